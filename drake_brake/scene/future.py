"""The predicted braking path against obstacles that move (issue 11): where they will be.

Row i of a prediction made at time `now` is the arm at now + latency + t_i (the state estimator
predicts from the state the torque will meet, `latency` s ahead; t_i from 0, Prediction.t). Two
modes, the scenario's scene.moving_mode:

- ``known``: the obstacles' trajectories are known to the safety layer; row i is measured against
  the obstacles posed at now + latency + t_i (Clearance.set_time: the model's ObstaclePoses).
- ``bounded``: only their pose now and a speed bound v_max per obstacle are known; row i is
  measured against the obstacles where they are now, each grown by v_max·(t_i + reaction_time),
  reaction_time = latency + one control period (the pose is the one at the tick, and the arm runs
  its nominal motion for a tick before the next decision). Growing a convex shape by r lowers
  every positive distance to it by exactly r, so d_i = min over pairs (d_pair − r_obstacle): the
  reachable set of a point moving at ≤ v_max, what ISO/TS 15066 calls the human's approach S_h.

Between rows (the lever-arm bound of Clearance.min_over_motion): over segment i no robot point
travels further than L_i and no obstacle point (or the grown obstacle's surface) further than
v_max·Δt_i, so the distance is 1-Lipschitz in both and, at any instant of the segment,
d ≥ (d_i + d_{i+1} − L_i − v_max·Δt_i)/2, v_max the largest of the moving obstacles' bounds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene.clearance import Clearance
from drake_brake.scene.scan import NO_BREAKS, anchor_bounds, motion_travel, walk

MODES = ("known", "bounded")


class FutureClearance:
    """d̂ of a predicted path when obstacles move: each row against the obstacles at its time
    (``known``) or their reachable set (``bounded``); see the module. ``speed_bounds``: m/s per
    moving obstacle geometry (world.MovingObstacles.speed_bounds); ``latency`` s, ≥ 0;
    ``reaction_time`` s, ≥ latency."""

    def __init__(
        self,
        *,
        clearance: Clearance,
        speed_bounds: dict,
        mode: str,
        latency: float,
        reaction_time: float,
    ):
        if mode not in MODES:
            raise DrakeBrakeError(
                f"scene.moving_mode: unknown '{mode}'; allowed: {', '.join(MODES)}"
            )
        if not (math.isfinite(latency) and latency >= 0 and reaction_time >= latency):
            raise DrakeBrakeError(
                f"FutureClearance: need 0 ≤ latency ≤ reaction_time (s), got {latency}, "
                f"{reaction_time}"
            )
        if any(not (math.isfinite(v) and v >= 0) for v in speed_bounds.values()):
            raise DrakeBrakeError(
                f"FutureClearance: speed bounds must be ≥ 0 m/s, got {speed_bounds}"
            )
        self.clearance = clearance
        self.speed_bounds = dict(speed_bounds)
        self.mode = mode
        self.latency = float(latency)
        self.reaction_time = float(reaction_time)
        self.v_max = max(self.speed_bounds.values(), default=0.0)  # m/s, between rows
        self._rates = clearance.pair_offsets(self.speed_bounds)  # m/s per pair: its growth
        self._still = np.zeros_like(self._rates)  # ``known`` mode: no growth

    def row_distance(self, q, now: float, t_i: float, bound: float = math.inf) -> float:
        """m: the signed distance bound of the arm at q, t_i s into a prediction made at `now`
        (only what is below `bound` counts: inf if nothing is)."""
        if self.mode == "known":
            self.clearance.set_time(now + self.latency + t_i)
            return self.clearance.min_grown(q, self._still, bound)
        self.clearance.set_time(now)
        return self.clearance.min_grown(q, self._rates * (self.reaction_time + t_i), bound)

    def min_over_motion(
        self,
        Q,
        V,
        t,
        breaks: Sequence[int] = (),
        *,
        now: float,
        above: float | None = None,
        anchors=None,
        known: dict[int, float] | None = None,
        clock=None,
    ) -> tuple[float, int]:
        """(d̂, row) as Clearance.min_over_motion, for obstacles that move (the module's bound),
        rows culled as there (Clearance._min_rows' argument, with L_i + v_max·Δt_i); NaN and
        the first offending row if an entry is not finite. `above` (m) as there: only the rows
        the motion bound cannot keep above it are measured (clearance.sparse_bound's walk, with the
        same L_i: d_{i+1} ≥ d_i − L_i holds for moving obstacles too), the result exact when
        ≤ `above`, else a lower bound > `above`. `anchors` (scene/anchors.py; ``bounded`` mode
        only, with `above`): rows measured at earlier ticks, against the reachable sets of
        their own τ, spare the rows they bound above `above`; this call's are added. `known`
        (with `above`): rows already measured at `now` (row -> distance), not measured again.
        `clock`: as Clearance.min_over_motion's."""
        Q, V, t = (np.asarray(x, dtype=float) for x in (Q, V, t))
        if Q.ndim != 2 or len(Q) == 0 or V.shape != Q.shape or t.shape != Q.shape[:1]:
            raise DrakeBrakeError(
                f"FutureClearance: Q (N ≥ 1, n), V like Q and t (N,), got {Q.shape}, "
                f"{V.shape}, {t.shape}"
            )
        for b in breaks:
            if not (isinstance(b, int | np.integer) and 0 < b < len(Q)):
                raise DrakeBrakeError(
                    f"FutureClearance: breaks must be row indices in [1, {len(Q) - 1}], got {b!r}"
                )
        # The lever-arm travel plus v_max·Δt, −inf where a break starts a new path (no motion
        # joins it), with the checks, in one compiled call.
        L, bad, _ = motion_travel(
            Q, V, t, self.clearance.lever_arms,
            np.array(breaks, dtype=np.int64) if len(breaks) else NO_BREAKS, self.v_max,
        )  # fmt: skip
        if bad >= 0 or not math.isfinite(now):
            return math.nan, max(int(bad), 0)
        if above is not None and math.isfinite(above):

            def measure(row: int) -> float:
                return self.row_distance(Q[row], now, float(t[row]))

            # Exact where ≤ above (scan.sparse_scan), a lower bound > above elsewhere.
            known = {} if known is None else known
            return self._sparse_bound(Q, t, L, now, float(above), known, measure, anchors, clock)
        return self._min_rows(Q, t, L.tolist(), now)

    def _sparse_bound(self, Q, t, L, now, above, known, measure, anchors, clock=None):
        """sparse_bound, compiled (scan.walk), with the anchors' bounds (``bounded`` mode)."""
        if anchors is None or self.mode != "bounded":
            return walk(L, np.full(len(Q), -math.inf), above, known, measure, clock)
        tau = now + self.reaction_time + t  # the time each row's reachable set stands for
        P = anchor_bounds(Q, tau, anchors.rows, self.clearance.lever_arms, self.v_max)
        try:
            return walk(L, P, above, known, measure, clock)
        finally:  # unfinished too: what was measured is exact
            for row, d in known.items():
                anchors.add(Q[row], d, tau[row])

    def _min_rows(self, Q, t, L: list[float], now: float) -> tuple[float, int]:
        """min(min_i d_i, min_i (d_i + d_{i+1} − L_i)/2), each row measured only below the
        limit past which it cannot change the result (the argument of Clearance._min_rows)."""
        best, best_row, previous = math.inf, 0, math.inf
        reach = [-math.inf, *L, -math.inf]
        for row, (q, t_i) in enumerate(zip(Q, t, strict=True)):
            back, ahead = reach[row], reach[row + 1]
            limit = max(best, 2.0 * best + back - previous, best + ahead)
            d = self.row_distance(q, now, float(t_i), limit)
            if d != d:
                return math.nan, row
            d = min(d, limit)
            if d < best:
                best, best_row = d, row
            segment = 0.5 * (previous + d - back)
            if segment < best:
                best, best_row = segment, row - 1
            previous = d
        return best, best_row
