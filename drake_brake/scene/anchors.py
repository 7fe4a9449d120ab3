"""Anchors: configurations measured at earlier ticks, kept as lower bounds on the distance to
fixed obstacles at any other configuration.

Moving the joints from q_a to q on a straight line moves no monitored point further than
Σ_j r_j |q_j − q_a,j| (r: Clearance.lever_arms, bounds over every configuration), and the
distance to a fixed obstacle is 1-Lipschitz in the points' positions, so

    d(q) ≥ max_a (d_a − Σ_j r_j |q_j − q_a,j|).

Consecutive ticks predict nearly the same stop (the start moves by one period of motion, a few
mm), so a row the motion bound cannot clear is mostly cleared by what the tick before measured,
and SceneGraph is asked only where d̂ could really reach ε. Only exact measurements become
anchors (a bound derived from one is weaker than the anchor itself).

Obstacles that move within speed bounds (scene/future.py's ``bounded`` mode): a row's distance
is to the obstacles' reachable set at τ = now + reaction_time + t_i, the set of where they can
be by then from where they were at `now`. A later tick's set at τ lies within the earlier one's
grown by v_max·max(0, τ − τ_a) (their poses now lie within the earlier poses grown by v_max
times the time between), so an anchor also carries its τ_a and bounds

    d(q, τ) ≥ d_a − Σ_j r_j |q_j − q_a,j| − v_max·max(0, τ − τ_a)

(v_max = 0 for fixed obstacles, τ unused). ``known`` mode is left out: its rows are measured
against known trajectories, which the speed bounds need not describe.

Kept in a Context as a fixed-size vector (the trigger's discrete state): ``slots`` rows of
[q (n), d, τ], the newest last; an empty slot has d = −inf (it bounds nothing).
"""

from __future__ import annotations

import math

import numpy as np

from drake_brake.errors import DrakeBrakeError

SLOTS = 8  # enough for the 1–3 configurations a tick near ε measures, and the tick before's


class Anchors:
    """A ring of measured (q, d, τ), read from and written back to a state vector."""

    def __init__(self, lever_arms, vector):
        self.r = np.asarray(lever_arms, dtype=float)
        n = len(self.r)
        self.rows = np.array(vector, dtype=float).reshape(-1, n + 2)
        self.changed = False  # whether add() kept anything (the state needs writing back)

    @staticmethod
    def empty(n: int, slots: int = SLOTS) -> np.ndarray:
        """The state vector of a ring that holds nothing."""
        if not (isinstance(slots, int) and slots > 0):
            raise DrakeBrakeError(f"anchors: slots must be an integer >= 1, got {slots}")
        rows = np.zeros((slots, n + 2))
        rows[:, n] = -math.inf
        return rows.ravel()

    def bound(self, q, tau: float = 0.0, v_max: float = 0.0) -> float:
        """A lower bound on d(q) (at τ s, the obstacles moving at ≤ v_max m/s), m: −inf when
        nothing bounds it; NaN if q is not finite."""
        n = len(self.r)
        Q, d, t = self.rows[:, :n], self.rows[:, n], self.rows[:, n + 1]
        moved = v_max * np.maximum(tau - t, 0.0) if v_max > 0.0 else 0.0
        return float(np.max(d - np.abs(Q - q) @ self.r - moved))

    def add(self, q, d: float, tau: float = 0.0) -> None:
        """Keeps an exact measurement d = d(q) (at τ; the oldest one goes)."""
        if not math.isfinite(d):
            return  # inf: nothing within reach of the query; NaN: never a bound
        n = len(self.r)
        self.rows[:-1] = self.rows[1:]
        self.rows[-1, :n], self.rows[-1, n], self.rows[-1, n + 1] = q, d, tau
        self.changed = True

    def vector(self) -> np.ndarray:
        return self.rows.ravel()
