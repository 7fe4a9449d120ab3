"""The dataclasses of a scenario: each field's unit, range and meaning in the comment above or
beside it (docs/scenario.md is generated from them). validate_scenario (checks.py) checks the
ranges; what needs the robot model (waypoints inside its joint limits, one damping gain per
joint, the monitored bodies) is checked where the model is loaded, by the diagram factory.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses

from pydrake.systems.analysis import SimulatorConfig

from drake_brake.braking import BrakingParams
from drake_brake.paths import shipped
from drake_brake.robot import DEFAULT_MODEL
from drake_brake.scene import Scene

DIAGRAMS_DIR = shipped("diagrams")
# Bytes of a scenario file or text. A scenario is a page of settings (the shipped ones are a few
# KB) and PyYAML is slow on large files: above the limit a file is a mistake (a log, a data
# file) that would stall the command, not a scenario.
MAX_SCENARIO_BYTES = 1_000_000
MAX_LATENCY_TICKS = 100
# Control ticks a run may last: every tick is logged (under a kilobyte each, in memory and in
# trajectory.npz), so 1e6 ticks (1000 s at 1 kHz) approach a gigabyte.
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
    # Where package://NAME/... in the model points, beyond what drake_brake finds by itself (a
    # package.xml beside the model or above it, a folder above it named NAME): each `DIR` (a
    # package's folder) or `NAME=DIR`; relative folders from the working folder (packages.py).
    package_paths: list[str] = dataclasses.field(default_factory=list)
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
    # trigger fired on (the default: no prediction in the ticks after the trigger).
    after_trigger: bool = False
    # true: the trigger's d̂ is the exact bound at every tick (for studies of the prediction
    # against the true distance; every needed row measured, so each tick costs more); false:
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
    within the estimate's own noise (layer/estimation.py latch_velocity)."""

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
    # The largest joint friction the truth may have, as truth.friction's coulomb and viscous
    # (per joint, or [] for none; the smoothing is not read): what collision detection's
    # threshold allows for (|τ_f,i| ≤ viscous_i·|q̇_i| + coulomb_i).
    friction: Friction = dataclasses.field(default_factory=Friction)


@dataclasses.dataclass
class Detection:
    """Collision detection below the brake: the generalized-momentum residual of the measured
    state and the torque sent (systems/momentum_observer.py), its threshold per joint from what
    `known`, `sensing` and `actuation` declare (detection/bounds.py), its alarm latched."""

    enabled: bool = False
    # K_O, 1/s, in (0, 0.5/control_period]: the residual follows the external torque with this
    # bandwidth; the velocity noise enters it in proportion.
    gain: float = 25.0
    # N·m ≥ 0, added to every joint's threshold: the allowance for what no declaration bounds
    # (the sampled integral's error over a tick, the position noise through M(q) and g(q)).
    floor: float = 1.0


def _default_simulator() -> SimulatorConfig:
    # A continuous plant (a discrete one at the 1 ms tick is too coarse to judge a stop a few
    # centimetres short of an obstacle), RK2 in fixed 1 ms steps: as close to a fine RK3
    # reference as the stops need on every shipped scenario and with stiff joint friction, with
    # fewer derivative evaluations than RK3, and error control bought no accuracy there while
    # its steps collapsed at events and under friction (benchmarks/truth_integrator.py,
    # docs/performance.md). An arm of one's own may ask for it back: integration_scheme:
    # runge_kutta3, use_error_control: true, accuracy: 1.0e-6.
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
    # The imperfect world: the truth's departures from the model, the sensing and
    # actuation between them, and what the safety layer is told. Defaults: the perfect world.
    truth: Truth = dataclasses.field(default_factory=Truth)
    sensing: Sensing = dataclasses.field(default_factory=Sensing)
    actuation: Actuation = dataclasses.field(default_factory=Actuation)
    known: Known = dataclasses.field(default_factory=Known)
    detection: Detection = dataclasses.field(default_factory=Detection)

    def latency_ticks(self) -> int:
        """The true total latency, measurement + actuation, in control periods."""
        return self.sensing.latency_ticks + self.actuation.latency_ticks

    def assumed_latency_ticks(self) -> int:
        """The total latency the safety layer is told of and compensates."""
        return self.sensing.assumed() + self.actuation.assumed()
