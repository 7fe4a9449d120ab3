"""Compiled joint-damping motion with M frozen: prediction/closed_forms.py's
damping_saturated_phase then DampingMotion, sampled as the predictors sample them.

damping_motion is VaryingInertiaPredictor._damping_motion, damping_path
ConstantInertiaPredictor._damping_path; both take plain arrays and scalars only, so a fused
(njit) prediction loop can call them. The Python code is the reference: every step here mirrors
one there, in the same order of floating-point operations where that is cheap, so that the
discrete decisions (saturation, the oscillation check's locks, the grid index of rest) agree.
numba cannot raise a formatted error: the diverging hold comes back as status DIVERGING_HOLD,
and the caller raises the reference's DrakeBrakeError.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drake_brake.kernel.chain import chain_terms
from drake_brake.kernel.eigen import eigh
from drake_brake.kernel.limits import torque_limit
from drake_brake.kernel.linalg import mtv, mv

# braking.smoothing as integers (BrakingParams.smoothing: "none", "small_region",
# "oscillation_check").
SMOOTHING_NONE = 0
SMOOTHING_SMALL_REGION = 1
SMOOTHING_OSCILLATION_CHECK = 2
SMOOTHING_CODES = {
    "none": SMOOTHING_NONE,
    "small_region": SMOOTHING_SMALL_REGION,
    "oscillation_check": SMOOTHING_OSCILLATION_CHECK,
}
# Status of a kernel call: OK, or the hold the reference refuses (DampingMotion._segment:
# not lock and λ_max·period ≥ 2).
OK = 0
DIVERGING_HOLD = 1
GRID = 48  # DampingMotion.solve's default grid
MIN_SAMPLES_PER_STEP = 4  # varying_inertia.MIN_SAMPLES_PER_STEP


def smoothing_code(law) -> int:
    """The integer code of the law's braking.smoothing."""
    return SMOOTHING_CODES[law.params.smoothing]


@njit(cache=True)
def _linspace(start, stop, num):
    """np.linspace(start, stop, num) by numpy's own formula (numba's differs in rounding)."""
    y = np.empty(num)
    div = num - 1
    if div <= 0:
        for i in range(num):
            y[i] = start
        return y
    delta = stop - start
    step = delta / div
    for i in range(num):
        y[i] = (i / div * delta if step == 0.0 else i * step) + start
    y[num - 1] = stop
    return y


@njit(cache=True)
def compensated(m_Q, Q, v, damping, u_min, u_max, smoothing, small_region_velocity, period):
    """JointDamping.compensated: clip(−K_d q̇) to the box, the smoothing, then the clip again."""
    n = v.size
    u = np.empty(n)
    for i in range(n):
        u[i] = min(max(-damping[i] * v[i], u_min[i]), u_max[i])
    if smoothing == SMOOTHING_SMALL_REGION:
        speed = 0.0
        for i in range(n):
            speed = max(speed, abs(v[i]))
        u = u * min(1.0, speed / small_region_velocity)
    elif smoothing == SMOOTHING_OSCILLATION_CHECK:
        u_Q = mtv(Q, u)
        p_Q = m_Q * mtv(Q, v)
        for i in range(n):
            if abs(p_Q[i]) <= period * abs(u_Q[i]):
                u_Q[i] = -p_Q[i] / period
        u = mv(Q, u_Q)
    for i in range(n):
        u[i] = min(max(u[i], u_min[i]), u_max[i])
    return u


@njit(cache=True)
def saturates(v, damping, u_min, u_max):
    """joint_damping.saturates: whether −K_d q̇ leaves the box (NaN does)."""
    for i in range(v.size):
        u = -damping[i] * v[i]
        if not (u_min[i] <= u <= u_max[i]):
            return True
    return False


@njit(cache=True)
def saturated_phase(m_Q, Q, u_min, u_max, v0, t_limit, damping, period, smoothing, eps):
    """damping_saturated_phase: rows (t, Δq, q̇) at the period ends, row 0 at t = 0, and the
    row count (the arrays are longer)."""
    n = v0.size
    h = period
    # The loop runs while t < t_limit − 1e-12, t += h: at most ceil(t_limit/h) + 1 periods.
    size = int(math.ceil(max(t_limit, 0.0) / h)) + 3
    ts, dqs, vs = np.zeros(size), np.zeros((size, n)), np.zeros((size, n))
    vs[0] = v0
    if not saturates(v0, damping, u_min, u_max):
        return ts, dqs, vs, 1
    dq, v, t, rows = np.zeros(n), v0.copy(), 0.0, 1
    a, a_Q = np.empty(n), np.empty(n)
    while t < t_limit - 1e-12 and rows < size:
        u = compensated(m_Q, Q, v, damping, u_min, u_max, smoothing, eps, period)
        _modal_solve(Q, m_Q, u, a_Q, a)
        for i in range(n):  # the reference's dq + h v + (h²/2) a, v + h a
            dq[i] = dq[i] + h * v[i] + (0.5 * h * h) * a[i]
            v[i] = v[i] + h * a[i]
        t += h
        ts[rows] = t
        for i in range(n):
            dqs[rows, i], vs[rows, i] = dq[i], v[i]
        rows += 1
        if not saturates(v, damping, u_min, u_max):
            break
    return ts, dqs, vs, rows


@njit(cache=True)
def _modal_solve(Q, m_Q, u, a_Q, a):
    """a = mv(Q, mtv(Q, u) / m_Q), M⁻¹u in M's modes, summed in their order but into the
    caller's buffers: the saturated phase does this every control period."""
    n = u.size
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += Q[i, j] * u[i]
        a_Q[j] = s / m_Q[j]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Q[i, j] * a_Q[j]
        a[i] = s


@njit(cache=True)
def _locks(v_Q, free, m_Q, K_Q, period):
    """DampingMotion._locks for one modal velocity: the free modes the check brings to rest."""
    n = v_Q.size
    out = np.zeros(n, dtype=np.bool_)
    for b in range(n):
        if free[b]:
            u = 0.0
            for a in range(n):
                u += v_Q[a] * K_Q[a, b]
            out[b] = abs(m_Q[b] * v_Q[b]) <= period * abs(-u)
    return out


@njit(cache=True)
def _segment(m_Q, Q, K_Q, v_Q, free, period, lock):
    """DampingMotion._segment: (Φ (n, |F|), Λ, z0, U, D_F^-½, status)."""
    n = v_Q.size
    idx = np.flatnonzero(free)
    nf = idx.size
    sF = np.empty(nf)
    for j in range(nf):
        sF[j] = 1.0 / math.sqrt(m_Q[idx[j]])
    S = np.empty((nf, nf))
    for j in range(nf):
        for k in range(nf):
            S[j, k] = sF[j] * K_Q[idx[j], idx[k]] * sF[k]
    if nf == 0:  # every mode locked: no motion left
        return np.zeros((n, 0)), np.zeros(0), np.zeros(0), np.zeros((0, 0)), sF, OK
    lam, U = eigh(S)
    lam = np.maximum(lam, 0.0)  # K_d ≥ 0: rounding only
    status = OK
    if not lock and lam[nf - 1] * period >= 2.0:
        status = DIVERGING_HOLD
    phi = np.zeros((n, nf))
    z0 = np.zeros(nf)
    for k in range(nf):
        for i in range(n):
            s = 0.0
            for j in range(nf):
                s += Q[i, idx[j]] * sF[j] * U[j, k]
            phi[i, k] = s
        s = 0.0
        for j in range(nf):
            s += U[j, k] * (v_Q[idx[j]] / sF[j])
        z0[k] = s
    return phi, lam, z0, U, sF, status


@njit(cache=True)
def _segment_at(t0, dq0, phi, lam, z0, nf, t):
    """DampingMotion._segment_at at one time t: (Δq, q̇); the first nf columns of Φ, Λ, z0."""
    n = dq0.size
    dq, v = np.empty(n), np.empty(n)
    _segment_into(t0, dq0, phi, lam, z0, nf, t, np.empty(nf), np.empty(nf), dq, v)
    return dq, v


@njit(cache=True)
def _segment_into(t0, dq0, phi, lam, z0, nf, t, wd, wv, dq, v):
    """_segment_at into dq and v (rows of the caller's), wd and wv scratch (≥ nf)."""
    n = dq0.size
    tau = t - t0
    for k in range(nf):  # wd: (∫0^τ e^{−λs} ds) z0, wv: e^{−λτ} z0
        lt = tau * lam[k]
        wd[k] = (-math.expm1(-lt) / lam[k] if lt > 1e-12 else tau) * z0[k]
        wv[k] = math.exp(-lt) * z0[k]
    for i in range(n):
        sd, sv = 0.0, 0.0
        for k in range(nf):
            sd += wd[k] * phi[i, k]
            sv += wv[k] * phi[i, k]
        dq[i], v[i] = dq0[i] + sd, sv


@njit(cache=True)
def _horizon(phi, lam, z0, time_left, v_stop):
    """DampingMotion._horizon."""
    n, nf = phi.shape
    bound = 0.0
    for i in range(n):
        s = 0.0
        for k in range(nf):
            s += abs(phi[i, k]) * abs(z0[k])
        bound = max(bound, s)
    horizon = time_left
    if nf and lam[0] > 0.0:
        horizon = min(horizon, math.log(max(bound / v_stop, 1.0)) / lam[0])
    return horizon


@njit(cache=True)
def _speed_at(tau_k, phi, lam, z0, zt):
    """max_i |q̇_i| at τ_k after the segment's start, and its i; zt is left e^{−λτ_k} z0."""
    n, nf = phi.shape
    for j in range(nf):
        zt[j] = math.exp(-tau_k * lam[j]) * z0[j]
    s, i_max, top = 0.0, 0, -1.0
    for i in range(n):
        vi = 0.0
        for j in range(nf):
            vi += zt[j] * phi[i, j]
        if abs(vi) > top:
            top, i_max = abs(vi), i
        s = max(s, abs(vi))
    return s, i_max


@njit(cache=True)
def _rates(phi, lam, z0):
    """Per joint, Σ_j λ_j |z0_j Φ_ij| ≥ |d q̇_i/dτ| at every τ ≥ 0 (λ ≥ 0), and Σ_j |z0_j Φ_ij| ≥
    |q̇_i|."""
    n, nf = phi.shape
    rate, size = np.zeros(n), np.zeros(n)
    for i in range(n):
        for j in range(nf):
            rate[i] += lam[j] * abs(z0[j] * phi[i, j])
            size[i] += abs(z0[j] * phi[i, j])
    return rate, size


@njit(cache=True)
def _events(phi, lam, z0, U, sF, free, m_Q, K_Q, period, lock, horizon, v_stop, grid):
    """DampingMotion._events: (τ, max_i |q̇_i|, first grid index at rest, first one where the
    check locks a mode), `grid` for never; the scan stops at the first of the two (the only one
    solve uses: at rest wins a tie). Without the check it skips the grid points that cannot be
    at rest — |q̇_i| falls by at most rate_i per second (_rates), so a speed s at τ_k stays
    above v_stop until (s − v_stop)/rate_i later; rounding is ~1e-16 of size_i, the margin
    1e-9 of it — and computes the speed only where it might be (a step that does not reach rest
    needs a few of the 48 instead of all): the same first index at rest, the same speeds
    around it; the skipped entries of the speeds are not computed (0)."""
    n, nf = phi.shape
    idx = np.flatnonzero(free)
    tau = _linspace(0.0, horizon, grid)
    speed = np.zeros(grid)
    zt = np.empty(nf)
    rate, size = _rates(phi, lam, z0)
    k, last = 0, -1  # last: the grid point whose speed was computed last
    while k < grid:
        s, i_max = _speed_at(tau[k], phi, lam, z0, zt)
        speed[k] = s
        if s <= v_stop:
            if k > 0 and last != k - 1:  # _crossing reads the speed before
                speed[k - 1] = _speed_at(tau[k - 1], phi, lam, z0, zt)[0]
            return tau, speed, k, grid
        last = k
        if lock:
            vQt = np.zeros(n)
            for j in range(nf):
                w = 0.0
                for m in range(nf):
                    w += zt[m] * U[j, m]
                vQt[idx[j]] = w * sF[j]
            if _locks(vQt, free, m_Q, K_Q, period).any():
                return tau, speed, grid, k
            k += 1
            continue
        gap = s - v_stop - 1e-9 * size[i_max]
        reach = tau[k] + (1.0 - 1e-9) * gap / rate[i_max] if rate[i_max] > 0.0 else math.inf
        k += 1
        while k < grid and gap > 0.0 and tau[k] < reach:
            k += 1
    return tau, speed, grid, grid


@njit(cache=True)
def _crossing(t, tau, speed, stop_k, v_stop):
    """DampingMotion._crossing."""
    if stop_k == 0:
        return t
    s0, s1 = speed[stop_k - 1], speed[stop_k]
    frac = (s0 - v_stop) / max(s0 - s1, 1e-300)
    return t + tau[stop_k - 1] + frac * (tau[stop_k] - tau[stop_k - 1])


@njit(cache=True)
def damping_solve(m_Q, Q, v0, t_end, damping, period, v_stop, lock):
    """DampingMotion(M, damping, period, lock).solve(v0, t_end, v_stop), (m_Q, Q) = decouple(M).

    Returns (segments, count, stop_time, t_final, status); segments = (starts (n+1,), Δq0
    (n+1, n), Φ (n+1, n, n), Λ (n+1, n), z0 (n+1, n), |F| (n+1,)), the first `count` used
    (Φ's columns, Λ and z0 beyond |F| unused)."""
    n = v0.size
    K_Q = np.empty((n, n))  # Qᵀ K_d Q
    for a in range(n):
        for b in range(n):
            k = 0.0
            for i in range(n):
                k += Q[i, a] * (damping[i] * Q[i, b])
            K_Q[a, b] = k
    starts, dq0s, nfs = np.zeros(n + 1), np.zeros((n + 1, n)), np.zeros(n + 1, dtype=np.int64)
    phis, lams, z0s = np.zeros((n + 1, n, n)), np.zeros((n + 1, n)), np.zeros((n + 1, n))
    free = np.ones(n, dtype=np.bool_)
    t, dq, v_Q = 0.0, np.zeros(n), mtv(Q, v0)
    # Scalar loops and one exit: numba compiles these far faster than array expressions.
    count, stop_time, t_final, status = n + 1, np.inf, t, OK
    for s in range(n + 1):
        locked = _locks(v_Q, free, m_Q, K_Q, period) if lock else np.zeros(n, dtype=np.bool_)
        for i in range(n):
            free[i] = free[i] and not locked[i]
            v_Q[i] = v_Q[i] if free[i] else 0.0
        phi, lam, z0, U, sF, status = _segment(m_Q, Q, K_Q, v_Q, free, period, lock)
        if status != OK:
            count, t_final = s, 0.0
            break
        nf = lam.size
        starts[s], nfs[s] = t, nf
        for i in range(n):
            dq0s[s, i] = dq[i]
            for k in range(nf):
                phis[s, i, k] = phi[i, k]
        for k in range(nf):
            lams[s, k], z0s[s, k] = lam[k], z0[k]
        count = s + 1
        if np.max(np.abs(mv(Q, v_Q))) <= v_stop:
            stop_time, t_final = t, t
            break
        horizon = _horizon(phi, lam, z0, t_end - t, v_stop)
        tau, speed, stop_k, lock_k = _events(
            phi, lam, z0, U, sF, free, m_Q, K_Q, period, lock, horizon, v_stop, GRID
        )
        if stop_k < GRID and stop_k <= lock_k:
            stop_time = t_final = _crossing(t, tau, speed, stop_k, v_stop)
            break
        if lock_k < GRID:
            t_lock = t + tau[max(lock_k, 1)]
            dq, v = _segment_at(t, dq, phi, lam, z0, nf, t_lock)
            t, v_Q = t_lock, mtv(Q, v)
            t_final = t
            continue
        if horizon >= t_end - t - 1e-12:  # reached t_end still moving
            stop_time, t_final = np.inf, t_end
        else:  # the bound said rest by the horizon, the grid missed it
            stop_time = t_final = t + horizon
        break
    return (starts, dq0s, phis, lams, z0s, nfs), count, stop_time, t_final, status


@njit(cache=True)
def motion_at(segments, count, times):
    """DampingMotion.at: (Δq, q̇) rows at times (K,), each in the last segment started by then."""
    starts, dq0s, phis, lams, z0s, nfs = segments
    n = dq0s.shape[1]
    dq, V = np.empty((times.size, n)), np.empty((times.size, n))
    wd, wv = np.empty(n), np.empty(n)
    for r in range(times.size):
        s = 0
        while s + 1 < count and starts[s + 1] <= times[r]:
            s += 1
        _segment_into(
            starts[s], dq0s[s], phis[s], lams[s], z0s[s], nfs[s], times[r], wd, wv, dq[r], V[r]
        )
    return dq, V


@njit(cache=True)
def sample_times(span, step):
    """VaryingInertiaPredictor._sample_times: every Δ/2 and at least 4, the end included."""
    k = max(MIN_SAMPLES_PER_STEP, int(round(2.0 * span / step)))
    times = (span / k) * np.arange(1.0, k + 1.0)
    times[-1] = span
    return times


@njit(cache=True)
def damping_motion(M, u_min, u_max, v0, dt, damping, period, v_stop, smoothing, eps, step):
    """VaryingInertiaPredictor._damping_motion(M, (u_min, u_max), v0, dt): rows (t, Δq, q̇)
    after the step's start, whether at rest, and the status (DIVERGING_HOLD: no rows)."""
    n = v0.size
    m_Q, Q = eigh(M)
    ts, dqs, vs, rows = saturated_phase(
        m_Q, Q, u_min, u_max, v0, dt, damping, period, smoothing, eps
    )
    t0, v_end = ts[rows - 1], vs[rows - 1]
    if t0 >= dt:
        none = np.zeros((0, n))
        t, dq_out, v_out = _join(ts, dqs, vs, np.arange(1, rows), rows - 1, np.zeros(0), none, none)
        return t, dq_out, v_out, np.max(np.abs(v_end)) <= v_stop, OK
    lock = smoothing == SMOOTHING_OSCILLATION_CHECK
    segments, count, stop_time, t_final, status = damping_solve(
        m_Q, Q, v_end, dt - t0, damping, period, v_stop, lock
    )
    if status != OK:
        return np.zeros(0), np.zeros((0, n)), np.zeros((0, n)), False, status
    times = sample_times(t_final, step) if t_final > 0 else np.zeros(1)
    dq, V = motion_at(segments, count, times)
    t, dq_out, v_out = _join(ts, dqs, vs, np.arange(1, rows), rows - 1, times, dq, V)
    return t, dq_out, v_out, bool(np.isfinite(stop_time)), OK


@njit(cache=True)
def _join(ts, dqs, vs, keep, end, times, dq, V):
    """Rows `keep` of the saturated phase, then the closed form's rows (times, Δq, q̇) after the
    phase's row `end`: (t, Δq, q̇)."""
    n, k = dqs.shape[1], keep.size
    size = k + times.size
    t_out, dq_out, v_out = np.empty(size), np.empty((size, n)), np.empty((size, n))
    for r in range(k):
        t_out[r] = ts[keep[r]]
        for i in range(n):
            dq_out[r, i], v_out[r, i] = dqs[keep[r], i], vs[keep[r], i]
    for r in range(times.size):
        t_out[k + r] = ts[end] + times[r]
        for i in range(n):
            dq_out[k + r, i], v_out[k + r, i] = dqs[end, i] + dq[r, i], V[r, i]
    return t_out, dq_out, v_out


@njit(cache=True)
def _kept_rows(rows, samples):
    """ConstantInertiaPredictor._damping_path's saturated rows kept: at most `samples`, spread
    as np.unique(np.linspace(0, rows − 1, min(rows, samples)).astype(int)), the last dropped."""
    picks = _linspace(0.0, rows - 1.0, min(rows, samples))
    keep = np.empty(picks.size, dtype=np.int64)
    count = 0
    for p in picks:
        i = int(p)
        if count == 0 or keep[count - 1] != i:
            keep[count] = i
            count += 1
    return keep[: count - 1]


@njit(cache=True)
def damping_path(M, u_min, u_max, v0, t_limit, damping, period, v_stop, smoothing, eps, samples):
    """ConstantInertiaPredictor._damping_path(M, u_min, u_max, v0) with max_time t_limit: rows
    (t, Δq, q̇) from t = 0, the stop time (inf: moving at t_limit) and the status."""
    n = v0.size
    m_Q, Q = eigh(M)
    ts, dqs, vs, rows = saturated_phase(
        m_Q, Q, u_min, u_max, v0, t_limit, damping, period, smoothing, eps
    )
    t0, v_end = ts[rows - 1], vs[rows - 1]
    lock = smoothing == SMOOTHING_OSCILLATION_CHECK
    segments, count, stop_time, t_final, status = damping_solve(
        m_Q, Q, v_end, t_limit - t0, damping, period, v_stop, lock
    )
    if status != OK:
        return np.zeros(0), np.zeros((0, n)), np.zeros((0, n)), np.inf, status
    tail = t_final * _linspace(0.0, 1.0, samples) if t_final > 0 else np.zeros(1)
    dq, V = motion_at(segments, count, tail)
    t, dq_out, v_out = _join(ts, dqs, vs, _kept_rows(rows, samples), rows - 1, tail, dq, V)
    return t, dq_out, v_out, t0 + stop_time, OK


@njit(cache=True)
def damping_torque(chain, limits, smoothing, eps, period, damping, q, v):
    """JointDamping.__call__ at (q, v) with kernel/chain.py's terms: (τ, M, C q̇, g)."""
    n = q.shape[0]
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    chain_terms(*chain, q, v, M, Cv, g)
    if smoothing == SMOOTHING_OSCILLATION_CHECK:
        m_Q, Q = eigh(M)
    else:
        m_Q, Q = np.empty(0), np.empty((0, 0))
    bias = Cv + g
    limit = torque_limit(limits, g)
    u = compensated(m_Q, Q, v, damping, -limit - bias, limit - bias, smoothing, eps, period)
    tau = np.minimum(np.maximum(u + Cv + g, -limit), limit)
    return tau, M, Cv, g
