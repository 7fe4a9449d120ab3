"""The fast path of d̂'s bound (reference.py's definition): the same decision, sooner.

Three things spare measurements, each exact where the bound is ≤ `above` (ε + the noise margin):

- within a row, the pairs are measured in the order of their lower bounds, until none can be
  closer (Clearance.distance);
- across rows, the sparse walk (walk.py) measures a row only where no travel bound from a
  measured row keeps it above `above`;
- across ticks, anchors (anchors.py: configurations measured at earlier ticks) bound rows too,
  and each path's rest, where the anchors do not clear it, is measured first: a rest within
  `above` decides the tick (it fires) whatever the rest of the path gives, and the rows measured
  then bound the rows before them.

The result is the reference's bound exactly when that is ≤ `above`, and a lower bound > `above`
otherwise; `above` = inf measures every row that can change it (the exact bound).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from drake_brake.distance import anchors as ring
from drake_brake.distance.clearance import Clearance
from drake_brake.distance.rows import RowTiming
from drake_brake.distance.travel import NO_BREAKS, motion_travel, motion_travel_numpy
from drake_brake.distance.walk import Clock, walk
from drake_brake.distance.walk import warm_up as warm_up_walk
from drake_brake.errors import DrakeBrakeError


@dataclass(frozen=True)
class BoundResult:
    value: float  # m: the bound (NaN: cannot be computed, or unfinished)
    row: int  # where it is attained (or the offending row)
    measured: tuple[tuple[int, float], ...] = ()  # (row, exact distance) measured, in order
    decided_at: tuple[float, float] | None = None  # clock when known to be ≤ above (walk.py)
    finished: bool = True  # False: abandoned at stop_at
    anchors: np.ndarray | None = None  # the ring with this call's measurements added


class DistanceBound:
    """d̂'s bound for a predicted path (see the module), on ``clearance`` with ``timing``."""

    def __init__(self, *, clearance: Clearance, timing: RowTiming, compiled: bool = True):
        # bounded grows each pair by its rate; fixed and known need none (v_max at most).
        allowed = (len(clearance.pairs),) if timing.mode == "bounded" else (0, len(clearance.pairs))
        if len(timing.rates) not in allowed:
            raise DrakeBrakeError(
                f"DistanceBound: timing.rates needs one speed per pair ({len(clearance.pairs)}),"
                f" got {len(timing.rates)}"
            )
        self.clearance, self.timing, self.compiled = clearance, timing, bool(compiled)
        self.n = clearance.n
        self._travel = motion_travel if self.compiled else motion_travel_numpy
        self._bounds = ring.bounds if self.compiled else ring.bounds_numpy
        if self.compiled:
            warm_up_walk(self.n)

    @property
    def keeps_anchors(self) -> bool:
        """Whether a row measured at one tick bounds rows of later ticks (not ``known``)."""
        return self.timing.mode != "known"

    def empty_anchors(self) -> np.ndarray:
        return ring.empty(self.n)

    def travel(self, Q, V, t, breaks: Sequence[int]) -> tuple[np.ndarray, int]:
        """(L, bad): travel.py's L_i, or bad ≥ 0 the first row not finite (L empty)."""
        for b in breaks:  # (motion_travel skips those outside, these are refused)
            if not (isinstance(b, int | np.integer) and 0 < b < len(Q)):
                raise DrakeBrakeError(
                    f"prediction: breaks must be row indices in [1, {len(Q) - 1}], got {b!r}"
                )
        breaks = np.array(breaks, dtype=np.int64) if len(breaks) else NO_BREAKS
        L, bad, backwards = self._travel(
            Q, V, t, self.clearance.lever_arms, breaks, self.timing.v_max
        )
        if bad < 0 and backwards:
            raise DrakeBrakeError("prediction: t must not decrease within a path")
        return L, int(bad)

    def measure(self, q, now: float, t_i: float) -> float:
        """One row's distance d_i, m (rows.py)."""
        timing = self.timing
        return self.clearance.distance(
            q, time=timing.pose_time(now, t_i), offset=timing.offset(t_i)
        )

    def __call__(
        self,
        Q,
        V,
        t,
        breaks: Sequence[int] = (),
        *,
        now: float,
        above: float,
        anchors: np.ndarray | None = None,
        clock: Clock | None = None,
        stop_at: float | None = None,
        decide: float | None = None,
    ) -> BoundResult:
        """The bound of the rows (t, Q, V) of a prediction made at `now` s: reference.py's where
        it is ≤ `above` (m), a lower bound > `above` elsewhere. `anchors`: a ring (anchors.py)
        held from earlier ticks (only if keeps_anchors); the result carries it with this call's
        measurements. `decide` (m, ≤ above; default above): the decision's threshold, when a
        measured row within it decides the tick (decided_at). `clock`, `stop_at`: walk.py's."""
        decide = above if decide is None else decide
        Q, V, t = (np.asarray(x, dtype=float) for x in (Q, V, t))
        if Q.ndim != 2 or Q.shape[1] != self.n or len(Q) == 0 or V.shape != Q.shape:
            raise DrakeBrakeError(
                f"prediction: Q (N ≥ 1, {self.n}) and V like it, got {Q.shape}, {V.shape}"
            )
        if t.shape != Q.shape[:1]:
            raise DrakeBrakeError(f"prediction: t must have shape ({len(Q)},), got {t.shape}")
        L, bad = self.travel(Q, V, t, breaks)
        if bad >= 0 or not math.isfinite(now):
            return BoundResult(math.nan, max(bad, 0), anchors=anchors)
        use_anchors = anchors is not None and self.keeps_anchors and math.isfinite(above)
        tau = self.timing.anchor_times(now, t) if use_anchors else None
        P = np.full(len(Q), -math.inf)
        if use_anchors:
            P = self._bounds(Q, tau, ring.rows_of(anchors, self.n), self.clearance.lever_arms,
                             self.timing.v_max)  # fmt: skip
        known, decided_at = {}, None
        if use_anchors:
            known, decided_at = self._rests_first(Q, t, breaks, P, now, above, decide, clock)

        def measure(row: int) -> float:
            return self.measure(Q[row], now, float(t[row]))

        result = walk(
            L, P, above, known, measure, clock=clock, stop_at=stop_at, decide=decide,
            compiled=self.compiled,
        )  # fmt: skip
        measured = (*known.items(), *result.measured)
        kept = ring.with_measured(anchors, self.n, measured, Q, tau) if use_anchors else anchors
        return BoundResult(
            result.value,
            result.row,
            measured,
            decided_at or result.decided_at,
            result.finished,
            kept,
        )

    def _rests_first(self, Q, t, breaks, P, now, above, decide, clock):
        """({row: d} of each path's rest the priors do not keep above `above`, measured until
        one is within `decide`; the clock then, or None)."""
        known = {}
        for row in [b - 1 for b in breaks] + [len(Q) - 1]:
            if P[row] > above:
                continue
            d = known[row] = self.measure(Q[row], now, float(t[row]))
            if not d > decide:  # NaN too: the tick fires
                return known, clock() if clock is not None else None
        return known, None

    def warm_up(self, Q, V, t, breaks: Sequence[int] = ()) -> None:
        """Bounds a prediction once and measures every pair, so that no one-time cost (a first
        query, a first coal shape pair) comes in a run's first tick."""
        self(Q, V, t, breaks, now=0.0, above=math.inf)
        self.clearance.warm_up(np.asarray(Q, dtype=float)[-1])
