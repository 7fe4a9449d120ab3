"""MomentumObserver: collision detection below the brake, by the generalized-momentum residual
(drake_brake/detection/momentum.py) of the measured state and the applied torque."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_brake.checks import check_control_period
from drake_brake.detection.momentum import beta, coriolis_transpose_v, step
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog


def _per_joint(values, n: int, name: str, *, positive: bool) -> np.ndarray:
    try:
        a = np.broadcast_to(np.asarray(values, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        a = np.array([np.nan])
    ok = np.all(np.isfinite(a)) and (np.all(a > 0.0) if positive else np.all(a >= 0.0))
    if not ok:
        raise DrakeBrakeError(
            f"momentum observer: {name} must be {'> 0' if positive else '≥ 0'} and finite per "
            f"joint ({n} values or one), got {values}"
        )
    return a


class MomentumObserver(LeafSystem):
    """The residual r ≈ τ_ext, filtered with gains K_O (1/s), and its latched alarm: once any
    |r_i| exceeds its threshold, ``contact`` reads 1 for good.

    .. pydrake_system::

        name: MomentumObserver
        input_ports:
        - state
        - actuation
        output_ports:
        - residual
        - contact
        - time_detected

    ``state`` is [q; q̇] as measured; ``actuation`` the joint torque held over the control period
    that ends at this tick: what a discrete controller's held output reads at its own update
    (clipped to the actuators' effort limits, as the plant applies it). Sampled every ``period``
    s; r is 0 at the first sample (p(0) is taken there). A
    failed evaluation (a non-finite state, a model error) raises the alarm: the layer below the
    brake fails safe like the brake does.
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        gain,
        threshold,
        period: float,
    ):
        super().__init__()
        self._dynamics = Dynamics(plant)
        n = self._n = plant.num_velocities()
        self._gain = _per_joint(gain, n, "gain (1/s)", positive=True)
        self._threshold = _per_joint(threshold, n, "threshold (N·m)", positive=False)
        check_control_period(period, "momentum observer: period")
        if np.any(self._gain * period >= 1.0):
            raise DrakeBrakeError(
                f"momentum observer: gain · period must be < 1 for the sampled filter to be "
                f"stable, got gain {self._gain.max()} 1/s at period {period} s"
            )
        self._period = period
        # The plant applies the torque clipped to its actuators' effort limits (as a drive
        # saturates): the momentum balance holds for that torque, not the commanded one.
        B = plant.MakeActuationMatrix()
        effort = [
            plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()
        ]
        self._effort = np.abs(B) @ np.asarray(effort, dtype=float)
        self.failures = FailureLog()
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._actuation = self.DeclareVectorInputPort("actuation", n)
        # [∫ (n), r (n), p0 (n), β the tick before (n), started, contact, time_detected]
        self._index = self.DeclareDiscreteState(
            np.concatenate([np.zeros(4 * n), [0.0, 0.0, math.inf]])
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("residual", n, self._calc_residual)
        self.DeclareVectorOutputPort("contact", 1, self._calc_contact)
        self.DeclareVectorOutputPort("time_detected", 1, self._calc_time)

    def _slice(self, x: np.ndarray, i: int) -> np.ndarray:
        return x[i * self._n : (i + 1) * self._n]

    def _update(self, context, discrete_state) -> EventStatus:
        n = self._n
        x = context.get_discrete_state(self._index).get_value().copy()
        t = context.get_time()
        try:
            measured = self._state.Eval(context)
            q, v = measured[:n], measured[n:]
            tau = np.clip(self._actuation.Eval(context), -self._effort, self._effort)
            M = self._dynamics.mass_matrix(q)
            p = M @ v
            b = beta(self._dynamics, q, v, coriolis_transpose_v(self._dynamics, q, v))
            if x[4 * n] == 0.0:
                x[2 * n : 3 * n], x[4 * n] = p, 1.0  # p(0), r(0) = 0
            else:
                integral, r = step(
                    self._slice(x, 0), self._slice(x, 1), self._slice(x, 2), p,
                    tau, self._slice(x, 3), b, self._gain, self._period,
                )  # fmt: skip
                x[:n], x[n : 2 * n] = integral, r
            x[3 * n : 4 * n] = b
            alarm = not np.all(np.abs(x[n : 2 * n]) <= self._threshold)  # NaN: alarm
        except SAFETY_ERRORS as error:
            self.failures.record(t, error)
            alarm = True
        if alarm and x[4 * n + 1] == 0.0:
            x[4 * n + 1], x[4 * n + 2] = 1.0, t
        discrete_state.get_mutable_vector(self._index).SetFromVector(x)
        return EventStatus.Succeeded()

    def _calc_residual(self, context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._index).get_value()
        output.SetFromVector(x[self._n : 2 * self._n])

    def _calc_contact(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._index).get_value()[4 * self._n + 1])

    def _calc_time(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._index).get_value()[4 * self._n + 2])
