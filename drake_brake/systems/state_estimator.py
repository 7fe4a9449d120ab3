"""StateEstimator: the dead-time compensation of the safety layer (a Smith-predictor-like state
predictor): the measured state, extrapolated over the known latency with the torques already
commanded but not yet seen in the measurement."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_brake.checks import check_control_period, check_ticks
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError


def extrapolate(dynamics: Dynamics, x: np.ndarray, torques, dt: float) -> np.ndarray:
    """The state after applying each torque of `torques` (oldest first) for `dt` s from x = [q; v],
    integrating M(q) q̈ = τ − C(q, q̇) q̇ − g(q) with one classical Runge–Kutta step per torque."""
    x = np.array(x, dtype=float)
    for tau in torques:
        x = dynamics.rk4_step(x, np.asarray(tau, dtype=float), dt)
    return x


class StateEstimator(LeafSystem):
    """Where the arm will be when a torque computed now reaches the motors.

    .. pydrake_system::

        name: StateEstimator
        input_ports:
        - measured_state
        - command
        output_ports:
        - estimated_state

    With L = ``latency_ticks`` the total latency the safety layer is told of (measurement L_s +
    actuation L_a), a consumer updating at t_k reads ``measured_state`` y_k = x(t_{k−L_s}), and
    the torque it computes reaches the motors at t_{k+L_a}. Between those instants the motors
    run the commands computed at t_{k−L}, ..., t_{k−1} (oldest first), all already known: so
    ``estimated_state`` is x̂_k = x̂(t_{k+L_a}), y_k integrated over those L commands on the
    robot model (M, C q̇, g of ``plant``, one RK4 step per period, `extrapolate`). The braking
    controller then acts on the state its torque will meet (Algorithm 3's dead-beat step on a
    one-tick-old velocity is what made the loop unstable), and the predictor predicts the stop
    from where braking would begin, the motion under the already commanded (nominal) torques
    included.

    ``command`` is the torque switch's output, the commanded torque (not the delayed one). At
    t_k, before the discrete updates, it holds u_{k−1}; discrete state holds the L − 1 before it
    [u_{k−2}, ..., u_{k−L}] (each update pushes the input), initially ``initial_command`` (n,
    default zeros; the diagram passes the torque holding the arm at its initial pose).

    L = 0: the output is ``measured_state`` itself (feedthrough, bit for bit). The extrapolation
    is exact only as far as the model is the truth and L the true latency: a longer true latency
    is outside what this compensates (the run summary says so).

    This is the one place the latency is compensated: the braking controller and the predictor
    both read ``estimated_state`` (so they agree on the state, as they share the law), and the
    nominal controller, not safety-relevant, reads the measured state.
    """

    def __init__(
        self, *, plant: MultibodyPlant, period: float, latency_ticks: int = 0, initial_command=None
    ):
        super().__init__()
        n = plant.num_positions()
        self.n = n
        self.period = check_control_period(period, "state estimator: period")
        self.latency_ticks = check_ticks("state estimator: latency_ticks", latency_ticks)
        self._dynamics = Dynamics(plant)
        u0 = np.zeros(n) if initial_command is None else np.asarray(initial_command, dtype=float)
        if u0.shape != (n,) or not np.all(np.isfinite(u0)):
            raise DrakeBrakeError(
                f"state estimator: initial_command must be {n} finite numbers, got {u0}"
            )
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._command = self.DeclareVectorInputPort("command", n)
        L = self.latency_ticks
        self._buffer = None
        if L >= 2:
            self._buffer = self.DeclareDiscreteState(np.tile(u0, L - 1))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=self.period, offset_sec=0.0, update=self._update
            )
        self.DeclareVectorOutputPort("estimated_state", 2 * n, self._calc)

    def commands(self, context) -> list[np.ndarray]:
        """The L torques applied between the measured state and the estimate, oldest first."""
        L = self.latency_ticks
        if L == 0:
            return []
        newest = np.array(self._command.Eval(context), dtype=float)
        if self._buffer is None:
            return [newest]
        older = context.get_discrete_state(self._buffer).get_value().reshape(L - 1, self.n)
        return [*older[::-1], newest]

    def _calc(self, context, output: BasicVector) -> None:
        y = self._measured.Eval(context)
        if self.latency_ticks == 0:
            output.SetFromVector(y)
            return
        output.SetFromVector(extrapolate(self._dynamics, y, self.commands(context), self.period))

    def _update(self, context, discrete_state) -> EventStatus:
        old = context.get_discrete_state(self._buffer).get_value()
        u = self._command.Eval(context)
        discrete_state.get_mutable_vector(self._buffer).SetFromVector(
            np.concatenate([u, old[: -self.n]])
        )
        return EventStatus.Succeeded()
