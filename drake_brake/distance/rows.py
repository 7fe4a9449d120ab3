"""How each row of a predicted braking path is measured: against the obstacles where they can be
when the arm is there.

Row i of a prediction made at time `now` is the arm t_i s after braking starts, at
now + latency + t_i (the state estimator predicts from the state the torque will meet, `latency`
s ahead). Per obstacle kind (scene.moving_mode where obstacles move):

- ``fixed``: no obstacle moves; row i is the distance at q_i.
- ``known``: the obstacles' trajectories are known to the safety layer; row i is measured
  against them posed at now + latency + t_i.
- ``bounded``: only their pose now and a speed bound v_k per obstacle are known; row i is
  measured against them where they are now, each grown by v_k·(reaction_time + t_i),
  reaction_time = latency + one control period (the pose is the one at the tick, and the arm
  runs its nominal motion for a tick before the next decision). Growing a convex shape by r
  lowers every positive distance to it by exactly r, so d_i = min over pairs (d_pair − r_k): the
  reachable set of a point moving at ≤ v_k, what ISO/TS 15066 calls the human's approach S_h.

Between rows, obstacles that move (known or bounded) travel at most v_max·Δt_i, v_max the
largest speed bound (travel.py adds it to the arm's travel L_i).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_brake.errors import DrakeBrakeError

MODES = ("known", "bounded")


@dataclass(frozen=True)
class RowTiming:
    """Where the obstacles are for each row (see the module)."""

    mode: str = "fixed"  # fixed, known or bounded
    latency: float = 0.0  # s, ≥ 0: how far ahead of the tick the prediction starts
    reaction_time: float = 0.0  # s, ≥ latency: a bounded obstacle's head start
    # m/s per pair (Clearance.rates): each pair's obstacle speed bound; empty when fixed.
    rates: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v_max: float = 0.0  # m/s, the largest of them: obstacle travel between rows

    def __post_init__(self):
        if self.mode not in ("fixed", *MODES):
            raise DrakeBrakeError(
                f"scene.moving_mode: unknown '{self.mode}'; allowed: {', '.join(MODES)}"
            )
        valid = math.isfinite(self.latency) and 0 <= self.latency <= self.reaction_time
        if not (valid and math.isfinite(self.reaction_time)):
            raise DrakeBrakeError(
                f"row timing: need 0 ≤ latency ≤ reaction_time (s), got {self.latency}, "
                f"{self.reaction_time}"
            )
        rates = np.asarray(self.rates, dtype=float)
        if not (np.all(np.isfinite(rates)) and np.all(rates >= 0)):
            raise DrakeBrakeError(f"row timing: speed bounds must be ≥ 0 m/s, got {rates}")
        object.__setattr__(self, "rates", rates)
        object.__setattr__(self, "v_max", float(rates.max(initial=0.0)))

    @property
    def moving(self) -> bool:
        return self.mode != "fixed"

    def pose_time(self, now: float, t_i: float) -> float:
        """s: the time the obstacles are posed at for row i (fixed: any; 0)."""
        if self.mode == "known":
            return now + self.latency + t_i
        return now if self.mode == "bounded" else 0.0

    def offset(self, t_i: float) -> np.ndarray | None:
        """m per pair: how far row i's obstacles are grown (None: not grown)."""
        if self.mode != "bounded":
            return None
        return self.rates * (self.reaction_time + t_i)

    def anchor_times(self, now: float, t: np.ndarray) -> np.ndarray | None:
        """s per row: the time each row's measurement stands for, for anchors (anchors.py);
        None where a row's measurement bounds no other tick's (``known``: the trajectories
        need not keep to the speed bounds)."""
        if self.mode == "known":
            return None
        if self.mode == "fixed":
            return np.zeros(len(t))
        return now + self.reaction_time + np.asarray(t, dtype=float)
