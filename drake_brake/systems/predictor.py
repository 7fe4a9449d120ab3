"""BrakingTrajectoryPredictor: runs a braking-trajectory predictor every control period."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.checks import check_control_period
from drake_brake.clock import Clock, system_clock
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog


@dataclass(frozen=True)
class PredictionResult:
    """The latest prediction, or why there is none (then the trigger brakes).

    Immutable (its arrays are read-only copies, see BrakingTrajectoryPredictor.predict), so the
    copies Drake makes of abstract state share it instead of deep-copying it every period.
    """

    prediction: Prediction | None
    error: str = ""  # empty when prediction is not None
    compute_time: float = math.nan  # s, wall time of the predict call
    time: float = -math.inf  # s, simulation time of the state it was predicted from
    # s, the thread's CPU time of the predict call: the wall time less what the machine took
    # away (another process, the hypervisor), which a real-time controller would not see.
    compute_cpu_time: float = math.nan

    def __copy__(self) -> PredictionResult:
        return self

    def __deepcopy__(self, memo) -> PredictionResult:
        return self


NO_PREDICTION = PredictionResult(None, "no prediction yet")


def _read_only(x) -> np.ndarray:
    x = np.array(x, dtype=float)  # a copy: the predictor may reuse its buffers
    x.flags.writeable = False
    return x


def _frozen(p: Prediction) -> Prediction:
    return Prediction(
        t=_read_only(p.t),
        q=_read_only(p.q),
        v=_read_only(p.v),
        stop_time=float(p.stop_time),
        ee=_read_only(p.ee),
        breaks=tuple(int(i) for i in p.breaks),
    )


class BrakingTrajectoryPredictor(LeafSystem):
    """Predicts, every ``period`` s, the braking trajectory from the measured state, and holds it.

    .. pydrake_system::

        name: BrakingTrajectoryPredictor
        input_ports:
        - state
        - fired (optional)
        output_ports:
        - prediction
        - compute_time

    ``state`` is the plant's [q; v] (2n). ``fired`` (optional, the trigger's latch): once it is
    1 the predictor stops predicting and holds the prediction the trigger fired on, as on the
    robot, where nothing needs a braking prediction once braking has begun (its compute time
    then NaN: none made). ``prediction`` is a :class:`PredictionResult`: the :class:`Prediction`
    made at the latest update, or ``None`` with the reason if the predictor
    raised or returned non-finite numbers. ``compute_time`` is the wall time of that predict
    call, s (NaN before the first); it is measured in the update event and held in the state, so
    the output's Calc has no side effects.

    The result is abstract state, set by an unrestricted update at initialization and every
    ``period`` s. Drake's Simulator applies all unrestricted updates of a time step before any
    discrete update, so a discrete-state consumer updating at the same instants (the
    BrakingTrigger) sees the prediction made from the state at the same instant.
    """

    def __init__(
        self,
        *,
        predictor: Predictor,
        period: float,
        end_effector: bool = True,
        clock: Clock = system_clock,
    ):
        super().__init__()
        self._clock = clock  # (wall, CPU) s: what a prediction's compute time is measured by
        check_control_period(period, "predictor: period")
        self.predictor = predictor
        predictor.track_end_effector(end_effector)  # off: Prediction.ee is (0, 3)
        self.period = float(period)
        self.failures = FailureLog()  # the predictions that failed (the trigger fired on them)
        self._n = predictor.robot.n
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        self._fired = self.DeclareVectorInputPort("fired", 1)
        self._result = self.DeclareAbstractState(AbstractValue.Make(NO_PREDICTION))
        self.DeclareStateOutputPort("prediction", self._result)
        self.DeclareVectorOutputPort(
            "compute_time",
            1,
            self._calc_compute_time,
            prerequisites_of_calc={self.abstract_state_ticket(self._result)},
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)

    def predict(self, x: np.ndarray) -> PredictionResult:
        """The result for the state x = [q; v]; never raises."""
        start, cpu = self._clock()
        try:
            prediction = self.predictor.predict(x[: self._n], x[self._n :])
            end = self._clock()
            elapsed, cpu = end[0] - start, end[1] - cpu
            error = prediction.non_finite()
            if not error:
                prediction = _frozen(prediction)
        except SAFETY_ERRORS as e:  # any failure must reach the trigger as "brake"
            return PredictionResult(None, f"{type(e).__name__}: {e}", self._clock()[0] - start)
        if error:
            return PredictionResult(None, error, elapsed, compute_cpu_time=cpu)
        return PredictionResult(prediction, "", elapsed, compute_cpu_time=cpu)

    def _update(self, context, state) -> EventStatus:
        if self._fired.HasValue(context) and self._fired.Eval(context)[0] > 0.5:
            # Latched: the prediction it fired on stays (no new one: compute time NaN).
            held = context.get_abstract_state(self._result).get_value()
            if held.compute_time == held.compute_time:
                held = PredictionResult(held.prediction, held.error, math.nan, held.time)
                state.get_mutable_abstract_state(self._result).set_value(held)
            return EventStatus.Succeeded()
        try:  # the state may come from a system that can fail (the latency compensation)
            x = np.array(self._state.Eval(context), dtype=float)
        except SAFETY_ERRORS as e:  # no state to predict from: the trigger brakes
            result = PredictionResult(None, f"state: {type(e).__name__}: {e}", 0.0)
        else:
            result = self.predict(x)
        if result.prediction is None:
            self.failures.record(context.get_time(), result.error)
        # (Built directly: dataclasses.replace's field copying is slower, every tick.)
        result = PredictionResult(
            result.prediction,
            result.error,
            result.compute_time,
            context.get_time(),
            result.compute_cpu_time,
        )
        state.get_mutable_abstract_state(self._result).set_value(result)
        return EventStatus.Succeeded()

    def _calc_compute_time(self, context, output) -> None:
        result = context.get_abstract_state(self._result).get_value()
        output.SetAtIndex(0, result.compute_time)
