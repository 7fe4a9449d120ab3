"""The definition of d̂: every predicted row against every robot–obstacle pair, and the motion
bound between consecutive rows. Slow and obviously correct: the specification that the fast path
(bound.py) is held to (tests/test_reference.py).

For a prediction made at `now` with rows (t_i, q_i, q̇_i), i = 0 … N−1 (row 0 the state it starts
from, the last its rest; `breaks` start new, independent paths):

    d_i = min over pairs k of (distance_k(q_i, obstacles at pose_time_i) − offset_k,i)   (rows.py)
    L_i = Σ_j r_j·∫|q̇_j| dt + v_max·Δt_i   over rows i → i+1 on one path              (travel.py)
    bound = min( min_i d_i, min_i (d_i + d_{i+1} − L_i)/2 )
    d̂ = bound − noise margin                                      (safety/margin.py)

The guarantee. Along segment i no monitored point travels further than L_i − v_max·Δt_i and no
obstacle point further than v_max·Δt_i; the distance between two sets is 1-Lipschitz in their
points' positions, so after a travel λ ∈ [0, L_i], d ≥ max(d_i − λ, d_{i+1} − (L_i − λ)) ≥
(d_i + d_{i+1} − L_i)/2. Hence, if the arm follows the predicted path, its distance to the
obstacles stays ≥ bound all along it, between the rows too, provided that (1) ∫|q̇_j| between rows
is as travel.py takes it (exact while q̇_j keeps its sign; for a reversal, constant acceleration);
(2) the obstacles are fixed, move as known, or within their speed bounds; (3) every monitored
geometry lies within its bounding sphere (lever_arms.py). For a penetration the argument holds for
convex pairs; where the bound is positive the robot is clear, which is what the trigger needs.
How far the real arm departs from the prediction is the prediction's own error (docs/guarantee.md).
"""

from __future__ import annotations

import math

import numpy as np

from drake_brake.distance.clearance import Clearance
from drake_brake.distance.rows import RowTiming
from drake_brake.distance.travel import segment_travel


def reference_rows(clearance: Clearance, timing: RowTiming, Q, t, now: float) -> np.ndarray:
    """(N,) d_i: every pair measured at SceneGraph's poses (Clearance.every_pair)."""
    d = np.empty(len(Q))
    for i, (q, t_i) in enumerate(zip(Q, t, strict=True)):
        pairs = clearance.every_pair(q, time=timing.pose_time(now, float(t_i)))
        grown = timing.offset(float(t_i))
        d[i] = np.min(pairs - (0.0 if grown is None else grown), initial=math.inf)
    return d


def reference_bound(clearance: Clearance, timing: RowTiming, Q, V, t, breaks=(), *, now) -> float:
    """The bound (m) of the rows (t, Q, V) of a prediction made at `now` s: see the module. NaN if
    an entry is not finite or a pair's distance is NaN (the trigger brakes on NaN)."""
    Q, V, t = (np.asarray(x, dtype=float) for x in (Q, V, t))
    if not (np.isfinite(Q).all() and np.isfinite(V).all() and np.isfinite(t).all()):
        return math.nan
    d = reference_rows(clearance, timing, Q, t, now)
    L = segment_travel(Q, V, t, clearance.lever_arms, breaks, timing.v_max)
    joined = L > -math.inf
    segments = 0.5 * (d[:-1] + d[1:] - L)[joined]
    terms = np.concatenate([d, segments])
    return math.nan if np.isnan(terms).any() else float(terms.min())
