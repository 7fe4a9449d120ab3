"""ActuationDelay: the torque commanded at t_k reaches the motors at t_{k+L}."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_brake.checks import check_control_period, check_ticks
from drake_brake.errors import DrakeBrakeError


class ActuationDelay(LeafSystem):
    """Delays a torque command held over control periods by ``latency_ticks`` periods.

    .. pydrake_system::

        name: ActuationDelay
        input_ports:
        - actuation
        output_ports:
        - delayed_actuation

    ``actuation`` is the commanded torque (n), piecewise constant: the value computed at t_k
    (a controller's discrete update) is held over [t_k, t_{k+1}). ``delayed_actuation`` is the
    torque at the motors: over [t_k, t_{k+1}) the command computed at t_{k−L}, L = latency.

    - L = 0: direct feedthrough (the output is the input, bit for bit; no state, no event).
    - L ≥ 1: discrete state holds the last L commands. The update at t_k reads the input as the
      context was before the discrete updates of t_k, i.e. the command computed at t_{k−1}, and
      pushes it; the output is the oldest, so over [t_k, t_{k+1}) the motors get u_{k−L}.

    Over the first L − 1 periods the motors get ``initial`` (n, default zeros; the diagram passes
    the torque that holds the arm at rest at its initial pose), over [t_{L−1}, t_L) the input's
    value before t_0 (the diagram latches the nominal controller's hold to its t_0 torque).
    """

    def __init__(self, *, n: int, period: float, latency_ticks: int = 0, initial=None):
        super().__init__()
        if not (isinstance(n, int) and n > 0):
            raise DrakeBrakeError(f"actuation delay: n must be an integer ≥ 1, got {n}")
        self.n = n
        self.period = check_control_period(period, "actuation delay: period")
        self.latency_ticks = check_ticks("actuation.latency_ticks", latency_ticks)
        u0 = np.zeros(n) if initial is None else np.asarray(initial, dtype=float)
        if u0.shape != (n,) or not np.all(np.isfinite(u0)):
            raise DrakeBrakeError(f"actuation delay: initial must be {n} finite numbers, got {u0}")
        self._input = self.DeclareVectorInputPort("actuation", n)
        L = self.latency_ticks
        if L == 0:
            self.DeclareVectorOutputPort(
                "delayed_actuation",
                n,
                lambda context, output: output.SetFromVector(self._input.Eval(context)),
            )
            return
        self._buffer = self.DeclareDiscreteState(np.tile(u0, L))
        self.DeclareVectorOutputPort(
            "delayed_actuation",
            n,
            self._calc,
            prerequisites_of_calc={self.discrete_state_ticket(self._buffer)},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._buffer).get_value()[-self.n :])

    def _update(self, context, discrete_state) -> EventStatus:
        old = context.get_discrete_state(self._buffer).get_value()
        u = self._input.Eval(context)
        discrete_state.get_mutable_vector(self._buffer).SetFromVector(
            np.concatenate([u, old[: -self.n]])
        )
        return EventStatus.Succeeded()
