"""The scenario's checks: each value's range, raising DrakeBrakeError naming the field and what is
allowed (validate_scenario). What needs the robot model is checked where the
model is loaded, by the diagram factory."""

import math

import numpy as np
from pydrake.systems.analysis import GetIntegrationSchemes

from drake_brake.checks import (
    MIN_CONTROL_PERIOD,
    MIN_PREDICTION_STEP,
    OVERRUN_MODES,
    check_control_period,
    check_positive,
    check_vector,
    require,
)
from drake_brake.distance.rows import MODES as MOVING_MODES
from drake_brake.errors import DrakeBrakeError
from drake_brake.packages import parse_package_path
from drake_brake.prediction import PREDICTOR_CLASSES
from drake_brake.robot import resolve_model_path
from drake_brake.scenario.config import (
    MAX_GYRATION_RADIUS,
    MAX_HELD_TICKS,
    MAX_LATENCY_TICKS,
    MAX_TICKS,
    MIN_SIMULATOR_STEP,
    Filter,
    Payload,
)
from drake_brake.scene import resolve_directives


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


def validate_scenario(scenario):
    """Returns `scenario`, or raises DrakeBrakeError naming the first bad field and its range."""
    _check_name(scenario.name)
    require(scenario.threshold >= 0.0, "threshold (ε) must be ≥ 0 m", scenario.threshold)
    check_control_period(scenario.control_period)
    require(scenario.duration > 0.0, "duration must be > 0 s", scenario.duration)
    require(
        scenario.duration <= MAX_TICKS * scenario.control_period,
        f"duration must be ≤ {MAX_TICKS:.0e} control periods = "
        f"{MAX_TICKS * scenario.control_period:g} s (every tick is logged, ~0.7 KB each)",
        scenario.duration,
    )
    _validate_period_coupling(scenario)
    require(scenario.settle >= 0.0, "settle must be ≥ 0 s", scenario.settle)
    require(scenario.rest_velocity > 0.0, "rest_velocity must be > 0 rad/s", scenario.rest_velocity)
    _validate_simulator(scenario)
    _validate_visualization(scenario)
    if scenario.predictor.name not in PREDICTOR_CLASSES:
        raise DrakeBrakeError(
            f"predictor.name: unknown '{scenario.predictor.name}'; "
            f"allowed: {', '.join(PREDICTOR_CLASSES)}"
        )
    require(
        scenario.predictor.step >= MIN_PREDICTION_STEP,
        f"predictor.step must be ≥ {MIN_PREDICTION_STEP:g} s (finer steps make a prediction "
        "last hours)",
        scenario.predictor.step,
    )
    _validate_overrun(scenario)
    scenario.braking.validate()
    paths = scenario.robot.package_paths
    for spec in paths:
        parse_package_path(spec, field="robot.package_paths")
    resolve_model_path(scenario.robot.model, paths)
    if scenario.truth.model:
        resolve_model_path(scenario.truth.model, paths)
    for i, obstacle in enumerate(scenario.scene.obstacles):
        obstacle.check(f"scene.obstacles[{i}]")
    if scenario.scene.directives:
        resolve_directives(scenario.scene.directives)
    if scenario.scene.moving_mode not in MOVING_MODES:
        raise DrakeBrakeError(
            f"scene.moving_mode: unknown '{scenario.scene.moving_mode}'; allowed: "
            f"{', '.join(MOVING_MODES)}"
        )
    _validate_motion(scenario)
    _validate_hold(scenario)
    _validate_imperfections(scenario)
    return scenario


def _validate_overrun(scenario) -> None:
    p = scenario.predictor
    if p.overrun not in OVERRUN_MODES:
        raise DrakeBrakeError(
            f"predictor.overrun: unknown '{p.overrun}'; allowed: {', '.join(OVERRUN_MODES)}"
        )
    if not (isinstance(p.max_held_ticks, int) and 1 <= p.max_held_ticks <= MAX_HELD_TICKS):
        raise DrakeBrakeError(
            f"predictor.max_held_ticks must be an integer in [1, {MAX_HELD_TICKS}], got "
            f"{p.max_held_ticks}"
        )


def _validate_imperfections(scenario) -> None:
    _validate_payload(scenario.truth.payload)
    friction = scenario.truth.friction
    for name in ("coulomb", "viscous"):
        values = getattr(friction, name)
        if not all(math.isfinite(x) and x >= 0 for x in values):
            raise DrakeBrakeError(f"truth.friction.{name}: every value must be ≥ 0, got {values}")
    check_positive("truth.friction.smoothing", friction.smoothing, "rad/s")
    for name in ("coulomb", "viscous"):
        values = getattr(scenario.known.friction, name)
        if not all(math.isfinite(x) and x >= 0 for x in values):
            raise DrakeBrakeError(f"known.friction.{name}: every value must be ≥ 0, got {values}")
    _validate_detection(scenario)
    check_positive("truth.mass_scale", scenario.truth.mass_scale, "(a factor)")
    s = scenario.sensing
    for field, value in (
        ("sensing.latency_ticks", s.latency_ticks),
        ("actuation.latency_ticks", scenario.actuation.latency_ticks),
    ):
        if not (isinstance(value, int) and 0 <= value <= MAX_LATENCY_TICKS):
            raise DrakeBrakeError(
                f"{field} must be an integer in [0, {MAX_LATENCY_TICKS}], got {value}"
            )
    for field, value in (
        ("sensing.assumed_latency_ticks", s.assumed_latency_ticks),
        ("actuation.assumed_latency_ticks", scenario.actuation.assumed_latency_ticks),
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
    lo_hi = scenario.known.payload_mass
    if not (len(lo_hi) == 2 and all(math.isfinite(x) for x in lo_hi) and 0 <= lo_hi[0] <= lo_hi[1]):
        raise DrakeBrakeError(
            "known.payload_mass must be [lowest, highest] with 0 ≤ lowest ≤ highest kg, "
            f"got {lo_hi}"
        )
    lo_hi = scenario.known.mass_scale
    if not (len(lo_hi) == 2 and all(math.isfinite(x) for x in lo_hi) and 0 < lo_hi[0] <= lo_hi[1]):
        raise DrakeBrakeError(
            f"known.mass_scale must be [lowest, highest] with 0 < lowest ≤ highest, got {lo_hi}"
        )


def _validate_period_coupling(scenario) -> None:
    """control_period bounds three other fields (a controller's frequency ω ≤ 0.5 / period,
    the prediction's drawing ≥ once a period): a conflict names them all, and the range
    control_period may take with their present values."""
    T, conflicts, longest = scenario.control_period, [], scenario.visualization.ghost_period
    for field, omega in (
        ("motion.frequency", scenario.motion.frequency),
        ("hold.frequency", scenario.hold.frequency),
    ):
        if isinstance(omega, int | float) and omega > 0 and math.isfinite(omega):
            longest = min(longest, 0.5 / omega)
            if omega > 0.5 / T:
                conflicts.append(
                    f"{field} = {omega:g} rad/s (must be ≤ 0.5 / control_period = "
                    f"{0.5 / T:.4g} rad/s)"
                )
    ghost = scenario.visualization.ghost_period
    if isinstance(ghost, int | float) and 0 < ghost < T:
        conflicts.append(f"visualization.ghost_period = {ghost:g} s (must be ≥ control_period)")
    if conflicts:
        raise DrakeBrakeError(
            f"control_period = {T:g} s conflicts with {'; '.join(conflicts)}: with their "
            f"values, control_period must be in [{MIN_CONTROL_PERIOD:g}, {longest:.4g}] s "
            "(change them together)"
        )


def _validate_visualization(scenario) -> None:
    view = scenario.visualization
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
        scenario.control_period <= view.ghost_period <= scenario.duration,
        f"visualization.ghost_period must be in [control_period, duration] = "
        f"[{scenario.control_period:g}, {scenario.duration:g}] s (the prediction changes once a "
        "control period)",
        view.ghost_period,
    )


def _validate_hold(scenario) -> None:
    hold, limit = scenario.hold, 0.5 / scenario.control_period
    require(
        0 < hold.frequency <= limit,
        f"hold.frequency must be in (0, {limit:.4g}] rad/s (≤ 0.5 / control_period)",
        hold.frequency,
    )
    require(hold.damping_ratio > 0, "hold.damping_ratio must be > 0", hold.damping_ratio)


def _validate_simulator(scenario) -> None:
    sim = scenario.simulator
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


def _validate_motion(scenario) -> None:
    motion = scenario.motion
    if not motion.waypoints:
        raise DrakeBrakeError("motion.waypoints: needs at least one waypoint")
    limit = 0.5 / scenario.control_period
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


def _validate_detection(scenario) -> None:
    d = scenario.detection
    limit = 0.5 / scenario.control_period
    if not (math.isfinite(d.gain) and 0.0 < d.gain <= limit):
        raise DrakeBrakeError(
            f"detection.gain must be in (0, {limit:g}] 1/s (0.5 / control_period), got {d.gain}"
        )
    if not (math.isfinite(d.floor) and d.floor >= 0.0):
        raise DrakeBrakeError(f"detection.floor must be ≥ 0 N·m, got {d.floor}")
