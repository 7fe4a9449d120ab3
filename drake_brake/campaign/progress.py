"""The campaign's progress bar on stderr: one line, redrawn with '\\r' on a terminal (a new
line every `every` s otherwise, so that a log file stays readable)."""

from __future__ import annotations

import sys
import time

WIDTH = 30  # characters of the bar


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class ProgressBar:
    """done/total runs, collisions and errors of the guarded runs so far, and an ETA from the
    runs done by this invocation (resumed runs count as done, not towards the rate)."""

    def __init__(self, *, stream=None, every: float = 10.0):
        self.stream = stream if stream is not None else sys.stderr
        self.every = every
        self._tty = getattr(self.stream, "isatty", lambda: False)()
        self._start = time.perf_counter()
        self._last = -float("inf")
        self._shown = ""

    def line(self, *, done: int, total: int, resumed: int, collisions: int, errors: int) -> str:
        fraction = done / total if total else 1.0
        filled = int(WIDTH * fraction)
        new = done - resumed
        elapsed = time.perf_counter() - self._start
        eta = _duration(elapsed / new * (total - done)) if new > 0 else "?"
        return (
            f"[{'#' * filled}{'.' * (WIDTH - filled)}] {done}/{total} runs"
            f"{f' ({resumed} resumed)' if resumed else ''}, {collisions} collisions, "
            f"{errors} errors, {_duration(elapsed)} elapsed, ETA {eta}"
        )

    def update(self, *, final: bool = False, **counts) -> None:
        now = time.perf_counter()
        if not final and not self._tty and now - self._last < self.every:
            return
        text = self.line(**counts)
        if final and not self._tty and text == self._shown:
            return
        self._last, self._shown = now, text
        if self._tty:
            self.stream.write("\r" + text + ("\n" if final else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
