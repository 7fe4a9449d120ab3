"""What the stopping report measures: the grid of speeds, payloads and extensions (ISO 10218-1
Annex B's 33 / 66 / 100 %), and the initial state of each stop.

Extension: the flange's horizontal distance from the axis of joint 1 (the base's vertical axis), as
a fraction of the largest such distance, the arm stretched straight out horizontally from the
shoulder (joint 2). The report's configuration of extension e is that stretched arm (every joint
but the shoulder at 0) tilted from the vertical by q2 = ±asin(e): the fraction is exact for it, and
it is measured back by forward kinematics (`measured_extension`).

Speed s: every joint at s·q̇_max, all in the + direction except the shoulder (joint 2), which moves
either with gravity (the arm falling outward: the harder stop) or against it, as `direction` says.
Payload p: p·rated_payload kg, 5 cm past the flange (the scenarios' tool), a solid ball's inertia.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_brake.braking import law_names
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot
from drake_brake.scenario import Payload
from drake_brake.truth import add_payload

DRIVE_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
DIRECTIONS = ("with_gravity", "against_gravity")
SHOULDER = 1  # index of joint 2, the shoulder, which the extension tilts
PAYLOAD_COM = (0.0, 0.0, 0.05)  # m, in the flange frame
PAYLOAD_GYRATION = 0.0316  # m: I = m·r_g² per axis (a 5 cm ball: 0.4·0.05² = 0.001 m²)


@dataclasses.dataclass
class ReportParams:
    """The report's settings; every fraction in (0, 1]."""

    model: str = DRIVE_MODEL  # robot model (URDF/SDFormat path or package:// URL)
    # kg: KUKA's rated payload of the LWR 4+ (data sheet: 7 kg at full torque).
    rated_payload: float = 7.0
    speeds: list[float] = dataclasses.field(default_factory=lambda: [0.33, 0.66, 1.0])
    payloads: list[float] = dataclasses.field(default_factory=lambda: [0.33, 0.66, 1.0])
    extensions: list[float] = dataclasses.field(default_factory=lambda: [0.33, 0.66, 1.0])
    directions: list[str] = dataclasses.field(default_factory=lambda: list(DIRECTIONS))
    laws: list[str] = dataclasses.field(default_factory=lambda: list(law_names()))
    smoothing: str = "oscillation_check"  # the laws' smoothing (braking.smoothing)
    limit_scale: float = 0.5  # fraction of τ_max braking may use, (0, 1]
    latency: float = 0.002  # s, sensing + actuation (the LWR's bus: 1 + 1 ms), ≥ 0
    control_period: float = 0.001  # s, > 0: the trigger tick and the law's hold

    def __post_init__(self):
        for field in ("speeds", "payloads", "extensions"):
            values = getattr(self, field)
            if not values or not all(math.isfinite(x) and 0 < x <= 1 for x in values):
                raise DrakeBrakeError(f"report.{field}: fractions in (0, 1] needed, got {values}")
        _check_choice("directions", self.directions, DIRECTIONS)
        _check_choice("laws", self.laws, law_names())
        if not (math.isfinite(self.rated_payload) and self.rated_payload >= 0):
            raise DrakeBrakeError(f"report.rated_payload must be ≥ 0 kg, got {self.rated_payload}")
        if not (math.isfinite(self.limit_scale) and 0 < self.limit_scale <= 1):
            raise DrakeBrakeError(f"report.limit_scale must be in (0, 1], got {self.limit_scale}")
        if not (math.isfinite(self.latency) and self.latency >= 0):
            raise DrakeBrakeError(f"report.latency must be ≥ 0 s, got {self.latency}")
        if not (math.isfinite(self.control_period) and self.control_period > 0):
            raise DrakeBrakeError(f"report.control_period must be > 0 s, got {self.control_period}")

    @property
    def reaction_time(self) -> float:
        """s: the latency, then one trigger tick, before the braking torque acts."""
        return self.latency + self.control_period


def _check_choice(field: str, given: list[str], allowed) -> None:
    bad = [x for x in given if x not in allowed]
    if not given or bad:
        raise DrakeBrakeError(
            f"report.{field}: unknown {bad or 'empty list'}; allowed: {', '.join(allowed)}"
        )


def payload(params: ReportParams, fraction: float) -> Payload:
    mass = fraction * params.rated_payload
    return Payload(mass=mass, com=list(PAYLOAD_COM), inertia=[mass * PAYLOAD_GYRATION**2] * 3)


def payload_hook(robot_ee_frame: str, load: Payload):
    """BrakingSimulator's before_finalize: the payload welded to the flange."""

    def hook(plant: MultibodyPlant, instance: ModelInstanceIndex) -> None:
        add_payload(plant, instance, robot_ee_frame, load, visual=False)

    return hook


def extension_configuration(n: int, extension: float) -> np.ndarray:
    """The stretched arm tilted by asin(extension) from the vertical (sign: toward −x)."""
    q = np.zeros(n)
    q[SHOULDER] = math.asin(extension)
    return q


def horizontal_distance(robot: Robot, q) -> float:
    p = robot.ee_position(np.asarray(q, dtype=float))
    return float(math.hypot(p[0], p[1]))


def measured_extension(robot: Robot, q) -> float:
    """The flange's horizontal distance from joint 1's axis / the stretched-horizontal one."""
    full = extension_configuration(robot.n, 1.0)
    return horizontal_distance(robot, q) / horizontal_distance(robot, full)


def initial_velocity(plant: MultibodyPlant, robot: Robot, q, speed: float, direction: str):
    """speed·q̇_max, the shoulder's sign set by `direction` against gravity's torque at q."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, dtype=float))
    tau_g = plant.CalcGravityGeneralizedForces(context)  # the torque gravity applies
    sign = np.ones(robot.n)
    down = 1.0 if tau_g[SHOULDER] >= 0 else -1.0
    sign[SHOULDER] = down if direction == "with_gravity" else -down
    return speed * robot.limits.velocity * sign
