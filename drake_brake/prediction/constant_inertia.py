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

from drake_brake.braking import BrakingLaw, Propagation
from drake_brake.dynamics import Dynamics, decouple
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    DEFAULT_MAX_TIME,
    DEFAULT_SAMPLES,
    DEFAULT_STOP_VELOCITY,
    Prediction,
    Predictor,
    StateCheck,
    check_predictor_options,
)
from drake_brake.prediction.closed_forms import (
    DampingMotion,
    damping_saturated_phase,
    modal_stop_times,
    uniform_modal_motion,
)
from drake_brake.robot import Robot


class ConstantInertiaPredictor(Predictor):
    """Algorithms 4 (joint damping) and 5 (simultaneous), and the hypercube law's per-mode uniform
    deceleration, with M, C q̇ and g frozen at the braking state."""

    name = "constant_inertia"
    supports = frozenset({Propagation.DAMPING, Propagation.MODAL_BANG_BANG})
    compiles = True

    def __init__(
        self,
        *,
        robot: Robot,
        law: BrakingLaw,
        samples: int = DEFAULT_SAMPLES,
        v_stop: float = DEFAULT_STOP_VELOCITY,
        max_time: float = DEFAULT_MAX_TIME,
        compiled: bool = False,
    ):
        super().__init__(robot=robot, law=law)
        check_predictor_options(samples, v_stop, max_time)
        self.samples = int(samples)
        self.v_stop = float(v_stop)
        self.max_time = float(max_time)
        # compiled: the terms by kernel/chain.py and joint damping's path by kernel/damping.py
        # (the same result to rounding); the bang-bang closed form is one evaluation in Python.
        self.compiled = bool(compiled)
        self._dynamics, self.kernel_note = Dynamics(robot.plant), "python"
        if self.compiled:  # (imported here: a Python-only run does not import numba)
            from drake_brake.kernel.chain import compiled_terms

            self._dynamics, self.kernel_note = compiled_terms(robot.plant)
        self._check = StateCheck(robot)
        self._unit = np.linspace(0.0, 1.0, self.samples)
        self._is_damping = law.propagation is Propagation.DAMPING
        self._damping = law.damping if self._is_damping else None
        self._period = law.control_period
        self._lock = law.params.smoothing == "oscillation_check"
        if self.compiled and self._is_damping:
            self._warm_up()

    def _warm_up(self) -> None:
        """The damping kernel compiled (or loaded from numba's cache) now, not at the first
        tick that brakes (which it would make late); any state will do, so whatever it
        raises there says nothing of the law (a too-stiff one raises at predict's own state)."""
        from drake_brake.kernel.varying_inertia import warm_up_state

        try:
            self.predict(*warm_up_state(self.robot))
        except DrakeBrakeError:
            pass

    def predict(self, q, v) -> Prediction:
        q, v = self._check(q, v)
        if np.max(np.abs(v)) <= self.v_stop:  # at rest already: one row, as the others
            return Prediction(
                t=np.zeros(1),
                q=q[None, :],
                v=v[None, :],
                stop_time=0.0,
                ee=self.end_effector_path(q[None, :]),
            )
        M, Cv, g = self._dynamics.terms(q, v)
        u_min, u_max = self.law.box(Cv, g)
        if self._is_damping:
            t, dq, V, stop = self._damping_path(M, u_min, u_max, v)
        else:
            t, dq, V, stop = self._bang_bang_path(M, u_min, u_max, v)
        dq[0], V[0] = 0.0, v  # row 0 is the state itself, not its modal round trip
        Qs = q + dq
        return Prediction(t=t, q=Qs, v=V, stop_time=stop, ee=self.end_effector_path(Qs))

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
        if self.compiled:
            return self._compiled_damping_path(M, u_min, u_max, v)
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

    def _compiled_damping_path(self, M, u_min, u_max, v):
        """_damping_path by kernel.damping.damping_path (imported here: a Python-only run does
        not import numba)."""
        from drake_brake.kernel.damping import OK, damping_path, smoothing_code

        law = self.law
        t, dq, V, stop, status = damping_path(
            M,
            u_min,
            u_max,
            v,
            self.max_time,
            self._damping,
            self._period,
            self.v_stop,
            smoothing_code(law),
            law.params.small_region_velocity,
            self.samples,
        )
        if status != OK:  # the diverging hold: the reference raises its error
            DampingMotion(M, self._damping, self._period, self._lock).solve(
                v, self.max_time, self.v_stop
            )
            raise DrakeBrakeError("prediction: joint damping kernel and reference disagree")
        return t, dq, V, float(stop)
