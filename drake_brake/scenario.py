"""Scenarios: what `drake-brake simulate` runs, as typed YAML (diagrams/*.yaml).

A scenario is loaded with Drake's yaml_load_typed against the `Scenario` dataclass; an override text
(`--scenario-text`) is merged on top of the file. Every value is checked in one place,
`Scenario.validate()`, which raises DrakeBrakeError naming the field and its allowed range.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import math
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_brake.braking import LWR_DAMPING, BrakingParams, make_law
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import PREDICTORS
from drake_brake.robot import (
    DEFAULT_BASE_FRAME,
    DEFAULT_EE_FRAME,
    DEFAULT_MODEL,
    Robot,
    resolve_path,
)

DIAGRAMS_DIR = Path(__file__).resolve().parents[1] / "diagrams"


def _vec(*values: float):
    return dataclasses.field(default_factory=lambda: list(values))


@dataclasses.dataclass
class RobotConfig:
    # URDF/SDFormat file path, or package://drake_brake_models/... (the project's models/).
    model: str = DEFAULT_MODEL
    # Frame welded to the world at the origin.
    base_frame: str = DEFAULT_BASE_FRAME
    # End-effector frame (its path is plotted and logged).
    ee_frame: str = DEFAULT_EE_FRAME
    # Robot bodies whose collision geometry counts in the robot–obstacle distance; empty: all.
    # (The plane scenario watches the wrist and flange, links 5-7: the base stands on the plane.)
    monitored_bodies: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Sphere:
    name: str = "sphere"
    center: list[float] = _vec(0.0, 0.0, 0.0)  # m, world frame
    radius: float = 0.1  # m, > 0


@dataclasses.dataclass
class Box:
    name: str = "box"
    center: list[float] = _vec(0.0, 0.0, 0.0)  # m, world frame
    size: list[float] = _vec(0.1, 0.1, 0.1)  # m, full edge lengths, each > 0
    rpy: list[float] = _vec(0.0, 0.0, 0.0)  # rad, roll-pitch-yaw of the box in world


@dataclasses.dataclass
class Plane:
    """A half-space: the obstacle is the side the normal points away from (e.g. the thesis'
    y = −0.0013 with free side y > −0.0013: point [0, −0.0013, 0], normal [0, 1, 0]).

    It is a Drake HalfSpace (the Clearance computes the cylinder–half-space distance Drake
    lacks); Meshcat draws no half-space, so a thin square slab `extent` wide stands for it."""

    name: str = "plane"
    point: list[float] = _vec(0.0, 0.0, 0.0)  # m, a point of the plane
    normal: list[float] = _vec(0.0, 0.0, 1.0)  # unitless, non-zero; towards the free side
    extent: float = 4.0  # m, > 0, edge of the drawn square (drawing only)


Obstacle = typing.Union[Sphere, Box, Plane]  # noqa: UP007  (yaml_load_typed needs Union)


@dataclasses.dataclass
class Scene:
    # Obstacles, tagged: [!Sphere {center: [...], radius: ...}, !Box {...}, !Plane {...}]
    # (untagged means !Sphere, as in Drake's YAML).
    obstacles: list[Obstacle] = dataclasses.field(default_factory=list)
    # Optional Drake model directives (.dmd.yaml; path or package://drake_brake_models/scenes/...)
    # adding fixed models; every collision geometry they bring counts as an obstacle.
    directives: str = ""


@dataclasses.dataclass
class Motion:
    """The nominal motion, as move_joint(q, t) commands: from `initial` to each waypoint in turn."""

    initial: list[float] = dataclasses.field(default_factory=list)  # rad, the start (at rest)
    waypoints: list[list[float]] = dataclasses.field(default_factory=list)  # rad, one per segment
    durations: list[float] = dataclasses.field(default_factory=list)  # s, > 0, one per waypoint
    frequency: float = 30.0  # rad/s, natural frequency of the tracking error, ≤ 0.5/period
    damping_ratio: float = 1.0  # unitless, > 0


@dataclasses.dataclass
class PredictorConfig:
    # constant_inertia, varying_inertia or exact.
    name: str = "varying_inertia"
    # Δ, s, > 0: how often the varying-inertia predictor re-evaluates M, C q̇, g.
    step: float = 0.01


@dataclasses.dataclass
class Visualization:
    # Meshcat publishing (and recording frame) period, s, > 0.
    publish_period: float = 0.02
    camera: list[float] = _vec(1.6, 1.6, 1.3)  # m, where the Meshcat camera sits, world frame
    target: list[float] = _vec(0.0, 0.0, 0.5)  # m, where it looks, world frame


@dataclasses.dataclass
class Scenario:
    name: str = "sphere"
    description: str = ""
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    scene: Scene = dataclasses.field(default_factory=Scene)
    motion: Motion = dataclasses.field(default_factory=Motion)
    # The braking law; it is evaluated every control_period (below), as everything else.
    braking: BrakingParams = dataclasses.field(default_factory=BrakingParams)
    # False: the nominal motion runs unguarded (no predictor, no trigger) — to show the collision.
    braking_enabled: bool = True
    predictor: PredictorConfig = dataclasses.field(default_factory=PredictorConfig)
    # ε, m, ≥ 0: brake when the predicted minimum robot–obstacle distance is ≤ ε.
    threshold: float = 0.05
    # Control period of the nominal controller, predictor, trigger and braking controller, s.
    control_period: float = 0.001
    # Simulated time, s, > 0 (a braked run ends `settle` s after the arm comes to rest).
    duration: float = 3.0
    # s, ≥ 0: how long a braked run goes on after rest (every |q̇_i| ≤ rest_velocity).
    settle: float = 0.1
    rest_velocity: float = 0.01  # rad/s, > 0
    # Integrator (RK3, error-controlled) target accuracy, in (0, 0.1).
    accuracy: float = 1e-6
    visualization: Visualization = dataclasses.field(default_factory=Visualization)

    def validate(self) -> "Scenario":
        """Raises DrakeBrakeError naming the first bad field and its allowed range."""
        _check_name(self.name)
        if not (_finite(self.threshold) and self.threshold >= 0.0):
            raise DrakeBrakeError(f"threshold (ε) must be ≥ 0 m, got {self.threshold}")
        if not (_finite(self.control_period) and 0.0 < self.control_period <= 0.1):
            raise DrakeBrakeError(
                f"control_period must be in (0, 0.1] s, got {self.control_period}"
            )
        if not (_finite(self.duration) and self.duration > 0.0):
            raise DrakeBrakeError(f"duration must be > 0 s, got {self.duration}")
        if not (_finite(self.settle) and self.settle >= 0.0):
            raise DrakeBrakeError(f"settle must be ≥ 0 s, got {self.settle}")
        if not (_finite(self.rest_velocity) and self.rest_velocity > 0.0):
            raise DrakeBrakeError(f"rest_velocity must be > 0 rad/s, got {self.rest_velocity}")
        if not (_finite(self.accuracy) and 0.0 < self.accuracy < 0.1):
            raise DrakeBrakeError(f"accuracy must be in (0, 0.1), got {self.accuracy}")
        if not (
            _finite(self.visualization.publish_period) and self.visualization.publish_period > 0
        ):
            raise DrakeBrakeError(
                "visualization.publish_period must be > 0 s, "
                f"got {self.visualization.publish_period}"
            )
        _check_vector("visualization.camera", self.visualization.camera)
        _check_vector("visualization.target", self.visualization.target)
        if np.allclose(self.visualization.camera, self.visualization.target):
            raise DrakeBrakeError("visualization.camera must differ from visualization.target")
        if self.predictor.name not in PREDICTORS:
            raise DrakeBrakeError(
                f"predictor.name: unknown '{self.predictor.name}'; allowed: {', '.join(PREDICTORS)}"
            )
        if not (_finite(self.predictor.step) and self.predictor.step > 0.0):
            raise DrakeBrakeError(f"predictor.step must be > 0 s, got {self.predictor.step}")
        for i, obstacle in enumerate(self.scene.obstacles):
            _check_obstacle(f"scene.obstacles[{i}]", obstacle)
        if self.scene.directives:
            resolve_directives(self.scene.directives)
        robot = Robot.load(
            model=self.robot.model, base_frame=self.robot.base_frame, ee_frame=self.robot.ee_frame
        )
        make_law(  # the law's own checks (damping gains per joint, ...)
            self.braking,
            effort_limit=robot.limits.effort,
            control_period=self.control_period,
            default_damping=LWR_DAMPING,
        )
        for i, body in enumerate(self.robot.monitored_bodies):
            if not robot.plant.HasBodyNamed(body, robot.instance):
                raise DrakeBrakeError(
                    f"robot.monitored_bodies[{i}]: the robot has no body '{body}'; allowed: "
                    + ", ".join(
                        robot.plant.get_body(b).name()
                        for b in robot.plant.GetBodyIndices(robot.instance)
                    )
                )
        # Imported here: systems import the braking package, which imports nothing from here.
        from drake_brake.systems.nominal_controller import JointMotion, joint_names

        if len(self.motion.initial) != robot.n:
            raise DrakeBrakeError(
                f"motion.initial needs {robot.n} joint angles (rad), got {len(self.motion.initial)}"
            )
        if not self.motion.waypoints:
            raise DrakeBrakeError("motion.waypoints: needs at least one waypoint")
        JointMotion(
            initial=self.motion.initial,
            waypoints=self.motion.waypoints,
            durations=self.motion.durations,
            limits=robot.limits,
            joint_names=joint_names(robot.plant),
        )
        if not (
            _finite(self.motion.frequency)
            and 0 < self.motion.frequency * self.control_period <= 0.5
        ):
            raise DrakeBrakeError(
                f"motion.frequency must be in (0, {0.5 / self.control_period:.4g}] rad/s, "
                f"got {self.motion.frequency}"
            )
        if not (_finite(self.motion.damping_ratio) and self.motion.damping_ratio > 0):
            raise DrakeBrakeError(
                f"motion.damping_ratio must be > 0, got {self.motion.damping_ratio}"
            )
        return self


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _check_name(name: str) -> None:
    # The name becomes the default output folder out/<name>.
    if not name or not all(c.isalnum() or c in "-_." for c in name) or name.startswith("."):
        raise DrakeBrakeError(
            f"name must be a non-empty word of letters, digits, '-', '_', '.', got '{name}'"
        )


def _check_vector(field: str, v, size: int = 3) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise DrakeBrakeError(f"{field} must be {size} finite numbers, got {v}")
    return a


def _check_obstacle(field: str, obstacle: Obstacle) -> None:
    if isinstance(obstacle, Sphere):
        _check_vector(f"{field}.center", obstacle.center)
        if not (_finite(obstacle.radius) and obstacle.radius > 0.0):
            raise DrakeBrakeError(f"{field}.radius must be > 0 m, got {obstacle.radius}")
    elif isinstance(obstacle, Box):
        _check_vector(f"{field}.center", obstacle.center)
        _check_vector(f"{field}.rpy", obstacle.rpy)
        size = _check_vector(f"{field}.size", obstacle.size)
        if not np.all(size > 0.0):
            raise DrakeBrakeError(f"{field}.size: every edge must be > 0 m, got {obstacle.size}")
    elif isinstance(obstacle, Plane):
        _check_vector(f"{field}.point", obstacle.point)
        normal = _check_vector(f"{field}.normal", obstacle.normal)
        if not np.linalg.norm(normal) > 1e-9:
            raise DrakeBrakeError(f"{field}.normal must be non-zero, got {obstacle.normal}")
        if not (_finite(obstacle.extent) and obstacle.extent > 0.0):
            raise DrakeBrakeError(f"{field}.extent must be > 0 m, got {obstacle.extent}")
    else:  # pragma: no cover - yaml_load_typed only builds the Union's types
        raise DrakeBrakeError(f"{field}: unknown obstacle type {type(obstacle).__name__}")
    if not obstacle.name:
        raise DrakeBrakeError(f"{field}.name must be non-empty")


def resolve_directives(path: str) -> Path:
    """The file behind scene.directives (a path or package://drake_brake_models/...)."""
    return resolve_path(
        path, field="scene.directives", suffixes=(".dmd.yaml",), kind="a .dmd.yaml file"
    )


# --- loading -------------------------------------------------------------------------------------


class _TaggedLoader(yaml.SafeLoader):
    """Reads any !Tag on a mapping as {'!': 'Tag', ...}, to check keys before Drake loads."""


def _construct_tagged(loader, tag_suffix, node):
    if isinstance(node, yaml.MappingNode):
        data = loader.construct_mapping(node, deep=True)
        return {"!": tag_suffix, **data}
    return loader.construct_object(node)


_TaggedLoader.add_multi_constructor("!", _construct_tagged)


def _field_types(cls) -> dict[str, typing.Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _is_number(data, cast) -> bool:
    if isinstance(data, bool):
        return False
    if isinstance(data, int | float):
        return cast is float or isinstance(data, int)
    try:  # PyYAML reads 1e-3 as a string; Drake's YAML reads it as the number it is
        cast(data)
        return isinstance(data, str)
    except (TypeError, ValueError):
        return False


_LEAVES = {
    float: (lambda x: _is_number(x, float), "a number"),
    int: (lambda x: _is_number(x, int), "an integer"),
    bool: (lambda x: isinstance(x, bool), "true or false"),
    str: (lambda x: isinstance(x, str), "a string"),
}


def _check_keys(where: str, data, schema) -> None:
    """Raises DrakeBrakeError for the first key that `schema` does not have, or the first value
    of the wrong type, naming its path."""
    if schema in _LEAVES:
        check, what = _LEAVES[schema]
        if not check(data):
            raise DrakeBrakeError(f"{where}: must be {what}, got {data!r}")
        return
    origin = typing.get_origin(schema)
    if origin is list:
        (item,) = typing.get_args(schema)
        if not isinstance(data, list):
            raise DrakeBrakeError(f"{where}: must be a list, got {data!r}")
        for i, x in enumerate(data):
            _check_keys(f"{where}[{i}]", x, item)
        return
    if origin is typing.Union:
        options = {t.__name__: t for t in typing.get_args(schema) if dataclasses.is_dataclass(t)}
        if isinstance(data, dict):
            # As in Drake's YAML: an untagged value is of the first type (e.g. !Sphere).
            tag = data.get("!", next(iter(options)))
            if tag not in options:
                raise DrakeBrakeError(
                    f"{where}: unknown type !{tag}; allowed: {', '.join('!' + k for k in options)}"
                )
            _check_keys(where, {k: v for k, v in data.items() if k != "!"}, options[tag])
        return
    if dataclasses.is_dataclass(schema):
        if not isinstance(data, dict):
            raise DrakeBrakeError(f"{where or 'scenario'}: must be a mapping of keys, got {data!r}")
        fields = _field_types(schema)
        for key, value in data.items():
            path = f"{where}.{key}" if where else str(key)
            if key == "!":
                raise DrakeBrakeError(f"{where or 'scenario'}: takes no type tag (!{value})")
            if key not in fields:
                raise DrakeBrakeError(f"{path}: unknown key; allowed: {', '.join(fields)}")
            _check_keys(path, value, fields[key])


def _parse(text: str, source: str):
    try:
        data = yaml.load(text, Loader=_TaggedLoader)
    except yaml.YAMLError as e:
        raise DrakeBrakeError(f"{source}: not valid YAML: {e}") from e
    data = {} if data is None else data
    try:
        _check_keys("", data, Scenario)
    except DrakeBrakeError as e:
        raise DrakeBrakeError(f"{source}: {e}") from None
    return data


def _load_typed(text: str, source: str, defaults: Scenario | None) -> Scenario:
    try:
        kwargs = {"defaults": defaults} if defaults is not None else {}
        return yaml_load_typed(schema=Scenario, data=text, **kwargs)
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise DrakeBrakeError(f"{source}: {e}") from e


def default_scenario_path() -> Path:
    return DIAGRAMS_DIR / "sphere.yaml"


def resolve_scenario_path(name_or_path: str | Path | None) -> Path:
    """A scenario file: a path, or the name of one in diagrams/ ('plane' -> diagrams/plane.yaml)."""
    if name_or_path is None:
        return default_scenario_path()
    path = Path(name_or_path).expanduser()
    if path.is_file():
        return path
    shipped = DIAGRAMS_DIR / f"{name_or_path}.yaml"
    if not path.suffix and shipped.is_file():
        return shipped
    available = ", ".join(sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml")))
    raise DrakeBrakeError(
        f"scenario: no such file '{name_or_path}'; give a path or one of: {available}"
    )


def load_scenario(
    path: str | Path | None = None, *, override: str = "", text: str | None = None
) -> Scenario:
    """Loads a scenario file (default: the sphere scenario), merges `override` YAML on top and
    validates the result. `text` loads from a string instead of a file."""
    if text is None:
        file = resolve_scenario_path(path)
        source = str(file)
        try:
            text = file.read_text()
        except OSError as e:
            raise DrakeBrakeError(f"scenario: cannot read '{file}': {e}") from e
    else:
        source = "scenario text"
    _parse(text, source)  # YAML syntax and unknown keys, with their paths
    scenario = _load_typed(text, source, None)
    if override.strip():
        _parse(override, "--scenario-text")
        scenario = _load_typed(override, "--scenario-text", scenario)
    return scenario.validate()


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML (what was run, written next to the outputs)."""
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)
