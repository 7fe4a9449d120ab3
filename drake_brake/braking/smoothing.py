"""The two smoothings of bang-bang braking near rest (thesis §3.4)."""

import numpy as np


def small_region(u: np.ndarray, v: np.ndarray, epsilon: float) -> np.ndarray:
    """(3.11), with one factor for all joints: the torque fades as max_i |q̇_i|/ε below ε.

    (3.11) fades each joint by its own |q̇_i|/ε. That turns the torque away from −M q̇, so the joints
    no longer stop together, and where joint axes align (small modal inertias) the per-joint fade
    held at 1 kHz can oscillate without end (benchmarks/braking.py). One common factor keeps the
    direction, and q̈ = −c q̇ then brings every joint to rest at the same exponential rate.
    """
    return u * min(1.0, float(np.max(np.abs(v))) / epsilon)


def oscillation_check(
    u: np.ndarray, m_Q: np.ndarray, Q: np.ndarray, v: np.ndarray, period: float
) -> np.ndarray:
    """Algorithm 3: a modal coordinate that would cross zero within one control period gets the
    torque −m_Q,i q̇_Q,i / period, which brings it to rest exactly at the period's end."""
    u_Q = Q.T @ u
    p_Q = m_Q * (Q.T @ v)  # modal momentum
    # arrives_within per coordinate, in scalar Python (n = 7: cheaper than numpy's masks).
    checked = [
        -p / period if abs(p) <= period * abs(x) else x
        for p, x in zip(p_Q.tolist(), u_Q.tolist(), strict=True)
    ]
    return Q @ np.array(checked)


def arrives_within(p_Q: np.ndarray, u_Q: np.ndarray, period: float) -> np.ndarray:
    """Algorithm 3's test, per modal coordinate: t_check = |m_Q,i q̇_Q,i / ũ_Q,i| ≤ period, for
    momenta p_Q and modal torques u_Q of any matching shape. 0/0 (at rest, no torque) counts as
    arriving now; a momentum with no torque never arrives."""
    return np.abs(p_Q) <= period * np.abs(u_Q)
