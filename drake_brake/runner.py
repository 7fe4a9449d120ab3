"""Running a scenario's diagram: `run(scenario)` simulates it and returns the logs and summary.

The `drake-brake simulate` command (drake_brake.commands.simulate) and the diagram scripts in
diagrams/ call it; tests reuse it.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import gc
import math
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatAnimation
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, EventStatus

from drake_brake.diagram import Handles, PredictorFactory, check_gravity, make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.gravity import GravityCheck
from drake_brake.guarantee import (
    approach_per_tick,
    distance_approach_per_tick,
    format_guarantee,
    guarantee_summary,
)
from drake_brake.motion import joint_names
from drake_brake.prediction import ExactPredictor
from drake_brake.recording_hud import with_hud
from drake_brake.scenario import Scenario
from drake_brake.separation import format_separation, separation_summary
from drake_brake.warnings import baseline_pairing, format_warnings, from_summary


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
    # Robot bodies with collision geometry that no distance measures (README, *Outputs*).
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


def _log(logger, context) -> tuple[np.ndarray, np.ndarray]:
    log = logger.FindLog(context)
    return np.asarray(log.sample_times()).copy(), np.asarray(log.data()).T.copy()


def make_simulator(
    diagram: Diagram, h: Handles, scenario: Scenario, *, realtime_rate: float = 0.0
) -> Simulator:
    """A Simulator of the scenario's diagram: its SimulatorConfig applied, the arm at rest at
    motion.initial, and (when braking) a monitor that ends the run `settle` s after rest."""
    if not (math.isfinite(realtime_rate) and realtime_rate >= 0.0):
        raise DrakeBrakeError(f"realtime_rate must be ≥ 0, got {realtime_rate}")
    simulator = Simulator(diagram)
    config = copy.copy(scenario.simulator)
    config.target_realtime_rate = realtime_rate
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    plant_context = h.plant.GetMyMutableContextFromRoot(context)
    h.plant.SetPositions(plant_context, np.asarray(scenario.motion.initial, dtype=float))
    h.plant.SetVelocities(plant_context, np.zeros(h.plant.num_velocities()))
    h.nominal.latch(h.nominal.GetMyMutableContextFromRoot(context))  # the logs' τ at t = 0
    if h.trigger is not None:
        simulator.set_monitor(_StopAfterRest(diagram, h, scenario, context))
        _warm_up(h, scenario)
    return simulator


def _warm_up(h: Handles, scenario: Scenario) -> None:
    """One prediction and distance check from the initial state at rest, before the run: the
    first tick (its deadline, its overrun count) then does not pay their one-time costs (first
    calls measured at up to 4.6 ms against 0.2–0.3 ms after), as on the robot, warmed up
    before the arm is enabled."""
    x0 = np.concatenate([scenario.motion.initial, np.zeros(h.plant.num_velocities())])
    result = h.predictor.predict(x0)
    if result.prediction is not None:  # none: the first tick fails, and fires, anyway
        h.trigger.warm_up(result.prediction)


# s of wall time between two progress reports of a run (run(progress=...)).
PROGRESS_EVERY_S = 10.0


class _Progress:
    """Simulator monitor: calls progress(t, wall_s) at most every `every` s of wall time, then
    the monitor it wraps (if any)."""

    def __init__(self, progress, every: float, inner=None):
        self._progress, self._every, self._inner = progress, every, inner
        self._start = self._last = time.perf_counter()

    def __call__(self, root_context) -> EventStatus:
        now = time.perf_counter()
        if now - self._last >= self._every:
            self._last = now
            self._progress(root_context.get_time(), now - self._start)
        return self._inner(root_context) if self._inner is not None else EventStatus.DidNothing()


class _StopAfterRest:
    """Simulator monitor: terminates `settle` s after the arm first rests once braking began."""

    def __init__(self, diagram: Diagram, h: Handles, scenario: Scenario, context):
        self._diagram, self._plant, self._scenario = diagram, h.plant, scenario
        self._fired = h.trigger.GetOutputPort("fired")
        self._trigger_context = h.trigger.GetMyContextFromRoot(context)
        self._plant_context = h.plant.GetMyContextFromRoot(context)
        self._rest_since = None

    def __call__(self, root_context) -> EventStatus:
        if not self._fired.Eval(self._trigger_context)[0] > 0.5:
            return EventStatus.DidNothing()
        v = self._plant.GetVelocities(self._plant_context)
        t = root_context.get_time()
        if self._rest_since is None and np.all(np.abs(v) <= self._scenario.rest_velocity):
            self._rest_since = t
        if self._rest_since is not None and t - self._rest_since >= self._scenario.settle:
            return EventStatus.ReachedTermination(self._diagram, "at rest after braking")
        return EventStatus.DidNothing()


@contextlib.contextmanager
def frozen_heap():
    """Within it, the objects that existed when it began (the diagrams and models built
    before: ~190,000 in a run) are out of the garbage collector's passes (gc.freeze), so that a
    collection within a control tick traverses only what the run itself allocated, as a
    real-time process would set itself up: a generation-1 pass over them took 1.05 ms in a
    sphere_real tick, the whole period. Given back after (gc.unfreeze, unless frozen before),
    so that a campaign's finished runs are still collected."""
    frozen_before = gc.get_freeze_count() > 0
    gc.freeze()
    try:
        yield
    finally:
        if not frozen_before:
            gc.unfreeze()


def run(
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    realtime_rate: float = 0.0,
    predictor_factory: PredictorFactory | None = None,
    progress=None,
    progress_every: float = PROGRESS_EVERY_S,
) -> RunResult:
    """Simulates `scenario`; with `meshcat`, shows it there and keeps a recording of it.

    realtime_rate > 0 paces the simulation (1.0: wall clock) for a person watching live;
    predictor_factory(robot, law), if given, replaces the scenario's predictor;
    progress(t, wall_s), if given, is called every `progress_every` s of wall time.
    """
    diagram, h = make_diagram(scenario, meshcat=meshcat, predictor_factory=predictor_factory)
    simulator = make_simulator(diagram, h, scenario, realtime_rate=realtime_rate)
    if progress is not None:
        simulator.set_monitor(_Progress(progress, progress_every, simulator.get_monitor()))
    if meshcat is not None:
        start_recording(meshcat, scenario)
    simulator.Initialize()
    first_frame = simulator.get_context().Clone() if meshcat is not None else None
    with frozen_heap():
        start = time.perf_counter()
        simulator.AdvanceTo(scenario.duration)
        wall_time = time.perf_counter() - start
    result = collect(scenario, h, simulator.get_context(), wall_time=wall_time)
    if meshcat is not None:
        result.recording_html = _with_numbers(finish_recording(meshcat, h, first_frame), result)
        result.summary = summarize(result)
    return result


def _with_numbers(html: str, r: RunResult) -> str:
    """The recording with the trigger's d̂ and state over it, once a ghost period (the
    prediction's drawing) when it is drawn; unchanged without braking."""
    s = r.scenario
    if not (s.braking_enabled and s.visualization.ghost) or len(r.predicted_t) == 0:
        return html
    step = max(1, round(s.visualization.ghost_period / s.control_period))
    return with_hud(
        html,
        t=r.predicted_t[::step],
        distance=r.predicted_distance[::step],
        fired=r.fired[::step],
        threshold=s.threshold,
    )


def start_recording(meshcat: Meshcat, scenario: Scenario) -> None:
    """Points the camera at the scene and starts a recording before the simulator initializes:
    the initialization publishes (the arm at motion.initial) are its first frame. One frame per
    publish of the faster of the arm's and the prediction's drawings."""
    view = scenario.visualization
    meshcat.SetCameraPose(np.asarray(view.camera, float), np.asarray(view.target, float))
    meshcat.DeleteRecording()
    period = view.publish_period
    if scenario.braking_enabled and view.ghost:
        period = min(period, view.ghost_period)
    meshcat.StartRecording(frames_per_second=1.0 / period, set_visualizations_while_recording=True)


def finish_recording(meshcat: Meshcat, h: Handles, first_frame) -> str:
    """Stops the recording, draws the run's first frame again (the scene a recording opens on;
    otherwise the last one sent), and returns the self-contained HTML of the recording, which
    plays once by itself when opened and stays on its last frame."""
    meshcat.StopRecording()
    for system in (h.visualizer, h.prediction_visualizer):
        if system is not None:  # not recording any more: sent to the scene only
            system.ForcedPublish(system.GetMyContextFromRoot(first_frame))
    animation = meshcat.get_mutable_recording()
    animation.set_autoplay(True)
    animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopOnce)
    animation.set_repetitions(1)
    animation.set_clamp_when_finished(True)
    meshcat.PublishRecording()
    return meshcat.StaticHtml()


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
    result.separation = _separation(result, h)
    result.gravity = _gravity(h, q)
    result.approach_per_tick, result.distance_approach_per_tick = _approaches(h, result)
    result.summary = summarize(result)
    return result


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


_GRAVITY_KEYS = (
    "braking_gravity_ratio",
    "braking_gravity_joint",
    "effort_gravity_ratio",
    "effort_gravity_joint",
)


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def summarize(r: RunResult) -> dict:
    """The run's figures, JSON-ready (None where a figure does not exist)."""
    s = r.scenario
    # With no obstacle (braking disabled) every distance is +inf: reported as None.
    k = int(np.argmin(r.distance))
    simulated = float(r.t[-1]) if len(r.t) else 0.0
    summary = {
        "scenario": s.name,
        "controller": s.braking.controller,
        "smoothing": s.braking.smoothing,
        "predictor": s.predictor.name,
        "predictor_step_s": s.predictor.step,
        "threshold_m": s.threshold,
        "braking_enabled": s.braking_enabled,
        "braked": r.trigger_time is not None,
        "trigger_time_s": _num(r.trigger_time),
        "stop_time_s": _num(r.stop_time),
        "braking_duration_s": (
            _num(r.stop_time - r.trigger_time) if r.stop_time is not None else None
        ),
        "hold_time_s": _num(r.hold_time),
        "predicted_distance_at_trigger_m": None,
        "min_distance_m": _num(float(r.distance[k])),
        "min_distance_time_s": float(r.t[k]),
        "final_distance_m": _num(float(r.distance[-1])),
        "collided": bool(r.distance[k] < 0.0),
        # The true distance at t = 0: a scenario that starts in collision, or within ε (the
        # trigger fires at once), tests nothing of the prediction (warned in the summary).
        "initial_distance_m": _num(float(r.distance[0])) if len(r.distance) else None,
        "starts_in_collision": bool(len(r.distance) and r.distance[0] < 0.0),
        "starts_within_threshold": bool(len(r.distance) and r.distance[0] <= s.threshold),
        # The heaviest declared arm's |g_i| / (limit_scale·τ_max,i) at the run's poses, and
        # against τ_max (> 1: nothing holds it there), with their joints (GravityCheck).
        **(r.gravity.summary() if r.gravity is not None else dict.fromkeys(_GRAVITY_KEYS)),
        "unmonitored_bodies": list(r.unmonitored_bodies),
        "final_ee_m": [float(c) for c in r.ee[-1]],
        "peak_joint_velocity_ratio": float(np.max(np.abs(r.v) / r.velocity_limit)),
        "peak_joint_velocity_ratio_braking": _peak_after(r, r.trigger_time),
        "simulated_time_s": simulated,
        "wall_time_s": r.wall_time,
        "real_time_factor": simulated / r.wall_time if r.wall_time > 0 else None,
        **_compute_summary(r),
        "recording": None,
        "trajectory": None,  # the trajectory log's path (trajectory.py), set by the command
        # Bytes of the self-contained HTML recording (None without one).
        "recording_bytes": len(r.recording_html.encode()) if r.recording_html else None,
        **_io_summary(s),
    }
    summary.update(_drift_after_rest(r))
    summary.update(_drift_after_hold(r))
    summary.update(r.separation)
    summary["safety_failures"] = dict(r.safety_failures)
    summary["audit"] = r.audit
    if r.trigger_time is not None and np.any(r.fired > 0.5):
        i = int(np.argmax(r.fired > 0.5))  # the d̂ that fired the trigger
        summary["predicted_distance_at_trigger_m"] = _num(float(r.predicted_distance[i]))
    summary.update(
        guarantee_summary(
            s, r.t, r.distance, r.trigger_time, r.approach_per_tick, r.distance_approach_per_tick
        )
    )
    summary["warnings"] = [w.as_dict() for w in from_summary(summary)]
    return summary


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


def _compute_summary(r: RunResult) -> dict:
    """The predictions' wall-clock cost, and how many ticks overran the control period."""
    s = r.scenario
    compute = r.compute_time[np.isfinite(r.compute_time)]
    return {
        "prediction_compute_ms_median": (float(np.median(compute) * 1e3) if compute.size else None),
        "prediction_compute_ms_p99": (
            float(np.percentile(compute, 99) * 1e3) if compute.size else None
        ),
        # Ticks whose prediction alone took longer than the control period (on a real-time
        # controller these would have missed their deadline).
        "prediction_overruns": int(np.count_nonzero(compute > s.control_period)),
        "prediction_ticks": int(compute.size),
        # Whether an overrun acts on the trigger (predictor.deadline), rather than only being
        # counted, and how (predictor.overrun; None without the deadline).
        "deadline_enforced": s.predictor.deadline,
        "overrun_mode": s.predictor.overrun if s.predictor.deadline else None,
        # Ticks whose prediction and d̂ together overran the period (wall clock), and of those
        # the ones over it in the thread's CPU time too (the rest: the machine's stalls).
        "tick_overruns": r.tick_overruns,
        "tick_overruns_cpu": r.tick_overruns_cpu,
        "kernels": r.kernels,
        **_overrun_stop(r),
    }


def _overrun_stop(r: RunResult) -> dict:
    """With the deadline: the ticks that held the previous d̂, and whether the stop was an
    overrun's (the firing tick had missed the deadline) and a false one (its own prediction,
    computed but not used, gave d̂ > ε: on time, it would not have fired)."""
    deadline = r.scenario.predictor.deadline
    stopped = bool(deadline and r.trigger_time is not None and r.fired_on_overrun)
    own = r.own_distance_at_fire if stopped else math.nan
    return {
        "held_ticks": r.held_ticks if deadline else 0,
        "max_held_ticks": (
            r.scenario.predictor.max_held_ticks
            if deadline and r.scenario.predictor.overrun == "hold"
            else None
        ),
        "stopped_by_overrun": stopped,
        "false_stop_by_overrun": bool(stopped and own > r.scenario.threshold),
        "own_distance_at_trigger_m": _num(own),
    }


def _peak_after(r: RunResult, t0: float | None) -> float | None:
    """Largest |q̇_i|/q̇_max,i from t0 on (None without t0)."""
    if t0 is None:
        return None
    after = r.t >= t0
    return float(np.max(np.abs(r.v[after]) / r.velocity_limit)) if np.any(after) else None


def _io_summary(s: Scenario) -> dict:
    """The sensing and actuation that were active, and whether the latency stayed within what the
    safety layer was told of (and compensates): beyond it, the run shows what happens, nothing
    the safety layer vouches for."""
    sensing, actuation = s.sensing, s.actuation
    exceeded = sensing.latency_ticks > sensing.assumed() or (
        actuation.latency_ticks > actuation.assumed()
    )
    return {
        "sensing": {
            "latency_ticks": sensing.latency_ticks,
            "assumed_latency_ticks": sensing.assumed(),
            "position_resolution_rad": sensing.position_resolution,
            "position_noise_rad": sensing.position_noise,
            "velocity_noise_rad_s": sensing.velocity_noise,
            "seed": sensing.seed,
            # Whether the safety layer filtered the measurement (sensing.filter, StateEstimator).
            "filtered": sensing.filtered(),
        },
        "actuation": {
            "latency_ticks": actuation.latency_ticks,
            "assumed_latency_ticks": actuation.assumed(),
        },
        "latency_ticks": s.latency_ticks(),
        "assumed_latency_ticks": s.assumed_latency_ticks(),
        # True latency (measurement or actuation) longer than the safety layer compensates.
        "latency_bound_exceeded": bool(exceeded),
        # The true payload outside the range the safety layer is told of (known.payload_mass).
        "payload_mass_kg": s.truth.payload.mass,
        "known_payload_mass_kg": list(s.known.payload_mass),
        # A pairing that does not carry the ε guarantee (guarantee.py): a baseline.
        "baseline_prediction": s.braking_enabled
        and baseline_pairing(s.braking.controller, s.predictor.name, s.braking.smoothing)
        is not None,
        "payload_bound_exceeded": not (
            s.known.payload_mass[0] <= s.truth.payload.mass <= s.known.payload_mass[1]
        ),
        "mass_scale": s.truth.mass_scale,
        "known_mass_scale": list(s.known.mass_scale),
        "mass_scale_bound_exceeded": not (
            s.known.mass_scale[0] <= s.truth.mass_scale <= s.known.mass_scale[1]
        ),
        # The simulated arm another model file than the safety layer's (truth.model): no
        # declared bound covers that.
        "model_bound_exceeded": bool(s.truth.model) and s.truth.model != s.robot.model,
    }


def _drift_after_rest(r: RunResult) -> dict:
    """How far the arm moved after it came to rest (stop_time; without one, from the hold's
    latch: with sensor noise the held arm jitters above rest_velocity) until the end of the
    run: the largest end-effector displacement from the rest pose (m) and the largest joint
    displacement (rad); None without either. A stop that holds keeps both near zero."""
    rest = r.stop_time if r.stop_time is not None else r.hold_time
    if rest is None:
        return {"drift_after_rest_m": None, "drift_after_rest_rad": None}
    k = int(np.searchsorted(r.t, rest))
    ee, q = r.ee[k:] - r.ee[k], r.q[k:] - r.q[k]
    return {
        "drift_after_rest_m": float(np.max(np.linalg.norm(ee, axis=1))),
        "drift_after_rest_rad": float(np.max(np.abs(q))),
    }


def _drift_after_hold(r: RunResult) -> dict:
    """How far the true arm moved from where it was when the hold latched (hold_time) until
    the end of the run: the largest end-effector displacement (m) and joint displacement (rad);
    None without a latch. Everything the hold let through counts, the motion it had to stop
    at the latch included (drift_after_rest starts later, at the first tick at rest)."""
    if r.hold_time is None:
        return {"drift_after_hold_m": None, "drift_after_hold_rad": None}
    k = int(np.searchsorted(r.t, r.hold_time - 1e-9))
    ee, q = r.ee[k:] - r.ee[k], r.q[k:] - r.q[k]
    return {
        "drift_after_hold_m": float(np.max(np.linalg.norm(ee, axis=1))),
        "drift_after_hold_rad": float(np.max(np.abs(q))),
    }


def _deadline_text(summary: dict) -> str:
    if not summary.get("deadline_enforced"):
        return ""
    if summary.get("overrun_mode") == "hold":
        text = (
            f" (deadline enforced: an overrun holds the previous d̂, lowered, for at most "
            f"{summary.get('max_held_ticks', 1)} tick(s), {summary.get('held_ticks', 0)} held"
        )
    else:
        text = " (deadline enforced: an overrun fires the trigger"
    if summary.get("stopped_by_overrun"):
        own = summary.get("own_distance_at_trigger_m")
        own_text = "—" if own is None else f"{own:.4f} m"
        text += "; this stop was an overrun's, " + (
            f"a false stop: its own d̂ {own_text} > ε"
            if summary.get("false_stop_by_overrun")
            else f"its own d̂ {own_text} would have fired too"
        )
    return text + ")"


def _audit_lines(audit: dict | None) -> list[str]:
    if not audit:
        return []
    return [
        f"  audit: the reference d̂ beside the trigger's at {audit['ticks']} ticks: decisions "
        f"differ at {audit['decisions_differ']}, values at {audit['values_differ']} (largest "
        f"difference within ε + margin {audit['max_difference_m']:.2e} m)"
        + (f"; first: {audit['first']}" if audit["first"] else "")
    ]


def format_summary(summary: dict) -> str:
    def f(key, unit="", fmt="{:.4f}"):
        value = summary.get(key)
        return "—" if value is None else (fmt.format(value) + unit)

    lines = [
        f"scenario {summary['scenario']}: {summary['controller']} braking "
        f"({summary['smoothing']}), {summary['predictor']} prediction, ε = "
        f"{summary['threshold_m']:.3f} m",
        f"  braked: {summary['braked']}  trigger at {f('trigger_time_s', ' s')}, at rest at "
        f"{f('stop_time_s', ' s')} (braking {f('braking_duration_s', ' s')}), holding from "
        f"{f('hold_time_s', ' s', '{:.3f}')}",
        f"  distance robot–obstacle: min {f('min_distance_m', ' m')} at "
        f"{f('min_distance_time_s', ' s', '{:.3f}')}, final {f('final_distance_m', ' m')}, "
        f"collided: {summary['collided']}",
        f"  drift after rest: {f('drift_after_rest_m', ' m', '{:.2e}')} at the end effector, "
        f"{f('drift_after_rest_rad', ' rad', '{:.2e}')} at the joints; after the hold latched: "
        f"{f('drift_after_hold_m', ' m', '{:.2e}')}, {f('drift_after_hold_rad', ' rad', '{:.2e}')}",
        f"  simulated {f('simulated_time_s', ' s', '{:.3f}')} in {f('wall_time_s', ' s', '{:.2f}')}"
        f" (real-time factor {f('real_time_factor', '', '{:.3f}')}); prediction "
        f"{f('prediction_compute_ms_median', ' ms', '{:.3f}')} median, "
        f"{f('prediction_compute_ms_p99', ' ms', '{:.3f}')} p99, "
        f"{summary['prediction_overruns']} of {summary['prediction_ticks']} ticks over the period"
        f" ({summary['tick_overruns']} with d̂, {summary['tick_overruns_cpu']} of them in CPU "
        "time)" + _deadline_text(summary),
    ]
    lines.extend(format_guarantee(summary))
    kernels = summary.get("kernels")
    if kernels:
        lines.append(
            f"  kernels: prediction {kernels['predictor']}, braking torque "
            f"{kernels['braking_controller']}"
        )
    if summary.get("unmonitored_bodies"):
        lines.append(
            f"  not measured: {', '.join(summary['unmonitored_bodies'])} (left out of "
            "robot.monitored_bodies, or welded to the world: a fixed base cannot brake away)"
        )
    sensing, actuation = summary.get("sensing"), summary.get("actuation")
    if sensing is not None and actuation is not None:
        lines.append(
            f"  sensing: latency {sensing['latency_ticks']} ticks (compensated "
            f"{sensing['assumed_latency_ticks']}), resolution "
            f"{sensing['position_resolution_rad']:g} rad, noise σ_q "
            f"{sensing['position_noise_rad']:g} rad, σ_v {sensing['velocity_noise_rad_s']:g} "
            f"rad/s (seed {sensing['seed']}{', filtered' if sensing.get('filtered') else ''}); "
            f"actuation: latency {actuation['latency_ticks']} "
            f"ticks (compensated {actuation['assumed_latency_ticks']})"
        )
    lines.extend(_audit_lines(summary.get("audit")))
    lines.extend(format_separation(summary))
    lines.extend(format_warnings(summary.get("warnings", [])))
    if summary.get("recording"):
        size = summary.get("recording_bytes")
        size = f" ({size / 1e6:.1f} MB)" if size else ""
        lines.append(f"  recording: {summary['recording']}{size}")
    return "\n".join(lines)
