"""Joint-space damping braking, ũ = −K_d q̇ (thesis §3.2), saturated to the torque box."""

import numpy as np


def joint_damping(
    v: np.ndarray, damping: np.ndarray, u_min: np.ndarray, u_max: np.ndarray
) -> np.ndarray:
    """ũ = clip(−K_d v, ũ_min, ũ_max), with K_d = diag(damping)."""
    return np.clip(-damping * v, u_min, u_max)


def saturates(v: np.ndarray, damping: np.ndarray, u_min: np.ndarray, u_max: np.ndarray) -> bool:
    """Whether −K_d v leaves the box, so that joint_damping clips it."""
    u = -damping * v
    return not bool(np.all((u >= u_min) & (u <= u_max)))
