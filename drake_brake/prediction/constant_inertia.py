"""Constant-inertia braking prediction (thesis §4.3.2–4.3.3, Algorithms 4 and 5).

M, C q̇ and g are evaluated once at the braking state and frozen; the arm is then the linear system
M q̈ = ũ (4.5), solved in closed form:

- bang-bang laws (simultaneous, hypercube): ũ is constant, so in the modal coordinates of M each
  coordinate decelerates uniformly, q_Q,i = q_Q0,i + q̇_Q0,i t + ½ τ̃_Q,i/m_Q,i t² (4.14), until its
  own zero crossing t_i = −m_Q,i q̇_Q0,i / τ̃_Q,i. Simultaneous braking gives t_i = 1/r for all i.
- joint damping: ũ = −K_d q̇. With K_d = diag(damping) the modal coordinates of M alone stay coupled
  (Qᵀ K_d Q is not diagonal), so the system is diagonalised as a whole: with D = diag(m_Q) and
  S = D^-½ Qᵀ K_d Q D^-½ = U Λ Uᵀ, the coordinates z = Uᵀ D^½ Qᵀ q̇ obey ż = −Λ z, i.e.
  q̇(t) = expm(−M⁻¹K_d t) q̇0 evaluated by its eigen-decomposition (exact, no series). For K_d = k·I
  this is Algorithm 4. Two things the controller does are modelled on top:
  * saturation: where −K_d q̇ leaves the torque box (the LWR's shoulder at full speed) the closed
    form does not hold; that phase is stepped at the control period with the law's torque held, as
    the controller holds it (exact motion within each period), until every joint's damping torque
    is inside the box. Limitation: it is then assumed to stay inside the (frozen) box.
  * Algorithm 3 (smoothing oscillation_check, the default): modal coordinates the damping would
    overshoot within one period are brought to rest and held there; the closed form restarts
    without them at each such event (DampingMotion).

Rest is declared, as the braking simulation does, when every |q̇_i| ≤ v_stop (joint space).
"""

from __future__ import annotations

import numpy as np

from drake_brake.braking import BrakingLaw
from drake_brake.braking.joint_damping import saturates
from drake_brake.braking.smoothing import arrives_within
from drake_brake.dynamics import Dynamics, decouple
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.robot import Robot

DEFAULT_SAMPLES = 10  # rows of a constant-inertia prediction (each one FK)
DEFAULT_STOP_VELOCITY = 0.01  # rad/s, the braking simulation's rest_velocity
DEFAULT_MAX_TIME = 2.0  # s: a prediction that has not stopped by then reports stop_time = inf


class StateCheck:
    """robot.check_state(q, v, check_velocity=False) with a fast path for the valid case (the
    hot path); any problem is reported by robot.check_state's own message."""

    def __init__(self, robot: Robot):
        self._robot = robot
        self._shape = (robot.n,)
        self._lo = robot.limits.position_lower - 1e-9
        self._hi = robot.limits.position_upper + 1e-9

    def __call__(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if (
            q.shape == self._shape
            and v.shape == self._shape
            and np.isfinite(v).all()
            and (q >= self._lo).all()  # False for NaN
            and (q <= self._hi).all()
        ):
            return q, v
        return self._robot.check_state(q, v, check_velocity=False)


def check_predictor_options(samples: int, v_stop: float, max_time: float) -> None:
    if not (isinstance(samples, int | np.integer) and samples >= 2):
        raise DrakeBrakeError(f"prediction samples must be an integer ≥ 2, got {samples}")
    if not (np.isfinite(v_stop) and v_stop > 0):
        raise DrakeBrakeError(f"prediction v_stop must be > 0 rad/s, got {v_stop}")
    if not (np.isfinite(max_time) and max_time > 0):
        raise DrakeBrakeError(f"prediction max_time must be > 0 s, got {max_time}")


def modal_stop_times(v_Q: np.ndarray, a_Q: np.ndarray) -> np.ndarray:
    """Per modal coordinate, the time its uniform deceleration brings it to rest: 0 if already at
    rest, inf if its acceleration does not oppose its velocity (it never stops)."""
    t = np.full(len(v_Q), np.inf)
    braking = v_Q * a_Q < 0.0
    t[braking] = -v_Q[braking] / a_Q[braking]
    t[v_Q == 0.0] = 0.0
    return t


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
        """Follows the motion from q̇0 until every |q̇_i| ≤ v_stop (stop_time) or t_end."""
        n = len(v0)
        m_Q, Q = self.m_Q, self.Q
        free = np.ones(n, dtype=bool)
        t, dq, v_Q = 0.0, np.zeros(n), Q.T @ v0
        self.segments = []
        for _ in range(n + 1):
            if self.lock:
                free = free & ~self._locks(v_Q[None, :], free)[0]
            v_Q = np.where(free, v_Q, 0.0)
            sF = 1.0 / np.sqrt(m_Q[free])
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
            QF = Q[:, free]
            phi = (QF * sF) @ U  # q̇ = Φ z
            z0 = U.T @ (v_Q[free] / sF)
            self.segments.append((t, dq, phi, lam, z0))
            if np.max(np.abs(Q @ v_Q)) <= v_stop:
                self.stop_time = self.t_final = t
                return self
            # Horizon: every |q̇_i| ≤ Σ_k |Φ_ik z0_k| e^{−λ_min τ} has reached v_stop by then.
            bound = float(np.max(np.abs(phi) @ np.abs(z0)))
            horizon = t_end - t
            if lam.size and lam[0] > 0.0:
                horizon = min(horizon, np.log(max(bound / v_stop, 1.0)) / lam[0])
            tau = np.linspace(0.0, horizon, grid)
            zt = np.exp(-tau[:, None] * lam[None, :]) * z0  # (K, |F|)
            speed = np.max(np.abs(zt @ phi.T), axis=1)
            stop_k = np.flatnonzero(speed <= v_stop)
            stop_k = int(stop_k[0]) if stop_k.size else grid
            lock_k = grid
            if self.lock and free.any():
                vQt = np.zeros((grid, n))
                vQt[:, free] = (zt @ U.T) * sF
                locks = self._locks(vQt, free)
                hits = np.flatnonzero(locks.any(axis=1))
                lock_k = int(hits[0]) if hits.size else grid
            if stop_k < grid and stop_k <= lock_k:
                if stop_k == 0:
                    t_stop = t
                else:
                    s0, s1 = speed[stop_k - 1], speed[stop_k]
                    frac = (s0 - v_stop) / max(s0 - s1, 1e-300)
                    t_stop = t + tau[stop_k - 1] + frac * (tau[stop_k] - tau[stop_k - 1])
                self.stop_time = self.t_final = float(t_stop)
                return self
            if lock_k < grid:
                t_lock = tau[max(lock_k, 1)]
                dq_seg, v_seg = self._segment_at(self.segments[-1], np.array([t + t_lock]))
                t, dq, v_Q = t + t_lock, dq_seg[0], Q.T @ v_seg[0]
                continue
            if horizon >= t_end - t - 1e-12:  # reached t_end still moving
                self.stop_time, self.t_final = np.inf, t_end
                return self
            # The bound said rest by the horizon, but the grid missed it: finish on a finer look.
            self.stop_time = self.t_final = t + horizon
            return self
        self.stop_time, self.t_final = np.inf, t
        return self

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
    damping = np.asarray(law.params.damping, dtype=float)
    ts, dqs, vs = [0.0], [np.zeros(n)], [v0]
    if not saturates(v0, damping, u_min, u_max):
        return np.array(ts), np.array(dqs), np.array(vs)
    h = law.params.control_period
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


class ConstantInertiaPredictor(Predictor):
    """Algorithms 4 (joint damping) and 5 (simultaneous), and the hypercube law's per-mode uniform
    deceleration, with M, C q̇ and g frozen at the braking state."""

    name = "constant_inertia"

    def __init__(
        self,
        *,
        robot: Robot,
        law: BrakingLaw,
        samples: int = DEFAULT_SAMPLES,
        v_stop: float = DEFAULT_STOP_VELOCITY,
        max_time: float = DEFAULT_MAX_TIME,
    ):
        super().__init__(robot=robot, law=law)
        check_predictor_options(samples, v_stop, max_time)
        self.samples = int(samples)
        self.v_stop = float(v_stop)
        self.max_time = float(max_time)
        self._dynamics = Dynamics(robot.plant)
        self._check = StateCheck(robot)
        self._unit = np.linspace(0.0, 1.0, self.samples)
        self._damping = np.asarray(law.params.damping, dtype=float)
        self._is_damping = law.params.controller == "joint_damping"
        self._period = law.params.control_period
        self._lock = law.params.smoothing == "oscillation_check"

    def predict(self, q, v) -> Prediction:
        q, v = self._check(q, v)
        if np.max(np.abs(v)) <= self.v_stop:  # at rest already: one row, as the others
            return Prediction(
                t=np.zeros(1),
                q=q[None, :],
                v=v[None, :],
                stop_time=0.0,
                ee=self.robot.ee_positions(q[None, :]),
            )
        M, Cv, g = self._dynamics.terms(q, v)
        u_min, u_max = self.law.box(Cv, g)
        if self._is_damping:
            t, dq, V, stop = self._damping_path(M, u_min, u_max, v)
        else:
            t, dq, V, stop = self._bang_bang_path(M, u_min, u_max, v)
        dq[0], V[0] = 0.0, v  # row 0 is the state itself, not its modal round trip
        Qs = q + dq
        return Prediction(t=t, q=Qs, v=V, stop_time=stop, ee=self.robot.ee_positions(Qs))

    def _bang_bang_path(self, M, u_min, u_max, v):
        m_Q, Q = decouple(M)
        u = self.law.compensated(M, v, u_min, u_max, decomposition=(m_Q, Q))
        v_Q = Q.T @ v
        a_Q = (Q.T @ u) / m_Q
        t_stop = modal_stop_times(v_Q, a_Q)
        stop = float(np.max(t_stop))
        end = stop if stop <= self.max_time else self.max_time
        t = end * self._unit
        dq, V = uniform_modal_motion(Q, v_Q, a_Q, t_stop, t)
        return t, dq, V, (stop if stop <= self.max_time else np.inf)

    def _damping_path(self, M, u_min, u_max, v):
        t_sat, dq_sat, v_sat = damping_saturated_phase(self.law, M, u_min, u_max, v, self.max_time)
        t0, dq0, v0 = t_sat[-1], dq_sat[-1], v_sat[-1]
        motion = DampingMotion(M, self._damping, self._period, self._lock)
        motion.solve(v0, self.max_time - t0, self.v_stop)
        tail = motion.t_final * self._unit if motion.t_final > 0 else np.zeros(1)
        dq_tail, v_tail = motion.at(tail)
        # Keep at most `samples` rows of the saturated phase (its end included).
        keep = np.unique(np.linspace(0, len(t_sat) - 1, min(len(t_sat), self.samples)).astype(int))
        keep = keep[:-1]
        t = np.concatenate([t_sat[keep], t0 + tail])
        dq = np.concatenate([dq_sat[keep], dq0 + dq_tail])
        V = np.concatenate([v_sat[keep], v_tail])
        return t, dq, V, float(t0 + motion.stop_time)
