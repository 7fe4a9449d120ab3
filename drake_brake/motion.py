"""The nominal motion as a Drake trajectory: minimum-jerk segments through joint-space waypoints.

q_d(t) goes from `initial` through each waypoint in turn, segment i taking durations[i] s, each a
quintic blend q = a + Δq·(10s³ − 15s⁴ + 6s⁵), s = (t − t_i)/T_i, with zero velocity and
acceleration at both ends (the thesis' move_joint(q, t)). After the last waypoint the motion
holds it: the PiecewisePolynomial ends with a constant segment of HOLD_DURATION s, and past its end
a PiecewisePolynomial is clamped (its value at the end time), so the hold lasts forever.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import JointLimits

# Peak of the minimum-jerk profile's velocity, in units of Δq / T: ṡ(1/2) = 30/16.
PEAK_VELOCITY_FACTOR = 1.875
# s, the constant segment after the last waypoint (any length: the trajectory clamps past it).
HOLD_DURATION = 1.0


def joint_names(plant: MultibodyPlant) -> list[str]:
    """The actuated joints' names, in actuator order (= position order for the arms here)."""
    return [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()]


def minimum_jerk_trajectory(
    *,
    initial: Sequence[float],
    waypoints: Sequence[Sequence[float]],
    durations: Sequence[float],
) -> PiecewisePolynomial:
    """q_d(t), an n×1 PiecewisePolynomial: the quintic segments, then the hold (see the module).

    Raises DrakeBrakeError naming the field (motion.initial, motion.waypoints[i],
    motion.durations[i]) if a count is wrong, a value is not finite or a duration is not > 0.
    """
    initial = np.asarray(initial, dtype=float)
    n = initial.shape[0] if initial.ndim == 1 else -1
    if initial.ndim != 1 or n == 0 or not np.all(np.isfinite(initial)):
        raise DrakeBrakeError(f"motion.initial must be a list of finite angles, got {initial}")
    if len(waypoints) != len(durations):
        raise DrakeBrakeError(
            f"motion.durations: needs one duration per waypoint ({len(waypoints)}), "
            f"got {len(durations)}"
        )
    if not waypoints:
        raise DrakeBrakeError("motion.waypoints: needs at least one waypoint")
    points = [initial]
    for i, w in enumerate(waypoints):
        w = np.asarray(w, dtype=float)
        if w.shape != (n,) or not np.all(np.isfinite(w)):
            raise DrakeBrakeError(
                f"motion.waypoints[{i}] must be {n} finite angles (rad), got {np.ravel(w).tolist()}"
            )
        points.append(w)
    for i, T in enumerate(durations):
        if not (np.isfinite(T) and T > 0):
            raise DrakeBrakeError(f"motion.durations[{i}] must be > 0 s, got {T}")
    durations = np.asarray(durations, dtype=float)
    breaks = np.concatenate([[0.0], np.cumsum(durations)])
    segments = []
    for a, b, T in zip(points[:-1], points[1:], durations, strict=True):
        dq = b - a
        # In the segment's own time τ = t − t_i: a + Δq (10 τ³/T³ − 15 τ⁴/T⁴ + 6 τ⁵/T⁵).
        coefficients = np.stack(
            [a, 0 * a, 0 * a, 10 * dq / T**3, -15 * dq / T**4, 6 * dq / T**5], axis=1
        )
        segments.append(np.array([[Polynomial(c)] for c in coefficients]))
    segments.append(np.array([[Polynomial([p])] for p in points[-1]]))
    return PiecewisePolynomial(segments, list(np.append(breaks, breaks[-1] + HOLD_DURATION)))


def motion_points(trajectory: PiecewisePolynomial) -> tuple[np.ndarray, np.ndarray]:
    """(points, durations) of a minimum_jerk_trajectory: [initial; waypoints] (m+1, n), and the
    m segments' durations, s (the final hold is left out)."""
    breaks = np.asarray(trajectory.get_segment_times())
    points = np.array([trajectory.value(t)[:, 0] for t in breaks[:-1]])
    return points, np.diff(breaks[:-1])


def motion_end_time(trajectory: PiecewisePolynomial) -> float:
    """When the arm reaches the last waypoint, s (the hold starts)."""
    return float(trajectory.get_segment_times()[-2])


def peak_velocity(trajectory: PiecewisePolynomial) -> np.ndarray:
    """Largest |q̇_d| per joint over a minimum_jerk_trajectory, rad/s (at mid-segment)."""
    points, durations = motion_points(trajectory)
    dq = np.abs(np.diff(points, axis=0))
    return PEAK_VELOCITY_FACTOR * np.max(dq / durations[:, None], axis=0)


def check_motion(
    trajectory: PiecewisePolynomial,
    limits: JointLimits,
    joint_names: Sequence[str] | None = None,
) -> None:
    """Raises DrakeBrakeError if a point of a minimum_jerk_trajectory is outside the position
    limits or a segment is faster than the velocity limits allow, naming the field and the
    allowed range. (Each segment is monotonic, so checking the points checks the whole path.)"""
    points, durations = motion_points(trajectory)
    n = points.shape[1]
    if limits.position_lower.shape != (n,):
        raise DrakeBrakeError(
            f"motion: the robot has {limits.position_lower.shape[0]} joints, the motion {n}"
        )
    names = list(joint_names) if joint_names else [f"joint {j}" for j in range(n)]
    lo, hi = limits.position_lower, limits.position_upper
    for i, p in enumerate(points):
        where = "motion.initial" if i == 0 else f"motion.waypoints[{i - 1}]"
        bad = np.flatnonzero((p < lo) | (p > hi))
        if bad.size:
            j = bad[0]
            raise DrakeBrakeError(
                f"{where}: {names[j]} = {p[j]:.6g} rad is outside the joint limits "
                f"[{lo[j]:.6g}, {hi[j]:.6g}] rad"
            )
    for i, T in enumerate(durations):
        peak = PEAK_VELOCITY_FACTOR * np.abs(points[i + 1] - points[i]) / T
        bad = np.flatnonzero(peak > limits.velocity)
        if bad.size:
            j = bad[0]
            shortest = PEAK_VELOCITY_FACTOR * abs(points[i + 1, j] - points[i, j])
            raise DrakeBrakeError(
                f"motion.durations[{i}] = {T:.6g} s is too short: {names[j]} would peak at "
                f"{peak[j]:.4g} rad/s, over its velocity limit {limits.velocity[j]:.4g} rad/s; "
                f"allowed: ≥ {shortest / limits.velocity[j]:.4g} s"
            )
