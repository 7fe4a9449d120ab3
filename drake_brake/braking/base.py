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
    """τ = ũ(M, q̇, box) + C q̇ + g, with |τ| ≤ limit_scale·τ_max always.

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
    ):
        effort_limit = np.asarray(effort_limit, dtype=float)
        self.n = len(effort_limit)
        self.params = params.validate()
        self.control_period = check_control_period(control_period)
        self.tau_limit = params.limit_scale * effort_limit
        self._effort_limit = effort_limit
        self._modal = self.needs_modes or params.smoothing == "oscillation_check"
        torque_box(effort_limit, effort_limit, effort_limit, params.limit_scale)  # checks scale
        self._box_limit = params.limit_scale * effort_limit

    def box(self, Cv: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """torque_box(effort_limit, Cv, g, limit_scale), its limit computed once."""
        bias = Cv + g
        return -self._box_limit - bias, self._box_limit - bias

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
        # The oscillation check can turn a joint-damping ũ out of the box (by up to 28 % of the
        # limit on the LWR); clipped here, ũ is what __call__ sends, so predictors integrate that.
        # (np.clip's own result, without its Python wrapper: u_min < u_max.)
        return np.minimum(np.maximum(u, u_min), u_max)

    def __call__(self, M: np.ndarray, Cv: np.ndarray, g: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The joint torque τ to send, clipped to ±limit_scale·τ_max against rounding."""
        if v.shape != (self.n,) or not np.all(np.isfinite(v)):
            raise DrakeBrakeError(f"braking: velocity must be {self.n} finite numbers, got {v}")
        u_min, u_max = self.box(Cv, g)
        tau = self.compensated(M, v, u_min, u_max) + Cv + g
        return np.clip(tau, -self.tau_limit, self.tau_limit)
