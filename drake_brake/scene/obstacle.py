"""What an obstacle type is, and the registry that makes a new one a single file.

An obstacle type is a dataclass (its YAML schema: the class name is its tag, `!Sphere`) that
derives from `Obstacle` and is decorated with `@register_obstacle`. It knows, in one place, how
to check its fields, the shape the distances are measured against, the shape drawn in Meshcat,
its pose, and how to draw itself in the PNG plots. The world builder (world.py), the clearance
and the plots ask the obstacle; none of them has a list of types.

Poses are functions of time. Any obstacle may carry a `motion` (obstacle_motion.py: its frame
translated along a trajectory); one made of several parts (`parts`, e.g. a person) may also move
its parts relative to its frame (`X_OG_at(t)`). A fixed single-part obstacle is welded to the
world (world.py); one that moves, or has several parts, gets a frame per part in SceneGraph,
posed by the ObstaclePoses system (systems/obstacle_poses.py).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import typing

import numpy as np
from pydrake.geometry import Shape
from pydrake.math import RigidTransform

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene.obstacle_motion import ObstacleMotion, OffsetPath

OBSTACLE_COLOR = np.array([0.85, 0.1, 0.1, 0.6])  # rgba, Meshcat
PLOT_STYLE = {"color": "tab:red", "alpha": 0.3}  # matplotlib patches

# Registered obstacle types by YAML tag (= class name), in registration order: the first is what
# an untagged scene.obstacles entry is read as (Drake's YAML convention).
OBSTACLE_TYPES: dict[str, type] = {}


@dataclasses.dataclass
class Obstacle:
    """Base of the obstacle dataclasses (each declares its own `name: str` field first, with its
    default). Every type inherits the optional `motion`."""

    name: str = ""
    # How the obstacle moves (obstacle_motion.py); none: fixed.
    motion: typing.Optional[ObstacleMotion] = None  # noqa: UP045 (yaml_load_typed's Optional)

    def check(self, field: str) -> None:
        """Raises DrakeBrakeError naming `field` (e.g. scene.obstacles[0]) and the bad value."""
        if not self.name:
            raise DrakeBrakeError(f"{field}.name must be non-empty")
        if self.motion is not None:
            self.motion.check(f"{field}.motion")

    # --- moving and composite obstacles ---

    def moves(self) -> bool:
        """Whether any part's pose in world changes with time."""
        return self.motion is not None

    def parts(self) -> list[tuple[str, Shape]]:
        """(name suffix, shape) of each part, drawn and measured alike; one part by default (the
        collision shape; a fixed single part keeps its own visual shape, world.add_obstacle)."""
        return [("", self.collision_shape()[0])]

    def X_OG_at(self, t: float) -> list[RigidTransform]:
        """Each part's pose in O at time t, s (fixed unless a type moves its parts)."""
        return [self.collision_shape()[1]]

    def offset(self, t: float) -> np.ndarray:
        """m, world: the motion's offset of O at time t (zero without a motion)."""
        if self.motion is None:
            return np.zeros(3)
        if getattr(self, "_path", None) is None:  # built once, on first use
            object.__setattr__(self, "_path", OffsetPath(self.motion))
        return self._path(t)

    def geometry_poses(self, t: float) -> tuple[RigidTransform, ...]:
        """X_WG of each part at time t, s: the motion's offset, then X_WO, then X_OG_at(t).
        The last four times' are kept: the safety layer's Clearance and its SceneGraph source
        (ObstaclePoses) both ask for the tick's time."""
        cache = getattr(self, "_poses", None)
        if cache is None:
            cache = {}
            object.__setattr__(self, "_poses", cache)
        poses = cache.get(t)
        if poses is None:
            X_WO = RigidTransform(self.offset(t)) @ self.X_WO(t)
            poses = tuple(X_WO @ X_OG for X_OG in self.X_OG_at(t))
            if len(cache) >= 4:
                cache.pop(next(iter(cache)))
            cache[t] = poses
        return poses

    def peak_speed(self) -> float:
        """m/s, the largest speed of any point of the obstacle: the motion's (a translation moves
        every point alike); a type that moves its parts adds theirs."""
        return self.motion.peak_speed() if self.motion is not None else 0.0

    def speed_bound(self) -> float:
        """m/s, the v_max the safety layer is told: motion.speed_bound, or the peak speed."""
        if self.motion is not None and self.motion.speed_bound >= 0:
            return float(self.motion.speed_bound)
        return self.peak_speed()

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        """The obstacle frame O in world at time t, s."""
        raise NotImplementedError

    def collision_shape(self) -> tuple[Shape, RigidTransform]:
        """(shape, X_OG): what distances are measured against, posed in O."""
        raise NotImplementedError

    def visual_shape(self) -> tuple[Shape, RigidTransform]:
        """(shape, X_OG): what Meshcat draws; the collision shape unless overridden."""
        return self.collision_shape()

    def draw(self, ax, axes: tuple[int, int], *, center: np.ndarray, reach: float) -> None:
        """Draws the obstacle's projection on world axes `axes` into a matplotlib Axes; `center`
        and `reach` (m) say where the plot looks, for unbounded obstacles."""


def register_obstacle(cls: type) -> type:
    """Class decorator: adds an obstacle dataclass to the scene's YAML schema under `!ClassName`."""
    if not (dataclasses.is_dataclass(cls) and issubclass(cls, Obstacle)):
        raise TypeError(f"{cls.__name__}: an obstacle type is a dataclass deriving from Obstacle")
    OBSTACLE_TYPES[cls.__name__] = cls
    _refresh_schema()
    return cls


def unregister_obstacle(cls: type) -> None:
    """Removes a type added by register_obstacle (for tests that add a toy type)."""
    OBSTACLE_TYPES.pop(cls.__name__, None)
    _refresh_schema()


@dataclasses.dataclass
class Scene:
    # Obstacles, tagged: [!Sphere {center: [...], radius: ...}, !Box {...}, !Plane {...}]
    # (untagged means the first registered type, !Sphere, as in Drake's YAML).
    obstacles: list = dataclasses.field(default_factory=list)  # type: set by _refresh_schema
    # Optional Drake model directives (.dmd.yaml; path or package://drake_brake_models/scenes/...)
    # adding fixed models; every collision geometry they bring counts as an obstacle.
    directives: str = ""
    # How the safety layer sees obstacles that move (distance/rows.py): bounded (only their pose
    # now and each motion's speed_bound: grown by v_max·(t_i + reaction time)) or known (their
    # trajectories: each predicted row against the obstacles at its time).
    moving_mode: str = "bounded"


def _refresh_schema() -> None:
    # yaml_load_typed reads dataclasses.fields(Scene) at every load, so the registry's current
    # types are what a scenario may hold.
    types = tuple(OBSTACLE_TYPES.values())
    item = typing.Union[types] if len(types) > 1 else (types[0] if types else Obstacle)  # noqa: UP007
    Scene.__dataclass_fields__["obstacles"].type = list[item]
