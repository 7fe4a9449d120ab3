"""MomentumObserver: collision detection below the brake, by the generalized-momentum residual
(drake_brake/detection/momentum.py) of the measured state and the applied torque."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_brake.checks import check_control_period, check_ticks
from drake_brake.detection import bounds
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
    """The residual r ≈ τ_ext, filtered with gains K_O (1/s), its threshold from what is declared
    (detection/bounds.py), and the latched alarm: once any |r_i| exceeds its threshold,
    ``contact`` reads 1 for good.

    .. pydrake_system::

        name: MomentumObserver
        input_ports:
        - state
        - actuation
        output_ports:
        - residual
        - threshold
        - contact
        - time_detected

    ``state`` is [q; q̇] as measured; ``actuation`` the joint torque held over the control period
    that ends at this tick: what a discrete controller's held output reads at its own update
    (clipped to the actuators' effort limits, as the plant applies it). With a latency of L
    ticks between the torque sent and the state measured (sensing + actuation), the state is
    paired with the torque sent L ticks earlier. Sampled every ``period`` s; r is 0 at the first
    sample (p(0) is taken there). A failed evaluation (a non-finite state, a model error) raises
    the alarm: the layer below the brake fails safe like the brake does.
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        gain,
        floor,
        period: float,
        corners: Sequence[MultibodyPlant] = (),
        friction_viscous=0.0,
        friction_coulomb=0.0,
        velocity_noise: float = 0.0,
        latency_ticks: int = 0,
    ):
        super().__init__()
        self._dynamics = Dynamics(plant)
        self._corners = [Dynamics(c) for c in corners]
        n = self._n = plant.num_velocities()
        self._gain = _per_joint(gain, n, "gain (1/s)", positive=True)
        self._floor = _per_joint(floor, n, "floor (N·m)", positive=False)
        self._viscous = _per_joint(
            friction_viscous, n, "friction viscous (N·m·s/rad)", positive=False
        )
        self._coulomb = _per_joint(friction_coulomb, n, "friction coulomb (N·m)", positive=False)
        if not (math.isfinite(velocity_noise) and velocity_noise >= 0.0):
            raise DrakeBrakeError(
                f"momentum observer: velocity_noise must be ≥ 0 rad/s, got {velocity_noise}"
            )
        self._sigma_v = float(velocity_noise)
        self._latency = check_ticks("momentum observer: latency_ticks", latency_ticks)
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
        # [∫, r, p0, β the tick before, ρ, threshold (n each), the torques of the last L ticks
        # (L·n, oldest first), started, contact, time_detected]
        self._flags = (6 + self._latency) * n
        self._index = self.DeclareDiscreteState(
            np.concatenate([np.zeros(self._flags), [0.0, 0.0, math.inf]])
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("residual", n, self._output(1))
        self.DeclareVectorOutputPort("threshold", n, self._output(5))
        self.DeclareVectorOutputPort("contact", 1, self._flag(1))
        self.DeclareVectorOutputPort("time_detected", 1, self._flag(2))

    def _slice(self, x: np.ndarray, i: int, count: int = 1) -> np.ndarray:
        return x[i * self._n : (i + count) * self._n]

    def _paired_torque(self, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The torque that acted over the tick the measured state ends: L ticks before `tau`;
        shifts `tau` into the history."""
        if self._latency == 0:
            return tau
        history = self._slice(x, 6, self._latency)
        paired = history[: self._n].copy()
        history[: -self._n] = history[self._n :]
        history[-self._n :] = tau
        return paired

    def _update(self, context, discrete_state) -> EventStatus:
        n, f = self._n, self._flags
        x = context.get_discrete_state(self._index).get_value().copy()
        t = context.get_time()
        try:
            measured = self._state.Eval(context)
            q, v = measured[:n], measured[n:]
            tau = self._paired_torque(
                x, np.clip(self._actuation.Eval(context), -self._effort, self._effort)
            )
            terms = M, _, g = self._dynamics.terms(q, v)  # once: every term below reads them
            p = M @ v
            b = beta(self._dynamics, v, coriolis_transpose_v(self._dynamics, q, v, terms), g)
            if x[f] == 0.0:
                x[2 * n : 3 * n], x[f] = p, 1.0  # p(0), r(0) = 0
            else:
                integral, r = step(
                    self._slice(x, 0), self._slice(x, 1), self._slice(x, 2), p,
                    tau, self._slice(x, 3), b, self._gain, self._period,
                )  # fmt: skip
                x[:n], x[n : 2 * n] = integral, r
                bound = bounds.model_error(terms, self._corners, q, v, tau)
                bound += bounds.friction(v, self._viscous, self._coulomb)
                rho = self._slice(x, 4)
                rho += self._gain * self._period * (bound - rho)
            x[3 * n : 4 * n] = b
            x[5 * n : 6 * n] = (
                self._slice(x, 4) + bounds.noise(M, self._gain, self._sigma_v) + self._floor
            )
            alarm = not np.all(np.abs(self._slice(x, 1)) <= self._slice(x, 5))  # NaN: alarm
        except SAFETY_ERRORS as error:
            self.failures.record(t, error)
            alarm = True
        if alarm and x[f + 1] == 0.0:
            x[f + 1], x[f + 2] = 1.0, t
        discrete_state.get_mutable_vector(self._index).SetFromVector(x)
        return EventStatus.Succeeded()

    def _output(self, i: int):
        def calc(context, output: BasicVector) -> None:
            output.SetFromVector(
                self._slice(context.get_discrete_state(self._index).get_value(), i)
            )

        return calc

    def _flag(self, i: int):
        def calc(context, output: BasicVector) -> None:
            value = context.get_discrete_state(self._index).get_value()[self._flags + i]
            output.SetAtIndex(0, value)

        return calc
