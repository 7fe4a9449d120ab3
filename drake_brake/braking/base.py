"""The braking-law interface: what a law computes, and what predictors may assume about it."""

from __future__ import annotations

import abc
import enum
from typing import TYPE_CHECKING

import numpy as np

from drake_brake.braking.smoothing import oscillation_check, small_region
from drake_brake.checks import check_control_period
from drake_brake.dynamics import decouple, torque_box
from drake_brake.errors import DrakeBrakeError

if TYPE_CHECKING:  # params.py imports the registry, which imports this module
    from drake_brake.braking.params import BrakingParams


class Propagation(enum.Enum):
    """What is known in closed form about a law's motion with M, C q̇ and g frozen (thesis ch. 4);
    predictors declare which ones they can propagate."""

    # ũ = −K_d q̇ clipped to the torque box: the closed form of M q̈ = −K_d q̇. The law has
    # `damping`, the gains K_d (one per joint).
    DAMPING = "damping"
    # ũ constant for a frozen M and box: every modal coordinate of M decelerates uniformly.
    MODAL_BANG_BANG = "modal_bang_bang"
    # Nothing known: only a numerical integration of the closed loop predicts it.
    NUMERICAL = "numerical"


class BrakingLaw(abc.ABC):
    """τ = ũ(M, q̇, box) + C q̇ + g, with |τ_i| ≤ torque_limit(g)_i: limit_scale·τ_max,i, or
    τ_max,i on a joint whose weight the scaled limit cannot hold (torque_limit).

    A law is one subclass with a `name` (the `braking.controller` that selects it), its
    `propagation`, and `raw`, the torque before smoothing. `compensated` gives ũ for a given torque
    box (what the predictors integrate); calling the law gives the joint torque to send. The law
    is evaluated and its torque held for `control_period` seconds (zero-order hold).
    """

    name: str = ""
    propagation: Propagation = Propagation.NUMERICAL
    # Whether `raw` works in M's modal coordinates (then it gets them from `modes`).
    needs_modes: bool = False
    # The varying-inertia predictor's default scheme for this law (see varying_inertia.SCHEMES).
    varying_inertia_scheme: str = "start"
    # Whether the law reads braking.damping; gains given to a law that ignores them are refused.
    uses_damping: bool = False

    def __init__(
        self,
        params: BrakingParams,
        *,
        effort_limit,
        control_period: float,
        default_damping=None,
        gravity_margin=None,
    ):
        effort_limit = np.asarray(effort_limit, dtype=float)
        self.n = len(effort_limit)
        self.params = params.validate()
        self.control_period = check_control_period(control_period)
        # The scaled limit limit_scale·τ_max (N·m): the torque limit wherever it holds the arm.
        self.tau_limit = params.limit_scale * effort_limit
        self._effort_limit = effort_limit
        self._modal = self.needs_modes or params.smoothing == "oscillation_check"
        torque_box(effort_limit, effort_limit, effort_limit, params.limit_scale)  # checks scale
        self._box_limit = params.limit_scale * effort_limit
        margin = np.zeros(self.n) if gravity_margin is None else np.asarray(gravity_margin, float)
        if margin.shape != (self.n,) or not np.all(np.isfinite(margin) & (margin >= 0.0)):
            raise DrakeBrakeError(
                f"braking: gravity_margin must be {self.n} finite numbers ≥ 0 N·m, got "
                f"{gravity_margin}"
            )
        self.gravity_margin = margin
        # |g_i| from which joint i takes τ_max (torque_limit).
        self._full_from = self._box_limit - margin
        # torque_limit as the kernels take it (kernel/limits.py joint_limit): rows
        # [limit_scale·τ_max, τ_max, limit_scale·τ_max − gravity_margin].
        self.limits = np.ascontiguousarray([self._box_limit, effort_limit, self._full_from])

    def torque_limit(self, g: np.ndarray) -> np.ndarray:
        """N·m per joint, the largest |τ_i| the law (and the hold) may send at gravity g:
        limit_scale·τ_max,i, or τ_max,i where |g_i| + gravity_margin_i ≥ limit_scale·τ_max,i.

        Why: limit_scale keeps a bang-bang brake off the motors' full torque (the thesis
        halves it "to avoid applying maximum torques"), and the thesis' own condition for its
        laws is on τ_max, τ_max > |C q̇ + g| (3.10). Where the arm's weight alone, at the
        worst of the declared payload and mass-scale ranges (gravity_margin: the most the true
        g_i can exceed the model's, gravity.declared_gravity_margin), needs the scaled limit
        or more, a brake held to it cannot decelerate the arm against gravity, and its hold
        cannot hold it: the arm sinks, into what it braked for. There the joint may use all
        the motor has. Anywhere else the limit is the scaled one, so a world whose weight the
        scale holds brakes as before, bit for bit. The switch reads g only: at rest (the hold,
        the end of a stop) C q̇ = 0, and a joint's viscous damping (in C q̇) only helps.
        NaN in g keeps the scaled limit (the torque is NaN anyway, and fails)."""
        if bool(np.all(np.abs(g) < self._full_from)):
            return self._box_limit
        return np.where(np.abs(g) >= self._full_from, self._effort_limit, self._box_limit)

    def box(self, Cv: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ũ_min, ũ_max) = ∓torque_limit(g) − C q̇ − g: torque_box with the law's limit."""
        limit = self.torque_limit(g)
        bias = Cv + g
        return -limit - bias, limit - bias

    def modes(
        self, M: np.ndarray, decomposition: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(m_Q, Q) the law and the oscillation check work in: decouple(M) unless given."""
        return decomposition if decomposition is not None else decouple(M)

    @abc.abstractmethod
    def raw(
        self,
        M: np.ndarray,
        v: np.ndarray,
        u_min: np.ndarray,
        u_max: np.ndarray,
        modes: tuple[np.ndarray, np.ndarray] | None,
    ) -> np.ndarray:
        """ũ before smoothing; `modes` = self.modes(M, ...) where the law or smoothing needs
        them (needs_modes, or smoothing oscillation_check), else None."""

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
        modes = self.modes(M, decomposition) if self._modal else None
        u = self.raw(M, v, u_min, u_max, modes)
        if p.smoothing == "small_region":
            u = small_region(u, v, p.small_region_velocity)
        elif p.smoothing == "oscillation_check":
            u = oscillation_check(u, *modes, v, self.control_period)
        # The oscillation check can turn a joint-damping ũ out of the box; clipped here, ũ is
        # what __call__ sends, so predictors integrate that.
        # (np.clip's own result, without its Python wrapper: u_min < u_max.)
        return np.minimum(np.maximum(u, u_min), u_max)

    def __call__(self, M: np.ndarray, Cv: np.ndarray, g: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The joint torque τ to send, clipped to ±torque_limit(g) against rounding."""
        if v.shape != (self.n,) or not np.all(np.isfinite(v)):
            raise DrakeBrakeError(f"braking: velocity must be {self.n} finite numbers, got {v}")
        limit = self.torque_limit(g)
        bias = Cv + g
        tau = self.compensated(M, v, -limit - bias, limit - bias) + Cv + g
        return np.clip(tau, -limit, limit)
