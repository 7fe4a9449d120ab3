"""BrakingTrigger: brakes when the predicted stop comes closer to an obstacle than ε."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.checks import check_control_period
from drake_brake.clock import Clock, system_clock
from drake_brake.distance.bound import BoundResult, DistanceBound
from drake_brake.errors import DrakeBrakeError
from drake_brake.safety.audit import ReferenceAudit
from drake_brake.safety.deadline import (
    NO_PREDICTION,
    REFINE_BEFORE,
    Own,
    Previous,
    make_overrun_policy,
)
from drake_brake.safety.margin import NoiseMargin
from drake_brake.safety.tick_log import TickLog
from drake_brake.systems.failsafe import SAFETY_ERRORS
from drake_brake.systems.predictor import NO_PREDICTION as NO_RESULT
from drake_brake.systems.predictor import PredictionResult

# Discrete state: the outputs, then what the next tick needs of this one (a held d̂ starts from
# it) and what the summary reads (held ticks, the firing tick's overrun and own d̂).
FIRED, TIME_FIRED, PREDICTED_DISTANCE = 0, 1, 2
HELD_RUN, HELD_TOTAL, FIRED_ON_OVERRUN, OWN_AT_FIRE, STOP_TIME, START = 3, 4, 5, 6, 7, 8


def _check_threshold(threshold) -> float:
    if not (isinstance(threshold, int | float) and math.isfinite(threshold) and threshold >= 0):
        raise DrakeBrakeError(f"trigger: threshold must be a finite number >= 0 m, got {threshold}")
    return float(threshold)


class BrakingTrigger(LeafSystem):
    """Fires, and stays fired, when d̂ of the tick's prediction is ≤ ε (thesis eq. 5.1: y =
    step(ε − d̂)).

    .. pydrake_system::

        name: BrakingTrigger
        input_ports:
        - prediction
        output_ports:
        - predicted_distance
        - fired
        - time_fired

    ``prediction`` is the BrakingTrajectoryPredictor's PredictionResult. d̂ is its bound
    (distance/reference.py defines it; ``bound`` computes it, exact where it can decide) less the
    noise ``margin``. Only a prediction of this very tick (made at most ``max_prediction_age``
    before it, by default half a period) that comes to rest may keep the arm going: a missing,
    stale or failed one, one that does not come to rest, a NaN d̂ or any exception fires, with
    d̂ NaN. With ``deadline`` (s) a tick whose prediction and d̂ together took longer in wall
    time is late, and ``overrun`` says what it does (deadline.py: ``brake`` fires). The update
    at initialization has no deadline: the arm is at rest, not yet commanded.

    Discrete state: [fired, time_fired (s, NaN until fired), predicted_distance (m), ...] (the
    layout at the top of the module) and, where rows bound later ticks, the anchors
    (distance/anchors.py); the outputs are its first three. Once fired it stays fired and
    time_fired keeps the first firing time; predicted_distance is updated on, for the plots.

    The predictor's update is unrestricted and this one discrete, so at each tick Drake applies
    the predictor's first: the decision at t_k uses the prediction from x(t_k), and braking
    starts where that prediction assumed (docs/concepts.md, "The tick").
    """

    def __init__(
        self,
        *,
        bound: DistanceBound,
        threshold: float,
        period: float,
        margin: NoiseMargin | None = None,
        deadline: float | None = None,
        overrun: str = "brake",
        max_held_ticks: int = 1,
        exact: bool = False,
        max_prediction_age: float | None = None,
        clock: Clock = system_clock,
        audit: bool = False,
    ):
        super().__init__()
        self.bound = bound
        self.threshold = _check_threshold(threshold)
        self.period = check_control_period(period, "trigger: period")
        self.margin = margin or NoiseMargin(lever_arms=bound.clearance.lever_arms)
        if deadline is not None and not (math.isfinite(deadline) and deadline > 0):
            raise DrakeBrakeError(f"trigger: deadline must be > 0 s, got {deadline}")
        self.deadline = None if deadline is None else float(deadline)
        self.overrun = make_overrun_policy(overrun, max_held_ticks)
        # True: d̂ exact at every tick (every row that can change it measured), for studies.
        self.exact = bool(exact)
        age = 0.5 * self.period if max_prediction_age is None else float(max_prediction_age)
        if not age >= 0:
            raise DrakeBrakeError(f"trigger: max_prediction_age must be ≥ 0 s, got {age}")
        self.max_prediction_age = age
        self._clock = clock
        self.log = TickLog(self.period)
        self.audit = ReferenceAudit(bound) if audit else None
        self._prediction = self.DeclareAbstractInputPort(
            "prediction", AbstractValue.Make(NO_RESULT)
        )
        self._declare_state_and_outputs(bound)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(
            update=lambda context, state: self._update(context, state, deadline=False)
        )

    def _declare_state_and_outputs(self, bound: DistanceBound) -> None:
        initial = np.full(START + 2 * bound.n, math.nan)
        initial[[FIRED, HELD_RUN, HELD_TOTAL, FIRED_ON_OVERRUN]] = 0.0
        self._xd = self.DeclareDiscreteState(initial)
        self._anchors = None
        if not self.exact and bound.keeps_anchors:
            self._anchors = self.DeclareDiscreteState(bound.empty_anchors())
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

    @property
    def overruns(self):
        return self.log.overruns

    @property
    def cpu_overruns(self):
        return self.log.cpu_overruns

    @property
    def failures(self):
        return self.log.failures

    def d_hat(
        self, prediction, *, now: float, anchors=None, clock: Clock | None = None
    ) -> tuple[float, BoundResult]:
        """(d̂, the bound's result) of `prediction` made at `now` s, as a tick decides on it:
        exact where d̂ ≤ ε (all of it with ``exact``), a lower bound > ε elsewhere. `anchors`: a
        ring (distance/anchors.py) as the trigger's state holds it."""
        margin = self.margin(prediction.stop_time)
        decide = self.threshold + margin
        result = self.bound(
            prediction.q, prediction.v, prediction.t, prediction.breaks, now=now,
            above=math.inf if self.exact else decide, decide=decide, anchors=anchors,
            clock=clock,
        )  # fmt: skip
        return result.value - margin, result

    def _own(self, context, anchors, deadline: bool, previous: Previous):
        """(this tick's Own, the anchors to keep). Never raises."""
        try:
            result = self._prediction.Eval(context)
            if not isinstance(result, PredictionResult) or result.prediction is None:
                return NO_PREDICTION, anchors
            p = result.prediction
            stale = context.get_time() - result.time > self.max_prediction_age
            if stale or not math.isfinite(p.stop_time) or len(p.q) == 0:
                return NO_PREDICTION, anchors
            start = self._clock()
            x0 = np.concatenate([p.q[0], p.v[0]])
            d, b = self.d_hat(p, now=result.time, anchors=anchors, clock=self._clock)
            spent = self._spent(result, start, b.decided_at)
            kept = b.anchors
            headroom = 0.0
            if self.deadline is not None:
                headroom = self.overrun.headroom(self.lever_arms, previous, x0, p.stop_time)
            if headroom > 0.0 and d > self.threshold and spent[0] < REFINE_BEFORE * self.period:
                d, kept = self._refined(d, p, result, kept, headroom, start)
            self.log.tick(context.get_time(), *spent)
            if self.audit is not None:  # instrumentation: it never changes the decision
                self.audit.check(context.get_time(), p, result.time, d, self)
            late = deadline and self.deadline is not None and not spent[0] <= self.deadline
            # Only a measured overrun may hold: NaN (none made this tick) has nothing to hold.
            return Own(d, late, late and math.isfinite(spent[0]), x0, float(p.stop_time)), kept
        except SAFETY_ERRORS as e:  # whatever went wrong, the answer is "brake"
            self.log.failures.record(context.get_time(), e)
            return NO_PREDICTION, anchors

    @property
    def lever_arms(self) -> np.ndarray:
        return self.bound.clearance.lever_arms

    def _spent(self, result, start, at=None) -> tuple[float, float]:
        """(wall, CPU) s of the tick until `at` (a clock reading; None: now): the prediction's
        and this update's since `start`."""
        at = self._clock() if at is None else at
        wall = result.compute_time + (at[0] - start[0])
        return wall, result.compute_cpu_time + (at[1] - start[1])

    def _refined(self, d, p, result, anchors, headroom: float, start):
        """(d̂, anchors) with d̂ made exact up to ε + margin + headroom, for a late next tick to
        hold, where this tick's decision left the time: abandoned at the end of the period (the
        rows measured until then stay anchors), kept only if done within it."""
        margin = self.margin(p.stop_time)
        b = self.bound(
            p.q, p.v, p.t, p.breaks, now=result.time,
            above=self.threshold + margin + headroom, decide=self.threshold + margin,
            anchors=anchors, clock=self._clock,
            stop_at=start[0] + self.period - result.compute_time,
        )  # fmt: skip
        if b.finished and self._spent(result, start)[0] <= self.period:
            return max(d, b.value - margin), b.anchors  # both lower bounds of the exact one
        return d, b.anchors

    def _update(self, context, discrete_state, deadline: bool = True) -> EventStatus:
        old = context.get_discrete_state(self._xd).get_value()
        anchors = None
        if self._anchors is not None:
            anchors = context.get_discrete_state(self._anchors).get_value()
        previous = Previous(
            float(old[PREDICTED_DISTANCE]), int(old[HELD_RUN]), float(old[STOP_TIME]), old[START:]
        )
        own, kept = self._own(context, anchors, deadline, previous)
        # A late tick's measurements are not there in time either: its anchors are not kept.
        if anchors is not None and kept is not anchors and not own.late:
            discrete_state.get_mutable_vector(self._anchors).SetFromVector(kept)
        if own.late:
            v_max = self.bound.timing.v_max
            d, held_run, stop_time = self.overrun.held(
                self.lever_arms, previous, own, v_max, self.period
            )
        else:
            d, held_run, stop_time = own.d, 0, own.stop_time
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

    def warm_up(self, prediction) -> None:
        """Bounds `prediction` once, outside any Context, so that the first tick's deadline does
        not pay the distance query's one-time costs (on the robot this happens before the arm
        is enabled)."""
        p = prediction
        self.bound.warm_up(p.q, p.v, p.t, p.breaks)

    def report(self, context) -> dict:
        """The deadline's figures in ``context`` (for the summary): held ticks, whether the
        firing tick was late (False before firing) and its own d̂ (m, NaN when none)."""
        x = context.get_discrete_state(self._xd).get_value()
        return {
            "held_ticks": int(x[HELD_TOTAL]),
            "fired_on_overrun": bool(x[FIRED_ON_OVERRUN] > 0.5),
            "own_distance_at_fire": float(x[OWN_AT_FIRE]),
        }
