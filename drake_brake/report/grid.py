"""What the stopping report measures: the grid of speeds, payloads and extensions (ISO 10218-1
Annex B's 33 / 66 / 100 %), and the initial state of each stop, on any arm.

Extension: the flange's horizontal distance from the axis of joint 1 (the base's vertical axis), as
a fraction of the arm's reach, the largest such distance of its stretched arm. The stretched arm is
the arm as long as its limits allow: the flange farthest from the shoulder (joint 2), joint 1 and
the shoulder at 0 (`stretched_configuration`; q = 0 for the LWR and the iiwa). Tilting its shoulder
over the joint's range, the flange's distance from the axis has a smallest value (the arm upright,
the highest such pose if there are several) and, turning on from there, a largest one: the reach.
The state of extension e is the shoulder angle between the two where the distance is e·reach,
every other joint as stretched; an extension the arm cannot come that close to its axis with is an
error, not a row. It is measured back by forward kinematics (`measured_extension`).

Speed s: every joint at s·q̇_max, each towards the far side of its range (+ from the middle), except
the shoulder (joint 2), which moves either with gravity (the arm falling outward: the harder stop)
or against it, as `direction` says.
Payload p: p·rated_payload kg, 5 cm past the flange (the scenarios' tool), a solid ball's inertia;
the rated payload is the robot's defaults file's (`rated_payload`) unless given.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.optimize
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_brake.braking import law_names
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot, load_defaults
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
    # kg, ≥ 0; None: the robot's defaults file's rated_payload (the LWR 4+: 7 kg).
    rated_payload: float | None = None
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
        if self.rated_payload is None:
            try:
                self.rated_payload = load_defaults(self.model).rated_payload
            except DrakeBrakeError as e:
                raise DrakeBrakeError(f"report.model: {e}") from e
            if not self.rated_payload > 0:
                raise DrakeBrakeError(
                    f"report.rated_payload: not given, and the defaults file of '{self.model}' "
                    "names none (rated_payload: kg); give it"
                )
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


# Starts of the search for the stretched arm besides q = 0 (seeded: the same arm, the same state).
_STRETCH_STARTS = 16
_STRETCH_SEED = 0
_STRETCH_TOLERANCE = 1e-6  # m: a longer arm than q = 0's by less than this keeps q = 0's


def stretched_configuration(robot: Robot) -> np.ndarray:
    """The arm as long as its limits allow: joint 1 and the shoulder at 0 (clipped into their
    ranges), the joints past the shoulder where the flange is farthest from the shoulder's
    origin. Searched from q = 0 clipped into the limits and from seeded random starts; q = 0's
    result stands unless another is longer (an arm straight at q = 0, as the LWR and the iiwa, is
    that q = 0; the Panda's joints 4 and 6 are not straight at 0)."""
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    start = np.clip(np.zeros(robot.n), lo, hi)
    free = np.arange(SHOULDER + 1, robot.n)
    if free.size == 0:
        return start
    plant = robot.plant
    joint = plant.get_joint_actuator(plant.GetJointActuatorIndices()[SHOULDER]).joint()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, start)
    p_shoulder = joint.frame_on_child().CalcPoseInWorld(context).translation()

    def minus_length(x: np.ndarray) -> float:
        q = start.copy()
        q[free] = x
        return -float(np.linalg.norm(robot.ee_position(q) - p_shoulder))

    rng = np.random.default_rng(_STRETCH_SEED)
    starts = [start[free], *rng.uniform(lo[free], hi[free], size=(_STRETCH_STARTS, free.size))]
    bounds = list(zip(lo[free], hi[free], strict=True))
    found = [scipy.optimize.minimize(minus_length, x0, bounds=bounds, method="L-BFGS-B")
             for x0 in starts]  # fmt: skip
    best = min(range(len(found)), key=lambda k: found[k].fun)
    if found[best].fun > found[0].fun - _STRETCH_TOLERANCE:
        best = 0
    q = start.copy()
    q[free] = np.clip(found[best].x, lo[free], hi[free])
    return q


def horizontal_distance(robot: Robot, q) -> float:
    p = robot.ee_position(np.asarray(q, dtype=float))
    return float(math.hypot(p[0], p[1]))


# Shoulder angles sampled to find the stretched arm's nearest and farthest pose, then refined.
_SHOULDER_SAMPLES = 2001


@dataclasses.dataclass(frozen=True)
class ShoulderTilt:
    """The stretched arm tilted at its shoulder: from `upright` (the flange nearest the base's
    axis) to `outstretched` (farthest: `reach`), rad and m."""

    stretched: np.ndarray  # (n,) rad, the other joints' angles
    upright: float  # rad, shoulder angle
    outstretched: float  # rad, shoulder angle
    nearest: float  # m, the flange's distance from the axis, upright
    reach: float  # m, outstretched

    def distance(self, robot: Robot, shoulder: float) -> float:
        q = self.stretched.copy()
        q[SHOULDER] = shoulder
        return horizontal_distance(robot, q)


def shoulder_tilt(robot: Robot) -> ShoulderTilt:
    """The arm's upright and outstretched shoulder angles (see the module)."""
    if robot.n <= SHOULDER:
        raise DrakeBrakeError(
            f"report: the arm needs a shoulder (joint {SHOULDER + 1}); it has {robot.n} joint(s)"
        )
    stretched = stretched_configuration(robot)
    lo = robot.limits.position_lower[SHOULDER]
    hi = robot.limits.position_upper[SHOULDER]
    angles = np.linspace(lo, hi, _SHOULDER_SAMPLES)
    qs = np.repeat(stretched[None, :], len(angles), axis=0)
    qs[:, SHOULDER] = angles
    p = robot.ee_positions(qs)
    h = np.hypot(p[:, 0], p[:, 1])
    # Upright: the smallest distance (to 1e-9 m), the highest flange among such poses.
    ties = np.flatnonzero(h <= h.min() + 1e-9)
    i = int(ties[np.argmax(p[ties, 2])])

    # Outstretched: turning on from upright while the distance grows, whichever way gets
    # farther (up on a tie).
    def turn(step: int) -> int:
        j = i
        while 0 <= j + step < len(h) and h[j + step] > h[j]:
            j += step
        return j

    j = max((turn(1), turn(-1)), key=lambda k: h[k])
    if j == i:
        raise DrakeBrakeError(
            "report: tilting the stretched arm's shoulder does not move its flange away from the "
            "base's axis; no extension can be built"
        )
    tilt = ShoulderTilt(stretched, float(angles[i]), float(angles[j]), float(h[i]), float(h[j]))

    def refine(k: int, sign: float) -> float:
        a, b = angles[max(k - 1, 0)], angles[min(k + 1, len(angles) - 1)]
        found = scipy.optimize.minimize_scalar(
            lambda x: sign * tilt.distance(robot, x),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-10},
        )
        return float(found.x)

    upright, outstretched = refine(i, 1.0), refine(j, -1.0)
    return ShoulderTilt(
        stretched,
        upright,
        outstretched,
        tilt.distance(robot, upright),
        tilt.distance(robot, outstretched),
    )


def extension_configuration(
    robot: Robot, extension: float, *, tilt: ShoulderTilt | None = None
) -> np.ndarray:
    """The stretched arm with its shoulder tilted so that the flange is extension·reach from the
    base's axis (between upright and outstretched). DrakeBrakeError if the arm cannot.
    `tilt`: the arm's shoulder_tilt, if already computed."""
    tilt = tilt if tilt is not None else shoulder_tilt(robot)
    target = extension * tilt.reach
    if target < tilt.nearest:
        raise DrakeBrakeError(
            f"report.extensions: {extension:g} cannot be built on this arm: its stretched "
            f"flange comes no closer than {tilt.nearest:.3f} m to the base's axis, "
            f"{tilt.nearest / tilt.reach:.1%} of its {tilt.reach:.3f} m reach; allowed: "
            f"({tilt.nearest / tilt.reach:.3f}, 1]"
        )
    q = tilt.stretched.copy()
    if extension >= 1.0:
        q[SHOULDER] = tilt.outstretched
    else:
        q[SHOULDER] = scipy.optimize.brentq(
            lambda x: tilt.distance(robot, x) - target,
            tilt.upright,
            tilt.outstretched,
            xtol=1e-12,
        )
    robot.check_state(q, np.zeros(robot.n))
    return q


def measured_extension(robot: Robot, q, *, tilt: ShoulderTilt | None = None) -> float:
    """The flange's horizontal distance from joint 1's axis / the arm's reach."""
    tilt = tilt if tilt is not None else shoulder_tilt(robot)
    return horizontal_distance(robot, q) / tilt.reach


def initial_velocity(plant: MultibodyPlant, robot: Robot, q, speed: float, direction: str):
    """speed·q̇_max: each joint towards the far side of its range from q (+ from the middle), the
    shoulder's sign set by `direction` against gravity's torque at q."""
    context = plant.CreateDefaultContext()
    q = np.asarray(q, dtype=float)
    plant.SetPositions(context, q)
    tau_g = plant.CalcGravityGeneralizedForces(context)  # the torque gravity applies
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    sign = np.where(hi - q >= q - lo, 1.0, -1.0)
    down = 1.0 if tau_g[SHOULDER] >= 0 else -1.0
    sign[SHOULDER] = down if direction == "with_gravity" else -down
    return speed * robot.limits.velocity * sign
