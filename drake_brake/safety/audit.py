"""The reference beside the fast path at every tick: the trigger's d̂ (bound.py) checked against
its definition (reference.py) on the prediction the trigger decided on.

The fast bound must equal the reference's wherever that is ≤ ε + margin, and be a lower bound
above ε + margin elsewhere, so both give the same decision. Equal means to TOLERANCE: the fast
path poses the robot by the compiled chain and coal converges from other poses, both exact to
rounding and coal's own tolerance (1e-9 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drake_brake.distance.bound import DistanceBound
from drake_brake.distance.reference import reference_bound

TOLERANCE = 1e-8  # m


@dataclass
class AuditReport:
    ticks: int = 0  # ticks checked
    decisions_differ: int = 0  # ticks whose fire / not-fire differed
    values_differ: int = 0  # ticks where the fast bound broke its contract (beyond TOLERANCE)
    max_difference_m: float = 0.0  # the largest |fast − reference| where the reference ≤ above
    first: str | None = None  # the first disagreement

    def as_dict(self) -> dict:
        return dict(vars(self))


class ReferenceAudit:
    """Checks each tick's fast bound against reference_bound on `bound`'s clearance and timing."""

    def __init__(self, bound: DistanceBound):
        self.bound = bound
        self.report = AuditReport()

    def check(self, t: float, prediction, now: float, d_hat: float, trigger) -> None:
        """One tick at `t`: `d_hat` the trigger's (m) for `prediction` made at `now`. Never
        raises: a reference that cannot be computed is recorded as a disagreement."""
        r = self.report
        margin = trigger.margin(prediction.stop_time)
        fast, threshold = d_hat + margin, trigger.threshold
        above = threshold + margin
        try:
            p, b = prediction, self.bound
            ref = reference_bound(b.clearance, b.timing, p.q, p.v, p.t, p.breaks, now=now)
        except Exception as e:  # reported, never raised into the tick
            ref = f"{type(e).__name__}: {e}"
        r.ticks += 1
        if isinstance(ref, str):
            ok, fires = False, (True, False)
        else:
            fires = (not fast - margin > threshold, not ref - margin > threshold)
            if ref <= above:
                ok = abs(fast - ref) <= TOLERANCE
                r.max_difference_m = max(r.max_difference_m, abs(fast - ref))
            elif math.isnan(ref):
                ok = math.isnan(fast)
            else:
                ok = above < fast <= ref + TOLERANCE
        r.decisions_differ += fires[0] != fires[1]
        r.values_differ += not ok
        if not ok and r.first is None:
            r.first = f"t = {t:.4f} s: fast {fast!r} m, reference {ref!r} m, above {above!r} m"
