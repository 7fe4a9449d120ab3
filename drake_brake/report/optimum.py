"""The physical reference for a stop: the torque-limited time-optimal stop along the current
joint-space direction, by TOPP-RA (pydrake.multibody.optimization.Toppra).

The path is the straight line q(s) = q0 + d·s in joint space, d = v0/|v0|, s the joint-space arc
length (rad), entered at ṡ0 = |v0|. Toppra finds the fastest traversal of [0, L] that ends at rest;
for L longer than the shortest stop it would speed up first, for L shorter it is infeasible. The
time-optimal stop is therefore the traversal of the shortest feasible L (there the profile is the
maximum deceleration all the way), found by bisection on L. The torque box is the one the laws
use on the full inverse dynamics M q̈ + C q̇ − τ_g (gravity included): a constant, or a function
of the path's poses (the laws' limit depends on the weight at each pose: BrakingLaw.torque_limit),
then the widest it gets along [0, L] on each joint, which grows with L (the bisection stays
monotone) and contains the laws' box at every pose of the path (the stop stays a lower bound).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging

import numpy as np
from pydrake.multibody.optimization import Toppra
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.errors import DrakeBrakeError

GRID_POINTS = 400  # Toppra grid points over [0, L]
LENGTH_TOLERANCE = 1e-4  # relative width of the bisection's final bracket on L
FIRST_LENGTH = 0.05  # rad, the first L tried; doubled until feasible
MAX_LENGTH = 20.0  # rad: no feasible stop within it counts as none


@dataclasses.dataclass
class OptimalStop:
    """The time-optimal stop along d from (q0, v0); every field NaN when none is feasible."""

    time: float  # s, to ṡ = 0
    rest_time: float  # s, to max_i |q̇_i| ≤ rest_velocity (the simulator's criterion)
    length: float  # rad, joint-space arc length L
    joint_distance: np.ndarray  # (n,) rad, |d_i|·L
    direction: np.ndarray  # (n,) d = v0/|v0|
    t: np.ndarray  # (N,) s, samples of the stop
    s: np.ndarray  # (N,) rad
    s_dot: np.ndarray  # (N,) rad/s

    @property
    def feasible(self) -> bool:
        return bool(np.isfinite(self.time))

    def positions(self, q0: np.ndarray) -> np.ndarray:
        """(N, n) joint positions along the stop."""
        d = self.direction
        return np.asarray(q0)[None, :] + self.s[:, None] * d[None, :]


def _solve(plant: MultibodyPlant, q0, d, s_dot0: float, length: float, tau_limit):
    """Toppra over [0, length] from ṡ0 to rest: s(t), or None when infeasible."""
    path = PiecewisePolynomial.FirstOrderHold([0.0, length], np.column_stack([q0, q0 + length * d]))
    grid = np.linspace(0.0, length, GRID_POINTS)
    toppra = Toppra(path, plant, grid)
    if callable(tau_limit):
        tau_limit = np.asarray(tau_limit(q0[None, :] + grid[:, None] * d[None, :]), dtype=float)
    toppra.AddJointTorqueLimit(-tau_limit, tau_limit)
    with _quiet():  # an infeasible L is an expected answer of the bisection, not an error
        return toppra.SolvePathParameterization(s_dot_start=s_dot0, s_dot_end=0.0)


@contextlib.contextmanager
def _quiet():
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def _bracket(plant, q0, d, s_dot0, tau_limit):
    """(infeasible L, feasible L, its s(t)), or None when nothing up to MAX_LENGTH is feasible."""
    lo, hi = 0.0, FIRST_LENGTH
    while hi <= MAX_LENGTH:
        s_of_t = _solve(plant, q0, d, s_dot0, hi, tau_limit)
        if s_of_t is not None:
            return lo, hi, s_of_t
        lo, hi = hi, 2.0 * hi
    return None


def optimal_stop(
    plant: MultibodyPlant, q0, v0, tau_limit, *, rest_velocity: float = 0.01
) -> OptimalStop:
    """The time-optimal stop from (q0, v0) along v0's direction within |τ| ≤ tau_limit: (n,)
    N·m, or tau_limit(poses (N, n)) -> (n,), the limit over a trial path's poses."""
    q0, v0 = (np.asarray(x, dtype=float) for x in (q0, v0))
    if not callable(tau_limit):
        tau_limit = np.asarray(tau_limit, dtype=float)
    speed = float(np.linalg.norm(v0))
    if not speed > 0:
        raise DrakeBrakeError("optimal_stop: v0 must be non-zero (a stop needs a motion)")
    d = v0 / speed
    found = _bracket(plant, q0, d, speed, tau_limit)
    if found is None:
        nan = float("nan")
        empty = np.empty(0)
        return OptimalStop(nan, nan, nan, np.full(len(q0), nan), d, empty, empty, empty)
    lo, hi, s_of_t = found
    while hi - lo > LENGTH_TOLERANCE * hi:
        mid = 0.5 * (lo + hi)
        trial = _solve(plant, q0, d, speed, mid, tau_limit)
        if trial is None:
            lo = mid
        else:
            hi, s_of_t = mid, trial
    return _sampled(s_of_t, hi, d, rest_velocity)


def _sampled(s_of_t, length: float, d: np.ndarray, rest_velocity: float) -> OptimalStop:
    t = np.linspace(s_of_t.start_time(), s_of_t.end_time(), 2001)
    s = s_of_t.vector_values(t)[0]
    s_dot = s_of_t.MakeDerivative(1).vector_values(t)[0]
    # Rest as the simulator defines it: the fastest joint at rest_velocity (|q̇_i| = |d_i|·ṡ).
    at_rest = np.flatnonzero(np.max(np.abs(d)) * s_dot <= rest_velocity)
    rest_time = float(t[at_rest[0]]) if at_rest.size else float(t[-1])
    return OptimalStop(
        time=float(t[-1] - t[0]),
        rest_time=rest_time - float(t[0]),
        length=length,
        joint_distance=np.abs(d) * length,
        direction=d,
        t=t - t[0],
        s=s,
        s_dot=s_dot,
    )
