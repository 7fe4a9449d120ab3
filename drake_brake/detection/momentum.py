"""The generalized-momentum residual of collision detection (De Luca and Mattone 2005; Haddadin,
De Luca and Albu-Schäffer 2017, "Robot Collisions: A Survey on Detection, Isolation, and
Identification", IEEE T-RO 33(6), eq. 20).

With p = M(q) q̇ and M q̈ + C q̇ + D q̇ + g = τ + τ_ext (D: the joints' viscous damping), and
Ṁ = C + Cᵀ,

    ṗ = τ + Cᵀq̇ − D q̇ − g + τ_ext,

so that the residual

    r(t) = K_O [p(t) − p(0) − ∫₀ᵗ (τ + Cᵀq̇ − D q̇ − g + r) ds]

obeys ṙ = K_O (τ_ext − r): a first-order filter of the external joint torque, with no q̈ and no
inverse of M. Sampled at the control period T, the integral is a rectangle sum over the ticks,
the torque held over each tick as the drive holds it, r the tick before's, the model's terms by
the trapezoid (`step`).

Cᵀq̇ = ∂/∂q (½ q̇ᵀ M(q) q̇): the fast path takes it as Ṁq̇ − Cq̇, Ṁq̇ by a central difference of M
along q̇ (`coriolis_transpose_v`, two mass matrices); the reference is the gradient of the
kinetic energy by Drake's automatic differentiation (`KineticEnergyGradient`, one mass matrix
in AutoDiffXd: about ten times the cost).
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.dynamics import Dynamics

# rad·s/rad: the central difference's step along q̇ (q ± h q̇): its truncation error is O(h²)
# and its rounding error O(ε_machine/h), both far below a N·m at the arm's speeds.
DIFFERENCE_STEP = 1e-6


def coriolis_transpose_v(
    dynamics: Dynamics, q: np.ndarray, v: np.ndarray, terms=None
) -> np.ndarray:
    """Cᵀ(q, q̇) q̇ as Ṁq̇ − Cq̇, Ṁq̇ ≈ (M(q + h q̇) − M(q − h q̇)) q̇ / 2h (N·m); `terms`, if
    given, is dynamics.terms(q, v) already evaluated (not evaluated again)."""
    h = DIFFERENCE_STEP
    M_plus = dynamics.mass_matrix(q + h * v)
    M_minus = dynamics.mass_matrix(q - h * v)
    _, Cv_D, _ = terms if terms is not None else dynamics.terms(q, v)
    return (M_plus - M_minus) @ v / (2.0 * h) - (Cv_D - dynamics.damping * v)


class KineticEnergyGradient:
    """∂/∂q (½ q̇ᵀ M(q) q̇) = Cᵀq̇ by automatic differentiation: the definition, slow."""

    def __init__(self, plant: MultibodyPlant):
        self._plant = plant.ToAutoDiffXd()
        self._context = self._plant.CreateDefaultContext()

    def __call__(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self._plant.SetPositions(self._context, InitializeAutoDiff(np.asarray(q, float)))
        M = self._plant.CalcMassMatrix(self._context)
        energy = 0.5 * np.asarray(v, float) @ M @ np.asarray(v, float)
        return ExtractGradient(np.array([energy]))[0]


def beta(dynamics: Dynamics, v: np.ndarray, ctv: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Cᵀq̇ − D q̇ − g: what the model adds to τ in ṗ (N·m), from ctv = Cᵀq̇ and g(q)."""
    return ctv - dynamics.damping * v - g


def step(
    integral: np.ndarray,
    r_before: np.ndarray,
    p0: np.ndarray,
    p: np.ndarray,
    tau_before: np.ndarray,
    b_before: np.ndarray,
    b: np.ndarray,
    gain: np.ndarray,
    period: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One tick of the sampled residual: (the integral over one more tick, r now), from the
    integral and r of the tick before, p = M q̇ now, p0 at the start, the torque held over the
    tick (tau_before: zero-order hold, as a drive applies it) and b = beta(...) at its two ends
    (the trapezoid: the model's terms change along the tick)."""
    integral = integral + period * (tau_before + r_before + 0.5 * (b_before + b))
    return integral, gain * (p - p0 - integral)


def residual_reference(
    plant: MultibodyPlant,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    gain: np.ndarray,
    period: float,
) -> np.ndarray:
    """(N, n) N·m: the residual at every sample of a log (q, v: (N, n) at the ticks; tau: (N, n),
    tau[k] the torque applied from tick k to k + 1), written out from the definition: every
    term evaluated by Drake directly, Cᵀq̇ by automatic differentiation."""
    context = plant.CreateDefaultContext()
    gradient = KineticEnergyGradient(plant)
    damping = Dynamics(plant).damping

    def momentum_and_beta(k):
        plant.SetPositions(context, q[k])
        plant.SetVelocities(context, v[k])
        p = plant.CalcMassMatrix(context) @ v[k]
        g = -plant.CalcGravityGeneralizedForces(context)
        return p, gradient(q[k], v[k]) - damping * v[k] - g

    out = np.zeros_like(np.asarray(q, float))
    p0, b_prev = momentum_and_beta(0)
    integral = np.zeros_like(p0)
    for k in range(1, len(q)):
        p, b = momentum_and_beta(k)
        integral = integral + period * (tau[k - 1] + out[k - 1] + 0.5 * (b_prev + b))
        out[k] = gain * (p - p0 - integral)
        b_prev = b
    return out
