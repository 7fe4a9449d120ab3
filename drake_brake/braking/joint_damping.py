"""Joint-space damping braking, ũ = −K_d q̇ (thesis §3.2), saturated to the torque box."""

import numpy as np

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.braking.registry import register_law
from drake_brake.errors import DrakeBrakeError


def joint_damping(
    v: np.ndarray, damping: np.ndarray, u_min: np.ndarray, u_max: np.ndarray
) -> np.ndarray:
    """ũ = clip(−K_d v, ũ_min, ũ_max), with K_d = diag(damping)."""
    return np.minimum(np.maximum(-damping * v, u_min), u_max)  # np.clip without its wrapper


def saturates(v: np.ndarray, damping: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> bool:
    """Whether −K_d v leaves the box, so that joint_damping clips it."""
    # Scalar Python (n = 7: cheaper than numpy's masks); NaN fails the test: saturates.
    for u, lo, hi in zip((-damping * v).tolist(), u_min.tolist(), u_max.tolist(), strict=True):
        if not lo <= u <= hi:
            return True
    return False


@register_law
class JointDamping(BrakingLaw):
    """ũ = −K_d q̇ (§3.2), clipped to the torque box; K_d from braking.damping, or the robot's
    default gains where that is empty."""

    name = "joint_damping"
    propagation = Propagation.DAMPING
    uses_damping = True
    # midpoint: the thesis' scheme freezes M at each step's start, an error first order in Δ
    # and optimistic where M grows along the stop; the midpoint rule's is second order, below
    # what the closed form's continuous −K_d q̇ leaves on the safe side of the controller's
    # held torque (a held −K_d q̇_k brakes harder than its continuous decay): docs/guarantee.md.
    varying_inertia_scheme = "midpoint"

    def __init__(
        self, params, *, effort_limit, control_period, default_damping=None, gravity_margin=None
    ):
        super().__init__(
            params,
            effort_limit=effort_limit,
            control_period=control_period,
            default_damping=default_damping,
            gravity_margin=gravity_margin,
        )
        gains = params.damping if len(params.damping) else default_damping
        if gains is None or len(gains) == 0:
            raise DrakeBrakeError(
                f"braking.damping: joint_damping needs {self.n} gains (one per joint) and this "
                "robot has no default gains; set braking.damping"
            )
        self.damping = np.asarray(gains, dtype=float)
        if self.damping.shape != (self.n,):
            source = "" if len(params.damping) else " (the robot's default gains)"
            raise DrakeBrakeError(
                f"braking.damping: needs {self.n} gains (one per joint), "
                f"got {len(self.damping)}{source}"
            )
        if not np.all(np.isfinite(self.damping) & (self.damping >= 0.0)):
            raise DrakeBrakeError(
                f"braking.damping: every gain must be finite and ≥ 0 N·m·s/rad, got {gains}"
            )

    def raw(self, M, v, u_min, u_max, modes):
        return joint_damping(v, self.damping, u_min, u_max)
