"""The trigger's row scan, compiled: the per-tick arithmetic of Clearance.min_over_motion with
`above` (the travel between rows, the anchors' bounds, clearance.sparse_bound's walk), so that
Python is left with only the SceneGraph queries. clearance.joint_path_lengths and sparse_bound
stay the reference (tests/test_scan.py holds these to them); moving obstacles (scene/future.py)
use the reference, their rows being measured at their own times.

Self-contained (no kernel inlined from another file), so numba's own cache next to this file
cannot go stale.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def path_travel(Q, V, t, r):
    """L_i = Σ_j r_j ∫|q̇_j| between rows i and i+1 (joint_path_lengths(Q, V, t) @ r, summed
    in joint order)."""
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
def anchor_bounds(Q, anchors, r):
    """(rows,) max_a (d_a − Σ_j r_j |Q_ij − q_a,j|) (scene/anchors.py, rows [q_a, d_a]); −inf
    without anchors, NaN for a row that is not finite."""
    rows, n = Q.shape
    P = np.full(rows, -math.inf)
    for i in range(rows):
        for a in range(anchors.shape[0]):
            b = anchors[a, n]
            for j in range(n):
                b -= r[j] * abs(Q[i, j] - anchors[a, j])
            if b > P[i] or b != b:
                P[i] = b
                if b != b:
                    break
    return P


@numba.njit(cache=True)
def sparse_scan(L, P, D, above):
    """sparse_bound's walk over the rows, with D[row] a measured distance (NaN: not measured)
    and P the anchors' bounds: (best, best_row, next), next ≥ 0 the first row that must be
    measured before the walk can go on (then best and best_row are not the answer yet), −1 once
    the walk is done."""
    best, best_row, previous, anchor = math.inf, 0, math.inf, math.nan
    for row in range(len(D)):
        back = L[row - 1] if row else -math.inf
        anchor = anchor - back if back > -math.inf else math.nan
        if anchor > above:
            d = anchor
        elif P[row] > above:
            d = anchor = P[row]
        elif D[row] == D[row]:
            d = anchor = D[row]
        else:
            return best, best_row, row
        if d < best:
            best, best_row = d, row
        segment = 0.5 * (previous + d - back)
        if segment < best:
            best, best_row = segment, row - 1
        previous = d
    return best, best_row, -1


def warm_up(n: int) -> None:
    """Compiles (or loads from the cache) every function here for the argument types the
    trigger passes, the predictions' read-only arrays included: at construction, not at the
    first tick, whose time would otherwise count the compilation."""
    r, anchors = np.ones(n), np.zeros((1, n + 1))
    for writeable in (True, False):
        Q, V, t = np.zeros((2, n)), np.zeros((2, n)), np.zeros(2)
        for x in (Q, V, t):
            x.flags.writeable = writeable
        L = path_travel(Q, V, t, r)
        sparse_scan(L, anchor_bounds(Q, anchors, r), np.zeros(2), 0.0)
