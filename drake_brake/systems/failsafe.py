"""What the safety layer's systems share when something in them fails: the exceptions their
fail-safes catch, and a log of the failures for the run's summary."""

from __future__ import annotations

# pydrake turns a failed internal assertion (e.g. SetPositions' AllFinite) into SystemExit,
# which `except Exception` does not catch: a fail-safe catches both. (A SIGTERM is neither: the
# command's Terminated unwinds through them.)
SAFETY_ERRORS = (Exception, SystemExit)


class FailureLog:
    """The failures of one system since its construction: how many, and the first (time and
    message). Kept on the system, not in a Context: a report, not state the dynamics read."""

    def __init__(self):
        self.count = 0
        self.first: str | None = None
        self.first_time: float | None = None  # s, simulated

    def record(self, t: float, error) -> None:
        self.count += 1
        if self.first is None:
            text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
            self.first = f"t = {t:.4f} s: {text}"
            self.first_time = float(t)

    def summary(self) -> dict | None:
        """{"count", "first"} (None without a failure)."""
        return {"count": self.count, "first": self.first} if self.count else None
