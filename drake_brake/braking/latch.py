"""When a braked arm is stopped enough for the hold: the one rule the braking controller latches
on and the predictors of an arm other than the model end their paths on."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.dynamics import Dynamics, solve
from drake_brake.errors import DrakeBrakeError


def check_rest_velocity(value, n: int):
    """rest_velocity as given, one speed for every joint (a float) or one per joint (n): each
    finite and > 0 rad/s; DrakeBrakeError otherwise."""
    v = np.asarray(value, dtype=float)
    if v.shape not in ((), (n,)) or not np.all(np.isfinite(v) & (v > 0)):
        raise DrakeBrakeError(
            f"hold latch: rest_velocity must be > 0 rad/s (one, or {n}: one per joint), got {value}"
        )
    return float(v) if v.shape == () else v


class HoldLatch:
    """Whether the law has done what it can: the braking controller latches its hold on it (one
    control period later), and a predictor following another arm than the model ends there.

    `rest_velocity` (rad/s) is one speed or one per joint (the braking controller's, from the
    estimate's noise: layer/estimation.py latch_velocity).

    - "done": the law's torque τ, by the model, brings every |q̇_i| ≤ rest_velocity within one
      control period (q̇ + T M⁻¹(τ − C q̇ − g)). For the bang-bang laws with Algorithm 3 that is
      their dead-beat end; an arm heavier or lighter than the model then creeps at ~T·M⁻¹Δg
      and never reaches rest by itself.
    - "creeping" (joint damping only, and only with `uncertain` models): ũ = −K_d q̇ against a
      torque the model gets wrong by δ settles at q̇ = K_d⁻¹δ, not at rest (an unknown 2 kg on
      the LWR: ~0.06 rad/s, for ever). δ_i = max over the `uncertain` models (the corners of the
      declared ranges) of |(C q̇ + g)_model − (C q̇ + g)_uncertain|_i at the state; once every
      |q̇_i| ≤ rest_velocity + δ_i/K_d,i the law can bring the arm no closer to rest than the
      creep it cannot tell from motion, and the hold takes over.
    """

    def __init__(
        self,
        *,
        law: BrakingLaw,
        rest_velocity,
        uncertain: Sequence[Dynamics] = (),
    ):
        self.law = law
        self.rest_velocity = check_rest_velocity(rest_velocity, law.n)
        damping = law.propagation is Propagation.DAMPING
        self.uncertain = tuple(uncertain) if damping else ()
        self._damping = law.damping if damping else None

    def done(self, v, M, Cv, g, tau) -> bool:
        v_next = v + self.law.control_period * solve(M, tau - Cv - g)
        return bool(np.all(np.abs(v_next) <= self.rest_velocity))

    def creep_bound(self, q, v, Cv, g) -> np.ndarray | None:
        """rest_velocity + δ_i/K_d,i per joint at the state (inf for a joint without gain that
        the models disagree on: any creep of it is allowed); None without `uncertain` models."""
        if not self.uncertain:
            return None
        bias = Cv + g
        delta = np.zeros_like(bias)
        for model in self.uncertain:
            _, Cv_u, g_u = model.terms(q, v)
            delta = np.maximum(delta, np.abs(bias - Cv_u - g_u))
        k = self._damping
        # A joint without damping gain gets no braking torque: any creep of it is allowed.
        creep = np.divide(delta, k, out=np.where(delta > 0, np.inf, 0.0), where=k > 0)
        return self.rest_velocity + creep

    def creeping(self, q, v, Cv, g) -> bool:
        bound = self.creep_bound(q, v, Cv, g)
        return bound is not None and bool(np.all(np.abs(v) <= bound))

    def __call__(self, q, v, M, Cv, g, tau) -> bool:
        """Whether the hold may latch at (q, v), where the model's terms are M, C q̇, g and the
        law's torque is τ."""
        return self.done(v, M, Cv, g, tau) or self.creeping(q, v, Cv, g)
