"""The robot: loading its model into a MultibodyPlant, its joint limits, end-effector frame and
its own defaults.

A robot model may have a defaults file beside it, `<model name>.robot.yaml` (e.g.
models/lwr4plus.robot.yaml next to lwr4plus.urdf): the frames to weld and to follow, the
joint-damping gains, a typical pose. They belong to that arm, so they live with its model; another
arm brings its own file or names them in its scenario.
"""

# No `from __future__ import annotations`: yaml_load_typed reads RobotDefaults' field types.
import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import CollisionFilterDeclaration, SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_brake import arm_joints, packages
from drake_brake.collision_meshes import prepare_urdf
from drake_brake.errors import DrakeBrakeError
from drake_brake.packages import MODELS_DIR, MODELS_PACKAGE  # noqa: F401 (used from here)
from drake_brake.paths import read_limited, what_is

DEFAULT_MODEL = f"package://{MODELS_PACKAGE}/lwr4plus.urdf"
DEFAULTS_SUFFIX = ".robot.yaml"

# Slack on limit checks, so that a state read back from a file or a log at a limit still passes.
_LIMIT_TOLERANCE = 1e-9
MAX_MODEL_BYTES = 64 * 2**20  # a robot model's text (a URDF of a whole humanoid is ~1 MB)


def make_parser(
    plant: MultibodyPlant,
    *,
    model_file: Path | None = None,
    package_paths: Sequence[str] = (),
    wanted: Sequence[str] = (),
) -> Parser:
    """A Parser that knows the packages of this run (drake_brake.packages): the project's
    models/, the given package paths, and those found from `model_file` upwards."""
    parser = Parser(plant)
    packages.populate(
        parser.package_map(), model_file=model_file, package_paths=package_paths, wanted=wanted
    )
    return parser


def resolve_path(
    path: str,
    *,
    field: str,
    suffixes: tuple[str, ...],
    kind: str,
    package_paths: Sequence[str] = (),
) -> Path:
    """The file behind a path or package:// URL, checked to exist and to end in one of
    `suffixes`; errors name `field` and say what `kind` of file it must be."""
    if path.startswith("package://"):
        file = packages.resolve_url(path, field=field, package_paths=package_paths)
    else:
        file = Path(path).expanduser()
    found = what_is(file)
    if found == "missing":
        raise DrakeBrakeError(f"{field}: no such file '{path}' (resolved to {file})")
    if found is not None:
        raise DrakeBrakeError(f"{field}: '{path}' is {found}; give {kind}")
    if not file.name.lower().endswith(suffixes):
        raise DrakeBrakeError(f"{field}: '{path}' must be {kind}")
    return file


def resolve_model_path(model: str, package_paths: Sequence[str] = ()) -> Path:
    """The robot model file behind a path or package:// URL; raises if there is none."""
    return resolve_path(
        model,
        field="robot model",
        suffixes=(".urdf", ".sdf", ".xml"),
        kind="a URDF (.urdf) or SDFormat (.sdf) file",
        package_paths=package_paths,
    )


@dataclass
class RobotDefaults:
    """A robot model's own defaults (its `<name>.robot.yaml`); empty means "none given"."""

    base_frame: str = ""  # frame welded to the world at the origin
    ee_frame: str = ""  # end-effector frame (its path is predicted, plotted and logged)
    # Joint-damping braking gains K_d, N·m·s/rad, one per joint (braking.damping overrides).
    damping: list[float] = dataclasses.field(default_factory=list)
    # rad: a typical working pose, one angle per joint (`drake-brake figures` brakes from it).
    pose: list[float] = dataclasses.field(default_factory=list)
    # rad: the accuracy campaign's states lie on centre + amplitude·sin(...) (accuracy.py);
    # empty: the middle of the joint range and 60 % of its half-width.
    sweep_centre: list[float] = dataclasses.field(default_factory=list)
    sweep_amplitude: list[float] = dataclasses.field(default_factory=list)
    # kg: the maker's rated payload (the stopping report's 100 % payload); 0: not given.
    rated_payload: float = 0.0
    # Joints welded at a position, rad or m, {name: position}: a gripper's fingers, a <mimic>
    # joint (arm_joints.py). The safety layer sees the joints that remain.
    locked_joints: dict[str, float] = dataclasses.field(default_factory=dict)
    # N·m, {name: effort}: the effort limit of a revolute joint that has no actuator in the
    # model (a URDF joint without a <transmission>); default: its URDF <limit effort=...>.
    effort_limits: dict[str, float] = dataclasses.field(default_factory=dict)


def defaults_path(model_file: Path) -> Path:
    """Where a model's defaults file is: beside it, `<name>.robot.yaml`."""
    return model_file.with_name(model_file.name.rsplit(".", 1)[0] + DEFAULTS_SUFFIX)


def load_defaults(model: str, package_paths: Sequence[str] = ()) -> RobotDefaults:
    """The defaults file beside the model (RobotDefaults() if there is none)."""
    file = defaults_path(resolve_model_path(model, package_paths))
    if not file.is_file():
        return RobotDefaults()
    try:
        return yaml_load_typed(schema=RobotDefaults, filename=str(file))
    except (RuntimeError, ValueError, TypeError) as e:
        raise DrakeBrakeError(f"robot defaults: cannot read '{file}': {e}") from e


def _frame(given: str, default: str, *, field: str, model: str) -> str:
    if given:
        return given
    if default:
        return default
    raise DrakeBrakeError(
        f"{field}: not given, and '{model}' has no defaults file ({DEFAULTS_SUFFIX}) naming one"
    )


def _parse(plant: MultibodyPlant, model: str, path: Path, package_paths: Sequence[str]):
    """The model's one instance in `plant`, its package:// references checked first and its
    collision meshes made measurable (collision_meshes.py); and the model's text."""
    text = read_limited(
        path, limit=MAX_MODEL_BYTES, field="robot model", what="a URDF or SDFormat file"
    ).decode("utf-8", errors="replace")
    used = packages.referenced_packages(text)
    parser = make_parser(plant, model_file=path, package_paths=package_paths, wanted=used)
    packages.check_known(parser.package_map(), used, file=path, field="robot model")
    is_urdf = path.suffix.lower() == ".urdf"
    prepared = prepare_urdf(path, text, parser.package_map()) if is_urdf else None
    try:
        if prepared is None:
            instances = parser.AddModels(str(path))
        else:
            instances = parser.AddModelsFromString(prepared, "urdf")
    except RuntimeError as e:
        fix = ""
        if "MakeConvexHull" in str(e):
            fix = (
                " (a collision mesh Drake cannot measure: convert it to .obj and point the "
                "<collision> mesh at it; a .urdf's are converted by drake_brake)"
            )
        raise DrakeBrakeError(f"robot model: cannot parse '{model}': {e}{fix}") from e
    if len(instances) != 1:
        raise DrakeBrakeError(f"robot model: '{model}' holds {len(instances)} models, not one")
    return instances[0], (text if is_urdf else "")


def add_robot(
    plant: MultibodyPlant,
    *,
    model: str = DEFAULT_MODEL,
    base_frame: str = "",
    package_paths: Sequence[str] = (),
) -> ModelInstanceIndex:
    """Parses the robot into an unfinalized plant, locks the joints its defaults file locks,
    gives actuators to the revolute joints without one (arm_joints.py) and welds its base
    frame (default: the defaults file's) to the world, unless the model joins the world
    itself."""
    path = resolve_model_path(model, package_paths)
    # Parsed before its defaults are read: a broken model is named as such, not as a model
    # whose defaults file is missing.
    instance, urdf_text = _parse(plant, model, path, package_paths)
    defaults = load_defaults(model, package_paths)
    defaults_file = defaults_path(path).name
    joints = arm_joints.urdf_joints(urdf_text) if urdf_text else {}
    mimics = {name: j["mimic"] for name, j in joints.items() if j["mimic"]}
    arm_joints.lock_joints(
        plant, instance, defaults.locked_joints, mimics=mimics, defaults_file=defaults_file
    )
    arm_joints.add_actuators(
        plant,
        instance,
        urdf=joints,
        effort_limits=defaults.effort_limits,
        defaults_file=defaults_file,
    )
    if arm_joints.attaches_itself(plant, instance):
        return instance
    base_frame = _frame(base_frame, defaults.base_frame, field="robot.base_frame", model=model)
    if not plant.HasFrameNamed(base_frame, instance):
        raise DrakeBrakeError(f"robot model: '{model}' has no base frame '{base_frame}'")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_frame, instance))
    return instance


def exclude_self_collisions(
    plant: MultibodyPlant, scene_graph: SceneGraph, instance: ModelInstanceIndex
) -> None:
    """Filters every robot-robot geometry pair: no self-contact, no self-distance queries."""
    bodies = [plant.get_body(index) for index in plant.GetBodyIndices(instance)]
    geometries = plant.CollectRegisteredGeometries(bodies)  # already a GeometrySet
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(geometries)
    )


@dataclass(frozen=True)
class JointLimits:
    """Limits of the actuated joints, in the plant's joint order."""

    position_lower: np.ndarray  # rad
    position_upper: np.ndarray  # rad
    velocity: np.ndarray  # rad/s, symmetric
    effort: np.ndarray  # N·m, symmetric

    @classmethod
    def from_plant(cls, plant: MultibodyPlant) -> "JointLimits":
        effort_lower, effort_upper = plant.GetEffortLowerLimits(), plant.GetEffortUpperLimits()
        velocity_upper = plant.GetVelocityUpperLimits()
        lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        unlimited = np.flatnonzero(~(np.isfinite(lower) & np.isfinite(upper)))
        if unlimited.size:
            # The nominal motion, the braking tests and the hold check positions against them.
            raise DrakeBrakeError(
                f"robot model: every joint needs finite position limits (<limit lower=... "
                f"upper=...>, not a continuous joint); position {int(unlimited[0])} has "
                f"[{lower[unlimited[0]]:g}, {upper[unlimited[0]]:g}] rad"
            )
        if not (np.all(np.isfinite(effort_upper)) and np.all(effort_upper > 0)):
            raise DrakeBrakeError(
                "robot model: every joint needs a finite, positive effort limit and an actuator "
                "(in URDF, <limit effort=...> and a <transmission> per joint)"
            )
        if not np.all(np.isfinite(velocity_upper)):
            raise DrakeBrakeError(
                "robot model: every joint needs a finite velocity limit (<limit velocity=...>)"
            )
        if not np.array_equal(-effort_lower, effort_upper):
            raise DrakeBrakeError(
                "robot model: effort limits must be symmetric (lower = −upper), got "
                f"lower {effort_lower}, upper {effort_upper}"
            )
        return cls(
            position_lower=plant.GetPositionLowerLimits(),
            position_upper=plant.GetPositionUpperLimits(),
            velocity=velocity_upper,
            effort=effort_upper,
        )


class Robot:
    """A finalized plant that holds one arm, with its joint limits and end-effector frame.

    The arm's positions and velocities must be all of the plant's (nq = nv = number of actuators).
    Forward kinematics runs on one context owned by this object: build once, reuse.
    `defaults` are the model's own (its defaults file); `ee_frame` empty means theirs.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        instance: ModelInstanceIndex,
        *,
        ee_frame: str = "",
        defaults: RobotDefaults | None = None,
    ):
        if not plant.is_finalized():
            raise DrakeBrakeError("Robot needs a finalized MultibodyPlant")
        defaults = defaults if defaults is not None else RobotDefaults()
        ee_frame = _frame(ee_frame, defaults.ee_frame, field="robot.ee_frame", model="the model")
        n = plant.num_positions()
        if plant.num_velocities() != n or plant.num_actuators() != n:
            raise DrakeBrakeError(
                f"robot model: every joint must be a 1-dof actuated joint (nq={n}, "
                f"nv={plant.num_velocities()}, actuators={plant.num_actuators()}): "
                f"{arm_joints.describe_mismatch(plant)}"
            )
        if not plant.HasFrameNamed(ee_frame, instance):
            raise DrakeBrakeError(f"robot model: no end-effector frame '{ee_frame}'")
        if not (math.isfinite(defaults.rated_payload) and defaults.rated_payload >= 0):
            raise DrakeBrakeError(
                f"robot defaults: rated_payload must be a finite mass ≥ 0 kg (0: not given), "
                f"got {defaults.rated_payload}"
            )
        for field in ("damping", "pose", "sweep_centre", "sweep_amplitude"):
            given = getattr(defaults, field)
            if given and len(given) != n:
                raise DrakeBrakeError(
                    f"robot defaults: {field} needs {n} values (one per joint), got {len(given)}"
                )
        self.plant = plant
        self.instance = instance
        self.n = n
        self.defaults = defaults
        self.limits = JointLimits.from_plant(plant)
        self.ee_frame = plant.GetFrameByName(ee_frame, instance)
        self._context = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._origin = np.zeros(3)

    @classmethod
    def load(
        cls,
        *,
        model: str = DEFAULT_MODEL,
        base_frame: str = "",
        ee_frame: str = "",
        package_paths: Sequence[str] = (),
    ) -> "Robot":
        """A robot on a plant of its own (continuous, no SceneGraph): for dynamics, prediction."""
        plant = MultibodyPlant(time_step=0.0)
        instance = add_robot(plant, model=model, base_frame=base_frame, package_paths=package_paths)
        plant.Finalize()
        defaults = load_defaults(model, package_paths)
        return cls(plant, instance, ee_frame=ee_frame, defaults=defaults)

    def check_state(self, q, v, *, check_velocity: bool = True):
        """Returns (q, v) as float arrays; raises DrakeBrakeError naming what is wrong."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        for name, x in (("q", q), ("v", v)):
            if x.shape != (self.n,):
                raise DrakeBrakeError(f"state: {name} must have shape ({self.n},), got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise DrakeBrakeError(f"state: {name} must be finite, got {x}")
        lo, hi = self.limits.position_lower, self.limits.position_upper
        bad = np.flatnonzero((q < lo - _LIMIT_TOLERANCE) | (q > hi + _LIMIT_TOLERANCE))
        if bad.size:
            i = bad[0]
            raise DrakeBrakeError(
                f"state: q[{i}] = {q[i]:.6g} rad is outside the joint limits "
                f"[{lo[i]:.6g}, {hi[i]:.6g}] rad"
            )
        if check_velocity:
            vmax = self.limits.velocity
            bad = np.flatnonzero(np.abs(v) > vmax * (1 + _LIMIT_TOLERANCE))
            if bad.size:
                i = bad[0]
                raise DrakeBrakeError(
                    f"state: v[{i}] = {v[i]:.6g} rad/s is outside the velocity limits "
                    f"[{-vmax[i]:.6g}, {vmax[i]:.6g}] rad/s"
                )
        return q, v

    def ee_position(self, q: np.ndarray) -> np.ndarray:
        """p_WE: the end-effector frame's origin in world, shape (3,)."""
        return self.ee_positions(np.asarray(q)[None, :])[0]

    def ee_positions(self, qs: np.ndarray) -> np.ndarray:
        """p_WE for each row of qs, shape (N, 3); the predictors call this every tick."""
        plant, context, frame, world = self.plant, self._context, self.ee_frame, self._world
        qs = np.atleast_2d(qs)
        if not np.isfinite(qs).all():  # SetPositions would end the process (SystemExit)
            raise DrakeBrakeError("robot: end-effector positions of a non-finite configuration")
        ee = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            plant.SetPositions(context, q)
            ee[k] = plant.CalcPointsPositions(context, frame, self._origin, world)[:, 0]
        return ee
