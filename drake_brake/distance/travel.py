"""How far the monitored geometry can travel between two predicted rows.

Between rows i and i+1 no point of the monitored geometry travels further than
L_i = Σ_j r_j·∫|q̇_j| dt (lever_arms.py), and no point of an obstacle that moves at ≤ v_max
further than v_max·Δt_i. ∫|q̇_j| is taken with q̇ linear between the rows (piecewise-constant
acceleration, what the closed-form predictors assume), never below |Δq_j|: exact for any motion
in which q̇_j keeps its sign between the rows (then ∫|q̇_j| = |Δq_j|); where it reverses, exact
for constant acceleration.

segment_travel is the reference (numpy); motion_travel is the same arithmetic compiled, with the
rows' finiteness checks in the same call (the trigger's hot path). Both sum the joints in index
order, so they agree to the bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import drake_brake.kernel  # noqa: F401  (before any njit: the keyed numba cache)

NO_BREAKS = np.empty(0, dtype=np.int64)  # a prediction of one path


def joint_path_lengths(Q, V, t) -> np.ndarray:
    """∫|q̇_j| dt between consecutive rows (N−1, n) of a sampled motion (t, Q, V): q̇ linear
    between the rows (a trapezoid, or two triangles where it changes sign), never below |Δq_j|."""
    t = np.asarray(t, dtype=float)
    half = 0.5 * (t[1:] - t[:-1])[:, None]
    v0, v1 = np.abs(V[:-1]), np.abs(V[1:])
    mean = v0 + v1
    reverses = V[:-1] * V[1:] < 0.0
    if reverses.any():
        mean[reverses] = (v0[reverses] ** 2 + v1[reverses] ** 2) / mean[reverses]
    return np.maximum(half * mean, np.abs(Q[1:] - Q[:-1]))


def segment_travel(Q, V, t, r, breaks=(), v_max: float = 0.0) -> np.ndarray:
    """(N−1,) L_i, m: Σ_j r_j·∫|q̇_j| (in joint order) plus v_max·|Δt_i|; −inf for the segment
    that ends at a break (row i+1 starts a new path: no motion joins the rows)."""
    lengths = joint_path_lengths(Q, V, t)
    L = np.zeros(len(lengths))
    for j in range(lengths.shape[1]):
        L += lengths[:, j] * r[j]
    if v_max > 0.0:
        L += v_max * np.abs(np.diff(np.asarray(t, dtype=float)))
    for b in breaks:
        L[b - 1] = -math.inf
    return L


@numba.njit(cache=True)
def path_travel(Q, V, t, r):
    """segment_travel without obstacles or breaks, compiled."""
    rows, n = Q.shape
    L = np.empty(max(rows - 1, 0))
    for i in range(rows - 1):
        half = 0.5 * (t[i + 1] - t[i])
        s = 0.0
        for j in range(n):
            v0, v1 = abs(V[i, j]), abs(V[i + 1, j])
            mean = v0 + v1
            if V[i, j] * V[i + 1, j] < 0.0:
                mean = (v0 * v0 + v1 * v1) / mean
            s += max(half * mean, abs(Q[i + 1, j] - Q[i, j])) * r[j]
        L[i] = s
    return L


@numba.njit(cache=True)
def motion_travel(Q, V, t, r, breaks, v_max=0.0):
    """(L, bad, backwards): segment_travel compiled, with the checks: bad is the first row with
    an entry that is not finite (−1: none; L is then not computed), backwards whether t
    decreases within a path. Breaks outside [1, rows) are skipped (the caller refuses them)."""
    rows, n = Q.shape
    for i in range(rows):
        finite = t[i] - t[i] == 0.0
        for j in range(n):
            finite = finite and Q[i, j] - Q[i, j] == 0.0 and V[i, j] - V[i, j] == 0.0
        if not finite:
            return np.empty(0), i, False
    L = path_travel(Q, V, t, r)
    if v_max > 0.0:
        for i in range(rows - 1):
            L[i] += v_max * abs(t[i + 1] - t[i])
    for b in breaks:
        if 0 < b < rows:
            L[b - 1] = -math.inf
    backwards = False
    for i in range(rows - 1):
        if t[i + 1] < t[i] and L[i] > -math.inf:
            backwards = True
    return L, -1, backwards


def motion_travel_numpy(Q, V, t, r, breaks, v_max=0.0):
    """motion_travel with segment_travel (numpy): the same (L, bad, backwards)."""
    finite = np.isfinite(Q).all(axis=1) & np.isfinite(V).all(axis=1) & np.isfinite(t)
    if not finite.all():
        return np.empty(0), int(np.flatnonzero(~finite)[0]), False
    L = segment_travel(Q, V, t, r, [int(b) for b in breaks if 0 < b < len(Q)], v_max)
    backwards = bool(np.any((np.diff(t) < 0.0) & (L > -math.inf)))
    return L, -1, backwards
