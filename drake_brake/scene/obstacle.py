"""What an obstacle type is, and the registry that makes a new one a single file.

An obstacle type is a dataclass (its YAML schema: the class name is its tag, `!Sphere`) that
derives from `Obstacle` and is decorated with `@register_obstacle`. It knows, in one place, how
to check its fields, the shape the distances are measured against, the shape drawn in Meshcat,
its pose, and how to draw itself in the PNG plots. The world builder (world.py), the clearance
and the plots ask the obstacle; none of them has a list of types.

Poses are functions of time (`X_WO(t)`), so an obstacle that moves needs no other room; the
obstacles shipped today are fixed (the world welds them at `X_WO(0)`).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import typing

import numpy as np
from pydrake.geometry import Shape
from pydrake.math import RigidTransform

from drake_brake.errors import DrakeBrakeError

OBSTACLE_COLOR = np.array([0.85, 0.1, 0.1, 0.6])  # rgba, Meshcat
PLOT_STYLE = {"color": "tab:red", "alpha": 0.3}  # matplotlib patches

# Registered obstacle types by YAML tag (= class name), in registration order: the first is what
# an untagged scene.obstacles entry is read as (Drake's YAML convention).
OBSTACLE_TYPES: dict[str, type] = {}


class Obstacle:
    """Base of the obstacle dataclasses (each declares a `name: str` field)."""

    name: str

    def check(self, field: str) -> None:
        """Raises DrakeBrakeError naming `field` (e.g. scene.obstacles[0]) and the bad value."""
        if not self.name:
            raise DrakeBrakeError(f"{field}.name must be non-empty")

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


def _refresh_schema() -> None:
    # yaml_load_typed reads dataclasses.fields(Scene) at every load, so the registry's current
    # types are what a scenario may hold.
    types = tuple(OBSTACLE_TYPES.values())
    item = typing.Union[types] if len(types) > 1 else (types[0] if types else Obstacle)  # noqa: UP007
    Scene.__dataclass_fields__["obstacles"].type = list[item]
