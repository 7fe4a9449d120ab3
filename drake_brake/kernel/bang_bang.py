"""Simultaneous braking (Algorithm 2) compiled: its torque (BrakingLaw.__call__: law_torque,
CompiledLaw, the braking controller's) and the varying-inertia step of its prediction
(VaryingInertiaPredictor._bang_bang_step and _period_steps, a world arm and the hold latch
included: the parts kernel/varying_inertia.py's _step takes a step with), with the rigid-body
terms from kernel/chain.py instead of pydrake.

The step's parts (the _into functions) write into a workspace its loop allocates once, and are
inlined into that loop (inline="always", arrays for arguments, an evaluation as two arrays): at
n = 7 an allocation, or an array handed to a call that is not inlined (a reference-count pair),
costs about as much as a mat-vec product. They compute the same operations in the same order as
the allocating forms (model_terms, compensated, response), bit for bit
(tests/test_kernel_linalg.py).

Every operation follows the reference's order, so the two agree to rounding (kernel/eigen.py's
eigh and Cholesky solves instead of LAPACK's, the terms from the chain's recursions instead of
Drake's; the law reads M's modes only through products Q(·)Qᵀ and per-mode magnitudes, so
neither an eigenvector's sign nor the basis of a repeated eigenvalue's space is its business):
tests/test_kernel_varying_inertia.py and tests/test_braking_controller.py hold them to 1e-9.
Two things the reference computes are skipped where they cannot change a decision: the inertia
ratio where below_ratio proves it under MAX_INERTIA_RATIO, the latch and the ratio at the
evaluations that do not read them.
`covers` says which laws the kernels compute; any other runs in Python.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from drake_brake.kernel.chain import chain_terms
from drake_brake.kernel.eigen import (
    cholesky_into,
    cholesky_solve_into,
    eigh,
    eigh_into,
    eigvalsh,
    forward_substitute,
    solve_spd,
)
from drake_brake.kernel.limits import joint_limit, torque_limit
from drake_brake.kernel.linalg import max_abs, mtv, mtv_into, mv, mv_into

SMOOTHINGS = ("none", "small_region", "oscillation_check")  # their index is the kernel's code
# The laws whose prediction is compiled (joint damping's motion: kernel/damping.py), and those
# whose torque is (law_torque, the braking controller's).
PREDICTED_LAWS = ("simultaneous", "joint_damping")
TORQUE_LAWS = ("simultaneous", "joint_damping")  # CompiledLaw (the braking controller's)
EXACT_LAWS = ("simultaneous",)  # kernel/exact.py
AT_REST = 1e-290  # N·m, as braking/simultaneous.py
MIN_SAMPLES_PER_STEP = 4  # as prediction/varying_inertia.py
MAX_INERTIA_RATIO = 2.0  # as prediction/varying_inertia.py
SETTLING_TOLERANCE = 1e-9  # as prediction/varying_inertia.py


@numba.njit(cache=True, inline="always")
def simultaneous_u_into(M, v, u_min, u_max, u, tau):
    """braking/simultaneous.py simultaneous_braking: r·(−M q̇) clipped to the box, into u; tau
    (n,) workspace."""
    n = v.shape[0]
    mv_into(M, v, tau)
    for i in range(n):
        tau[i] = -tau[i]
    r = math.inf
    for i in range(n):
        t = tau[i]
        if t > AT_REST:
            x = u_max[i] / t
        elif t < -AT_REST:
            x = u_min[i] / t
        else:
            continue
        if 0.0 < x < r:
            r = x
    if r == math.inf:
        r = 0.0
    for i in range(n):
        u[i] = min(max(r * tau[i], u_min[i]), u_max[i])


@numba.njit(cache=True)
def simultaneous_u(M, v, u_min, u_max):
    """simultaneous_u_into in a new array."""
    u = np.empty(v.shape[0])
    simultaneous_u_into(M, v, u_min, u_max, u, np.empty(v.shape[0]))
    return u


@numba.njit(cache=True, inline="always")
def smooth_into(u, v, m_Q, Q, smoothing, region_velocity, period, u_Q, p_Q):
    """BrakingLaw.compensated's smoothing (braking/smoothing.py) of u, in place; the caller
    clips. u_Q, p_Q (n,) workspace."""
    if smoothing == 1:  # small_region
        s = min(1.0, max_abs(v) / region_velocity)
        for i in range(u.shape[0]):
            u[i] = u[i] * s
    elif smoothing == 2:  # oscillation_check (Algorithm 3)
        mtv_into(Q, u, u_Q)
        mtv_into(Q, v, p_Q)
        for i in range(u_Q.shape[0]):
            p = m_Q[i] * p_Q[i]
            if abs(p) <= period * abs(u_Q[i]):
                u_Q[i] = -p / period
        mv_into(Q, u_Q, u)


@numba.njit(cache=True, inline="always")
def compensated_into(M, Cv, g, v, m_Q, Q, limits, smoothing, region_velocity, period, u, W):
    """BrakingLaw.compensated of simultaneous braking: ũ in the box of (C q̇, g), into u
    (limits: law.limits); W (≥ 4, n) workspace."""
    u_min, u_max = W[0], W[1]
    for i in range(v.shape[0]):
        bias = Cv[i] + g[i]
        limit = joint_limit(limits, g, i)
        u_min[i] = -limit - bias
        u_max[i] = limit - bias
    simultaneous_u_into(M, v, u_min, u_max, u, W[2])
    smooth_into(u, v, m_Q, Q, smoothing, region_velocity, period, W[2], W[3])
    for i in range(v.shape[0]):  # as np.minimum(np.maximum(u, u_min), u_max), NaN kept
        x = u[i]
        lo, hi = u_min[i], u_max[i]
        if x < lo or math.isnan(lo):
            x = lo
        if x > hi or math.isnan(hi):
            x = hi
        u[i] = x


@numba.njit(cache=True)
def compensated(M, Cv, g, v, m_Q, Q, limits, smoothing, region_velocity, period):
    """compensated_into in a new array."""
    n = v.shape[0]
    u = np.empty(n)
    compensated_into(
        M, Cv, g, v, m_Q, Q, limits, smoothing, region_velocity, period, u, np.empty((4, n))
    )
    return u


@numba.njit(cache=True)
def largest_generalized_eigenvalue(A, B):
    """λ_max of A x = λ B x (A symmetric, B symmetric positive definite), as dynamics.py's
    dsygvd: by B's Cholesky factor, λ(L⁻¹ A L⁻ᵀ)."""
    n = A.shape[0]
    L = np.empty((n, n))
    if not cholesky_into(B, L):
        raise np.linalg.LinAlgError("Matrix is not positive definite or not finite.")
    C = forward_substitute(L, forward_substitute(L, A).T)  # L⁻¹ (L⁻¹ A)ᵀ = L⁻¹ A L⁻ᵀ
    return eigvalsh(C)[-1]  # its lower triangle: eigh reads no other


@numba.njit(cache=True)
def below_ratio(A, B, limit):
    """Whether λ_max of A x = λ B x is below `limit`, proven: (limit·(1 − 1e-6)) B − A has a
    Cholesky factor. Rounding moves that matrix's eigenvalues by ~1e-15 of ‖A‖ + ‖B‖, and the
    test λ_max(B⁻¹A) by that over λ_min(B), far inside the 1e-6 margin: where it says True,
    largest_generalized_eigenvalue is below `limit` too. A fifth of its cost."""
    n = A.shape[0]
    return below_ratio_into(A, B, limit, np.empty((n, n)))


@numba.njit(cache=True, inline="always")
def below_ratio_into(A, B, limit, L):
    """below_ratio with its factor's workspace L (n, n)."""
    n = A.shape[0]
    c = limit * (1.0 - 1e-6)
    for i in range(n):
        for j in range(i + 1):
            s = c * B[i, j] - A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i != j:
                L[i, j] = s / L[j, j]
            elif s > 0.0:
                L[i, i] = math.sqrt(s)
            else:  # not positive definite (or NaN): not proven
                return False
    return True


@numba.njit(cache=True, inline="always")
def model_terms_into(chain, opts, q, v, mats, vecs, W):
    """model_terms into mats (2, n, n): M, Q and vecs (4, n): C q̇, g, m_Q, ũ; W (≥ 5, n)
    workspace. (An evaluation as two arrays: at n = 7 each array a call takes costs about a
    mat-vec product in reference counts.)"""
    M, Q, Cv, g, m_Q, u = mats[0], mats[1], vecs[0], vecs[1], vecs[2], vecs[3]
    chain_terms(*chain, q, v, M, Cv, g)
    eigh_into(M, m_Q, Q, W[0])
    compensated_into(M, Cv, g, v, m_Q, Q, opts[0], opts[1], opts[2], opts[3], u, W[1:])


@numba.njit(cache=True)
def evaluation(chain, opts, q, v):
    """model_terms_into's (mats, vecs) at (q, v), new arrays."""
    n = q.shape[0]
    mats, vecs = np.empty((2, n, n)), np.empty((4, n))
    model_terms_into(chain, opts, q, v, mats, vecs, np.empty((5, n)))
    return mats, vecs


@numba.njit(cache=True)
def as_model(mats, vecs):
    """(mats, vecs) as model_terms' tuple (M, C q̇, g, m_Q, Q, ũ): views."""
    return mats[0], vecs[0], vecs[1], vecs[2], mats[1], vecs[3]


@numba.njit(cache=True)
def model_terms(chain, opts, q, v):
    """The model's side of an evaluation at (q, v): (M, C q̇, g, m_Q, Q, ũ), ũ the law's
    compensated torque in the box of (C q̇, g)."""
    return as_model(*evaluation(chain, opts, q, v))


@numba.njit(cache=True)
def acceleration(chain, world, opts, q, v, latch=True, ratio=True):
    """VaryingInertiaPredictor._acceleration: (Q, q̈, done, ρ). M's modal basis at q and the
    law's M⁻¹ũ there; with a world arm (opts' has_world) its q̈ = M_w⁻¹(ũ + C q̇ + g − C_w q̇ −
    g_w) under the model's ũ, the hold latch's "done" (braking/latch.py, opts' has_latch) and
    ρ = λ_max(M_w⁻¹M), or 1 where below_ratio proves it below MAX_INERTIA_RATIO (it is only
    compared with that). latch, ratio False: done False, ρ 1 — for the callers that read
    neither (the reference computes both there and drops them; ρ, a generalized eigenvalue, is
    not cheap)."""
    return response(world, opts, q, v, model_terms(chain, opts, q, v), latch, ratio)


@numba.njit(cache=True)
def response(world, opts, q, v, model, latch, ratio):
    """acceleration from the model's side of the evaluation (model_terms at (q, v))."""
    period, has_world, has_latch, rest_velocity = opts[3], opts[7], opts[8], opts[9]
    M, Cv, g, m_Q, Q, u = model
    n = q.shape[0]
    if not has_world:
        return Q, mv(Q, mtv(Q, u) / m_Q), False, 1.0
    done = False
    if has_latch and latch:
        tau = u + Cv + g
        v_next = v + period * solve_spd(M, tau - Cv - g)
        done = np.max(np.abs(v_next)) <= rest_velocity
    M_w, Cv_w, g_w = np.empty((n, n)), np.empty(n), np.empty(n)
    chain_terms(*world, q, v, M_w, Cv_w, g_w)
    # ρ is only compared with MAX_INERTIA_RATIO: computed where the cheap proof fails.
    rho = 1.0
    if ratio and not below_ratio(M, M_w, MAX_INERTIA_RATIO):
        rho = largest_generalized_eigenvalue(M, M_w)
    return Q, solve_spd(M_w, u + (Cv - Cv_w) + (g - g_w)), done, rho


@numba.njit(cache=True, inline="always")
def modal_response_into(m_Q, Q, u, a, x):
    """response's q̈ without a world arm, M⁻¹ũ = Q (Qᵀũ / m_Q), into a; x (n,) workspace."""
    mtv_into(Q, u, x)
    for i in range(x.shape[0]):
        x[i] = x[i] / m_Q[i]
    mv_into(Q, x, a)


@numba.njit(cache=True, inline="always")
def _solve_spd_into(A, b, L, x):
    """solve_spd(A, b) into x; L (n, n) workspace."""
    if not cholesky_into(A, L):
        raise np.linalg.LinAlgError("Matrix is not positive definite or not finite.")
    cholesky_solve_into(L, b, x)


@numba.njit(cache=True, inline="always")
def world_response_into(world, opts, q, v, mats, vecs, latch, ratio, a, w_mats, w_vecs):
    """response's (done, ρ) with a world arm, its q̈ into a; w_mats (2, n, n), w_vecs (4, n)
    workspace. The same operations as response's, in the same order."""
    period, has_latch, rest_velocity = opts[3], opts[8], opts[9]
    M, Cv, g, u = mats[0], vecs[0], vecs[1], vecs[3]
    M_w, L, Cv_w, g_w, b, x = w_mats[0], w_mats[1], w_vecs[0], w_vecs[1], w_vecs[2], w_vecs[3]
    n = q.shape[0]
    done = False
    if has_latch and latch:
        for i in range(n):
            tau = u[i] + Cv[i] + g[i]
            b[i] = tau - Cv[i] - g[i]
        _solve_spd_into(M, b, L, x)
        for i in range(n):
            x[i] = v[i] + period * x[i]  # v_next
        done = max_abs(x) <= rest_velocity
    chain_terms(*world, q, v, M_w, Cv_w, g_w)
    # ρ is only compared with MAX_INERTIA_RATIO: computed where the cheap proof fails.
    rho = 1.0
    if ratio and not below_ratio_into(M, M_w, MAX_INERTIA_RATIO, L):
        rho = largest_generalized_eigenvalue(M, M_w)
    for i in range(n):
        b[i] = u[i] + (Cv[i] - Cv_w[i]) + (g[i] - g_w[i])
    _solve_spd_into(M_w, b, L, a)
    return done, rho


@numba.njit(cache=True)
def law_torque(chain, limits, smoothing, region_velocity, period, q, v):
    """BrakingLaw.__call__ at (q, v) with the chain's terms: (τ, M, C q̇, g)."""
    n = q.shape[0]
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    chain_terms(*chain, q, v, M, Cv, g)
    if smoothing == 2:  # the oscillation check works in M's modes
        m_Q, Q = eigh(M)
    else:
        m_Q, Q = np.empty(0), np.empty((0, 0))
    u = compensated(M, Cv, g, v, m_Q, Q, limits, smoothing, region_velocity, period)
    limit = torque_limit(limits, g)
    tau = np.minimum(np.maximum(u + Cv + g, -limit), limit)
    return tau, M, Cv, g


@numba.njit(cache=True, inline="always")
def stop_times_into(v_Q, a_Q, t):
    """Each mode's time to rest under its constant deceleration (inf: not decelerating)."""
    for i in range(v_Q.shape[0]):
        v, a = v_Q[i], a_Q[i]
        t[i] = 0.0 if v == 0.0 else (-v / a if v * a < 0.0 else math.inf)


@numba.njit(cache=True)
def modal_stop_times(v_Q, a_Q):
    t = np.empty(v_Q.shape[0])
    stop_times_into(v_Q, a_Q, t)
    return t


@numba.njit(cache=True, inline="always")
def modal_rates_into(Q, v, a, v_Q, a_Q, t_stop):
    """Qᵀq̇, Qᵀq̈ and their modes' stop times into v_Q, a_Q, t_stop."""
    mtv_into(Q, v, v_Q)
    mtv_into(Q, a, a_Q)
    stop_times_into(v_Q, a_Q, t_stop)


@numba.njit(cache=True)
def uniform_modal_step(Q, v_Q, a_Q, t_stop, t):
    tau = np.minimum(t_stop, t)
    moving = np.where(t_stop > t, 1.0, 0.0)
    return mv(Q, tau * (v_Q + 0.5 * a_Q * tau)), mv(Q, (v_Q + a_Q * tau) * moving)


# The rows of workspace (STEP_ROWS, n) kernel/varying_inertia.py's step takes: its own 9, and
# the midpoint's helpers' 5 after them.
STEP_ROWS = 14


@numba.njit(cache=True, inline="always")
def midpoint_state(q, Q, v_Q, a_Q, t_stop, dt, q_mid, v_mid, W):
    """_bang_bang_step's midpoint rule, its first part: the step's predicted middle (t_mid,
    returned) by uniform_modal_step, its state into q_mid, v_mid; W (≥ 3, n) workspace."""
    t_mid = 0.5 * min(dt, np.max(t_stop))
    s1, s2, dq = W[0], W[1], W[2]
    for i in range(q.shape[0]):
        ts = t_stop[i]
        tau = ts if ts <= t_mid else t_mid  # np.minimum(t_stop, t_mid)
        s1[i] = tau * (v_Q[i] + 0.5 * a_Q[i] * tau)
        s2[i] = (v_Q[i] + a_Q[i] * tau) * (1.0 if ts > t_mid else 0.0)
    mv_into(Q, s1, dq)
    mv_into(Q, s2, v_mid)
    for i in range(q.shape[0]):
        q_mid[i] = q[i] + dq[i]
    return t_mid


@numba.njit(cache=True, inline="always")
def midpoint_mix(period, Q, Q_mid, a, a_mid, v_mid, a_Q, t_stop, t_mid, W):
    """The midpoint rule's second part, into a_Q: the modes still moving at t_mid take the
    middle's deceleration (a_mid, in the middle's basis Q_mid), except the modes the law
    settles within a period there, which keep the start's (a); W (≥ 5, n) workspace."""
    a_Qm, v_Qm, a_start, x, a_mixed = W[0], W[1], W[2], W[3], W[4]
    mtv_into(Q_mid, a_mid, a_Qm)
    mtv_into(Q_mid, v_mid, v_Qm)
    mtv_into(Q_mid, a, a_start)
    n = a_Q.shape[0]
    for i in range(n):
        if abs(a_Qm[i]) * period >= abs(v_Qm[i]) * (1.0 - SETTLING_TOLERANCE):
            a_Qm[i] = a_start[i]
    mv_into(Q_mid, a_Qm, x)
    mtv_into(Q, x, a_mixed)
    for i in range(n):
        if not t_stop[i] <= t_mid:
            a_Q[i] = a_mixed[i]


@numba.njit(cache=True, inline="always")
def step_samples(span, step):
    """VaryingInertiaPredictor._sample_times' count: every Δ/2 and at least
    MIN_SAMPLES_PER_STEP (Python's round, half to even: np.rint); the last sample at the
    step's end."""
    return max(MIN_SAMPLES_PER_STEP, int(np.rint(2.0 * span / step)))


@numba.njit(cache=True, inline="always")
def uniform_rows(Q, v_Q, a_Q, t_stop, span, k, t, off, T, Dq, Vs, row0, dq_last, W):
    """closed_forms.uniform_modal_motion at _sample_times(span)'s k times, written as the
    prediction's rows row0 … row0 + k − 1: T = t + time, Dq = off + Δq, Vs = q̇; dq_last the
    last row's Δq. W (≥ 2, n) workspace. The modal rows are mapped back in a fixed-order loop,
    not BLAS's dgemm (whose rounding depends on layouts and the process's BLAS threads)."""
    n = v_Q.shape[0]
    h = span / k
    dq_Q, v_Qt = W[0], W[1]
    for r in range(k):
        time = span if r == k - 1 else h * (r + 1.0)
        for i in range(n):
            tau = min(time, t_stop[i])
            dq_Q[i] = v_Q[i] * tau + 0.5 * a_Q[i] * tau * tau
            v_Qt[i] = (v_Q[i] + a_Q[i] * tau) if time < t_stop[i] else 0.0
        row = row0 + r
        T[row] = t + time
        mv_into(Q, dq_Q, dq_last)
        mv_into(Q, v_Qt, Vs[row])
        for j in range(n):
            Dq[row, j] = off[j] + dq_last[j]


@numba.njit(cache=True)
def at_rest_now(v):
    """No motion: one row, the state itself (the controller latches its hold here)."""
    V = np.empty((1, v.shape[0]))
    V[0, :] = v
    return np.zeros(1), np.zeros((1, v.shape[0])), V, True


@numba.njit(cache=True)
def period_steps(chain, world, opts, q, v, dt, Q, a):
    """VaryingInertiaPredictor._period_steps: the step in control periods (a world far lighter
    than the model), the acceleration re-evaluated at each; rows every Δ/2, and the last."""
    T, n = opts[3], q.shape[0]
    count = int(math.ceil(dt / T - 1e-9)) + 1
    ts, dqs, vs = np.empty(count), np.empty((count, n)), np.empty((count, n))
    every = max(1, int(np.rint(0.5 * opts[4] / T)))
    t, dq, k, at_rest, done = 0.0, np.zeros(n), 0, False, False
    while t < dt - 1e-12 and not at_rest:
        if k:
            Q, a, done, _ = acceleration(chain, world, opts, q + dq, v, True, False)
            if done:
                break
        v_Q, a_Q = mtv(Q, v), mtv(Q, a)
        t_stop = modal_stop_times(v_Q, a_Q)
        last = np.max(t_stop)
        h = min(T, dt - t, last)
        at_rest = last <= min(T, dt - t)
        d, v = uniform_modal_step(Q, v_Q, a_Q, t_stop, h)
        t, dq = t + h, dq + d
        if at_rest:
            v = np.zeros(n)
        ts[k], dqs[k], vs[k] = t, dq, v
        k += 1
    if k == 0:
        return at_rest_now(v)
    at_rest = at_rest or done or np.max(np.abs(vs[k - 1])) <= opts[6]
    rows = list(range(every - 1, k - 1, every)) + [k - 1]
    index = np.array(rows)
    return ts[index], dqs[index], vs[index], at_rest


def covers(law, laws: tuple[str, ...] = PREDICTED_LAWS) -> str:
    """Why the kernels cannot compute this law ('' if they can): its prediction (laws =
    PREDICTED_LAWS) or its torque (TORQUE_LAWS)."""
    if law.name not in laws:
        return f"braking law '{law.name}' runs in Python (compiled: {', '.join(laws)})"
    if law.params.smoothing not in SMOOTHINGS:
        return f"smoothing '{law.params.smoothing}' runs in Python"
    return ""


def law_options(law) -> tuple:
    """The law as the kernels take it: (its limits (law.limits: joint_limit), smoothing code,
    small-region velocity, control period)."""
    p = law.params
    return (
        np.ascontiguousarray(law.limits, dtype=float),
        SMOOTHINGS.index(p.smoothing),
        float(p.small_region_velocity),
        float(law.control_period),
    )


class CompiledLaw:
    """BrakingLaw.__call__ with the chain's terms, compiled: torque(q, v) -> (τ, M, C q̇, g);
    simultaneous braking here, joint damping by kernel/damping.py's ũ."""

    def __init__(self, *, chain, law):
        from drake_brake.kernel.damping import damping_torque

        damping = getattr(law, "damping", None)
        self._torque, self._args = law_torque, (chain.arrays, *law_options(law))
        if damping is not None:
            self._torque = damping_torque
            self._args = (*self._args, np.asarray(damping, dtype=float))
        self.n = law.n
        self(np.zeros(self.n), np.ones(self.n))  # compiles, or loads the cache, now

    def __call__(self, q: np.ndarray, v: np.ndarray):
        return self._torque(*self._args, q, v)
