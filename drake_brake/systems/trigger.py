"""BrakingTrigger: brakes when the predicted stop comes closer to an obstacle than ε."""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.checks import check_control_period
from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Clearance
from drake_brake.scene.anchors import Anchors
from drake_brake.scene.future import FutureClearance
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog
from drake_brake.systems.predictor import NO_PREDICTION, PredictionResult

# Discrete state layout.
FIRED, TIME_FIRED, PREDICTED_DISTANCE = 0, 1, 2
# σ of the state estimate's error the noise margin covers (state_error).
MARGIN_SIGMAS = 3.0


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

    Deadline (``deadline`` s, the control period in the diagram with predictor.deadline): a tick
    whose prediction (PredictionResult.compute_time) and distance check together took longer
    than that, in wall-clock time, has no d̂ (NaN) and fires, as on a real-time controller the
    result would not be there in time. Without it, simulated time waits for the computation.
    Either way the ticks longer than the period are counted (``overruns``, for the summary).

    Anchors (without ``exact``; fixed obstacles, or moving ones in ``bounded`` mode, where their
    speed bounds say how far they can have come since): the configurations measured at earlier
    ticks are discrete state too (scene/anchors.py), and spare the rows they bound above ε +
    margin: a prediction is mostly the tick before's moved by one period, so near ε only the
    rows that may reach it are measured (sphere: 57 configurations measured in a run instead of
    749; the decisions, and d̂ wherever it is ≤ ε + margin, unchanged).

    Discrete state [fired (0/1), time_fired (s, NaN until fired), predicted_distance (m)],
    updated at initialization and every ``period`` s; the outputs are this state. Once fired it
    stays fired (the latch) and time_fired keeps the first firing time; predicted_distance keeps
    being updated, for the plots.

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
        future: FutureClearance | None = None,
        exact: bool = False,
    ):
        super().__init__()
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
        # s; a prediction made longer ago than this is stale. Half a period by default: only the
        # prediction of the same tick counts (inf: accept any, for a test holding one input).
        self.max_prediction_age = _prediction_age(max_prediction_age, self.period)
        self._state_error = _check_state_error(state_error, len(clearance.lever_arms))
        if deadline is not None and not (math.isfinite(deadline) and deadline > 0):
            raise DrakeBrakeError(f"trigger: deadline must be > 0 s, got {deadline}")
        self.deadline = None if deadline is None else float(deadline)
        self._prediction = self.DeclareAbstractInputPort(
            "prediction", AbstractValue.Make(NO_PREDICTION)
        )
        self._xd = self.DeclareDiscreteState(np.array([0.0, math.nan, math.nan]))
        # Configurations measured at earlier ticks (scene/anchors.py): fixed obstacles, or moving
        # ones within their speed bounds; only where d̂ needs to be a bound, not the exact one.
        self._anchors = None
        if not self.exact and (future is None or future.mode == "bounded"):
            self._anchors = self.DeclareDiscreteState(Anchors.empty(len(clearance.lever_arms)))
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
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)

    def empty_anchors(self) -> Anchors | None:
        """An empty ring of the anchors this trigger keeps; None if it keeps none."""
        if self._anchors is None:
            return None
        return Anchors(self.clearance.lever_arms, Anchors.empty(len(self.clearance.lever_arms)))

    def predicted_distance(self, context, anchors: Anchors | None = None) -> float:
        """d̂ for the input in ``context`` (m); NaN when it cannot be computed. Never raises.
        `anchors`: configurations measured before (bound()), updated with this tick's."""
        try:
            result = self._prediction.Eval(context)
            if not isinstance(result, PredictionResult) or result.prediction is None:
                return math.nan
            prediction = result.prediction
            # Only a prediction of this very tick, that comes to rest, may keep the arm going.
            stale = context.get_time() - result.time > self.max_prediction_age
            if stale or not math.isfinite(prediction.stop_time) or len(prediction.q) == 0:
                return math.nan
            start = time.perf_counter()
            d = self.bound(prediction, now=result.time, anchors=anchors)
            spent = result.compute_time + (time.perf_counter() - start)
            if spent > self.period:  # NaN: no prediction made this tick (held after the latch)
                self.overruns.record(context.get_time(), f"the tick took {1e3 * spent:.3f} ms")
            if self.deadline is not None and not spent <= self.deadline:
                return math.nan
            return d
        except SAFETY_ERRORS as e:  # whatever went wrong, the answer is "brake"
            self.failures.record(context.get_time(), e)
            return math.nan

    def bound(self, prediction, *, now: float, anchors: Anchors | None = None) -> float:
        """d̂ of a prediction made at `now`, m: the motion bound less the noise margin. Rows are
        measured only where d̂ could reach ε (min_over_motion's `above`; all of them with
        `exact`): d̂ is exact when ≤ ε, and a lower bound above ε otherwise, so the decision is
        the one every row measured would give. Obstacles that move: each row against where
        they will be (scene/future.py). `anchors` (fixed obstacles): the configurations
        measured at earlier ticks bound rows too, and this tick's measured rows are added."""
        margin = self.noise_margin(prediction.stop_time)
        above = None if self.exact else self.threshold + margin
        if self.future is not None:
            d, _ = self.future.min_over_motion(
                prediction.q,
                prediction.v,
                prediction.t,
                prediction.breaks,
                now=now,
                above=above,
                anchors=anchors,
            )
            return float(d) - margin  # NaN propagates
        d, _ = self.clearance.min_over_motion(
            prediction.q, prediction.v, prediction.t, prediction.breaks, above, anchors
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

    def _update(self, context, discrete_state) -> EventStatus:
        old = context.get_discrete_state(self._xd).get_value()
        anchors = None
        if self._anchors is not None:
            state = context.get_discrete_state(self._anchors).get_value()
            anchors = Anchors(self.clearance.lever_arms, state)
        d = self.predicted_distance(context, anchors)
        if anchors is not None and anchors.changed:
            discrete_state.get_mutable_vector(self._anchors).SetFromVector(anchors.vector())
        fire = not d > self.threshold  # NaN fires
        fired = old[FIRED] > 0.5
        time_fired = old[TIME_FIRED] if fired else (context.get_time() if fire else math.nan)
        discrete_state.get_mutable_vector(self._xd).SetFromVector(
            [1.0 if (fired or fire) else 0.0, time_fired, d]
        )
        return EventStatus.Succeeded()
