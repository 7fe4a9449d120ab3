"""Closed forms of the frozen-inertia braking motion M q̈ = ũ (thesis §4.3), shared by the
constant- and varying-inertia predictors.

- uniform modal deceleration (Propagation.MODAL_BANG_BANG: ũ constant): in M's modal coordinates
  each coordinate decelerates uniformly until its own zero crossing (modal_stop_times,
  uniform_modal_motion, uniform_modal_step);
- joint damping (Propagation.DAMPING: ũ = −K_d q̇): DampingMotion, after damping_saturated_phase
  has stepped the part where −K_d q̇ leaves the torque box.
"""

from __future__ import annotations

import math

import numpy as np

from drake_brake.braking import BrakingLaw
from drake_brake.braking.joint_damping import saturates
from drake_brake.braking.smoothing import arrives_within
from drake_brake.dynamics import decouple
from drake_brake.errors import DrakeBrakeError


def modal_stop_times(v_Q: np.ndarray, a_Q: np.ndarray) -> np.ndarray:
    """Per modal coordinate, the time its uniform deceleration brings it to rest: 0 if already at
    rest, inf if its acceleration does not oppose its velocity (it never stops)."""
    # Scalar Python: for n = 7 cheaper than numpy's masked operations.
    t = []
    for v, a in zip(v_Q.tolist(), a_Q.tolist(), strict=True):
        t.append(0.0 if v == 0.0 else (-v / a if v * a < 0.0 else math.inf))
    return np.array(t)


def uniform_modal_motion(
    Q: np.ndarray, v_Q: np.ndarray, a_Q: np.ndarray, t_stop: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(Δq, q̇) at times t (K,) of modal coordinates decelerating uniformly until their own stop
    time, then at rest; joint-space rows (K, n)."""
    tau = np.minimum(t[:, None], t_stop[None, :])  # (K, n) time each mode has been moving
    dq_Q = v_Q * tau + 0.5 * a_Q * tau * tau
    v_Qt = (v_Q + a_Q * tau) * (t[:, None] < t_stop[None, :])
    return dq_Q @ Q.T, v_Qt @ Q.T


def uniform_modal_step(
    Q: np.ndarray, v_Q: np.ndarray, a_Q: np.ndarray, t_stop: np.ndarray, t: float
) -> tuple[np.ndarray, np.ndarray]:
    """uniform_modal_motion at one time t: (Δq, q̇), each (n,)."""
    tau = np.minimum(t_stop, t)
    dq = Q @ (tau * (v_Q + 0.5 * a_Q * tau))
    v = Q @ ((v_Q + a_Q * tau) * (t_stop > t))
    return dq, v


class DampingMotion:
    """The closed-form solution of M q̈ = −K_d q̇ for a fixed M, piecewise where modes lock.

    Free modal coordinates (of M) obey D v̇_F = −(Qᵀ K_d Q)_FF v_F: with S = D^-½ (Qᵀ K_d Q)_FF D^-½
    = U Λ Uᵀ, z = Uᵀ D^½ v_F decays as e^{−Λt} (q̇(t) = expm(−M⁻¹K_d t) q̇0 when all are free).
    With the oscillation check (Algorithm 3), a modal coordinate whose momentum the damping torque
    would cancel within one control period is brought to rest and then held there (its momentum
    stays 0, so the check keeps firing): the closed form is restarted without it from that moment.
    """

    def __init__(self, M: np.ndarray, damping: np.ndarray, period: float, lock: bool):
        self.m_Q, self.Q = decouple(M)
        self.K_Q = self.Q.T @ (damping[:, None] * self.Q)
        self.period = period
        self.lock = lock
        self.segments: list[tuple] = []
        self.stop_time = np.inf
        self.t_final = 0.0

    def _locks(self, v_Q: np.ndarray, free: np.ndarray) -> np.ndarray:
        """Rows of v_Q (K, n): which free modes the oscillation check would bring to rest."""
        u_Q = -(v_Q @ self.K_Q)  # K_Q symmetric
        return free & arrives_within(self.m_Q * v_Q, u_Q, self.period)

    def solve(self, v0: np.ndarray, t_end: float, v_stop: float, grid: int = 48) -> DampingMotion:
        """Follows the motion from q̇0 until every |q̇_i| ≤ v_stop (stop_time) or t_end: one
        closed-form segment per set of free modes, restarted where the check locks one more."""
        n = len(v0)
        Q = self.Q
        free = np.ones(n, dtype=bool)
        t, dq, v_Q = 0.0, np.zeros(n), Q.T @ v0
        self.segments = []
        for _ in range(n + 1):
            if self.lock:
                free = free & ~self._locks(v_Q[None, :], free)[0]
            v_Q = np.where(free, v_Q, 0.0)
            segment, U, sF = self._segment(t, dq, v_Q, free)
            self.segments.append(segment)
            if np.max(np.abs(Q @ v_Q)) <= v_stop:
                return self._end(t, t)
            horizon = self._horizon(segment, t_end - t, v_stop)
            tau, speed, stop_k, lock_k = self._events(segment, U, sF, free, horizon, v_stop, grid)
            if stop_k < grid and stop_k <= lock_k:
                t_stop = self._crossing(t, tau, speed, stop_k, v_stop)
                return self._end(float(t_stop), float(t_stop))
            if lock_k < grid:
                t_lock = tau[max(lock_k, 1)]
                dq_seg, v_seg = self._segment_at(segment, np.array([t + t_lock]))
                t, dq, v_Q = t + t_lock, dq_seg[0], Q.T @ v_seg[0]
                continue
            if horizon >= t_end - t - 1e-12:  # reached t_end still moving
                return self._end(np.inf, t_end)
            # The bound said rest by the horizon, but the grid missed it: finish on a finer look.
            return self._end(t + horizon, t + horizon)
        return self._end(np.inf, t)

    def _end(self, stop_time, t_final) -> DampingMotion:
        self.stop_time, self.t_final = stop_time, t_final
        return self

    def _segment(self, t: float, dq: np.ndarray, v_Q: np.ndarray, free: np.ndarray):
        """The closed form from time t, (Δq, modal q̇ v_Q), with the modes `free` moving:
        ((t, Δq, Φ, Λ, z0), U, D_F^-½) with q̇ = Φ e^{−Λτ} z0."""
        sF = 1.0 / np.sqrt(self.m_Q[free])
        lam, U = np.linalg.eigh(sF[:, None] * self.K_Q[np.ix_(free, free)] * sF[None, :])
        lam = np.maximum(lam, 0.0)  # K_d ≥ 0: rounding only
        if not self.lock and lam.size and lam[-1] * self.period >= 2.0:
            # Held for a control period, −K_d q̇ overshoots and grows in this mode: the closed
            # form's smooth decay would be a wrong, finite answer. Fail, so the trigger brakes.
            raise DrakeBrakeError(
                f"prediction: joint damping held for {self.period:g} s diverges here "
                f"(dt·λ_max(M⁻¹K_d) = {lam[-1] * self.period:.3g} ≥ 2); "
                "use braking.smoothing: oscillation_check or lower braking.damping"
            )
        QF = self.Q[:, free]
        phi = (QF * sF) @ U  # q̇ = Φ z
        z0 = U.T @ (v_Q[free] / sF)
        return (t, dq, phi, lam, z0), U, sF

    @staticmethod
    def _horizon(segment, time_left: float, v_stop: float) -> float:
        """How far to look: every |q̇_i| ≤ Σ_k |Φ_ik z0_k| e^{−λ_min τ} has reached v_stop by
        then (capped at time_left)."""
        _, _, phi, lam, z0 = segment
        bound = float(np.max(np.abs(phi) @ np.abs(z0)))
        horizon = time_left
        if lam.size and lam[0] > 0.0:
            horizon = min(horizon, np.log(max(bound / v_stop, 1.0)) / lam[0])
        return horizon

    def _events(self, segment, U, sF, free, horizon: float, v_stop: float, grid: int):
        """The segment on `grid` times over [0, horizon] after its start: (τ, max_i |q̇_i|, first
        grid index at rest, first one where the check locks a mode), `grid` for never."""
        _, _, phi, lam, z0 = segment
        tau = np.linspace(0.0, horizon, grid)
        zt = np.exp(-tau[:, None] * lam[None, :]) * z0  # (K, |F|)
        speed = np.max(np.abs(zt @ phi.T), axis=1)
        stop_k = np.flatnonzero(speed <= v_stop)
        stop_k = int(stop_k[0]) if stop_k.size else grid
        lock_k = grid
        if self.lock and free.any():
            vQt = np.zeros((grid, len(free)))
            vQt[:, free] = (zt @ U.T) * sF
            locks = self._locks(vQt, free)
            hits = np.flatnonzero(locks.any(axis=1))
            lock_k = int(hits[0]) if hits.size else grid
        return tau, speed, stop_k, lock_k

    @staticmethod
    def _crossing(t: float, tau, speed, stop_k: int, v_stop: float):
        """When max_i |q̇_i| reaches v_stop: linear between the grid points around stop_k."""
        if stop_k == 0:
            return t
        s0, s1 = speed[stop_k - 1], speed[stop_k]
        frac = (s0 - v_stop) / max(s0 - s1, 1e-300)
        return t + tau[stop_k - 1] + frac * (tau[stop_k] - tau[stop_k - 1])

    @staticmethod
    def _segment_at(segment, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t0, dq0, phi, lam, z0 = segment
        lt = (t - t0)[:, None] * lam[None, :]
        decay = np.exp(-lt)
        with np.errstate(divide="ignore", invalid="ignore"):
            # ∫0^τ e^{−λs} ds = (1 − e^{−λτ})/λ, → τ as λτ → 0.
            integral = np.where(lt > 1e-12, -np.expm1(-lt) / lam, (t - t0)[:, None])
        return dq0 + (integral * z0) @ phi.T, (decay * z0) @ phi.T

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Δq, q̇) at times t (K,) within [0, t_final], rows (K, n)."""
        starts = np.array([seg[0] for seg in self.segments])
        which = np.searchsorted(starts, t, side="right") - 1
        dq = np.empty((len(t), self.Q.shape[0]))
        v = np.empty_like(dq)
        for k in np.unique(which):
            rows = which == k
            dq[rows], v[rows] = self._segment_at(self.segments[k], t[rows])
        return dq, v


def damping_saturated_phase(
    law: BrakingLaw,
    M: np.ndarray,
    u_min: np.ndarray,
    u_max: np.ndarray,
    v0: np.ndarray,
    t_limit: float,
    decomposition: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps the frozen-M, frozen-box damping system while −K_d q̇ leaves the box (≤ t_limit).

    As the controller does, the law's torque (its smoothing included) is evaluated and held for
    each control period; within a period the motion under that constant torque is exact. Returns
    (t, Δq, q̇) at the period ends, the first row at t = 0; the last row is the first state whose
    damping torque −K_d q̇ is inside the box (or the one at t_limit).
    """
    n = len(v0)
    damping = law.damping
    ts, dqs, vs = [0.0], [np.zeros(n)], [v0]
    if not saturates(v0, damping, u_min, u_max):
        return np.array(ts), np.array(dqs), np.array(vs)
    h = law.control_period
    decomposition = decomposition if decomposition is not None else decouple(M)
    m_Q, Q = decomposition
    dq, v, t = np.zeros(n), v0, 0.0
    while t < t_limit - 1e-12:
        a = Q @ ((Q.T @ law.compensated(M, v, u_min, u_max, decomposition)) / m_Q)
        dq = dq + h * v + (0.5 * h * h) * a
        v = v + h * a
        t += h
        ts.append(t)
        dqs.append(dq)
        vs.append(v)
        if not saturates(v, damping, u_min, u_max):
            break
    return np.array(ts), np.array(dqs), np.array(vs)
