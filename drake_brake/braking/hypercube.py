"""Decoupled hypercube braking: Algorithm 1 and the modal bang-bang law (3.3), (3.4).

The thesis' ref. [20] looks for the largest hypercube k·[ũ_min, ũ_max] in decoupled space whose
image under Q lies inside the joint-space box. Algorithm 1 finds k by visiting the box's 2ⁿ
vertices; the image of a box under a linear map reaches, in each joint j,
Σ_i max(Q_ji a_i, Q_ji b_i) at most and Σ_i min(...) at least, so the same k follows in O(n²)
without the vertex loop.
"""

import numpy as np
from scipy.optimize import linear_sum_assignment

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.braking.registry import register_law


def hypercube_scale(Q: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> float:
    """Largest k ≤ 1 with Q·c inside [u_min, u_max] for every c in k·[u_min, u_max] (Alg. 1).

    Needs u_min < 0 < u_max; returns 0 where the box does not hold the origin.
    """
    if np.any(u_min >= 0.0) or np.any(u_max <= 0.0):
        return 0.0
    a = Q * u_min  # a[j, i] = Q_ji ũ_min,i
    b = Q * u_max
    reach_max = np.maximum(a, b).sum(axis=1)  # > 0
    reach_min = np.minimum(a, b).sum(axis=1)  # < 0
    return float(min(1.0, np.min(u_max / reach_max), np.min(u_min / reach_min)))


def align_modes(m_Q: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reorders and re-signs the modes so that mode i is the one that mostly moves joint i.

    Algorithm 1 gives modal coordinate i the bounds of joint i; with eigh's ascending order a
    diagonal M would pair the wrist's bound with the shoulder's mode. Aligned, a diagonal M gives
    Q = I and k = 1: the hypercube is the joint box itself.
    """
    _, order = linear_sum_assignment(-np.abs(Q))
    Q = Q[:, order]
    sign = np.where(np.diag(Q) < 0.0, -1.0, 1.0)
    return m_Q[order], Q * sign


def hypercube_braking(
    m_Q: np.ndarray, Q: np.ndarray, v: np.ndarray, u_min: np.ndarray, u_max: np.ndarray
) -> np.ndarray:
    """ũ = Q τ_Q with τ_Q,i = k·ũ_min,i if q̇_Q,i > 0, k·ũ_max,i if q̇_Q,i < 0 (3.3), (3.4).

    A modal coordinate already at rest gets no torque (the thesis' ≥ would push it off zero).
    Q must be aligned (align_modes). Where the box does not hold zero there is no hypercube; the
    law then falls back to simultaneous braking's direction, clipped to the box.
    """
    k = hypercube_scale(Q, u_min, u_max)
    if k == 0.0:
        # No hypercube: the box does not hold zero ((3.10) fails). Brake along −M q̇ as far as
        # the box allows rather than not at all. (Imported here, not above: importing
        # simultaneous.py registers its law, and drake_brake.braking's imports fix the order the
        # registry lists the laws in.)
        from drake_brake.braking.simultaneous import simultaneous_braking

        return simultaneous_braking((Q * m_Q) @ Q.T, v, u_min, u_max)
    v_Q = Q.T @ v
    tau_Q = np.where(v_Q > 0.0, k * u_min, np.where(v_Q < 0.0, k * u_max, 0.0))
    return Q @ tau_Q


@register_law
class Hypercube(BrakingLaw):
    """Algorithm 1 with (3.3), (3.4): bang-bang in M's modal coordinates, aligned to the joints."""

    name = "hypercube"
    propagation = Propagation.MODAL_BANG_BANG
    needs_modes = True
    # start: its modes stop one by one, inside the midpoint scheme's longer steps too, and the
    # midpoint rule is no better for it (benchmarks/prediction.py runs both schemes).

    def modes(self, M, decomposition):
        """M's modes aligned to the joints (align_modes); the oscillation check uses them too."""
        return align_modes(*super().modes(M, decomposition))

    def raw(self, M, v, u_min, u_max, modes):
        m_Q, Q = modes
        return hypercube_braking(m_Q, Q, v, u_min, u_max)
