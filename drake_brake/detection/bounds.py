"""How large the momentum residual may grow without a contact, from what the scenario declares.

Without an external torque the residual tracks (detection/momentum.py, ṙ = K_O (e − r))

    e = ID_model(q, q̇, q̈) − τ − τ_f,

the torque the model's inverse dynamics asks for the arm's true acceleration, less the torque
applied and the friction's: zero for a perfect model. Each term is bounded from a declaration:

- the declared ranges (payload mass × mass scale): the true arm is one of the range's arms, its
  acceleration q̈ = M_c⁻¹(τ − C_c q̇ − g_c) for that arm c, so e_c = M q̈_c + C q̇ + g − τ.
  `model_error` takes the largest |e_c| over the corners of the ranges (e depends on the
  parameters through M_c⁻¹: the corners bound it to first order in the ranges' widths);
- the friction's declared bound (known.friction): |τ_f,i| ≤ viscous_i |q̇_i| + coulomb_i;
- the measurement's noise: p = M q̇ enters r unfiltered, K_O M n_v with |n_v,j| ≤ 4 σ_v
  (`noise`);
- a floor, the declared allowance for the rest (the sampled integral's error over a tick, the
  position noise through M(q) and g(q)).

Since ṙ = K_O (e − r) is a first-order filter, |e_i| ≤ E_i(t) gives |r_i| ≤ ρ_i(t) with
ρ̇ = K_O (E − ρ), ρ(0) = 0: the threshold follows the filtered bound, not its peak.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_brake.dynamics import Dynamics, solve

NOISE_SIGMAS = 4.0  # σ: the noise's bound taken per joint (a normal value beyond it: 6e-5)


def model_error(
    terms, corners: Sequence[Dynamics], q: np.ndarray, v: np.ndarray, tau: np.ndarray
) -> np.ndarray:
    """(n,) N·m: max over the corner arms c of |M q̈_c + C q̇ + g − τ| (0 without corners);
    `terms` is the model's (M, C q̇ + D q̇, g) at (q, q̇) (Dynamics.terms)."""
    M, Cv, g = terms
    out = np.zeros(len(tau))
    if not corners:
        return out
    for corner in corners:
        Mc, Cvc, gc = corner.terms(q, v)
        a = solve(Mc, tau - Cvc - gc)
        np.maximum(out, np.abs(M @ a + Cv + g - tau), out=out)
    return out


def friction(v: np.ndarray, viscous: np.ndarray, coulomb: np.ndarray) -> np.ndarray:
    """(n,) N·m: the declared friction's bound at q̇."""
    return viscous * np.abs(v) + coulomb


def noise(M: np.ndarray, gain: np.ndarray, velocity_noise: float) -> np.ndarray:
    """(n,) N·m: K_O |M| 4σ_v, the measured velocity's noise in r."""
    return gain * (np.abs(M) @ np.full(M.shape[0], NOISE_SIGMAS * velocity_noise))
