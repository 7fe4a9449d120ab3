"""safety/tick_log.py: a tick longer than the period in wall time is an overrun; of those, one
longer in CPU time too a CPU overrun; a tick that made nothing (NaN) records none."""

import math

from drake_brake.safety.tick_log import TickLog


def test_overruns_and_cpu_overruns():
    log = TickLog(0.001)
    log.tick(0.0, 0.0005, 0.0005)  # within the period
    log.tick(0.001, 0.002, 0.0004)  # a stall: long in wall time only
    log.tick(0.002, 0.003, 0.0025)  # computed too long
    log.tick(0.003, math.nan, math.nan)  # nothing made this tick
    assert log.overruns.count == 2 and log.overruns.first_time == 0.001
    assert log.overruns.first == "t = 0.0010 s: the tick took 2.000 ms (0.400 ms of CPU time)"
    assert log.cpu_overruns.count == 1 and log.cpu_overruns.first_time == 0.002
    assert log.failures.count == 0
