"""The rigid-body terms the thesis uses (ch. 2): M(q), C(q, q̇)q̇, g(q), decoupling, torque box.

With these, M q̈ + C q̇ + g = τ, and with τ̃ = τ − C q̇ − g the arm is M q̈ = τ̃ (2.2).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.errors import DrakeBrakeError


class Dynamics:
    """Evaluates M, C q̇ and g of a finalized plant on one context it owns (reused every call)."""

    def __init__(self, plant: MultibodyPlant):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self.n = plant.num_positions()

    def terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M(q), C(q, v) v, g(q)); Drake's gravity force is −g in the thesis' sign convention."""
        plant, context = self._plant, self._context
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        M = plant.CalcMassMatrix(context)
        Cv = plant.CalcBiasTerm(context)
        g = -plant.CalcGravityGeneralizedForces(context)
        return M, Cv, g

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        self._plant.SetPositions(self._context, q)
        return self._plant.CalcMassMatrix(self._context)


def decouple(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m_Q, Q) with M = Q diag(m_Q) Qᵀ, Q orthogonal (§2.3); modal coordinates q_Q = Qᵀ q."""
    m_Q, Q = np.linalg.eigh(M)
    return m_Q, Q


def torque_box(
    tau_max: np.ndarray, Cv: np.ndarray, g: np.ndarray, scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(ũ_min, ũ_max) = ∓ scale·τ_max − C q̇ − g: what is left for braking (§3.3.2).

    The scale applies to τ_max, so any ũ in the box keeps |τ| = |ũ + C q̇ + g| ≤ scale·τ_max.
    """
    if not 0.0 < scale <= 1.0:
        raise DrakeBrakeError(f"limit_scale must be in (0, 1], got {scale}")
    bias = Cv + g
    limit = scale * np.asarray(tau_max)
    return -limit - bias, limit - bias
