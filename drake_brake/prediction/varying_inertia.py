"""Varying-inertia braking prediction (thesis §4.3.4): the constant-inertia solution, re-linearised
as the prediction goes.

M, C q̇, g, the torque box and the braking torque (the same BrakingLaw the controller runs) are
evaluated at predicted states every Δ = `step` seconds of predicted time; over each step the
motion is the constant-inertia closed form from the step's start state (constant_inertia.py). Two
schemes place the evaluations:

- "start" (the thesis): one evaluation at each step's start, steps of Δ. First order in Δ.
- "midpoint" (the default for simultaneous braking and joint damping): steps of 2Δ, evaluated
  at their start and again at their predicted middle; the step is then taken from its start
  with the middle's torque and inertia (the midpoint rule).
  The evaluation rate is the same 1/Δ, the cost nearly the same, and the error second order in Δ
  (benchmarks/prediction.py runs both schemes; docs/comparing.md).

For the bang-bang laws each modal coordinate stops at its own zero crossing inside a step instead
of overshooting rest (modes already at rest at the middle keep the start's deceleration); for joint
damping the step ends where every |q̇_i| reaches v_stop. Works for every law whose propagation
is DAMPING or MODAL_BANG_BANG.

With a `world` (another arm than the model: an end of a payload range) the law's torque comes
from the model and the motion from the world arm; for joint damping each step is then
world_damping.py's period-by-period closed form (unsmoothed laws only).
"""

from __future__ import annotations

import numpy as np

from drake_brake.braking import BrakingLaw, Propagation
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics, decouple, largest_generalized_eigenvalue, solve
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    DEFAULT_MAX_TIME,
    DEFAULT_STEP,
    DEFAULT_STOP_VELOCITY,
    Prediction,
    Predictor,
    StateCheck,
    check_predictor_options,
    compiled_or_python,
)
from drake_brake.prediction.closed_forms import (
    DampingMotion,
    damping_saturated_phase,
    modal_stop_times,
    uniform_modal_motion,
    uniform_modal_step,
)
from drake_brake.prediction.world_damping import WorldDamping, freeze
from drake_brake.robot import Robot

# Where each step's torque and inertia are evaluated: at its start (the thesis, first order in Δ)
# or, for the bang-bang laws, also at its predicted middle (second order, two evaluations a step).
SCHEMES = ("start", "midpoint")
MIN_SAMPLES_PER_STEP = 4
# With a world: the largest ratio ρ = λ_max(M_w⁻¹ M) of the model's inertia to the world arm's
# for which a step of Δ holds the world's acceleration. Beyond it the law's torque (right for
# the model) over-drives some direction of the lighter arm, which the controller corrects every
# control period: the step is then taken in control periods. 2: where a dead-beat step of the
# model starts to overshoot on the world (BrakingLaw).
MAX_INERTIA_RATIO = 2.0
# Relative: a mode the oscillation check brings to rest within the period has |a|·period = |q̇|
# to rounding; without a tolerance rounding decided whether it counted as settling (the same
# state gave predictions 0.7 mrad/s apart with Drake's terms and with kernel/chain.py's).
SETTLING_TOLERANCE = 1e-9


def check_step(step) -> float:
    """The update interval Δ as a float; DrakeBrakeError unless it is a finite number > 0 s."""
    try:
        step = float(step)
    except (TypeError, ValueError):
        raise DrakeBrakeError(f"predictor step must be a number > 0 s, got {step!r}") from None
    if not (np.isfinite(step) and step > 0.0):
        raise DrakeBrakeError(f"predictor step must be > 0 s (finite), got {step}")
    return step


def default_scheme(law: BrakingLaw) -> str:
    """The law's BrakingLaw.varying_inertia_scheme: midpoint for simultaneous braking (the
    smaller error: benchmarks/prediction.py) and joint damping (on the safe side where start is
    not: docs/guarantee.md), start for the hypercube law (its modes stop one by one inside the
    longer midpoint steps; midpoint no better)."""
    return law.varying_inertia_scheme


class VaryingInertiaPredictor(Predictor):
    """§4.3.4: M, C q̇, g and the braking torque updated every `step` seconds of predicted time."""

    name = "varying_inertia"
    supports = frozenset({Propagation.DAMPING, Propagation.MODAL_BANG_BANG})
    takes_step = True
    compiles = True

    def __init__(
        self,
        *,
        robot: Robot,
        law: BrakingLaw,
        step: float = DEFAULT_STEP,
        v_stop: float = DEFAULT_STOP_VELOCITY,
        max_time: float = DEFAULT_MAX_TIME,
        scheme: str | None = None,
        world: Dynamics | None = None,
        latch: HoldLatch | None = None,
        compiled: bool = False,
    ):
        super().__init__(robot=robot, law=law)
        check_predictor_options(2, v_stop, max_time)
        if scheme is None:
            scheme = default_scheme(law)
        if scheme not in SCHEMES:
            raise DrakeBrakeError(
                f"varying_inertia scheme: unknown '{scheme}'; allowed: {', '.join(SCHEMES)}"
            )
        self.scheme = scheme
        check_step(step)
        self.step = float(step)
        self._window = self.step if scheme == "start" else 2.0 * self.step
        self.v_stop = float(v_stop)
        self.max_time = float(max_time)
        self._dynamics = Dynamics(robot.plant)
        self._check = StateCheck(robot)
        self._is_damping = law.propagation is Propagation.DAMPING
        self._damping = law.damping if self._is_damping else None
        self._period = law.control_period
        self._lock = law.params.smoothing == "oscillation_check"
        # The arm the motion happens on, when it is not the model the law computes with (an end
        # of a declared payload range): the law's torque from the model, the arm's response from
        # the world (for joint damping: world_damping.py).
        if world is not None and world.n != robot.n:
            raise DrakeBrakeError(f"varying_inertia: world has {world.n} joints, robot {robot.n}")
        self.world = world
        # With a world and the controller's hold: the path also ends where the controller would
        # latch its hold (braking/latch.py); the world arm itself creeps on.
        self.latch = latch if world is not None else None
        self._done = False
        self._world_damping = None
        if world is not None and self._is_damping:  # refuses a smoothed law
            self._world_damping = WorldDamping(law=law, latch=self.latch, v_stop=self.v_stop)
        # compiled: the whole loop by kernel/varying_inertia.py where it covers the law and the
        # model; else, for joint damping, at least each step's motion by kernel/damping.py.
        self.compiled = bool(compiled)
        self._kernel, self.kernel_note = None, "python"
        if self.compiled:
            self._kernel, self.kernel_note = self._compiled_loop()

    def _compiled_loop(self):
        """(the compiled loop, "compiled"), or (None, "python: why not") where the kernels do
        not cover the law or the model (kernel/bang_bang.py covers; kernel/chain.py's checks)."""
        from drake_brake.kernel import bang_bang, varying_inertia

        why = bang_bang.covers(self.law)
        if self._world_damping is not None:
            why = "joint damping on a world arm (world_damping.py) runs in Python"
        return compiled_or_python(
            why,
            lambda: varying_inertia.CompiledVaryingInertia(
                robot=self.robot,
                law=self.law,
                step=self.step,
                midpoint=self.scheme == "midpoint",
                v_stop=self.v_stop,
                max_time=self.max_time,
                world=None if self.world is None else self.world.plant,
                latch=self.latch,
            ),
        )

    def predict(self, q, v) -> Prediction:
        q, v = self._check(q, v)
        if self._kernel is None:
            return self._predict(q, v)
        t, Qs, V, stop, status = self._kernel(q, v)
        if status:  # joint damping's diverging hold: the Python loop raises its error
            self._predict(q, v)
            raise DrakeBrakeError("prediction: the compiled kernel and the reference disagree")
        return Prediction(t=t, q=Qs, v=V, stop_time=stop, ee=self.end_effector_path(Qs))

    def _predict(self, q, v) -> Prediction:
        """predict's Python loop (the reference), from a checked state."""
        self._done = False
        advance = self._damping_step if self._is_damping else self._bang_bang_step
        if self._world_damping is not None:
            advance = self._world_damping_step
        ts, dqs, vs = [np.zeros(1)], [np.zeros((1, len(q)))], [v[None, :]]
        q0, t = q, 0.0
        stop = 0.0 if float(np.abs(v).max()) <= self.v_stop else np.inf
        while stop == np.inf and t < self.max_time - 1e-12:
            dt = min(self._window, self.max_time - t)
            t_rel, dq, V, at_rest = advance(q, v, dt)
            ts.append(t + t_rel)
            dqs.append((q - q0) + dq)
            vs.append(V)
            q, v, t = q + dq[-1], V[-1], t + float(t_rel[-1])
            if at_rest:
                stop = t
        Qs = q0 + np.concatenate(dqs)
        return Prediction(
            t=np.concatenate(ts),
            q=Qs,
            v=np.concatenate(vs),
            stop_time=stop,
            ee=self.end_effector_path(Qs),
        )

    def _sample_times(self, span: float) -> np.ndarray:
        """Output samples within a step of length span: every Δ/2 and at least 4, the step's end
        included. The trigger measures the samples and bounds the motion between them (by the
        lever arms × the joints' travel): denser samples keep that bound tight on a short stop,
        which a step would otherwise cover with just its start and rest pose."""
        k = max(MIN_SAMPLES_PER_STEP, int(round(2.0 * span / self.step)))
        times = (span / k) * np.arange(1.0, k + 1.0)  # np.linspace(span / k, span, k), cheaper
        times[-1] = span
        return times

    def _acceleration(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """(Q, q̈): M's modal basis at q and the braking law's joint acceleration M⁻¹ũ there;
        with a world, the world arm's q̈ = M_w⁻¹(ũ + C q̇ + g − C_w q̇ − g_w) under the torque the
        law computes from the model (still in the model's modal basis)."""
        M, Cv, g = self._dynamics.terms(q, v)
        u_min, u_max = self.law.box(Cv, g)
        m_Q, Q = decouple(M)
        u = self.law.compensated(M, v, u_min, u_max, decomposition=(m_Q, Q))
        if self.world is None:
            return Q, Q @ ((Q.T @ u) / m_Q)
        if self.latch is not None:
            self._done = self.latch(q, v, M, Cv, g, u + Cv + g)
        M_w, Cv_w, g_w = self.world.terms(q, v)
        self._ratio = largest_generalized_eigenvalue(M, M_w)
        return Q, solve(M_w, u + (Cv - Cv_w) + (g - g_w))

    def _bang_bang_step(self, q, v, dt):
        """Constant braking acceleration over the step; each mode of M stops at its own zero
        crossing. "midpoint": the acceleration is re-evaluated at the predicted middle of the
        step's motion, except for the modes already at rest by then."""
        Q, a = self._acceleration(q, v)
        if self._done:  # the controller latches its hold here
            return np.zeros(1), np.zeros((1, len(q))), v[None, :], True
        if self.world is not None and self._ratio > MAX_INERTIA_RATIO:
            return self._period_steps(q, v, dt, Q, a)
        v_Q, a_Q = Q.T @ v, Q.T @ a
        t_stop = modal_stop_times(v_Q, a_Q)
        last = float(t_stop.max())
        if self.scheme == "midpoint":
            t_mid = 0.5 * min(dt, last)
            dq, v_mid = uniform_modal_step(Q, v_Q, a_Q, t_stop, t_mid)
            Q_mid, a_mid = self._acceleration(q + dq, v_mid)
            # A mode that the law brings to rest within one control period (Algorithm 3's
            # dead-beat, −q̇/period) is at rest at the middle: its huge one-period deceleration
            # must not be held over the step; it keeps the start's. The dead-beat gives
            # |a|·period = |q̇| exactly, so the test allows for rounding (SETTLING_TOLERANCE).
            a_Qm, v_Qm = Q_mid.T @ a_mid, Q_mid.T @ v_mid
            settling = np.abs(a_Qm) * self._period >= np.abs(v_Qm) * (1.0 - SETTLING_TOLERANCE)
            a_Qm[settling] = (Q_mid.T @ a)[settling]
            a_Q = np.where(t_stop <= t_mid, a_Q, Q.T @ (Q_mid @ a_Qm))
            t_stop = modal_stop_times(v_Q, a_Q)
            last = float(t_stop.max())
        if last <= dt:  # every mode reaches rest within the step
            times = self._sample_times(last)
            dq, V = uniform_modal_motion(Q, v_Q, a_Q, t_stop, times)
            V[-1] = 0.0
            return times, dq, V, True
        times = self._sample_times(dt)
        dq, V = uniform_modal_motion(Q, v_Q, a_Q, t_stop, times)
        return times, dq, V, bool(np.abs(V[-1]).max() <= self.v_stop)

    def _period_steps(self, q, v, dt, Q, a):
        """The step in control periods, the acceleration re-evaluated at each (a world far
        lighter than the model, MAX_INERTIA_RATIO); rows every Δ/2 as _sample_times, and the
        last."""
        T, t, dq = self._period, 0.0, np.zeros_like(q)
        ts, dqs, vs = [], [], []
        every = max(1, int(round(0.5 * self.step / T)))
        at_rest = False
        while t < dt - 1e-12 and not at_rest:
            if ts:
                Q, a = self._acceleration(q + dq, v)
                if self._done:
                    break
            v_Q, a_Q = Q.T @ v, Q.T @ a
            t_stop = modal_stop_times(v_Q, a_Q)
            h = min(T, dt - t, float(np.max(t_stop)))
            at_rest = float(np.max(t_stop)) <= min(T, dt - t)
            d, v = uniform_modal_step(Q, v_Q, a_Q, t_stop, h)
            t, dq = t + h, dq + d
            if at_rest:
                v = np.zeros_like(v)
            ts.append(t)
            dqs.append(dq)
            vs.append(v)
        if not ts:  # done at the step's start
            return np.zeros(1), np.zeros((1, len(q))), v[None, :], True
        at_rest = at_rest or self._done or bool(np.max(np.abs(vs[-1])) <= self.v_stop)
        rows = list(range(every - 1, len(ts) - 1, every)) + [len(ts) - 1]
        return np.array(ts)[rows], np.array(dqs)[rows], np.array(vs)[rows], at_rest

    def _damping_step(self, q, v, dt):
        """Joint damping over the step; "midpoint" redoes it with the middle's M and box."""
        M, Cv, g = self._dynamics.terms(q, v)
        box = self.law.box(Cv, g)
        if self.scheme == "midpoint":
            t_half, dq, V, _ = self._damping_motion(M, box, v, 0.5 * dt)
            M, Cv, g = self._dynamics.terms(q + dq[-1], V[-1])
            box = self.law.box(Cv, g)
        return self._damping_motion(M, box, v, dt)

    def _damping_motion(self, M, box, v, dt):
        """Saturated part held per control period, then the closed form of M q̈ = −K_d q̇; cut
        where every |q̇_i| ≤ v_stop. Rows (t, Δq, q̇) after the step's start, and whether at rest."""
        if self.compiled:
            return self._compiled_damping_motion(M, box, v, dt)
        u_min, u_max = box
        t_sat, dq_sat, v_sat = damping_saturated_phase(self.law, M, u_min, u_max, v, dt)
        t0, dq0, v0 = float(t_sat[-1]), dq_sat[-1], v_sat[-1]
        if t0 >= dt:
            return t_sat[1:], dq_sat[1:], v_sat[1:], bool(np.max(np.abs(v0)) <= self.v_stop)
        motion = DampingMotion(M, self._damping, self._period, self._lock)
        motion.solve(v0, dt - t0, self.v_stop)
        times = self._sample_times(motion.t_final) if motion.t_final > 0 else np.zeros(1)
        dq, V = motion.at(times)
        return (
            np.concatenate([t_sat[1:], t0 + times]),
            np.concatenate([dq_sat[1:], dq0 + dq]),
            np.concatenate([v_sat[1:], V]),
            bool(np.isfinite(motion.stop_time)),
        )

    def _compiled_damping_motion(self, M, box, v, dt):
        """_damping_motion by kernel.damping.damping_motion (imported here: a Python-only run
        does not import numba)."""
        from drake_brake.kernel.damping import OK, damping_motion, smoothing_code

        law = self.law
        t, dq, V, at_rest, status = damping_motion(
            M,
            *box,
            v,
            dt,
            self._damping,
            self._period,
            self.v_stop,
            smoothing_code(law),
            law.params.small_region_velocity,
            self.step,
        )
        if status != OK:  # the diverging hold: the reference raises its error
            DampingMotion(M, self._damping, self._period, self._lock).solve(v, dt, self.v_stop)
            raise DrakeBrakeError("prediction: joint damping kernel and reference disagree")
        return t, dq, V, bool(at_rest)

    def _world_damping_step(self, q, v, dt):
        """Joint damping on the world arm (world_damping.py): the terms frozen at the step's
        start, or with "midpoint" at its predicted middle; rows every Δ/2 and the last."""
        law, world, latch = self.law, self.world, self.latch
        count = max(1, int(round(dt / self._period)))
        frozen = freeze(law, self._dynamics, world, latch, q, v)
        if self.scheme == "midpoint":
            t, dq, V, _ = self._world_damping.periods(frozen, v, max(1, count // 2))
            frozen = freeze(law, self._dynamics, world, latch, q + dq[-1], V[-1])
        t, dq, V, end = self._world_damping.periods(frozen, v, count)
        every = max(1, int(round(0.5 * self.step / self._period)))
        rows = list(range(every - 1, len(t) - 1, every)) + [len(t) - 1]
        return t[rows], dq[rows], V[rows], end or bool(np.max(np.abs(V[-1])) <= self.v_stop)
