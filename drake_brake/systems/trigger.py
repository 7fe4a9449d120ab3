"""BrakingTrigger: brakes when the predicted stop comes closer to an obstacle than ε."""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.checks import OVERRUN_MODES, check_control_period
from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Clearance
from drake_brake.scene.anchors import Anchors
from drake_brake.scene.future import FutureClearance
from drake_brake.scene.scan import Unfinished, WalkClock, anchor_bounds
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog
from drake_brake.systems.predictor import NO_PREDICTION, PredictionResult

if TYPE_CHECKING:
    from drake_brake.prediction.base import Prediction

# Discrete state layout: the outputs, then what the next tick needs of this one (a held d̂
# starts from this tick's) and what the summary reads (held ticks, the firing tick's overrun).
FIRED, TIME_FIRED, PREDICTED_DISTANCE = 0, 1, 2
HELD_RUN, HELD_TOTAL, FIRED_ON_OVERRUN, OWN_AT_FIRE, STOP_TIME, START = 3, 4, 5, 6, 7, 8
# Safety factor on the first-order bound of a held d̂'s lowering (hold_lowering). Measured
# (tests/test_trigger_hold.py, every pair of consecutive ticks before the trigger): without
# noise (sphere, sphere_fast, plane) the bound holds as it is (at most 0.90 of it used); on
# sphere_real it fails at 4 of 1886 ticks, by up to 1.67×, where the stop time jumps (the arm
# near rest, setting off or reversing: 8 → 20 ms), and with it the noise margin (∝ t_stop) and
# the rows' spacing, which the first-order path argument does not see.
HOLD_FACTOR = 2.0
# With hold, a tick's d̂ is refined for the next tick to hold only if its decision was made
# within this fraction of the period (the rest of it is the refinement's): near ε the refinement
# measures most rows (1.6 ms measured on sphere_real, against 0.07 for the decision).
REFINE_BEFORE = 0.5
# σ of the state estimate's error the noise margin covers (state_error).
MARGIN_SIGMAS = 3.0


class _Own(NamedTuple):
    """A tick's own prediction, as the trigger checked it (BrakingTrigger._own)."""

    d: float  # m, its d̂; NaN when it cannot be computed
    late: bool  # it missed the deadline (its d̂ is not used)
    holdable: bool  # late by a measured overrun (a held d̂ may stand in for it)
    start: np.ndarray | None  # [q0; v0], the state it started from (None: no prediction)
    stop_time: float  # s


_NONE = _Own(math.nan, False, False, None, math.nan)


def _check_state_error(state_error, n: int):
    """(σ_q, σ_v) as arrays, None when absent or all zero; DrakeBrakeError when malformed."""
    if state_error is None:
        return None
    sigma_q, sigma_v = (np.asarray(x, dtype=float) for x in state_error)
    valid = sigma_q.shape == sigma_v.shape == (n,) and all(
        np.all(np.isfinite(x) & (x >= 0)) for x in (sigma_q, sigma_v)
    )
    if not valid:
        raise DrakeBrakeError(
            f"trigger: state_error must be two vectors of {n} finite σ ≥ 0 (rad, rad/s)"
        )
    return (sigma_q, sigma_v) if (np.any(sigma_q) or np.any(sigma_v)) else None


def _check_threshold(threshold) -> None:
    if not (isinstance(threshold, int | float) and math.isfinite(threshold) and threshold >= 0):
        raise DrakeBrakeError(f"trigger: threshold must be a finite number >= 0 m, got {threshold}")


def hold_lowering(lever_arms, previous_start, start, stop_time: float) -> float:
    """m: how far the braking path from `start` = [q; v] may lie from the one from
    `previous_start` (first order, as the noise margin: δq moves it by δq, δq̇ by δq̇·t_stop),
    through the lever arms, times HOLD_FACTOR; NaN propagates (then the held tick fires)."""
    n = len(lever_arms)
    delta = np.abs(np.asarray(start, dtype=float) - np.asarray(previous_start, dtype=float))
    joint = delta[:n] + delta[n:] * stop_time
    return HOLD_FACTOR * float(np.dot(lever_arms, joint))


def _check_deadline(deadline: float | None) -> float | None:
    if deadline is not None and not (math.isfinite(deadline) and deadline > 0):
        raise DrakeBrakeError(f"trigger: deadline must be > 0 s, got {deadline}")
    return None if deadline is None else float(deadline)


def _check_overrun(overrun: str, max_held_ticks: int) -> None:
    if overrun not in OVERRUN_MODES:
        raise DrakeBrakeError(
            f"trigger: overrun must be one of {', '.join(OVERRUN_MODES)}, got {overrun!r}"
        )
    if not (isinstance(max_held_ticks, int) and max_held_ticks >= 1):
        raise DrakeBrakeError(
            f"trigger: max_held_ticks must be an integer ≥ 1, got {max_held_ticks}"
        )


def _prediction_age(max_prediction_age: float | None, period: float) -> float:
    age = 0.5 * period if max_prediction_age is None else float(max_prediction_age)
    if not age >= 0:
        raise DrakeBrakeError(
            f"trigger: max_prediction_age must be ≥ 0 s, got {max_prediction_age}"
        )
    return age


class BrakingTrigger(LeafSystem):
    """Fires, and stays fired, when the predicted minimum distance to the obstacles is ≤ ε.

    .. pydrake_system::

        name: BrakingTrigger
        input_ports:
        - prediction
        output_ports:
        - predicted_distance
        - fired
        - time_fired

    ``prediction`` is a :class:`~drake_brake.systems.predictor.PredictionResult` from
    BrakingTrajectoryPredictor. The predicted minimum distance d̂ is a lower bound on the signed
    distance robot–obstacles (m) all along the predicted braking trajectory, not only at its
    rows (the first being the measured state): ``clearance`` measures the rows with SceneGraph
    signed distances (coal where Drake's are not exact) in the safety layer's model of the scene,
    and Clearance.min_over_motion bounds the motion between consecutive rows, d̂ =
    min(min_i d_i, min_i (d_i + d_{i+1} − L_i)/2), L_i the farthest any point of the monitored
    geometry can travel from row i to i+1 (never across one of Prediction.breaks). The trigger
    fires when d̂ ≤ ``threshold`` (thesis eq. 5.1: y = step(ε − d̂)).

    Guarantee: if the arm follows the predicted path, its distance to the obstacles stays ≥ d̂
    all along it, between the rows too (for d̂ > 0; anything less fires anyway), provided that
    (1) ∫|q̇_j| between rows is as estimated: L_i takes max(|Δq_j|, ∫|q̇_j| with q̇ linear in
    t), exact whatever the motion's shape while q̇_j keeps its sign over the segment (then
    ∫|q̇_j| = |Δq_j|); only where a joint reverses between rows does it rest on
    piecewise-constant acceleration, which the closed-form predictors assume (up to modes of M
    stopping inside a segment); (2) the obstacles are fixed, or (``future``, scene/future.py)
    move as known or within their speed bounds, each row then measured against the obstacles at
    its own time t + t_i (``known``) or their reachable set (``bounded``); (3)
    every monitored geometry lies within its bounding sphere (clearance.bounding_radius). Not
    covered: how far the real arm departs from the prediction (the prediction's own error), and
    the arm's nominal motion between two ticks before the trigger fires (1 ms; 2 mm at 2 m/s).

    Noise margin (``state_error`` = (σ_q, σ_v) per joint, the error of the state the prediction
    starts from: the noise filter's steady-state σ, or the raw noise unfiltered): a position
    error δq moves the predicted path by δq, a velocity error δq̇ by about δq̇·t_stop (the stop
    distance grows as q̇²/2a, d/dq̇ = t_stop); through the lever arms r_j a monitored point moves
    by Σ_j r_j δq_j. d̂ is lowered by MARGIN_SIGMAS × √Σ_j (r_j (σ_q,j + σ_v,j·t_stop))²: the
    3σ of that displacement for independent joint errors (the filter's are). Measured on
    sphere with sphere_real's noise: without it the arm ended 2.1 mm inside ε.

    Deadline (``deadline`` s, the control period in the diagram with predictor.deadline): a
    tick's prediction is there only once the time it took has elapsed; one whose prediction
    (PredictionResult.compute_time) and distance check together took longer than the deadline,
    in wall-clock time, is late, and its own d̂ is never used, at its tick or later (the next
    tick has its own prediction). What a late tick does (``overrun``): ``brake`` has no d̂ (NaN)
    and fires, as on a real-time controller the result would not be there in time; ``hold``
    keeps the previous tick's d̂ lowered by hold_lowering(previous start state, this one's, the
    previous stop time): the braking path from this tick's start state lies within that
    distance of the previous one's, to first order (the noise margin's argument; HOLD_FACTOR
    covers what the first order misses). At most ``max_held_ticks`` consecutive ticks hold
    (each lowered again from the one before); a late tick beyond them, one with no previous d̂
    (NaN: after a failure), or one whose own check failed fires. With moving obstacles
    (``future``) each held tick is lowered by their fastest speed bound × the period too: they
    moved on meanwhile. The start state is the late prediction's first row, the state it was
    asked about (on the robot, the estimator's output, there without the prediction). The
    update at initialization has no deadline: the arm, at rest and not yet commanded, waits for
    its first d̂, as the robot would be enabled only once there is one. Without a deadline,
    simulated time waits for the computation. Either way the ticks longer than the period are
    counted (``overruns``, for the summary), and of those the ones whose thread CPU time was
    longer too (``cpu_overruns``: the rest are the machine's stalls, another process or the
    hypervisor, which the deadline counts as the robot's controller would not see them);
    report() gives the held ticks and whether the firing tick was late, with its own d̂ (was
    the stop a false one).

    Anchors (without ``exact``; fixed obstacles, or moving ones in ``bounded`` mode, where their
    speed bounds say how far they can have come since): the configurations measured at earlier
    ticks are discrete state too (scene/anchors.py), and spare the rows they bound above ε +
    margin: a prediction is mostly the tick before's moved by one period, so near ε only the
    rows that may reach it are measured (sphere: 56 configurations measured in a run instead of
    748; the decisions, and d̂ wherever it is ≤ ε + margin, unchanged).

    Discrete state [fired (0/1), time_fired (s, NaN until fired), predicted_distance (m), then
    what a held tick needs of the tick before and the summary's figures: see the layout at the
    top of the module], updated at initialization and every ``period`` s; the outputs are its
    first three. Once fired it stays fired (the latch) and time_fired keeps the first firing
    time; predicted_distance keeps being updated, for the plots.

    Fails safe: a missing prediction (None, no input, the predictor raised or returned non-finite
    numbers), a stale one (made more than ``max_prediction_age`` before this update, by default
    half a period: only the prediction of the same tick), one that does not come to rest
    (stop_time not finite) or has no samples, a NaN distance, or any exception while computing
    the distance fires it, with predicted_distance NaN.

    Timing: at each update instant t_k Drake's Simulator applies all unrestricted updates, then
    all discrete updates, each group reading the context as the group before left it. The
    predictor (unrestricted) therefore stores the prediction from x(t_k) before this trigger
    (discrete) reads it: the decision at t_k uses the prediction from x(t_k), and the
    TorqueSwitch (stateless) passes the BrakingController's torque, also computed from x(t_k),
    from t_k on; braking starts where the prediction assumed (tested in test_trigger.py). Were
    both discrete (or both unrestricted), the trigger at t_k would read the prediction from
    x(t_{k-1}): one period of latency, the arm travelling one period further than predicted
    (at 2 m/s and 1 kHz, 2 mm).
    """

    def __init__(
        self,
        *,
        clearance: Clearance,
        threshold: float,
        period: float,
        max_prediction_age: float | None = None,
        state_error=None,
        deadline: float | None = None,
        overrun: str = "brake",
        max_held_ticks: int = 1,
        future: FutureClearance | None = None,
        exact: bool = False,
    ):
        super().__init__()
        _check_overrun(overrun, max_held_ticks)
        self.overrun, self.max_held_ticks = overrun, max_held_ticks
        # True: d̂ is the exact bound at every tick (every row measured that can change it), for
        # logs that study the prediction; False: only the rows that decide (bound()).
        self.exact = bool(exact)
        # Moving obstacles (issue 11): d̂ against their future poses or reachable sets.
        self.future = future
        _check_threshold(threshold)
        check_control_period(period, "trigger: period")
        self.clearance = clearance
        self.threshold = float(threshold)
        self.period = float(period)
        self.failures = FailureLog()  # d̂ that could not be computed (fired on)
        # Ticks whose prediction and d̂ together took longer than the period (wall clock); with
        # a deadline each of them fired.
        self.overruns = FailureLog()
        self.cpu_overruns = FailureLog()  # of those, the ticks over the period in CPU time too
        # s; a prediction made longer ago than this is stale. Half a period by default: only the
        # prediction of the same tick counts (inf: accept any, for a test holding one input).
        self.max_prediction_age = _prediction_age(max_prediction_age, self.period)
        self._state_error = _check_state_error(state_error, len(clearance.lever_arms))
        self.deadline = _check_deadline(deadline)
        self._prediction = self.DeclareAbstractInputPort(
            "prediction", AbstractValue.Make(NO_PREDICTION)
        )
        self._declare_state_and_outputs(len(clearance.lever_arms))
        # Configurations measured at earlier ticks (scene/anchors.py): fixed obstacles, or moving
        # ones within their speed bounds; only where d̂ needs to be a bound, not the exact one.
        self._anchors = None
        if not self.exact and (future is None or future.mode == "bounded"):
            self._anchors = self.DeclareDiscreteState(Anchors.empty(len(clearance.lever_arms)))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )
        # At initialization the arm is at rest and not yet commanded: on the robot it is enabled
        # once there is a d̂, however long that took; the deadline applies from the first tick.
        self.DeclareInitializationDiscreteUpdateEvent(
            update=lambda context, state: self._update(context, state, deadline=False)
        )

    def _declare_state_and_outputs(self, n: int) -> None:
        initial = np.full(START + 2 * n, math.nan)
        initial[[FIRED, HELD_RUN, HELD_TOTAL, FIRED_ON_OVERRUN]] = 0.0
        self._xd = self.DeclareDiscreteState(initial)
        for name, index in (
            ("predicted_distance", PREDICTED_DISTANCE),
            ("fired", FIRED),
            ("time_fired", TIME_FIRED),
        ):
            self.DeclareVectorOutputPort(
                name,
                1,
                lambda context, output, i=index: output.SetAtIndex(
                    0, context.get_discrete_state(self._xd).GetAtIndex(i)
                ),
                prerequisites_of_calc={self.xd_ticket()},
            )

    def empty_anchors(self) -> Anchors | None:
        """An empty ring of the anchors this trigger keeps; None if it keeps none."""
        if self._anchors is None:
            return None
        return Anchors(self.clearance.lever_arms, Anchors.empty(len(self.clearance.lever_arms)))

    def predicted_distance(self, context, anchors: Anchors | None = None) -> float:
        """d̂ of this tick's own prediction in ``context`` (m); NaN when it cannot be computed
        or missed the deadline (what ``brake`` does; ``hold`` is the update's). Never raises.
        `anchors`: configurations measured before (bound()), updated with this tick's."""
        own = self._own(context, anchors)
        return math.nan if own.late else own.d

    def _own(
        self, context, anchors: Anchors | None = None, deadline: bool = True, old=None
    ) -> _Own:
        """This tick's own prediction: its d̂ (NaN when it cannot be computed), whether it
        missed the deadline, and its start state and stop time; `old`, the state before this
        update, sets the headroom a held d̂ needs (_headroom). Never raises."""
        try:
            result = self._prediction.Eval(context)
            if not isinstance(result, PredictionResult) or result.prediction is None:
                return _NONE
            prediction = result.prediction
            # Only a prediction of this very tick, that comes to rest, may keep the arm going.
            stale = context.get_time() - result.time > self.max_prediction_age
            if stale or not math.isfinite(prediction.stop_time) or len(prediction.q) == 0:
                return _NONE
            start, cpu = time.perf_counter(), time.thread_time()
            x0 = np.concatenate([prediction.q[0], prediction.v[0]])
            known: dict[int, float] = {}
            # The decision's time: when a measured row first comes within ε + margin (the tick
            # fires whatever the rest gives: the robot brakes then, d̂ is recorded after), a
            # path's rest measured first (_rests_first) or a row of the walk; else the walk's end.
            clock = WalkClock()
            self._rests_first(prediction, result.time, anchors, known, clock)
            d = self.bound(prediction, now=result.time, anchors=anchors, known=known, clock=clock)
            spent, cpu = self._spent(result, start, cpu, clock.within)
            headroom = self._headroom(old, x0, prediction.stop_time)
            if headroom > 0.0 and d > self.threshold and spent < REFINE_BEFORE * self.period:
                d = self._refined(d, prediction, result, anchors, headroom, start)
            if spent > self.period:  # NaN: no prediction made this tick (held after the latch)
                self.overruns.record(
                    context.get_time(),
                    f"the tick took {1e3 * spent:.3f} ms ({1e3 * cpu:.3f} ms of CPU time)",
                )
                if cpu > self.period:
                    self.cpu_overruns.record(context.get_time(), f"{1e3 * cpu:.3f} ms of CPU")
            late = deadline and self.deadline is not None and not spent <= self.deadline
            # Only a measured overrun may hold: NaN (none made this tick) has nothing to hold.
            return _Own(d, late, late and math.isfinite(spent), x0, float(prediction.stop_time))
        except SAFETY_ERRORS as e:  # whatever went wrong, the answer is "brake"
            self.failures.record(context.get_time(), e)
            return _NONE

    @staticmethod
    def _spent(result, start: float, cpu: float, at=None) -> tuple[float, float]:
        """(wall, CPU) s of the tick until `at` ((perf_counter, thread_time); None: now): the
        prediction's and this update's since (start, cpu)."""
        wall_at, cpu_at = (time.perf_counter(), time.thread_time()) if at is None else at
        return result.compute_time + (wall_at - start), result.compute_cpu_time + (cpu_at - cpu)

    def _rests_first(self, prediction, now: float, anchors, known: dict, clock) -> None:
        """Measures each path's last row (its rest) first, where the anchors (static obstacles,
        or moving ones in ``bounded`` mode) do not already clear it (elsewhere the tick pays
        nothing for it): one within ε + margin is d̂ ≤ ε whatever the rest of the motion gives,
        so the tick fires there (clock.within, as scan.walk sets it) and its exact d̂ is
        computed after (bound(), `known` sparing the rows measured here, which also bound the
        rows before them), as the robot commands the brake first and records d̂ after."""
        if anchors is None:
            return
        above = self.threshold + self.noise_margin(prediction.stop_time)
        future = self.future
        ends = [b - 1 for b in prediction.breaks] + [len(prediction.q) - 1]
        Q, t = prediction.q[ends], prediction.t[ends]
        # The anchors' bounds of the ends in one compiled call (scene/scan.py).
        tau, v_max = (
            (0.0 * t, 0.0) if future is None else (now + future.reaction_time + t, future.v_max)
        )
        cleared = anchor_bounds(Q, tau, anchors.rows, self.clearance.lever_arms, v_max) > above
        for row, q, t_i, skip in zip(ends, Q, t, cleared, strict=True):
            if skip:
                continue
            if future is None:
                d = self.clearance.distance(q)
            else:
                d = future.row_distance(q, now, float(t_i))
            known[row] = d
            if not d > above:  # NaN fires too
                clock.within = (time.perf_counter(), time.thread_time())
                return

    def _refined(self, d, prediction, result, anchors, headroom: float, start: float) -> float:
        """d̂ made exact up to ε + margin + headroom, for a late next tick to hold, where this
        tick's decision left the time (it is made, and its lateness judged, before this):
        abandoned at the end of the period (no row is measured past it, as the robot would
        have to go on to the next tick; the rows measured until then stay anchors), and kept
        only if it was done within it."""
        clock = WalkClock(stop_at=start + self.period - result.compute_time)  # the period's end
        try:
            refined = self.bound(
                prediction, now=result.time, anchors=anchors, headroom=headroom, clock=clock
            )
        except Unfinished:
            return d
        if result.compute_time + (time.perf_counter() - start) <= self.period:
            return max(d, refined)  # both lower bounds of the exact one (or it)
        return d

    def _headroom(self, old, start: np.ndarray, stop_time: float) -> float:
        """m above ε + margin up to which this tick's d̂ is refined (_refined), with overrun:
        hold: a d̂ known only to clear ε + margin (the rows it spares) would fire as soon as a
        late tick lowered it (measured: sphere_real stopped at d̂ 0.14–0.18 m, two to five
        ticks held). Twice the lowering from the tick before, for each tick that may hold: the
        next ones' are alike. It changes which rows are measured, never a decision."""
        if self.overrun != "hold" or self.deadline is None or old is None:
            return 0.0
        lowering = hold_lowering(self.clearance.lever_arms, old[START:], start, stop_time)
        return 2.0 * self.max_held_ticks * lowering if math.isfinite(lowering) else 0.0

    def bound(
        self,
        prediction,
        *,
        now: float,
        anchors: Anchors | None = None,
        headroom: float = 0.0,
        known: dict[int, float] | None = None,
        clock: WalkClock | None = None,
    ) -> float:
        """d̂ of a prediction made at `now`, m: the motion bound less the noise margin. Rows are
        measured only where d̂ could reach ε (min_over_motion's `above`; all of them with
        `exact`): d̂ is exact when ≤ ε, and a lower bound above ε otherwise, so the decision is
        the one every row measured would give. Obstacles that move: each row against where
        they will be (scene/future.py). `anchors` (fixed obstacles, or moving ones in
        ``bounded`` mode): the configurations measured at earlier ticks bound rows too, and
        this tick's measured rows are added.
        `headroom` m: exact up to ε + margin + headroom instead (_headroom). `known`: rows
        already measured (row -> distance; _end_fires'). `clock`: scan.walk's (its stop_at
        for _refined, its `within` for the decision's time, _own)."""
        margin = self.noise_margin(prediction.stop_time)
        above = None if self.exact else self.threshold + margin + headroom
        if self.future is not None:
            d, _ = self.future.min_over_motion(
                prediction.q,
                prediction.v,
                prediction.t,
                prediction.breaks,
                now=now,
                above=above,
                anchors=anchors,
                known=known,
                clock=clock,
            )
            return float(d) - margin  # NaN propagates
        d, _ = self.clearance.min_over_motion(
            prediction.q,
            prediction.v,
            prediction.t,
            prediction.breaks,
            above,
            anchors,
            known,
            clock,
        )
        return float(d) - margin  # NaN propagates

    def noise_margin(self, stop_time: float) -> float:
        """m: MARGIN_SIGMAS × the σ of the predicted path's displacement that the state
        estimate's error causes (class docstring); 0 without a declared state error."""
        if self._state_error is None:
            return 0.0
        sigma_q, sigma_v = self._state_error
        joint = sigma_q + sigma_v * stop_time
        return MARGIN_SIGMAS * float(np.linalg.norm(self.clearance.lever_arms * joint))

    def _held(self, old: np.ndarray, own: _Own) -> tuple[float, int, float]:
        """(d̂, consecutive held ticks, stop time) of a late tick: NaN (fire) with ``brake``,
        beyond max_held_ticks, or when its own check failed (NaN anywhere fires); else the
        previous d̂ lowered by how far the start state moved (hold_lowering)."""
        if self.overrun != "hold" or not own.holdable or old[HELD_RUN] >= self.max_held_ticks:
            return math.nan, 0, own.stop_time
        if not math.isfinite(old[PREDICTED_DISTANCE]):  # nothing to hold (the first tick)
            return math.nan, 0, own.stop_time
        stop_time = float(old[STOP_TIME])  # the previous prediction's: this one is not there
        lowering = hold_lowering(self.clearance.lever_arms, old[START:], own.start, stop_time)
        if self.future is not None:  # and the obstacles moved a period on, at most this far
            lowering += self.future.v_max * self.period
        d = float(old[PREDICTED_DISTANCE]) - lowering if own.d == own.d else math.nan
        return d, int(old[HELD_RUN]) + 1, stop_time

    def _update(self, context, discrete_state, deadline: bool = True) -> EventStatus:
        old = context.get_discrete_state(self._xd).get_value()
        anchors = None
        if self._anchors is not None:
            state = context.get_discrete_state(self._anchors).get_value()
            anchors = Anchors(self.clearance.lever_arms, state)
        own = self._own(context, anchors, deadline, old)
        # A late tick's measurements are not there in time either: its anchors are not kept.
        if anchors is not None and anchors.changed and not own.late:
            discrete_state.get_mutable_vector(self._anchors).SetFromVector(anchors.vector())
        d, held_run, stop_time = self._held(old, own) if own.late else (own.d, 0, own.stop_time)
        fire = not d > self.threshold  # NaN fires
        new = np.array(old)
        if not old[FIRED] > 0.5 and fire:  # the firing tick: when, and was it late
            new[TIME_FIRED] = context.get_time()
            new[FIRED_ON_OVERRUN] = 1.0 if own.late else 0.0
            new[OWN_AT_FIRE] = own.d
        new[FIRED] = 1.0 if (old[FIRED] > 0.5 or fire) else 0.0
        new[PREDICTED_DISTANCE] = d
        new[HELD_RUN] = held_run
        new[HELD_TOTAL] += 1.0 if held_run else 0.0
        new[STOP_TIME] = stop_time
        new[START:] = own.start if own.start is not None else math.nan
        discrete_state.get_mutable_vector(self._xd).SetFromVector(new)
        return EventStatus.Succeeded()

    def warm_up(self, prediction: Prediction) -> None:
        """Bounds `prediction` once, outside any Context, so that the first tick's deadline
        does not pay the distance query's one-time costs (measured: 4.6 ms on a first call
        against 0.3 ms after; on the robot this happens before the arm is enabled); and every
        pair once (Clearance.warm_up)."""
        self.bound(prediction, now=0.0)
        self.clearance.warm_up(prediction.q[-1])

    def report(self, context) -> dict:
        """The deadline's figures in ``context`` (for the summary): held ticks, whether the
        firing tick was late (False before firing) and its own d̂ (m, NaN when none)."""
        x = context.get_discrete_state(self._xd).get_value()
        return {
            "held_ticks": int(x[HELD_TOTAL]),
            "fired_on_overrun": bool(x[FIRED_ON_OVERRUN] > 0.5),
            "own_distance_at_fire": float(x[OWN_AT_FIRE]),
        }
