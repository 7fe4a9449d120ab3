"""The clock the safety layer times its ticks with (the predictor, the trigger), injected so
that tests can drive it.

A reading is (wall, CPU) s: time.perf_counter, what a real-time deadline is about, and the
thread's CPU time, which tells a tick that computed too long from one the machine stalled
(another process, the hypervisor).
"""

from __future__ import annotations

import time
from collections.abc import Callable

Clock = Callable[[], tuple[float, float]]


def system_clock() -> tuple[float, float]:
    """(time.perf_counter(), time.thread_time()), s."""
    return time.perf_counter(), time.thread_time()


class ManualClock:
    """A clock that moves only when told: each reading advances it by `step` (s, wall and CPU
    alike) after returning, or by what `advance` adds (the CPU by `cpu` if given: a thread
    that waits spends wall time and no CPU time)."""

    def __init__(self, start: float = 0.0, step: float = 0.0):
        self.now, self.cpu, self.step = float(start), float(start), float(step)

    def advance(self, seconds: float, *, cpu: float | None = None) -> None:
        self.now += seconds
        self.cpu += seconds if cpu is None else cpu

    def __call__(self) -> tuple[float, float]:
        reading = (self.now, self.cpu)
        self.now += self.step
        self.cpu += self.step
        return reading
