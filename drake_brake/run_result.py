"""A run's logs at the control ticks (RunResult), read from the diagram's loggers (collect)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_brake.diagram import Handles
from drake_brake.errors import DrakeBrakeError
from drake_brake.gravity import GravityCheck
from drake_brake.guarantee import approach_per_tick, distance_approach_per_tick
from drake_brake.layer.parts import check_gravity
from drake_brake.motion import joint_names
from drake_brake.prediction import ExactPredictor
from drake_brake.scenario import Scenario
from drake_brake.separation import separation_summary
from drake_brake.summary import summarize


@dataclasses.dataclass
class RunResult:
    """One run: the logs at the control ticks, and its summary."""

    scenario: Scenario
    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, n) rad
    v: np.ndarray  # (N, n) rad/s
    tau: np.ndarray  # (N, n) N·m, the torque sent to the plant
    ee: np.ndarray  # (N, 3) m, end-effector path in world
    distance: np.ndarray  # (N,) m, true signed distance obstacles – robot (monitored bodies)
    predicted_t: np.ndarray  # (M,) s, when each d̂ was computed
    predicted_distance: np.ndarray  # (M,) m, the trigger's d̂ (NaN where it failed)
    fired: np.ndarray  # (M,) 0/1
    compute_time: np.ndarray  # (M,) s, wall time of each prediction (NaN: not measured)
    trigger_time: float | None  # s, when the trigger fired
    stop_time: float | None  # s, first tick at rest after the trigger
    hold_time: float | None  # s, when the braking controller latched its hold (None: never)
    wall_time: float  # s, spent in Simulator.AdvanceTo
    velocity_limit: np.ndarray  # (n,) rad/s
    effort_limit: np.ndarray  # (n,) N·m
    recording_html: str | None = None
    summary: dict = dataclasses.field(default_factory=dict)
    # (M,) 0/1, the braking controller's hold latch, logged like `fired` (None: no hold).
    holding: np.ndarray | None = None
    joint_names: list[str] = dataclasses.field(default_factory=list)
    # Robot bodies with collision geometry that no distance measures (docs/outputs.md).
    unmonitored_bodies: list[str] = dataclasses.field(default_factory=list)
    # {system: {"count", "first"}}: failures the safety layer's fail-safes acted on.
    safety_failures: dict = dataclasses.field(default_factory=dict)
    # {"separation": {...}} with moving obstacles: the ISO/TS 15066 terms (separation.py).
    separation: dict = dataclasses.field(default_factory=dict)
    # Ticks whose prediction and d̂ together took longer than the control period (wall clock).
    tick_overruns: int = 0
    tick_overruns_cpu: int = 0  # of those, over the period in the thread's CPU time too
    # The trigger's deadline figures (BrakingTrigger.report): ticks that held the previous d̂
    # (predictor.overrun: hold), whether the firing tick had missed the deadline, and the d̂ its
    # own (unused) prediction gave, m (NaN: none).
    held_ticks: int = 0
    fired_on_overrun: bool = False
    own_distance_at_fire: float = math.nan
    # {"predictor", "braking_controller"}: which path each ran, "compiled" or "python: why"
    # (scenario.compiled; kernel/).
    kernels: dict = dataclasses.field(default_factory=dict)
    # The weight of the model and of the declared ranges' corners at the run's poses against
    # the braking limit and τ_max (gravity.GravityCheck; None: no braking).
    gravity: GravityCheck | None = None
    # With predictor.audit: the reference d̂ beside the trigger's (safety/audit.py AuditReport).
    audit: dict | None = None
    # m: how much closer the stop came over the tick before the trigger (guarantee.py's
    # approach_per_tick, from the logged states) and the true distance's own drop over it
    # (distance_approach_per_tick); None without a trigger.
    approach_per_tick: float | None = None
    distance_approach_per_tick: float | None = None
    # With detection.enabled: the momentum observer's alarm (detection_summary).
    detection: dict | None = None


def _log(logger, context) -> tuple[np.ndarray, np.ndarray]:
    log = logger.FindLog(context)
    return np.asarray(log.sample_times()).copy(), np.asarray(log.data()).T.copy()


def collect(scenario: Scenario, h: Handles, context, *, wall_time: float) -> RunResult:
    """The run's logs at the control ticks, from the diagram's loggers in `context`."""
    n = h.plant.num_positions()
    t, x = _log(h.loggers["state"], context)
    _, tau = _log(h.loggers["actuation"], context)
    m = min(len(t), len(tau))
    t, x, tau = t[:m], x[:m], tau[:m]
    q, v = x[:, :n], x[:, n:]
    predicted_t, d_hat, fired, compute_time = (np.zeros(0) for _ in range(4))
    trigger_time = stop_time = None
    if h.trigger is not None:
        logged_t, d_hat = _log(h.loggers["predicted_distance"], context)
        fired = _log(h.loggers["fired"], context)[1][:, 0]
        compute_time = _log(h.loggers["compute_time"], context)[1][:, 0]
        d_hat = d_hat[:, 0]
        # A logger samples at t_k before the updates at t_k: its sample at t_k holds what the
        # trigger computed at t_k−1. Timed by when it was computed:
        predicted_t = np.maximum(logged_t - scenario.control_period, 0.0)
        trigger_context = h.trigger.GetMyContextFromRoot(context)
        value = float(h.trigger.GetOutputPort("time_fired").Eval(trigger_context)[0])
        trigger_time = value if math.isfinite(value) else None
    if trigger_time is not None:
        resting = np.all(np.abs(v) <= scenario.rest_velocity, axis=1) & (t >= trigger_time)
        if np.any(resting):
            stop_time = float(t[np.argmax(resting)])
    holding = _log(h.loggers["holding"], context)[1][:, 0] if "holding" in h.loggers else None
    hold_time = _hold_time(h, context, scenario.control_period)
    result = RunResult(
        scenario=scenario,
        t=t,
        q=q,
        v=v,
        tau=tau,
        ee=h.robot.ee_positions(q),
        distance=true_distances(h, t, q),
        predicted_t=predicted_t,
        predicted_distance=d_hat,
        fired=fired,
        compute_time=compute_time,
        trigger_time=trigger_time,
        stop_time=stop_time,
        hold_time=hold_time,
        wall_time=wall_time,
        velocity_limit=h.robot.limits.velocity,
        effort_limit=h.robot.limits.effort,
        holding=holding,
        joint_names=joint_names(h.plant),
        unmonitored_bodies=unmonitored_bodies(h.clearance),
        safety_failures=safety_failures(h),
        tick_overruns=h.trigger.overruns.count if h.trigger is not None else 0,
        tick_overruns_cpu=h.trigger.cpu_overruns.count if h.trigger is not None else 0,
        **_deadline_report(h, context),
        kernels=_kernels(h),
        audit=h.trigger.audit.report.as_dict() if h.trigger and h.trigger.audit else None,
    )
    _derive(result, h, context)
    return result


def _derive(result: RunResult, h: Handles, context) -> None:
    """The figures computed from the logs: detection, separation, gravity, the guarantee's
    approaches, and the summary of them all."""
    result.detection = detection_summary(h, context)
    result.separation = _separation(result, h)
    result.gravity = _gravity(h, result.q)
    result.approach_per_tick, result.distance_approach_per_tick = _approaches(h, result)
    result.summary = summarize(result)


def detection_summary(h: Handles, context) -> dict | None:
    """The collision detector's figures: whether its alarm rose and when (s), and the largest
    |r_i| / threshold_i over the run with its joint (> 1: the alarm); None without it."""
    if h.layer is None or h.layer.detector is None:
        return None
    detector = h.layer.detector
    detector_context = detector.GetMyContextFromRoot(context)
    time = float(detector.GetOutputPort("time_detected").Eval(detector_context)[0])
    _, r = _log(h.loggers["residual"], context)
    _, threshold = _log(h.loggers["residual_threshold"], context)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(r[1:]) / threshold[1:]  # the first sample precedes the first update
    # 0 / 0 (no residual against no allowance) is no alarm; a NaN residual is the worst.
    ratio[(r[1:] == 0.0) & (threshold[1:] == 0.0)] = 0.0
    ratio = np.nan_to_num(ratio, nan=np.inf)
    k, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape) if ratio.size else (0, 0)
    return {
        "alarm": math.isfinite(time),
        "time_s": time if math.isfinite(time) else None,
        "peak_ratio": float(ratio[k, joint]) if ratio.size else None,
        "peak_joint": int(joint) + 1 if ratio.size else None,
        "failures": detector.failures.count,
    }


def _deadline_report(h: Handles, context) -> dict:
    if h.trigger is None:
        return {}
    report = h.trigger.report(h.trigger.GetMyContextFromRoot(context))
    return {
        "held_ticks": report["held_ticks"],
        "fired_on_overrun": report["fired_on_overrun"],
        "own_distance_at_fire": report["own_distance_at_fire"],
    }


def _kernels(h: Handles) -> dict:
    if h.predictor is None:
        return {}
    return {
        "predictor": h.predictor.predictor.kernel_note,
        "braking_controller": h.braking.kernel_note,
    }


def _gravity(h: Handles, q: np.ndarray) -> GravityCheck | None:
    """The weight of the model and of the declared ranges' corners at every 10th tick's pose,
    against the braking limit and τ_max (diagram.check_gravity)."""
    if h.law is None or len(q) == 0:
        return None
    return check_gravity(h.robot, h.law, h.corners, q[::10])


def _separation(r: RunResult, h: Handles) -> dict:
    # The stop: at rest, or held (with noise the held arm dithers above rest_velocity).
    stops = [x for x in (r.stop_time, r.hold_time) if x is not None]
    stop = min(stops) if stops else None
    braking = (stop - r.trigger_time) if stop is not None else 0.0
    return separation_summary(
        r.scenario,
        t=r.t,
        ee=r.ee,
        distance=r.distance,
        trigger_time=r.trigger_time,
        stop_time=stop,
        noise_margin=h.trigger.margin(braking) if h.trigger is not None else 0.0,
    )


def true_distances(h: Handles, t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N,) m: the true signed distance at each tick, the moving obstacles posed at its time."""
    if h.model.moving is None:
        return h.clearance.distances_along(q)
    out = np.empty(len(q))
    for k, (tk, qk) in enumerate(zip(t, q, strict=True)):
        out[k] = h.clearance.distance(qk, time=float(tk))
    return out


def safety_failures(h: Handles) -> dict:
    """{name: {"count", "first"}} of the safety systems that failed during the run."""
    systems = {
        "state_estimator": h.estimator,
        "predictor": h.predictor,
        "trigger": h.trigger,
        "braking_controller": h.braking,
    }
    logs = {name: getattr(s, "failures", None) for name, s in systems.items()}
    return {name: log.summary() for name, log in logs.items() if log is not None and log.count}


def unmonitored_bodies(clearance) -> list[str]:
    """The robot's bodies with collision geometry in no measured pair: those left out of
    robot.monitored_bodies, and those the plant's collision filter excludes (geometry welded to
    the world, the base, is filtered against the anchored obstacles: it cannot brake away)."""
    plant = clearance.plant
    measured = {p.robot for p in clearance.pairs}
    names = []
    for i in plant.GetBodyIndices(clearance.robot_instance):
        body = plant.get_body(i)
        geometries = plant.GetCollisionGeometriesForBody(body)
        if geometries and not measured.intersection(geometries):
            names.append(body.name())
    return sorted(names)


def _hold_time(h: Handles, context, period: float) -> float | None:
    """When the braking controller latched its hold: its `holding` output, logged at t_k before
    the updates at t_k, first reads 1 one tick after the latching update."""
    if "holding" not in h.loggers:
        return None
    t, holding = _log(h.loggers["holding"], context)
    latched = holding[:, 0] > 0.5
    return float(t[np.argmax(latched)] - period) if np.any(latched) else None


def _approaches(h: Handles, r: RunResult) -> tuple[float | None, float | None]:
    """The run's guarantee.approach_per_tick (the exact predictor's stops from the logged true
    states before and at the trigger; None where it cannot predict them) and
    distance_approach_per_tick; (None, None) without a trigger."""
    if r.trigger_time is None:
        return None, None
    drop = distance_approach_per_tick(r.t, r.distance, r.trigger_time)
    reference = ExactPredictor(robot=h.robot, law=h.law, compiled=r.scenario.compiled)
    reference.track_end_effector(False)
    try:
        approach = approach_per_tick(
            reference,
            lambda times, Q: true_distances(h, times, Q),
            r.t,
            r.q,
            r.v,
            r.trigger_time,
        )
    except DrakeBrakeError:
        approach = None
    return approach, drop
