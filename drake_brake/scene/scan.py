"""The trigger's row scan, compiled: the per-tick arithmetic of Clearance.min_over_motion with
`above` (the travel between rows, the anchors' bounds, clearance.sparse_bound's walk), so that
Python is left with only the SceneGraph queries. clearance.joint_path_lengths and sparse_bound
stay the reference (tests/test_scan.py holds these to them).

Self-contained (no kernel inlined from another file), so numba's own cache next to this file
cannot go stale.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

NO_BREAKS = np.empty(0, dtype=np.int64)  # a prediction of one path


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
def motion_travel(Q, V, t, r, breaks, v_max=0.0):
    """Clearance.min_over_motion's checks and travel in one call: (L, bad, backwards) with L
    path_travel's plus v_max·|Δt| (obstacles that move at ≤ v_max m/s, scene/future.py), −inf
    at the segments that end at a break (a new path: no motion), bad the first row with an
    entry that is not finite (−1: none; L is then not computed) and backwards whether t
    decreases within a path. Breaks outside [1, rows) are skipped here (the caller rejects
    them)."""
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


@numba.njit(cache=True)
def anchor_bounds(Q, tau, anchors, r, v_max):
    """(rows,) Anchors.bound of each row i (at tau[i]; anchors: its rows [q_a, d_a, τ_a]): −inf
    without anchors, NaN for a row that is not finite."""
    rows, n = Q.shape
    P = np.full(rows, -math.inf)
    for i in range(rows):
        for a in range(anchors.shape[0]):
            lever = 0.0
            for j in range(n):
                lever += r[j] * abs(Q[i, j] - anchors[a, j])
            b = anchors[a, n] - lever
            if v_max > 0.0:
                b -= v_max * max(tau[i] - anchors[a, n + 1], 0.0)
            if b > P[i] or b != b:
                P[i] = b
                if b != b:
                    break
    return P


@numba.njit(cache=True)
def sparse_scan(L, P, D, above):
    """sparse_bound's walk over the rows, with D[row] a measured distance (NaN: not measured)
    and P lower bounds known without measuring (the anchors'; −inf: none): (best, best_row,
    next), next ≥ 0 the row that must be measured before the walk can go on (best and best_row
    are not the answer yet), −1 once it is done.

    A row not measured takes a bound where that is > `above`: the travel from the last row
    known (1-Lipschitz), else its prior. Should a segment next to such a row fall to ≤ `above`,
    the row is measured instead. So every term ≤ `above` at the end is one of rows measured,
    and since no term is larger than its exact value, the result is _min_rows' exactly when it
    is ≤ `above`, and a lower bound > `above` otherwise. Without priors this is sparse_bound
    exactly."""
    best, best_row, previous, anchor = math.inf, 0, math.inf, math.nan
    bounded_before = False
    for row in range(len(D)):
        back = L[row - 1] if row else -math.inf
        anchor = anchor - back if back > -math.inf else math.nan
        bounded = True
        if D[row] == D[row]:
            d, bounded = D[row], False
        elif anchor > above:
            d = anchor
        elif P[row] > above:
            d = P[row]
        else:
            return best, best_row, row
        anchor = d
        if d < best:
            best, best_row = d, row
        segment = 0.5 * (previous + d - back)
        if not segment > above:
            if bounded:
                return best, best_row, row
            if bounded_before:
                return best, best_row, row - 1
        if segment < best:
            best, best_row = segment, row - 1
        previous, bounded_before = d, bounded
    return best, best_row, -1


@numba.njit(cache=True)
def backward_bounds(L, P, D):
    """P with each row's bound from the measured rows after it on its path (D: NaN where not
    measured): d_i ≥ d_j − (L_i + … + L_{j−1}), the travel bound run backwards (1-Lipschitz
    either way; for moving obstacles the segment's L holds both ways, scene/future.py). A copy;
    P's NaN kept (a row that is not finite)."""
    out = P.copy()
    b = -math.inf
    for row in range(len(D) - 1, -1, -1):
        if D[row] == D[row] and D[row] > b:
            b = D[row]
        if b > out[row]:
            out[row] = b
        if row:
            b = b - L[row - 1] if L[row - 1] > -math.inf else -math.inf  # a break: a new path
    return out


class Unfinished(Exception):
    """The walk had a row left to measure past its clock's stop_at (a refinement out of time)."""


@dataclass
class WalkClock:
    """A walk's time (walk's `clock`). `stop_at` (time.perf_counter s; None: never): Unfinished
    with a row left to measure past it. `within`, set by the walk: (perf_counter, thread_time)
    s when a row it measured first came ≤ `above` (NaN too): from then the result is known to
    be ≤ above, whatever the rest gives (the trigger fires on it); None if none did."""

    stop_at: float | None = None
    within: tuple[float, float] | None = None


def walk(L, P, above: float, known: dict, measure, clock=None) -> tuple[float, int]:
    """sparse_scan to its end, measuring (measure(row): its distance, m) each row it asks for,
    into `known` (rows already in it are not measured again); (NaN, row) for a NaN distance.
    Rows known before the walk bound the rows before them too (backward_bounds): a path's rest,
    measured first (the trigger's _rests_first), spares the rows it clears. `clock`: a
    WalkClock, its stop_at kept and its `within` set."""
    D = np.full(len(P), math.nan)
    for row, d in known.items():
        D[row] = d
    if known:
        P = backward_bounds(L, P, D)
    while True:
        best, best_row, row = sparse_scan(L, P, D, above)
        if row < 0:
            return best, best_row
        if clock is not None and clock.stop_at is not None and time.perf_counter() > clock.stop_at:
            raise Unfinished
        D[row] = known[row] = d = measure(row)
        if clock is not None and clock.within is None and not d > above:
            clock.within = (time.perf_counter(), time.thread_time())
        if d != d:
            return math.nan, row


def warm_up(n: int) -> None:
    """Compiles (or loads from the cache) every function here for the argument types the
    trigger passes, the predictions' read-only arrays included: at construction, not at the
    first tick, whose time would otherwise count the compilation."""
    r, anchors = np.ones(n), np.zeros((1, n + 2))
    for writeable in (True, False):
        Q, V, t = np.zeros((2, n)), np.zeros((2, n)), np.zeros(2)
        for x in (Q, V, t):
            x.flags.writeable = writeable
        L = path_travel(Q, V, t, r)
        motion_travel(Q, V, t, r, NO_BREAKS)
        motion_travel(Q, V, t, r, NO_BREAKS, 1.0)
        P = anchor_bounds(Q, np.zeros(2), anchors, r, 0.0)
        sparse_scan(L, P, np.zeros(2), 0.0)
        backward_bounds(L, P, np.zeros(2))
