"""The value checks every room shares: each raises DrakeBrakeError naming the field, the rule
and the value, so the same rule reads the same wherever a value enters."""

from __future__ import annotations

import math

import numpy as np

from drake_brake.errors import DrakeBrakeError

MAX_CONTROL_PERIOD = 0.1  # s
# What a tick whose prediction missed the deadline does (safety/deadline.py): fire (the
# default), or hold the previous tick's d̂, lowered (experimental). Here, not in the trigger, so
# that the scenario's check needs no system.
OVERRUN_MODES = ("brake", "hold")
# s, 10 kHz: below it a run of a few seconds is millions of ticks, each with a prediction (a
# run that never ends, in practice).
MIN_CONTROL_PERIOD = 1e-4
# s, the finest varying-inertia step Δ: a prediction is stop time / Δ steps, over a thousand
# at this Δ for a stop of a fraction of a second (1e-9 would be 10⁸ steps, hours per tick).
MIN_PREDICTION_STEP = 1e-4
# m: the largest size or coordinate a scene's obstacle may have. An arm's cell is a few metres
# across; past this bound a value is a slip (1e308 overflows Drake's shape and pose arithmetic)
# rather than a place, and distances keep float64's precision far below a threshold ε.
MAX_SCENE_LENGTH = 100.0
# m/s, the fastest an obstacle may move (a walking person: 1.6; a thrown ball: ~30), and s, the
# latest time a motion's waypoint may have (the longest run: 1e6 ticks of 0.1 s); both keep a
# motion's poses finite.
MAX_SCENE_SPEED = 100.0
MAX_SCENE_TIME = 1e5


def finite(x) -> bool:
    """A real, finite number (not a bool, not a string)."""
    return (
        isinstance(x, int | float | np.floating | np.integer)
        and not isinstance(x, bool)
        and (math.isfinite(x))
    )


def plain(value):
    """value with numpy scalars and arrays as Python numbers and lists, for messages: numpy 2
    shows np.float64(0.1) inside a list."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, list | tuple):
        return [plain(x) for x in value]
    return value


def require(ok: bool, message: str, value) -> None:
    """Raises DrakeBrakeError(f"{message}, got {value}") unless value is finite and ok holds."""
    if not (finite(value) and ok):
        raise DrakeBrakeError(f"{message}, got {plain(value)}")


def check_positive(field: str, x, unit: str) -> float:
    require(finite(x) and x > 0.0, f"{field} must be > 0 {unit}", x)
    return float(x)


def check_control_period(value, field: str = "control_period") -> float:
    """The one control period of the loop (controllers, predictor, trigger), in
    [MIN_CONTROL_PERIOD, MAX_CONTROL_PERIOD] = [0.0001, 0.1] s."""
    require(
        finite(value) and MIN_CONTROL_PERIOD <= value <= MAX_CONTROL_PERIOD,
        f"{field} must be in [{MIN_CONTROL_PERIOD:g}, {MAX_CONTROL_PERIOD:g}] s",
        value,
    )
    return float(value)


def check_vector(field: str, v, size: int = 3) -> np.ndarray:
    """v as a float array of `size` finite numbers."""
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise DrakeBrakeError(f"{field} must be {size} finite numbers, got {plain(v)}")
    return a


def check_size(field: str, x) -> float:
    """A length of an obstacle (a radius, an edge): in (0, MAX_SCENE_LENGTH] m."""
    require(
        finite(x) and 0.0 < x <= MAX_SCENE_LENGTH,
        f"{field} must be in (0, {MAX_SCENE_LENGTH:g}] m",
        x,
    )
    return float(x)


def check_point(field: str, v, size: int = 3) -> np.ndarray:
    """A position in the scene: `size` coordinates, each within ±MAX_SCENE_LENGTH m."""
    a = check_vector(field, v, size)
    if not np.all(np.abs(a) <= MAX_SCENE_LENGTH):
        raise DrakeBrakeError(
            f"{field} must have every coordinate in [-{MAX_SCENE_LENGTH:g}, "
            f"{MAX_SCENE_LENGTH:g}] m, got {plain(v)}"
        )
    return a


def check_non_negative(field: str, value, unit: str) -> float:
    require(finite(value) and value >= 0, f"{field} must be ≥ 0 {unit}", value)
    return float(value)


def check_ticks(field: str, value) -> int:
    """A count of control periods: an integer ≥ 0."""
    if not (isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= 0):
        raise DrakeBrakeError(f"{field} must be an integer ≥ 0, got {plain(value)}")
    return int(value)
