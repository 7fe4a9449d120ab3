"""Simultaneous braking (thesis §3.3.2, Algorithm 2): every modal coordinate stops at once.

The decoupled direction τ_base,Q,i = −m_Q,i q̇_Q,i gives equal stopping times t_i = m q̇/τ (3.7);
in joint space it is τ_base = Q τ_base,Q = −M q̇. It is then scaled by the largest r that keeps
r·τ_base inside the torque box, so one joint always brakes at its limit (bang-bang).
"""

import math

import numpy as np

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.braking.registry import register_law

_AT_REST = 1e-290  # N·m


def simultaneous_ratio(tau_base: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> float:
    """Largest r ≥ 0 with r·τ_base inside [u_min, u_max], over the joints whose bound on τ_base's
    side lies on that side of zero; 0 for τ_base = 0.

    A joint whose box does not hold zero (C q̇ + g beyond the scaled limit: the thesis' condition
    (3.10) fails) has no r ≥ 0 at all; it is left out here and clipped by the caller, so one such
    joint does not take the braking torque of all the others away.
    """
    # Algorithm 2 prints min |τ_base/τ_limit|; the ratio fitting τ_base into the box is its inverse.
    # A |τ_base| at or below _AT_REST is rest to within rounding (and would overflow the ratio);
    # NaN entries fail every test and are left out. Scalar Python: for n = 7 it is faster than
    # the same in numpy (whose per-call overhead dominates such small arrays).
    r = math.inf
    for t, lo, hi in zip(tau_base.tolist(), u_min.tolist(), u_max.tolist(), strict=True):
        if t > _AT_REST:
            x = hi / t
        elif t < -_AT_REST:
            x = lo / t
        else:
            continue
        if 0.0 < x < r:
            r = x
    return r if r < math.inf else 0.0


def simultaneous_braking(
    M: np.ndarray, v: np.ndarray, u_min: np.ndarray, u_max: np.ndarray
) -> np.ndarray:
    """ũ = r·τ_base with τ_base = −M q̇ (Algorithm 2), clipped to the box: a no-op where the box
    holds zero, the nearest bound for a joint where it does not."""
    tau_base = -(M @ v)
    u = simultaneous_ratio(tau_base, u_min, u_max) * tau_base
    return np.minimum(np.maximum(u, u_min), u_max)  # np.clip, without its wrapper's cost


@register_law
class Simultaneous(BrakingLaw):
    """Algorithm 2: ũ = r·(−M q̇), every modal coordinate of M stopping at the same time."""

    name = "simultaneous"
    propagation = Propagation.MODAL_BANG_BANG
    # Its modes all stop together at the end, so the midpoint rule's longer steps (2Δ) hold no
    # mode past its stop, and its second-order error is the smaller (benchmarks/prediction.py
    # runs both schemes).
    varying_inertia_scheme = "midpoint"

    def raw(self, M, v, u_min, u_max, modes):
        return simultaneous_braking(M, v, u_min, u_max)
