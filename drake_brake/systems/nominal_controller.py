"""NominalController: the arm's normal motion, joint-space waypoints tracked by computed torque."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import JointLimits

# Peak of the minimum-jerk profile's velocity, in units of Δq / T: ṡ(1/2) = 30/16.
PEAK_VELOCITY_FACTOR = 1.875


def joint_names(plant: MultibodyPlant) -> list[str]:
    """The actuated joints' names, in actuator order (= position order for the arms here)."""
    return [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()]


class JointMotion:
    """q_d(t): from `initial` through each waypoint in turn, segment i taking durations[i] s.

    Each segment is a minimum-jerk (quintic) blend, zero velocity and acceleration at both ends,
    like the thesis' move_joint(q, t); after the last waypoint the motion holds it.
    """

    def __init__(
        self,
        *,
        initial: Sequence[float],
        waypoints: Sequence[Sequence[float]],
        durations: Sequence[float],
        limits: JointLimits | None = None,
        joint_names: Sequence[str] | None = None,
    ):
        initial = np.asarray(initial, dtype=float)
        n = initial.shape[0] if initial.ndim == 1 else -1
        if initial.ndim != 1 or not np.all(np.isfinite(initial)):
            raise DrakeBrakeError(f"motion.initial must be a list of finite angles, got {initial}")
        if len(waypoints) != len(durations):
            raise DrakeBrakeError(
                f"motion.durations: needs one duration per waypoint ({len(waypoints)}), "
                f"got {len(durations)}"
            )
        points = [initial]
        for i, w in enumerate(waypoints):
            w = np.asarray(w, dtype=float)
            if w.shape != (n,) or not np.all(np.isfinite(w)):
                raise DrakeBrakeError(
                    f"motion.waypoints[{i}] must be {n} finite angles (rad), got {list(w)}"
                )
            points.append(w)
        for i, T in enumerate(durations):
            if not (np.isfinite(T) and T > 0):
                raise DrakeBrakeError(f"motion.durations[{i}] must be > 0 s, got {T}")
        self.n = n
        self.points = np.array(points)
        self.durations = np.asarray(durations, dtype=float)
        self.times = np.concatenate([[0.0], np.cumsum(self.durations)])
        if limits is not None:
            self.check(limits, joint_names)

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    def check(self, limits: JointLimits, joint_names: Sequence[str] | None = None) -> None:
        """Raises DrakeBrakeError if a point is outside the position limits or a segment is faster
        than the velocity limits allow."""
        if limits.position_lower.shape != (self.n,):
            raise DrakeBrakeError(
                f"motion: the robot has {limits.position_lower.shape[0]} joints, the motion "
                f"{self.n}"
            )
        names = list(joint_names) if joint_names else [f"joint {j}" for j in range(self.n)]
        lo, hi = limits.position_lower, limits.position_upper
        for i, p in enumerate(self.points):
            where = "motion.initial" if i == 0 else f"motion.waypoints[{i - 1}]"
            bad = np.flatnonzero((p < lo) | (p > hi))
            if bad.size:
                j = bad[0]
                raise DrakeBrakeError(
                    f"{where}: {names[j]} = {p[j]:.6g} rad is outside the joint limits "
                    f"[{lo[j]:.6g}, {hi[j]:.6g}] rad"
                )
        for i, T in enumerate(self.durations):
            peak = PEAK_VELOCITY_FACTOR * np.abs(self.points[i + 1] - self.points[i]) / T
            bad = np.flatnonzero(peak > limits.velocity)
            if bad.size:
                j = bad[0]
                shortest = PEAK_VELOCITY_FACTOR * abs(self.points[i + 1, j] - self.points[i, j])
                raise DrakeBrakeError(
                    f"motion.durations[{i}] = {T:.6g} s is too short: {names[j]} would peak at "
                    f"{peak[j]:.4g} rad/s, over its velocity limit {limits.velocity[j]:.4g} rad/s; "
                    f"allowed: ≥ {shortest / limits.velocity[j]:.4g} s"
                )

    def peak_velocity(self) -> np.ndarray:
        """Largest |q̇_d| per joint over the motion, rad/s."""
        dq = np.abs(np.diff(self.points, axis=0))
        return PEAK_VELOCITY_FACTOR * np.max(dq / self.durations[:, None], axis=0)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, q̇_d, q̈_d) at time t, s."""
        if t >= self.times[-1]:
            return self.points[-1].copy(), np.zeros(self.n), np.zeros(self.n)
        if t <= 0.0:
            return self.points[0].copy(), np.zeros(self.n), np.zeros(self.n)
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        T = self.durations[i]
        a, dq = self.points[i], self.points[i + 1] - self.points[i]
        s = (t - self.times[i]) / T
        s2, s3 = s * s, s * s * s
        pos = 10 * s3 - 15 * s3 * s + 6 * s3 * s2
        vel = (30 * s2 - 60 * s3 + 30 * s2 * s2) / T
        acc = (60 * s - 180 * s2 + 120 * s3) / (T * T)
        return a + dq * pos, dq * vel, dq * acc


class NominalController(LeafSystem):
    """Computed-torque tracking of a JointMotion, sampled and held at the control rate:
    τ = M(q)(q̈_d + K_p e + K_d ė) + C q̇ + g, clipped to ±effort_scale·τ_max, with e = q_d − q.

    .. pydrake_system::

        name: NominalController
        input_ports:
        - state
        output_ports:
        - actuation

    ``state`` is the plant's [q; v]; ``actuation`` the joint torques. The torque is discrete state,
    updated at initialization and every control period (zero-order hold). The gains place every
    joint's error dynamics at natural frequency ``frequency`` (rad/s) with ``damping_ratio``.
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        initial: Sequence[float],
        waypoints: Sequence[Sequence[float]],
        durations: Sequence[float],
        control_period: float = 0.001,
        frequency: float = 30.0,
        damping_ratio: float = 1.0,
        effort_scale: float = 1.0,
    ):
        super().__init__()
        if not (np.isfinite(control_period) and 0.0 < control_period <= 0.1):
            raise DrakeBrakeError(f"control_period must be in (0, 0.1] s, got {control_period}")
        # The ZOH-sampled loop stays well damped while ω·dt is small; 0.5 leaves margin.
        if not (np.isfinite(frequency) and 0.0 < frequency * control_period <= 0.5):
            raise DrakeBrakeError(
                f"motion.frequency must be in (0, {0.5 / control_period:.4g}] rad/s "
                f"(≤ 0.5 / control_period), got {frequency}"
            )
        if not (np.isfinite(damping_ratio) and damping_ratio > 0.0):
            raise DrakeBrakeError(f"motion.damping_ratio must be > 0, got {damping_ratio}")
        if not (np.isfinite(effort_scale) and 0.0 < effort_scale <= 1.0):
            raise DrakeBrakeError(f"motion.effort_scale must be in (0, 1], got {effort_scale}")
        self._n = plant.num_positions()
        limits = JointLimits.from_plant(plant)
        names = joint_names(plant)
        self.motion = JointMotion(
            initial=initial,
            waypoints=waypoints,
            durations=durations,
            limits=limits,
            joint_names=names,
        )
        if self.motion.n != self._n:
            raise DrakeBrakeError(
                f"motion: needs {self._n} joint angles per point, got {self.motion.n}"
            )
        self.kp = frequency**2
        self.kd = 2.0 * damping_ratio * frequency
        self.tau_limit = effort_scale * limits.effort
        self._dynamics = Dynamics(plant)
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        torque = self.DeclareDiscreteState(self._n)
        self.DeclareStateOutputPort("actuation", torque)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=control_period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)

    def torque(self, t: float, x: np.ndarray) -> np.ndarray:
        """The computed torque at time t for the state x = [q; v]."""
        q, v = x[: self._n], x[self._n :]
        q_d, v_d, a_d = self.motion(t)
        M, Cv, g = self._dynamics.terms(q, v)
        tau = M @ (a_d + self.kp * (q_d - q) + self.kd * (v_d - v)) + Cv + g
        return np.clip(tau, -self.tau_limit, self.tau_limit)

    def _update(self, context, discrete_state) -> EventStatus:
        tau = self.torque(context.get_time(), self._state.Eval(context))
        discrete_state.get_mutable_vector(0).SetFromVector(tau)
        return EventStatus.Succeeded()
