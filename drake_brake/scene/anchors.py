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

Kept in a Context as a fixed-size vector (the trigger's discrete state): ``slots`` rows of
[q (n), d], the newest last; an empty slot has d = −inf (it bounds nothing).
"""

from __future__ import annotations

import math

import numpy as np

from drake_brake.errors import DrakeBrakeError

SLOTS = 8  # enough for the 1–3 configurations a tick near ε measures, and the tick before's


class Anchors:
    """A ring of measured (q, d), read from and written back to a state vector."""

    def __init__(self, lever_arms, vector):
        self.r = np.asarray(lever_arms, dtype=float)
        n = len(self.r)
        self.rows = np.array(vector, dtype=float).reshape(-1, n + 1)
        self.changed = False  # whether add() kept anything (the state needs writing back)

    @staticmethod
    def empty(n: int, slots: int = SLOTS) -> np.ndarray:
        """The state vector of a ring that holds nothing."""
        if not (isinstance(slots, int) and slots > 0):
            raise DrakeBrakeError(f"anchors: slots must be an integer >= 1, got {slots}")
        rows = np.zeros((slots, n + 1))
        rows[:, n] = -math.inf
        return rows.ravel()

    def bound(self, q) -> float:
        """A lower bound on d(q), m (−inf when nothing bounds it; NaN if q is not finite)."""
        n = len(self.r)
        return float(np.max(self.rows[:, n] - np.abs(self.rows[:, :n] - q) @ self.r))

    def add(self, q, d: float) -> None:
        """Keeps an exact measurement d = d(q) (the oldest one goes)."""
        if not math.isfinite(d):
            return  # inf: nothing within reach of the query; NaN: never a bound
        self.rows[:-1] = self.rows[1:]
        self.rows[-1, :-1], self.rows[-1, -1] = q, d
        self.changed = True

    def vector(self) -> np.ndarray:
        return self.rows.ravel()
