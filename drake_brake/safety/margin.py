"""The noise margin: how far the predicted path may lie from the true one because the state it
starts from is an estimate.

A position error δq moves the predicted path by δq, a velocity error δq̇ by about δq̇·t_stop (the
stop distance grows as q̇²/2a, whose derivative in q̇ is t_stop); through the lever arms r_j a
monitored point moves by Σ_j r_j δq_j. d̂ is lowered by MARGIN_SIGMAS × √Σ_j (r_j (σ_q,j +
σ_v,j·t_stop))², the 3σ of that displacement for independent joint errors (the state filter's
are), σ_q and σ_v the error of the state the prediction starts from (the filter's steady-state
σ, or the raw noise unfiltered).
"""

from __future__ import annotations

import numpy as np

from drake_brake.errors import DrakeBrakeError

MARGIN_SIGMAS = 3.0


class NoiseMargin:
    """margin(stop_time) in m for a state error (σ_q, σ_v) per joint (rad, rad/s); none is 0."""

    def __init__(self, *, lever_arms, state_error=None):
        self.lever_arms = np.asarray(lever_arms, dtype=float)
        n = len(self.lever_arms)
        self.sigma = None
        if state_error is None:
            return
        sigma_q, sigma_v = (np.asarray(x, dtype=float) for x in state_error)
        valid = sigma_q.shape == sigma_v.shape == (n,) and all(
            np.all(np.isfinite(x) & (x >= 0)) for x in (sigma_q, sigma_v)
        )
        if not valid:
            raise DrakeBrakeError(
                f"trigger: state_error must be two vectors of {n} finite σ ≥ 0 (rad, rad/s)"
            )
        if np.any(sigma_q) or np.any(sigma_v):
            self.sigma = (sigma_q, sigma_v)

    def __call__(self, stop_time: float) -> float:
        if self.sigma is None:
            return 0.0
        sigma_q, sigma_v = self.sigma
        return MARGIN_SIGMAS * float(
            np.linalg.norm(self.lever_arms * (sigma_q + sigma_v * stop_time))
        )
