"""Scenarios: what `drake-brake simulate` runs, as typed YAML (diagrams/*.yaml).

Configuration only: the dataclasses of a scenario and their field-local checks. A scenario is
read along one path: Drake's YAML reader (`yaml_load_data`) parses the text, the parsed tree is
checked against these dataclasses so that an unknown key or a value of the wrong type is named
by its path (`scene.obstacles[0].centre: unknown key`), and Drake's `yaml_load_typed` builds the
dataclasses (an override text, `--scenario-text`, is merged on top of the file the same way).
`Scenario.validate()` checks each value's range, raising DrakeBrakeError naming the field.

What needs the robot model (waypoints inside its joint limits, one damping gain per joint, the
monitored bodies) is checked where the model is loaded, once, by the diagram factory.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import math
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_brake.braking import BrakingParams
from drake_brake.checks import (
    MIN_CONTROL_PERIOD,
    MIN_PREDICTION_STEP,
    OVERRUN_MODES,
    check_control_period,
    check_positive,
    check_vector,
    plain,
    require,
)
from drake_brake.distance.rows import MODES as MOVING_MODES
from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import read_limited, shipped, what_is
from drake_brake.prediction import PREDICTOR_CLASSES
from drake_brake.robot import DEFAULT_MODEL, resolve_model_path
from drake_brake.scene import Scene, resolve_directives

DIAGRAMS_DIR = shipped("diagrams")
# Bytes of a scenario file or text. A scenario is a page of settings (the shipped ones are a few
# KB) and PyYAML parses about a megabyte a second: above the limit a file is a mistake (a log, a
# data file) that would stall the command for minutes, not a scenario.
MAX_SCENARIO_BYTES = 1_000_000
MAX_LATENCY_TICKS = 100
# Control ticks a run may last: every tick is logged (~0.7 KB in memory, 0.23 KB in
# trajectory.npz), so 1e6 ticks (1000 s at 1 kHz) cost ~0.7 GB.
MAX_TICKS = 1_000_000
# Consecutive ticks a held d̂ may stand for (predictor.max_held_ticks): each lowers it again
# by a first-order bound, which holds the better the shorter the run of them.
MAX_HELD_TICKS = 10
MIN_SIMULATOR_STEP = 1e-6  # s, simulator.max_step_size: a thousand steps per 1 ms tick


def _vec(*values: float):
    return dataclasses.field(default_factory=lambda: list(values))


@dataclasses.dataclass
class RobotConfig:
    # URDF/SDFormat file path, or package://drake_brake_models/... (the project's models/).
    model: str = DEFAULT_MODEL
    # Frame welded to the world at the origin; empty: the model's defaults file's (robot.py).
    base_frame: str = ""
    # End-effector frame (its path is predicted, plotted and logged); empty: the model's default.
    ee_frame: str = ""
    # Robot bodies whose collision geometry counts in the robot–obstacle distance; empty: all.
    # (The plane scenario watches the wrist and flange, links 5-7: the base stands on the plane.)
    monitored_bodies: list[str] = dataclasses.field(default_factory=list)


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
    # Δ, s, ≥ 0.0001: how often the varying-inertia predictor re-evaluates M, C q̇, g.
    step: float = 0.01
    # true: a tick whose prediction and distance check took longer (wall clock) than the control
    # period fires the trigger, as a real-time controller that missed its deadline would have no
    # fresh prediction; false: simulated time waits for the computation (the default).
    deadline: bool = False
    # With the deadline, what a tick whose prediction overran does: brake (fire, fail-safe) or
    # hold (experimental, warned: the previous tick's d̂, lowered by how far the start state
    # moved, times a safety factor that is not derived: safety/deadline.py).
    overrun: str = "brake"
    # hold: at most this many consecutive ticks hold, ≥ 1; the next overrun fires.
    max_held_ticks: int = 1
    # true: go on predicting after the trigger fired (d̂ logged while braking, a diagnostic of
    # the prediction's consistency); false: stop, as on the robot, and hold the prediction the
    # trigger fired on (the default: a third of a braked run's ticks spared).
    after_trigger: bool = False
    # true: the trigger's d̂ is the exact bound at every tick (for studies of the prediction
    # against the true distance; every needed row measured, ~0.1–0.3 ms more a tick); false:
    # above ε + margin d̂ is a lower bound (the rows that decide only: the same decisions).
    exact_distance: bool = False
    # true: the reference d̂ (distance/reference.py: every row, every pair) is computed beside
    # the trigger's at every tick and the summary says where they differ (none may); slow.
    audit: bool = False


@dataclasses.dataclass
class Visualization:
    # Meshcat publishing (and recording frame) period, s, > 0.
    publish_period: float = 0.02
    camera: list[float] = _vec(1.6, 1.6, 1.3)  # m, where the Meshcat camera sits, world frame
    target: list[float] = _vec(0.0, 0.0, 0.5)  # m, where it looks, world frame
    # The predicted stop drawn over the run (systems/prediction_visualizer.py), with braking on:
    # the ghost arm at the predicted rest pose, the predicted flange path, the closest points.
    ghost: bool = True
    # s, ≥ control_period: how often the prediction is drawn (and recorded: the recording grows
    # with 1 / ghost_period).
    ghost_period: float = 0.01
    shell: bool = True  # the obstacles grown by ε (threshold), translucent


MAX_GYRATION_RADIUS = 0.5  # m, of a payload: a 1.7 m rod about its middle


@dataclasses.dataclass
class Payload:
    """A rigid load fixed to the end-effector frame (a tool, a part)."""

    mass: float = 0.0  # kg, ≥ 0 (0: none)
    com: list[float] = _vec(0.0, 0.0, 0.0)  # m, its centre of mass in the end-effector frame
    # kg·m², principal moments about the centre of mass, along the end-effector frame's axes, ≥ 0,
    # each at most the sum of the other two (a rigid body's); all 0 for a point mass.
    inertia: list[float] = _vec(0.0, 0.0, 0.0)


@dataclasses.dataclass
class Friction:
    """Joint friction of the simulated arm: τ_f = −viscous·q̇ − coulomb·tanh(q̇/smoothing)."""

    coulomb: list[float] = dataclasses.field(default_factory=list)  # N·m, ≥ 0, per joint (or [])
    viscous: list[float] = dataclasses.field(default_factory=list)  # N·m·s/rad, ≥ 0 (or [])
    smoothing: float = 0.01  # rad/s, > 0: below this speed Coulomb friction fades to zero


@dataclasses.dataclass
class Truth:
    """How the simulated arm (the truth) differs from the robot model the controllers, the law
    and the predictor compute with. The defaults: not at all."""

    payload: Payload = dataclasses.field(default_factory=Payload)
    friction: Friction = dataclasses.field(default_factory=Friction)
    mass_scale: float = 1.0  # every link's mass and inertia × this, > 0 (a model error)
    # Another model file for the simulated arm, e.g. the drive-train LWR while the safety layer
    # believes the data-sheet one; empty: robot.model. It may differ in its dynamics only (same
    # joints, kinematics and collision geometry; checked when the diagram is built).
    model: str = ""


@dataclasses.dataclass
class Hold:
    """The stop that holds: once the trigger has fired and the arm is at rest (every
    |q̇_i| ≤ rest_velocity), the braking controller latches "holding" and from then on sends
    τ = M(q)(ω²(q_hold − q) − 2ζω q̇) + C q̇ + g(q), clipped to the law's torque limit
    (±braking.limit_scale·τ_max, τ_max on a joint whose weight that cannot hold): a position
    hold at the stop configuration with gravity compensation, as the real LWR's controlled stop
    before its brakes engage. It never releases by itself. With sensor noise, "at rest" is
    within the estimate's own noise (diagram.latch_velocity)."""

    enabled: bool = True  # false: the braking law goes on after rest (the arm may sag)
    frequency: float = 200.0  # ω, rad/s, in (0, 0.5 / control_period]
    damping_ratio: float = 1.0  # ζ, unitless, > 0


@dataclasses.dataclass
class Filter:
    """The safety layer's observer of the measured state (systems/state_estimator.py): a
    per-joint steady-state Kalman filter on [q, q̇, model's acceleration error] around the
    model's prediction under the commanded torques."""

    # true: filter when position_noise or velocity_noise > 0 (without noise the estimator is the
    # unfiltered one, bit for bit); false: the raw measurement, noise and all.
    enabled: bool = True
    # rad/s², > 0, σ_a of the model's acceleration error on every joint; -1: per joint, from
    # known.payload_mass (M⁻¹Δg at its ends, at least 0.5 rad/s² for what is not modelled).
    acceleration_noise: float = -1.0
    # s, > 0: the model's error may change by σ_a within this time. Shorter: the filter follows
    # a sudden model error sooner and filters the noise less.
    bias_time: float = 0.02


@dataclasses.dataclass
class Sensing:
    """Between the plant and the controllers: what they measure of the arm's state."""

    latency_ticks: int = 0  # control periods between a state and its measurement, ≥ 0
    position_resolution: float = 0.0  # rad, encoder quantisation step, ≥ 0 (0: exact)
    position_noise: float = 0.0  # rad, σ of Gaussian noise on q, ≥ 0
    velocity_noise: float = 0.0  # rad/s, σ of Gaussian noise on q̇, ≥ 0
    seed: int = 0  # of the noise
    # The latency_ticks the safety layer is told of and compensates (-1: the true one). Set it
    # below latency_ticks to run beyond the declared bound.
    assumed_latency_ticks: int = -1
    # The observer filtering the noise for the safety layer.
    filter: Filter = dataclasses.field(default_factory=Filter)

    def assumed(self) -> int:
        return self.latency_ticks if self.assumed_latency_ticks < 0 else self.assumed_latency_ticks

    def filtered(self) -> bool:
        """Whether the safety layer filters the measurement (sensing.filter.enabled)."""
        noisy = self.position_noise > 0 or self.velocity_noise > 0
        return self.filter.enabled and noisy


@dataclasses.dataclass
class Actuation:
    """Between the controllers and the plant."""

    latency_ticks: int = 0  # control periods between a torque command and the motors, ≥ 0
    # The latency_ticks the safety layer is told of and compensates (-1: the true one).
    assumed_latency_ticks: int = -1

    def assumed(self) -> int:
        return self.latency_ticks if self.assumed_latency_ticks < 0 else self.assumed_latency_ticks


@dataclasses.dataclass
class Known:
    """What the safety layer is told about the truth (its margins come from these bounds)."""

    # kg, [lowest, highest] payload mass the arm may carry (at Truth.payload's centre of mass);
    # the controllers and the predictor model the arm with the payload they are told of.
    payload_mass: list[float] = _vec(0.0, 0.0)
    # [lowest, highest] of truth.mass_scale (every link's mass and inertia × it, > 0): a model
    # error the safety layer is told to tolerate; the model carries the midpoint.
    mass_scale: list[float] = _vec(1.0, 1.0)


def _validate_payload(payload: Payload) -> None:
    require(payload.mass >= 0, "truth.payload.mass must be ≥ 0 kg", payload.mass)
    check_vector("truth.payload.com", payload.com)
    moments = check_vector("truth.payload.inertia", payload.inertia)
    if not np.all(moments >= 0):
        raise DrakeBrakeError(
            f"truth.payload.inertia: every moment must be ≥ 0 kg·m², got {payload.inertia}"
        )
    if np.any(moments > moments.sum() - moments + 1e-12 * moments.sum()):
        raise DrakeBrakeError(
            "truth.payload.inertia: each principal moment must be at most the sum of the "
            f"other two (a rigid body's), got {payload.inertia}"
        )
    if payload.mass == 0 and np.any(moments > 0):
        raise DrakeBrakeError(
            f"truth.payload.inertia: must be 0 without a payload (mass 0), got {payload.inertia}"
        )
    # The safety models keep the payload's shape (truth.model_payload scales its moments
    # with the mass): a gram carrying a kilogram's moments would become a body metres wide.
    if payload.mass > 0 and math.sqrt(moments.max() / payload.mass) > MAX_GYRATION_RADIUS:
        raise DrakeBrakeError(
            "truth.payload.inertia: its radius of gyration √(I/m) = "
            f"{math.sqrt(moments.max() / payload.mass):.3g} m must be ≤ "
            f"{MAX_GYRATION_RADIUS} m (moments {payload.inertia} kg·m² for "
            f"{payload.mass} kg)"
        )


def _validate_filter(f: Filter) -> None:
    require(
        f.acceleration_noise == -1.0 or f.acceleration_noise > 0,
        "sensing.filter.acceleration_noise must be > 0 rad/s² or -1 (from known.payload_mass)",
        f.acceleration_noise,
    )
    check_positive("sensing.filter.bias_time", f.bias_time, "s")


def _default_simulator() -> SimulatorConfig:
    # A continuous plant (a discrete one at 1 ms is only accurate to a millimetre or two, too
    # coarse to judge a stop 5 cm short of an obstacle), RK2 in fixed 1 ms steps: within 1.2e-6
    # rad and 4e-7 m (flange) of RK3 at 0.1 ms with error control on every shipped scenario, and
    # friction down to a smoothing of 1e-4 rad/s (benchmarks/truth_integrator.py), with a third
    # fewer derivative evaluations than RK3. Error control bought no accuracy there (RK3's was
    # within 6e-10 rad); it took steps of 2e-16 s at event times past 1 s, and shrank its steps
    # under friction. An arm of one's own may ask for it back: integration_scheme: runge_kutta3,
    # use_error_control: true, accuracy: 1.0e-6.
    return SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=0.001, use_error_control=False
    )


@dataclasses.dataclass
class Scenario:
    name: str = "sphere"
    description: str = ""
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    scene: Scene = dataclasses.field(default_factory=Scene)
    motion: Motion = dataclasses.field(default_factory=Motion)
    # The braking law (its control period is the scenario's control_period).
    braking: BrakingParams = dataclasses.field(default_factory=BrakingParams)
    # False: the nominal motion runs unguarded (no predictor, no trigger) — to show the collision.
    braking_enabled: bool = True
    # After the stop: the position hold the braking controller switches to at rest.
    hold: Hold = dataclasses.field(default_factory=Hold)
    predictor: PredictorConfig = dataclasses.field(default_factory=PredictorConfig)
    # true: the safety layer's hot loops (the prediction, the braking law's torque) run in the
    # compiled kernels (drake_brake/kernel/, numba) where those cover the law and the model: the
    # same results to rounding, several times faster; Python elsewhere (the summary's `kernels`
    # says which ran, and why not). false: Python only (the reference).
    compiled: bool = True
    # ε, m, ≥ 0: brake when the predicted minimum robot–obstacle distance is ≤ ε.
    threshold: float = 0.05
    # Control period of the nominal controller, predictor, trigger and braking controller, s, in
    # [0.0001, 0.1], and ≤ 0.5 / motion.frequency, ≤ 0.5 / hold.frequency, ≤ ghost_period.
    control_period: float = 0.001
    # Simulated time, s, in (0, 1e6 control periods] (a braked run ends `settle` s after rest).
    duration: float = 3.0
    # s, ≥ 0: how long a braked run goes on after rest (every |q̇_i| ≤ rest_velocity).
    settle: float = 0.1
    rest_velocity: float = 0.01  # rad/s, > 0
    # Drake's SimulatorConfig: integration_scheme, max_step_size (s), accuracy, use_error_control.
    # (target_realtime_rate is set by the command: 1 with --meshcat, else as fast as it goes.)
    simulator: SimulatorConfig = dataclasses.field(default_factory=_default_simulator)
    visualization: Visualization = dataclasses.field(default_factory=Visualization)
    # The imperfect world (issue 8): the truth's departures from the model, the sensing and
    # actuation between them, and what the safety layer is told. Defaults: the perfect world.
    truth: Truth = dataclasses.field(default_factory=Truth)
    sensing: Sensing = dataclasses.field(default_factory=Sensing)
    actuation: Actuation = dataclasses.field(default_factory=Actuation)
    known: Known = dataclasses.field(default_factory=Known)

    def latency_ticks(self) -> int:
        """The true total latency, measurement + actuation, in control periods."""
        return self.sensing.latency_ticks + self.actuation.latency_ticks

    def assumed_latency_ticks(self) -> int:
        """The total latency the safety layer is told of and compensates."""
        return self.sensing.assumed() + self.actuation.assumed()

    def validate(self) -> "Scenario":
        """Raises DrakeBrakeError naming the first bad field and its allowed range."""
        _check_name(self.name)
        require(self.threshold >= 0.0, "threshold (ε) must be ≥ 0 m", self.threshold)
        check_control_period(self.control_period)
        require(self.duration > 0.0, "duration must be > 0 s", self.duration)
        require(
            self.duration <= MAX_TICKS * self.control_period,
            f"duration must be ≤ {MAX_TICKS:.0e} control periods = "
            f"{MAX_TICKS * self.control_period:g} s (every tick is logged, ~0.7 KB each)",
            self.duration,
        )
        self._validate_period_coupling()
        require(self.settle >= 0.0, "settle must be ≥ 0 s", self.settle)
        require(self.rest_velocity > 0.0, "rest_velocity must be > 0 rad/s", self.rest_velocity)
        self._validate_simulator()
        self._validate_visualization()
        if self.predictor.name not in PREDICTOR_CLASSES:
            raise DrakeBrakeError(
                f"predictor.name: unknown '{self.predictor.name}'; "
                f"allowed: {', '.join(PREDICTOR_CLASSES)}"
            )
        require(
            self.predictor.step >= MIN_PREDICTION_STEP,
            f"predictor.step must be ≥ {MIN_PREDICTION_STEP:g} s (finer steps make a prediction "
            "last hours)",
            self.predictor.step,
        )
        self._validate_overrun()
        self.braking.validate()
        resolve_model_path(self.robot.model)
        if self.truth.model:
            resolve_model_path(self.truth.model)
        for i, obstacle in enumerate(self.scene.obstacles):
            obstacle.check(f"scene.obstacles[{i}]")
        if self.scene.directives:
            resolve_directives(self.scene.directives)
        if self.scene.moving_mode not in MOVING_MODES:
            raise DrakeBrakeError(
                f"scene.moving_mode: unknown '{self.scene.moving_mode}'; allowed: "
                f"{', '.join(MOVING_MODES)}"
            )
        self._validate_motion()
        self._validate_hold()
        self._validate_imperfections()
        return self

    def _validate_overrun(self) -> None:
        p = self.predictor
        if p.overrun not in OVERRUN_MODES:
            raise DrakeBrakeError(
                f"predictor.overrun: unknown '{p.overrun}'; allowed: {', '.join(OVERRUN_MODES)}"
            )
        if not (isinstance(p.max_held_ticks, int) and 1 <= p.max_held_ticks <= MAX_HELD_TICKS):
            raise DrakeBrakeError(
                f"predictor.max_held_ticks must be an integer in [1, {MAX_HELD_TICKS}], got "
                f"{p.max_held_ticks}"
            )

    def _validate_imperfections(self) -> None:
        _validate_payload(self.truth.payload)
        friction = self.truth.friction
        for name in ("coulomb", "viscous"):
            values = getattr(friction, name)
            if not all(math.isfinite(x) and x >= 0 for x in values):
                raise DrakeBrakeError(
                    f"truth.friction.{name}: every value must be ≥ 0, got {values}"
                )
        check_positive("truth.friction.smoothing", friction.smoothing, "rad/s")
        check_positive("truth.mass_scale", self.truth.mass_scale, "(a factor)")
        s = self.sensing
        for field, value in (
            ("sensing.latency_ticks", s.latency_ticks),
            ("actuation.latency_ticks", self.actuation.latency_ticks),
        ):
            if not (isinstance(value, int) and 0 <= value <= MAX_LATENCY_TICKS):
                raise DrakeBrakeError(
                    f"{field} must be an integer in [0, {MAX_LATENCY_TICKS}], got {value}"
                )
        for field, value in (
            ("sensing.assumed_latency_ticks", s.assumed_latency_ticks),
            ("actuation.assumed_latency_ticks", self.actuation.assumed_latency_ticks),
        ):
            if not (isinstance(value, int) and -1 <= value <= MAX_LATENCY_TICKS):
                raise DrakeBrakeError(
                    f"{field} must be -1 (the true latency) or an integer in "
                    f"[0, {MAX_LATENCY_TICKS}], got {value}"
                )
        for field, value, unit in (
            ("sensing.position_resolution", s.position_resolution, "rad"),
            ("sensing.position_noise", s.position_noise, "rad"),
            ("sensing.velocity_noise", s.velocity_noise, "rad/s"),
        ):
            require(value >= 0, f"{field} must be ≥ 0 {unit}", value)
        _validate_filter(s.filter)
        lo_hi = self.known.payload_mass
        if not (
            len(lo_hi) == 2 and all(math.isfinite(x) for x in lo_hi) and 0 <= lo_hi[0] <= lo_hi[1]
        ):
            raise DrakeBrakeError(
                "known.payload_mass must be [lowest, highest] with 0 ≤ lowest ≤ highest kg, "
                f"got {lo_hi}"
            )
        lo_hi = self.known.mass_scale
        if not (
            len(lo_hi) == 2 and all(math.isfinite(x) for x in lo_hi) and 0 < lo_hi[0] <= lo_hi[1]
        ):
            raise DrakeBrakeError(
                f"known.mass_scale must be [lowest, highest] with 0 < lowest ≤ highest, got {lo_hi}"
            )

    def _validate_period_coupling(self) -> None:
        """control_period bounds three other fields (a controller's frequency ω ≤ 0.5 / period,
        the prediction's drawing ≥ once a period): a conflict names them all, and the range
        control_period may take with their present values."""
        T, conflicts, longest = self.control_period, [], self.visualization.ghost_period
        for field, omega in (
            ("motion.frequency", self.motion.frequency),
            ("hold.frequency", self.hold.frequency),
        ):
            if isinstance(omega, int | float) and omega > 0 and math.isfinite(omega):
                longest = min(longest, 0.5 / omega)
                if omega > 0.5 / T:
                    conflicts.append(
                        f"{field} = {omega:g} rad/s (must be ≤ 0.5 / control_period = "
                        f"{0.5 / T:.4g} rad/s)"
                    )
        ghost = self.visualization.ghost_period
        if isinstance(ghost, int | float) and 0 < ghost < T:
            conflicts.append(f"visualization.ghost_period = {ghost:g} s (must be ≥ control_period)")
        if conflicts:
            raise DrakeBrakeError(
                f"control_period = {T:g} s conflicts with {'; '.join(conflicts)}: with their "
                f"values, control_period must be in [{MIN_CONTROL_PERIOD:g}, {longest:.4g}] s "
                "(change them together)"
            )

    def _validate_visualization(self) -> None:
        view = self.visualization
        require(
            view.publish_period > 0,
            "visualization.publish_period must be > 0 s",
            view.publish_period,
        )
        check_vector("visualization.camera", view.camera)
        check_vector("visualization.target", view.target)
        if np.allclose(view.camera, view.target):
            raise DrakeBrakeError("visualization.camera must differ from visualization.target")
        require(
            self.control_period <= view.ghost_period <= self.duration,
            f"visualization.ghost_period must be in [control_period, duration] = "
            f"[{self.control_period:g}, {self.duration:g}] s (the prediction changes once a "
            "control period)",
            view.ghost_period,
        )

    def _validate_hold(self) -> None:
        hold, limit = self.hold, 0.5 / self.control_period
        require(
            0 < hold.frequency <= limit,
            f"hold.frequency must be in (0, {limit:.4g}] rad/s (≤ 0.5 / control_period)",
            hold.frequency,
        )
        require(hold.damping_ratio > 0, "hold.damping_ratio must be > 0", hold.damping_ratio)

    def _validate_simulator(self) -> None:
        sim = self.simulator
        schemes = GetIntegrationSchemes()
        if sim.integration_scheme not in schemes:
            raise DrakeBrakeError(
                f"simulator.integration_scheme: unknown '{sim.integration_scheme}'; "
                f"allowed: {', '.join(schemes)}"
            )
        require(
            sim.max_step_size >= MIN_SIMULATOR_STEP,
            f"simulator.max_step_size must be ≥ {MIN_SIMULATOR_STEP:g} s",
            sim.max_step_size,
        )
        require(0.0 < sim.accuracy < 0.1, "simulator.accuracy must be in (0, 0.1)", sim.accuracy)

    def _validate_motion(self) -> None:
        motion = self.motion
        if not motion.waypoints:
            raise DrakeBrakeError("motion.waypoints: needs at least one waypoint")
        limit = 0.5 / self.control_period
        require(
            0 < motion.frequency <= limit,
            f"motion.frequency must be in (0, {limit:.4g}] rad/s (≤ 0.5 / control_period)",
            motion.frequency,
        )
        require(motion.damping_ratio > 0, "motion.damping_ratio must be > 0", motion.damping_ratio)


def _check_name(name: str) -> None:
    # The name becomes the default output folder out/<name>.
    if not name or not all(c.isalnum() or c in "-_." for c in name) or name.startswith("."):
        raise DrakeBrakeError(
            f"name must be a non-empty word of letters, digits, '-', '_', '.', got '{name}'"
        )


# --- loading -------------------------------------------------------------------------------------


def _field_types(schema) -> dict[str, typing.Any]:
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}  # Drake's bound configs (SimulatorConfig)


def _is_number(data, cast) -> bool:
    if isinstance(data, bool):
        return False
    if isinstance(data, int | float):
        return cast is float or isinstance(data, int)
    if isinstance(data, _QuotedStr):  # threshold: "0.1" is a string, not a number
        return False
    try:  # YAML 1.1 (PyYAML, under Drake's reader) reads 1e-3 as a string; Drake converts it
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


def _check_tree(where: str, data, schema) -> None:
    """Raises DrakeBrakeError for the first key of the parsed YAML tree `data` that `schema`
    does not have, or the first value of the wrong type, naming its path."""
    if schema in _LEAVES:
        check, what = _LEAVES[schema]
        if not check(data):
            quoted = isinstance(data, _QuotedStr)
            shown, note = (str(data), "; a quoted value is a string") if quoted else (data, "")
            raise DrakeBrakeError(f"{where}: must be {what}, got {plain(shown)!r}{note}")
        return
    origin = typing.get_origin(schema)
    if origin is list:
        (item,) = typing.get_args(schema)
        if not isinstance(data, list):
            raise DrakeBrakeError(f"{where}: must be a list, got {data!r}")
        for i, x in enumerate(data):
            _check_tree(f"{where}[{i}]", x, item)
        return
    if origin is typing.Union:
        _check_union(where, data, schema)
        return
    if not isinstance(data, dict):
        raise DrakeBrakeError(f"{where or 'scenario'}: must be a mapping of keys, got {data!r}")
    if "_tag" in data:
        raise DrakeBrakeError(f"{where or 'scenario'}: takes no type tag ({data['_tag']})")
    fields = _field_types(schema)
    for key, value in data.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in fields:
            raise DrakeBrakeError(f"{path}: unknown key; allowed: {', '.join(fields)}")
        _check_tree(path, value, fields[key])


def _check_union(where: str, data, schema) -> None:
    args = typing.get_args(schema)
    if type(None) in args:  # Optional[T] (an obstacle's motion): absent, or a T
        (inner,) = (t for t in args if t is not type(None))
        if data is not None:
            _check_tree(where, data, inner)
        return
    options = {t.__name__: t for t in args}
    if not isinstance(data, dict):
        raise DrakeBrakeError(f"{where}: must be a mapping of keys, got {data!r}")
    # As in Drake's YAML: an untagged value is of the first type (e.g. !Sphere).
    tag = data.get("_tag", "!" + next(iter(options)))[1:]
    if tag not in options:
        raise DrakeBrakeError(
            f"{where}: unknown type !{tag}; allowed: {', '.join('!' + k for k in options)}"
        )
    _check_tree(where, {k: v for k, v in data.items() if k != "_tag"}, options[tag])


class _QuotedStr(str):
    """A quoted YAML scalar: a string even where it spells a number ("0.1" is not 0.1)."""


class _StrictLoader(yaml.loader.SafeLoader):
    """Drake's YAML loader (pydrake.common.yaml's, as yaml_load_data parses), strict: a key
    given twice is an error (PyYAML lets the last win), and a quoted scalar stays recognisably
    a string for the type checks."""

    def construct_variant(self, tag, node):
        # As Drake's: a tagged mapping (!Sphere {...}) is the mapping plus its "_tag".
        result = self.construct_mapping(node)
        result.update({"_tag": tag})
        return result

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise DrakeBrakeError(
                    f"{key}: duplicate key (line {key_node.start_mark.line + 1}, first on line "
                    f"{seen[key]}); give each key once"
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_str(self, node):
        value = super().construct_yaml_str(node)
        return _QuotedStr(value) if node.style in ("'", '"') else value


_StrictLoader.add_constructor("tag:yaml.org,2002:str", _StrictLoader.construct_yaml_str)
_StrictLoader.add_multi_constructor("", _StrictLoader.construct_variant)


def _parse(text: str, source: str):
    """The YAML tree of `text` (as Drake's yaml_load_data: private root keys dropped)."""
    try:
        tree = yaml.load(text, Loader=_StrictLoader)
    except DrakeBrakeError as e:
        raise DrakeBrakeError(f"{source}: {e}") from None
    except Exception as e:  # noqa: BLE001 — PyYAML's errors have no common base worth naming
        raise DrakeBrakeError(f"{source}: not valid YAML: {e}") from e
    if isinstance(tree, dict):
        tree = {k: v for k, v in tree.items() if not (isinstance(k, str) and k.startswith("_"))}
    return tree


def _load(text: str, source: str, defaults: Scenario | None) -> Scenario:
    tree = _parse(text, source)
    if tree is None and defaults is None:
        raise DrakeBrakeError(
            f"{source}: empty (no keys, only blanks or comments); a scenario needs at least "
            "motion.initial, motion.waypoints and motion.durations"
        )
    tree = {} if tree is None else tree
    try:
        _check_tree("", tree, Scenario)
    except DrakeBrakeError as e:
        raise DrakeBrakeError(f"{source}: {e}") from None
    if not tree:
        return defaults if defaults is not None else Scenario()
    try:
        kwargs = {"defaults": defaults} if defaults is not None else {"schema": Scenario}
        return yaml_load_typed(data=text, **kwargs)
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise DrakeBrakeError(f"{source}: {e}") from e


def default_scenario_path() -> Path:
    return DIAGRAMS_DIR / "sphere.yaml"


def resolve_scenario_path(name_or_path: str | Path | None) -> Path:
    """A scenario file: a path, or the name of one in diagrams/ ('plane' -> diagrams/plane.yaml)."""
    if name_or_path is None:
        return default_scenario_path()
    path = Path(name_or_path).expanduser()
    found = what_is(path)
    if found is None:
        return path
    shipped_file = DIAGRAMS_DIR / f"{name_or_path}.yaml"
    if found == "missing" and not path.suffix and "/" not in str(name_or_path):
        if what_is(shipped_file) is None:
            return shipped_file
    if found != "missing":
        raise DrakeBrakeError(f"scenario: '{name_or_path}' is {found}; give a scenario YAML file")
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
        text = _read_text(file)
    else:
        source = "scenario text"
        _check_text_size(text, source)
    scenario = _load(text, source, None)
    _check_text_size(override, "--scenario-text")
    if override.strip():
        scenario = _load(override, "--scenario-text", scenario)
    return scenario.validate()


def _read_text(file: Path) -> str:
    """The scenario file's text; a binary or non-UTF-8 file is refused, naming it, and so is
    one above MAX_SCENARIO_BYTES or anything that is not a regular file (a FIFO, a device)."""
    data = read_limited(
        file, limit=MAX_SCENARIO_BYTES, field="scenario", what="a scenario YAML file"
    )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DrakeBrakeError(
            f"scenario: '{file}' is not a UTF-8 text file (byte 0x{data[e.start]:02x} at offset "
            f"{e.start}); give a scenario YAML file"
        ) from None
    if "\x00" in text:
        raise DrakeBrakeError(
            f"scenario: '{file}' is a binary file (a NUL byte at offset {text.index(chr(0))}); "
            "give a scenario YAML file"
        )
    return text


def _check_text_size(text: str, source: str) -> None:
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_SCENARIO_BYTES:
        raise DrakeBrakeError(
            f"{source}: {size:,} bytes; at most {MAX_SCENARIO_BYTES:,} allowed in a scenario"
        )


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML (what was run, written next to the outputs)."""
    return yaml_dump_typed(scenario)
