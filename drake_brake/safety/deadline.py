"""What a tick does when its prediction and d̂ missed the deadline (the control period).

``brake`` (the default): the tick has no d̂ in time, so it fires, as a real-time controller
would. It fails safe, and it is what the guarantee (docs/guarantee.md) covers.

``hold`` (experimental, warned when selected): the late tick keeps the previous tick's d̂,
lowered by how far the braking path from this tick's start state may lie from the previous one:
to first order, δq moves it by δq and δq̇ by δq̇·t_stop (the noise margin's argument,
margin.py), through the lever arms, times HOLD_FACTOR for what the first order misses. That
factor is not derived, so a held d̂ carries no guarantee. At most ``max_held_ticks`` consecutive
ticks hold (each lowered again from the one before); a late tick beyond them, one with no
previous d̂, or one whose own check failed fires. With moving obstacles each held tick is
lowered by their fastest speed bound × the period too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from drake_brake.checks import OVERRUN_MODES
from drake_brake.errors import DrakeBrakeError

HOLD_FACTOR = 2.0  # on the first-order lowering: a safety factor, not a derived bound
# A tick's d̂ is refined for the next tick to hold only if its decision was made within this
# fraction of the period (the rest of it is the refinement's).
REFINE_BEFORE = 0.5
EXPERIMENTAL = (
    "predictor.overrun: hold is experimental: a held d̂ is lowered by a first-order bound times "
    f"a safety factor ({HOLD_FACTOR}), not a derived one, so it carries no guarantee; brake "
    "(the default) fires on an overrun"
)


class Own(NamedTuple):
    """A tick's own prediction, as the trigger checked it."""

    d: float  # m, its d̂; NaN when it cannot be computed
    late: bool  # it missed the deadline (its d̂ is not used)
    holdable: bool  # late by a measured overrun (a held d̂ may stand in for it)
    start: np.ndarray | None  # [q0; v0], the state it started from (None: no prediction)
    stop_time: float  # s


NO_PREDICTION = Own(math.nan, False, False, None, math.nan)


class Previous(NamedTuple):
    """What a late tick reads of the tick before (the trigger's state)."""

    d: float  # m, its d̂
    held_run: int  # consecutive held ticks up to it
    stop_time: float  # s, its prediction's
    start: np.ndarray  # [q; v] its prediction started from


def hold_lowering(lever_arms, previous_start, start, stop_time: float) -> float:
    """m: the first-order distance between the braking paths from two start states [q; v],
    through the lever arms, times HOLD_FACTOR; NaN propagates (then the held tick fires)."""
    n = len(lever_arms)
    delta = np.abs(np.asarray(start, dtype=float) - np.asarray(previous_start, dtype=float))
    return HOLD_FACTOR * float(np.dot(lever_arms, delta[:n] + delta[n:] * stop_time))


class OverrunPolicy:
    """``brake``: a late tick fires (no d̂)."""

    mode = "brake"
    experimental = False
    max_held_ticks = 0

    def headroom(self, lever_arms, previous: Previous | None, start, stop_time: float) -> float:
        """m above ε + margin up to which a tick's d̂ is made exact for the next tick to hold."""
        return 0.0

    def held(
        self, lever_arms, previous: Previous, own: Own, v_max: float, period: float
    ) -> tuple[float, int, float]:
        """(d̂, consecutive held ticks, stop time) of the late tick `own`."""
        return math.nan, 0, own.stop_time


class HoldOnOverrun(OverrunPolicy):
    """``hold`` (experimental: see the module)."""

    mode = "hold"
    experimental = True

    def __init__(self, max_held_ticks: int):
        if not (isinstance(max_held_ticks, int) and max_held_ticks >= 1):
            raise DrakeBrakeError(
                f"trigger: max_held_ticks must be an integer ≥ 1, got {max_held_ticks}"
            )
        self.max_held_ticks = max_held_ticks

    def headroom(self, lever_arms, previous, start, stop_time):
        """Twice the lowering from the tick before, for each tick that may hold: a d̂ known only
        to clear ε + margin would fire as soon as a late tick lowered it. It changes which rows
        are measured, never a decision."""
        if previous is None:
            return 0.0
        lowering = hold_lowering(lever_arms, previous.start, start, stop_time)
        return 2.0 * self.max_held_ticks * lowering if math.isfinite(lowering) else 0.0

    def held(self, lever_arms, previous, own, v_max, period):
        """The previous d̂ lowered (hold_lowering, and v_max·period: the obstacles moved on);
        NaN (fire) beyond max_held_ticks, without a measured overrun to hold, with no previous
        d̂, or when this tick's own check failed (its d NaN)."""
        full = previous.held_run >= self.max_held_ticks
        if not own.holdable or full or not math.isfinite(previous.d):
            return math.nan, 0, own.stop_time
        # The previous prediction's stop time: this one's is not there in time.
        lowering = hold_lowering(lever_arms, previous.start, own.start, previous.stop_time)
        d = previous.d - lowering - v_max * period if own.d == own.d else math.nan
        return d, previous.held_run + 1, previous.stop_time


def make_overrun_policy(mode: str, max_held_ticks: int = 1) -> OverrunPolicy:
    if mode not in OVERRUN_MODES:
        raise DrakeBrakeError(
            f"trigger: overrun must be one of {', '.join(OVERRUN_MODES)}, got {mode!r}"
        )
    if mode == "hold":
        return HoldOnOverrun(max_held_ticks)
    if not (isinstance(max_held_ticks, int) and max_held_ticks >= 1):
        raise DrakeBrakeError(
            f"trigger: max_held_ticks must be an integer ≥ 1, got {max_held_ticks}"
        )
    return OverrunPolicy()
