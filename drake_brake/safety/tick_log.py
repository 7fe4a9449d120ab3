"""What the trigger's ticks cost and what failed in them: a report for the run's summary.

Kept on the system, not in a Context: nothing decides on it (the decisions and what the next
tick needs are the trigger's discrete state).
"""

from __future__ import annotations

from drake_brake.systems.failsafe import FailureLog


class TickLog:
    """Failures (d̂ that could not be computed: the trigger fired on them), and the ticks whose
    prediction and d̂ together took longer than the period: in wall time (``overruns``) and, of
    those, in the thread's CPU time too (``cpu_overruns``; the rest are the machine's stalls,
    which a deadline counts as a real-time controller would not see them)."""

    def __init__(self, period: float):
        self.period = float(period)
        self.failures = FailureLog()
        self.overruns = FailureLog()
        self.cpu_overruns = FailureLog()

    def tick(self, t: float, wall: float, cpu: float) -> None:
        """Records a tick at `t` that took `wall` (and `cpu`) s; NaN (nothing made) records none."""
        if wall > self.period:
            self.overruns.record(
                t, f"the tick took {1e3 * wall:.3f} ms ({1e3 * cpu:.3f} ms of CPU time)"
            )
            if cpu > self.period:
                self.cpu_overruns.record(t, f"{1e3 * cpu:.3f} ms of CPU")
