"""What every braking-trajectory predictor returns, and the interface they share."""

from __future__ import annotations

import abc
import dataclasses
import math

import numba
import numpy as np

import drake_brake.kernel  # noqa: F401  (before any njit: the keyed numba cache)
from drake_brake.braking import BrakingLaw, Propagation
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot

DEFAULT_SAMPLES = 10  # rows of a constant-inertia prediction (each one FK)
DEFAULT_STOP_VELOCITY = 0.01  # rad/s, the braking simulation's rest_velocity
DEFAULT_MAX_TIME = 2.0  # s: a prediction that has not stopped by then reports stop_time = inf
DEFAULT_STEP = 0.01  # s, the varying-inertia update interval Δ (the thesis')


class StateCheck:
    """robot.check_state(q, v, check_velocity=False) with a fast path for the valid case (the
    hot path); any problem is reported by robot.check_state's own message."""

    def __init__(self, robot: Robot):
        self._robot = robot
        self._shape = (robot.n,)
        self._lo = robot.limits.position_lower - 1e-9
        self._hi = robot.limits.position_upper + 1e-9
        # Compiled (or loaded from numba's cache) now, not at the first tick: this check and
        # Prediction.non_finite's, for the arrays a prediction holds.
        x = np.zeros(robot.n)
        _valid(x, x, self._lo, self._hi)
        _sums(np.zeros(1), np.zeros((1, robot.n)), np.zeros((1, robot.n)), np.zeros((0, 3)))

    def __call__(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape == self._shape and v.shape == self._shape and _valid(q, v, self._lo, self._hi):
            return q, v
        return self._robot.check_state(q, v, check_velocity=False)


@numba.njit(cache=True)
def _valid(q, v, lo, hi):
    """StateCheck's fast path in one call (not one numpy reduction per test): q within
    [lo, hi] (False for NaN), v finite."""
    for i in range(q.shape[0]):
        if not lo[i] <= q[i] <= hi[i] or v[i] - v[i] != 0.0:
            return False
    return True


def compiled_or_python(why: str, build) -> tuple[object | None, str]:
    """(build(), "compiled") — a kernel of drake_brake/kernel/ —, or (None, "python: why") when
    `why` says the kernels do not cover the law or options, or the chain kernel refuses the
    model (KernelUnsupported, kernel/chain.py)."""
    if why:
        return None, f"python: {why}"
    from drake_brake.kernel.chain import KernelUnsupported

    try:
        return build(), "compiled"
    except KernelUnsupported as e:
        return None, f"python: {e}"


def check_predictor_options(samples: int, v_stop: float, max_time: float) -> None:
    if not (isinstance(samples, int | np.integer) and samples >= 2):
        raise DrakeBrakeError(f"prediction samples must be an integer ≥ 2, got {samples}")
    if not (np.isfinite(v_stop) and v_stop > 0):
        raise DrakeBrakeError(f"prediction v_stop must be > 0 rad/s, got {v_stop}")
    if not (np.isfinite(max_time) and max_time > 0):
        raise DrakeBrakeError(f"prediction max_time must be > 0 s, got {max_time}")


@dataclasses.dataclass(frozen=True)
class Prediction:
    """A predicted braking trajectory from the current state, braking starting now.

    Row 0 is the current state; the last row is the predicted rest state. Between consecutive
    rows the arm moves with q̇ linear in t (piecewise-constant acceleration), as far as the
    trigger's motion bound is concerned (distance/travel.py).

    `breaks`: the rows at which a new, independent path starts (e.g. one path per payload of a
    declared range, concatenated; each restarts at t = 0 from the current state): rows i−1 and
    i, i in breaks, are not joined by a motion. Empty: one path.
    """

    t: np.ndarray  # (N,) s since braking starts, t[0] = 0
    q: np.ndarray  # (N, n) rad
    v: np.ndarray  # (N, n) rad/s
    stop_time: float  # s, predicted time to rest
    # (N, 3) m, p_WE: end-effector path in world; (0, 3) from a predictor told that no one
    # reads it (Predictor.track_end_effector(False): a diagram without Meshcat).
    ee: np.ndarray
    breaks: tuple[int, ...] = ()  # row indices in [1, N−1], increasing

    @property
    def final_ee(self) -> np.ndarray:
        return self.ee[-1]

    def non_finite(self) -> str:
        """The first field that is not finite ('' if none), or why the prediction is empty."""
        arrays = (np.asarray(x, dtype=float) for x in (self.t, self.q, self.v, self.ee))
        for name, x in zip(_ARRAYS, _sums(*arrays), strict=True):
            if not math.isfinite(x):
                return f"prediction.{name} is not finite"
        if not math.isfinite(self.stop_time):
            return "prediction.stop_time is not finite"
        if len(self.q) == 0:
            return "prediction.q is empty"
        return ""


_ARRAYS = ("t", "q", "v", "ee")


@numba.njit(cache=True)
def _sums(t, q, v, ee):
    """Each array's sum, in one call: finite only if every entry is (an overflow of finite
    entries to inf is refused too: conservative, the trigger brakes)."""
    return np.sum(t), np.sum(q), np.sum(v), np.sum(ee)


# name -> class, filled by register_predictor (prediction/__init__.py registers the shipped ones);
# every class takes (robot=, law=), and those with takes_step also `step`.
PREDICTOR_CLASSES: dict[str, type[Predictor]] = {}


def register_predictor(cls: type[Predictor]) -> type[Predictor]:
    """Makes a Predictor subclass buildable by name (make_predictor, predictor.name in YAML)."""
    if not (isinstance(cls, type) and issubclass(cls, Predictor) and cls.name):
        raise TypeError(f"{cls!r}: a predictor is a Predictor subclass with a name")
    if PREDICTOR_CLASSES.get(cls.name, cls) is not cls:
        raise ValueError(f"predictor name '{cls.name}' is taken")
    PREDICTOR_CLASSES[cls.name] = cls
    return cls


def supporting(propagation: Propagation) -> tuple[str, ...]:
    """The names of the registered predictors that can propagate laws of this kind."""
    return tuple(name for name, cls in PREDICTOR_CLASSES.items() if propagation in cls.supports)


class Predictor(abc.ABC):
    """Predicts where the arm goes if it brakes now with `law`. Built once, called every tick:
    implementations keep their plant contexts and buffers, and parse nothing in `predict`.

    `supports`: the laws' propagations (BrakingLaw.propagation) the predictor can follow; it
    refuses any other law at construction. (law None: a test stub that brakes with no law.)
    """

    name: str = ""
    supports: frozenset[Propagation] = frozenset()
    takes_step: bool = False  # whether the constructor takes make_predictor's `step`
    # Whether the constructor takes `compiled` (kernel/: a compiled path where it covers the law)
    # and reports in `kernel_note` which path runs ("compiled", or "python: why").
    compiles: bool = False
    kernel_note: str = "python"
    # Whether predict fills Prediction.ee: one forward kinematics a row, a share of the tick,
    # for a drawing only (track_end_effector).
    end_effector: bool = True

    def __init__(self, *, robot: Robot, law: BrakingLaw):
        if law is not None and law.propagation not in self.supports:
            raise DrakeBrakeError(
                f"prediction: predictor '{self.name}' cannot propagate braking law "
                f"'{law.name}' ({law.propagation.value}); predictors that can: "
                f"{', '.join(supporting(law.propagation)) or 'none'}"
            )
        if law is not None and law.n != robot.n:
            raise DrakeBrakeError(f"prediction: law has {law.n} joints, robot {robot.n}")
        self.robot = robot
        self.law = law

    def track_end_effector(self, on: bool) -> None:
        """Whether the predictions carry their end-effector path (Prediction.ee), or (0, 3)."""
        self.end_effector = bool(on)

    def end_effector_path(self, Q: np.ndarray) -> np.ndarray:
        """Prediction.ee for the rows Q: p_WE per row, or (0, 3) when not tracked."""
        return self.robot.ee_positions(Q) if self.end_effector else np.zeros((0, 3))

    @abc.abstractmethod
    def predict(self, q: np.ndarray, v: np.ndarray) -> Prediction:
        """The braking trajectory from (q, v); raises DrakeBrakeError on a bad state."""
