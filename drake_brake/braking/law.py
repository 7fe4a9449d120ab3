"""One braking law, bound to its parameters: the code both the controller and predictors run."""

from __future__ import annotations

import numpy as np

from drake_brake.braking.hypercube import align_modes, hypercube_braking
from drake_brake.braking.joint_damping import joint_damping
from drake_brake.braking.params import BrakingParams
from drake_brake.braking.simultaneous import simultaneous_braking
from drake_brake.braking.smoothing import oscillation_check, small_region
from drake_brake.dynamics import decouple, torque_box
from drake_brake.errors import DrakeBrakeError


class BrakingLaw:
    """τ = ũ(M, q̇, box) + C q̇ + g, with |τ| ≤ limit_scale·τ_max always.

    `compensated` gives ũ for a given torque box (what the predictors integrate); calling the law
    gives the joint torque to send.
    """

    def __init__(self, params: BrakingParams, effort_limit: np.ndarray):
        effort_limit = np.asarray(effort_limit, dtype=float)
        self.params = params.validate(n=len(effort_limit))
        self.n = len(effort_limit)
        self.tau_limit = params.limit_scale * effort_limit
        self._effort_limit = effort_limit
        self._damping = np.asarray(params.damping, dtype=float)
        self._modal = params.controller == "hypercube" or params.smoothing == "oscillation_check"

    def box(self, Cv: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return torque_box(self._effort_limit, Cv, g, self.params.limit_scale)

    def compensated(
        self,
        M: np.ndarray,
        v: np.ndarray,
        u_min: np.ndarray,
        u_max: np.ndarray,
        decomposition: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """ũ, the torque beyond C q̇ + g; `decomposition` = decouple(M) if the caller has it."""
        p = self.params
        if self._modal:
            m_Q, Q = decomposition if decomposition is not None else decouple(M)
        if p.controller == "joint_damping":
            u = joint_damping(v, self._damping, u_min, u_max)
        elif p.controller == "hypercube":
            m_Q, Q = align_modes(m_Q, Q)
            u = hypercube_braking(m_Q, Q, v, u_min, u_max)
        else:
            u = simultaneous_braking(M, v, u_min, u_max)
        if p.smoothing == "small_region":
            u = small_region(u, v, p.small_region_velocity)
        elif p.smoothing == "oscillation_check":
            u = oscillation_check(u, m_Q, Q, v, p.control_period)
        # The oscillation check can turn a joint-damping ũ out of the box (by up to 28 % of the
        # limit on the LWR); clipped here, ũ is what __call__ sends, so predictors integrate that.
        return np.clip(u, u_min, u_max)

    def __call__(self, M: np.ndarray, Cv: np.ndarray, g: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The joint torque τ to send, clipped to ±limit_scale·τ_max against rounding."""
        if v.shape != (self.n,) or not np.all(np.isfinite(v)):
            raise DrakeBrakeError(f"braking: velocity must be {self.n} finite numbers, got {v}")
        u_min, u_max = self.box(Cv, g)
        tau = self.compensated(M, v, u_min, u_max) + Cv + g
        return np.clip(tau, -self.tau_limit, self.tau_limit)
