"""Figures of merit of a braking run."""

from __future__ import annotations

import numpy as np

from drake_brake.braking_simulator import BrakingLog
from drake_brake.dynamics import Dynamics


def braking_torque(log: BrakingLog, dynamics: Dynamics) -> np.ndarray:
    """ũ = τ − C q̇ − g at every tick: the torque the law spends on braking, (N, n) N·m."""
    terms = map(dynamics.terms, log.q, log.v)
    return np.array([tau - Cv - g for tau, (_, Cv, g) in zip(log.tau, terms, strict=True)])


def chattering(
    log: BrakingLog,
    dynamics: Dynamics,
    tau_limit: np.ndarray,
    *,
    window: float = 0.02,
    noise: float = 1e-3,
) -> int:
    """Sign changes of the braking torque ũ over the log's last `window` seconds, all joints.

    ũ rather than τ: at rest τ = g(q), whose sign says nothing about chattering. Values below
    noise·tau_limit count as zero, so rounding noise around a torque of zero is not chattering.
    """
    dt = log.t[1] - log.t[0]
    tail = braking_torque(log, dynamics)[-int(round(window / dt)) - 1 :]
    sign = np.sign(np.where(np.abs(tail) > noise * tau_limit, tail, 0.0))
    # A change 0 -> ±1 is the torque coming on; chattering is + -> - or - -> +.
    nonzero = [s[s != 0] for s in sign.T]
    return int(sum(np.count_nonzero(np.diff(s)) for s in nonzero))
