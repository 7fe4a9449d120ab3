"""The sparse walk: the reference bound's value (reference.py) from as few measured rows as
decide it.

The reference needs every row's distance d_i. Along a joined path no monitored point travels
further than L_a + … + L_{i−1} from row a to row i (travel.py), so d_i ≥ d_a − that travel
(1-Lipschitz, either way along the path); a prior P_i (anchors.py: earlier ticks' measurements)
bounds d_i too. Only whether the bound exceeds `above` (ε + the noise margin) decides the tick,
so a row is measured only where no bound keeps it above `above`:

    a row not measured takes a bound > `above` (the travel from the last row known, else its
    prior); should a segment next to such a row fall to ≤ `above`, the row is measured instead.

Every term ≤ `above` at the end is then one of measured rows, and no term is larger than its
exact value, so the result is the reference's exactly when it is ≤ `above`, and a lower bound
> `above` otherwise. With `above` = inf every row is measured: the reference's value.

sparse_scan is one pass of that walk over what is known so far; walk() measures the rows it asks
for until it is done. Rows known before the walk bound the rows before them too
(backward_bounds). Each kernel is one Python function, compiled with numba for the hot path and
run as it is without (``compiled=False``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numba
import numpy as np

import drake_brake.kernel  # noqa: F401  (before any njit: the keyed numba cache)


def _sparse_scan(L, P, D, above):
    """One pass: (best, best_row, next), next ≥ 0 the row to measure before the walk can go on
    (best is not the answer yet), −1 once done. D[row]: a measured distance (NaN: not
    measured); P: priors (−inf: none)."""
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
        segment = 0.5 * (previous + d - back)  # +inf when not joined
        if not segment > above:
            if bounded:
                return best, best_row, row
            if bounded_before:
                return best, best_row, row - 1
        if segment < best:
            best, best_row = segment, row - 1
        previous, bounded_before = d, bounded
    return best, best_row, -1


def _backward_bounds(L, P, D):
    """P with each row's bound from the measured rows after it on its path: d_i ≥ d_j −
    (L_i + … + L_{j−1}). A copy; P's NaN kept (a row that is not finite)."""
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


sparse_scan = numba.njit(cache=True)(_sparse_scan)
backward_bounds = numba.njit(cache=True)(_backward_bounds)

Clock = Callable[[], tuple[float, float]]  # (wall, CPU) s: time.perf_counter, time.thread_time


@dataclass(frozen=True)
class WalkResult:
    value: float  # m: the bound (NaN: a NaN distance, or unfinished)
    row: int  # the row (or segment's first row) where it is attained
    measured: tuple[tuple[int, float], ...]  # (row, exact distance) measured by this walk, in order
    # The clock's reading when a measured row first came ≤ `decide` (NaN too): from then the
    # result is known to be ≤ it whatever the rest gives (the tick fires). None if none did.
    decided_at: tuple[float, float] | None = None
    finished: bool = True  # False: abandoned at stop_at with a row left to measure


def walk(
    L: np.ndarray,
    P: np.ndarray,
    above: float,
    known: Mapping[int, float],
    measure: Callable[[int], float],
    *,
    clock: Clock | None = None,
    stop_at: float | None = None,
    decide: float | None = None,
    compiled: bool = True,
) -> WalkResult:
    """sparse_scan to its end, measuring (measure(row): its distance, m) each row it asks for;
    rows in `known` (measured before, exact) are not measured again. `decide` (m, ≤ above; by
    default above): the decision's threshold, for decided_at. With `stop_at` (a wall time of
    `clock`'s) a walk with a row left past it is abandoned (finished False)."""
    decide = above if decide is None else decide
    scan, backward = (
        (sparse_scan, backward_bounds) if compiled else (_sparse_scan, _backward_bounds)
    )
    D = np.full(len(P), math.nan)
    for row, d in known.items():
        D[row] = d
    if known:
        P = backward(L, P, D)
    measured, decided_at = [], None
    while True:
        best, best_row, row = scan(L, P, D, above)
        if row < 0:
            return WalkResult(best, best_row, tuple(measured), decided_at)
        if stop_at is not None and clock()[0] > stop_at:
            return WalkResult(math.nan, row, tuple(measured), decided_at, finished=False)
        D[row] = d = measure(row)
        measured.append((row, d))
        if decided_at is None and not d > decide and clock is not None:
            decided_at = clock()
        if d != d:
            return WalkResult(math.nan, row, tuple(measured), decided_at)


def warm_up(n: int) -> None:
    """Compiles (or loads from the cache) the kernels for the argument types the trigger passes,
    read-only arrays included (the predictions', and the anchors' ring as the Context holds it;
    a ring just measured is writeable): at construction, not at the first tick."""
    from drake_brake.distance import anchors, travel

    r, held, kept = np.ones(n), np.zeros((1, n + 2)), np.zeros((1, n + 2))
    held.flags.writeable = False
    for writeable in (True, False):
        Q, V, t = np.zeros((2, n)), np.zeros((2, n)), np.zeros(2)
        for x in (Q, V, t):
            x.flags.writeable = writeable
        L = travel.path_travel(Q, V, t, r)
        travel.motion_travel(Q, V, t, r, travel.NO_BREAKS)
        travel.motion_travel(Q, V, t, r, travel.NO_BREAKS, 1.0)
        P = anchors.bounds(Q, np.zeros(2), held, r, 0.0)
        P = anchors.bounds(Q, np.zeros(2), kept, r, 0.0)
        sparse_scan(L, P, np.zeros(2), 0.0)
        backward_bounds(L, P, np.zeros(2))
