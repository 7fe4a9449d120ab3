"""Anchors: configurations measured at earlier ticks, kept as lower bounds on the distance at
any other configuration.

Moving the joints from q_a to q on a straight line moves no monitored point further than
Σ_j r_j |q_j − q_a,j| (r: lever_arms.py, bounds over every configuration), and the distance to a
fixed obstacle is 1-Lipschitz in the points' positions, so

    d(q) ≥ max_a (d_a − Σ_j r_j |q_j − q_a,j|).

Consecutive ticks predict nearly the same stop (the start moves by one period of motion), so a
row the motion bound cannot clear is mostly cleared by what the tick before measured. Only exact
measurements become anchors (a bound derived from one is weaker than the anchor itself).

Obstacles that move within speed bounds (rows.py's ``bounded``): a row's distance is to the
obstacles' reachable set at τ = now + reaction_time + t_i. A later tick's set at τ lies within
the earlier one's grown by v_max·max(0, τ − τ_a), so an anchor carries its τ_a and bounds

    d(q, τ) ≥ d_a − Σ_j r_j |q_j − q_a,j| − v_max·max(0, τ − τ_a)

(v_max = 0 and τ = 0 for fixed obstacles). ``known`` obstacles have no anchors: their rows are
measured against known trajectories, which the speed bounds need not describe.

Kept in a Context as a fixed-size vector (the trigger's discrete state): SLOTS rows of
[q (n), d, τ], the newest last; an empty slot has d = −inf (it bounds nothing). bounds_numpy is
the reference of the compiled bounds.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import drake_brake.kernel  # noqa: F401  (before any njit: the keyed numba cache)
from drake_brake.errors import DrakeBrakeError

SLOTS = 8  # enough for the few configurations a tick near ε measures, and the tick before's


def empty(n: int, slots: int = SLOTS) -> np.ndarray:
    """The state vector of a ring that holds nothing, (slots·(n + 2),)."""
    if not (isinstance(slots, int) and slots > 0):
        raise DrakeBrakeError(f"anchors: slots must be an integer >= 1, got {slots}")
    rows = np.zeros((slots, n + 2))
    rows[:, n] = -math.inf
    return rows.ravel()


def rows_of(vector: np.ndarray, n: int) -> np.ndarray:
    """The ring's rows [q, d, τ], (slots, n + 2): a view of `vector`."""
    return np.asarray(vector, dtype=float).reshape(-1, n + 2)


def with_measured(vector: np.ndarray, n: int, measured, Q, tau) -> np.ndarray:
    """A new ring: `vector`'s with the exact measurements `measured` [(row, d)] of rows Q[row]
    at tau[row] added in order, the oldest going (a non-finite d bounds nothing: skipped);
    `vector` itself when nothing is added."""
    if not any(math.isfinite(d) for _, d in measured):
        return vector
    rows = rows_of(vector, n).copy()
    for row, d in measured:
        if not math.isfinite(d):
            continue
        rows[:-1] = rows[1:]
        rows[-1, :n], rows[-1, n], rows[-1, n + 1] = Q[row], d, tau[row]
    return rows.ravel()


def bounds_numpy(Q, tau, anchors, r, v_max):
    """(rows,) the best anchor bound of each row i of Q at tau[i]: −inf without anchors, NaN
    for a row that is not finite."""
    n = Q.shape[1]
    if len(anchors) == 0:
        return np.full(len(Q), -math.inf)
    # (rows, anchors), summed in joint order as the compiled loop sums.
    lever = sum(r[j] * np.abs(Q[:, None, j] - anchors[None, :, j]) for j in range(n))
    moved = v_max * np.maximum(tau[:, None] - anchors[None, :, n + 1], 0.0) if v_max > 0 else 0.0
    b = anchors[None, :, n] - lever - moved
    P = np.max(b, axis=1)
    P[np.isnan(b).any(axis=1)] = math.nan
    return P


@numba.njit(cache=True)
def bounds(Q, tau, anchors, r, v_max):
    """bounds_numpy, compiled (the trigger's hot path)."""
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
