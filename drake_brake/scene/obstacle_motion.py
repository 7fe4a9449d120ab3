"""How an obstacle moves: `motion:` on any scene.obstacles entry.

The obstacle's frame O is translated by an offset p(t) (world frame) from the pose its own fields
give (X_WO): X_WO(t) = [I, p(t)] · X_WO. Either a constant velocity from t = 0, or timed
waypoints: before the first time the obstacle holds the first offset, after the last it holds the
last (it stops there), and between two waypoints it follows a minimum-jerk blend (at rest at each
waypoint, the nominal motion's profile, motion.py) or a straight line at constant speed
(`linear`: a person walking at a steady pace, ISO 13855's 1.6 m/s).

`speed_bound` is the v_max the safety layer is told (the `bounded` mode inflates the obstacle by
v_max·(t_i + reaction time); both modes use it between prediction samples): it must bound the
speed of every point of the obstacle. Left at -1 it is the motion's own peak speed (the
obstacle's, obstacle.py `peak_speed`); a declared bound below the peak is run and flagged.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import math

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.checks import MAX_SCENE_SPEED, MAX_SCENE_TIME, check_point, check_vector, finite
from drake_brake.errors import DrakeBrakeError
from drake_brake.motion import PEAK_VELOCITY_FACTOR, minimum_jerk_trajectory

PROFILES = ("minimum_jerk", "linear")
MIN_WAYPOINT_GAP = 1e-6  # s


@dataclasses.dataclass
class ObstacleMotion:
    # m/s, world: a constant velocity from t = 0 on, at most 100 m/s (empty with waypoints).
    velocity: list[float] = dataclasses.field(default_factory=list)
    # s, in [0, 1e5] and increasing (by > 1 µs): when the obstacle is at each of `offsets`.
    times: list[float] = dataclasses.field(default_factory=list)
    # m, world, each coordinate within ±100: the frame's offset from its pose at each time.
    offsets: list[list[float]] = dataclasses.field(default_factory=list)
    # Between waypoints: minimum_jerk (at rest at each waypoint) or linear (constant speed).
    profile: str = "minimum_jerk"
    # m/s, in [0, 100], v_max of any point of the obstacle told to the safety layer; -1: its
    # peak speed (which must be ≤ 100 m/s).
    speed_bound: float = -1.0

    def check(self, field: str) -> None:
        """Raises DrakeBrakeError naming `field` (scene.obstacles[i].motion.<key>) and the range."""
        if self.velocity and (self.times or self.offsets):
            raise DrakeBrakeError(
                f"{field}: give either velocity or times and offsets (waypoints), not both"
            )
        if self.velocity:
            if not np.all(np.abs(check_vector(f"{field}.velocity", self.velocity)) <= 1e3):
                # |v|² must not overflow in the speed check below.
                raise DrakeBrakeError(f"{field}.velocity must be ≤ 1000 m/s, got {self.velocity}")
        elif not self.times:
            raise DrakeBrakeError(
                f"{field}: needs a velocity (m/s, 3 numbers) or waypoints (times, offsets)"
            )
        else:
            self._check_waypoints(field)
        if self.profile not in PROFILES:
            raise DrakeBrakeError(
                f"{field}.profile: unknown '{self.profile}'; allowed: {', '.join(PROFILES)}"
            )
        if not self.peak_speed() <= MAX_SCENE_SPEED:
            raise DrakeBrakeError(
                f"{field}: its peak speed must be ≤ {MAX_SCENE_SPEED:g} m/s, got "
                f"{self.peak_speed():.6g} m/s (velocity, or offsets over times)"
            )
        bound = self.speed_bound
        if not (finite(bound) and (0 <= bound <= MAX_SCENE_SPEED or bound == -1)):
            raise DrakeBrakeError(
                f"{field}.speed_bound must be in [0, {MAX_SCENE_SPEED:g}] m/s (or -1: the "
                f"motion's own peak speed), got {bound}"
            )

    def _check_waypoints(self, field: str) -> None:
        if len(self.offsets) != len(self.times):
            raise DrakeBrakeError(
                f"{field}.offsets: needs one offset per time ({len(self.times)}), "
                f"got {len(self.offsets)}"
            )
        for i, p in enumerate(self.offsets):
            check_point(f"{field}.offsets[{i}]", p)
        times = self.times
        if not all(finite(x) and 0 <= x <= MAX_SCENE_TIME for x in times):
            raise DrakeBrakeError(
                f"{field}.times must be in [0, {MAX_SCENE_TIME:g}] s, got {times}"
            )
        for i in range(1, len(times)):
            # Drake's trajectories need their breaks apart by more than rounding.
            if not times[i] > times[i - 1] + MIN_WAYPOINT_GAP:
                raise DrakeBrakeError(
                    f"{field}.times must be strictly increasing (s), by more than "
                    f"{MIN_WAYPOINT_GAP:g} s, got {times} "
                    f"(times[{i}] = {times[i]} ≤ times[{i - 1}] = {times[i - 1]})"
                )

    def trajectory(self) -> PiecewisePolynomial | None:
        """p(t) as a 3×1 PiecewisePolynomial for waypoints (None for a constant velocity)."""
        if self.velocity:
            return None
        points = np.asarray(self.offsets, dtype=float)
        times = np.asarray(self.times, dtype=float)
        if len(times) == 1:
            return PiecewisePolynomial(points[0].reshape(3, 1))
        if self.profile == "linear":
            return PiecewisePolynomial.FirstOrderHold(times, points.T)
        profile = minimum_jerk_trajectory(
            initial=points[0], waypoints=list(points[1:]), durations=list(np.diff(times))
        )
        profile.shiftRight(times[0])
        return profile

    def peak_speed(self) -> float:
        """m/s, the largest speed of the obstacle frame along this motion (exact: the profile's
        peak in every segment)."""
        if self.velocity:
            return float(np.linalg.norm(self.velocity))
        points = np.asarray(self.offsets, dtype=float)
        if len(points) < 2:
            return 0.0
        factor = 1.0 if self.profile == "linear" else PEAK_VELOCITY_FACTOR
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(self.times)
        return float(factor * steps.max())


class OffsetPath:
    """p(t) (m, world) of an ObstacleMotion, evaluated fast and clamped outside its times."""

    def __init__(self, motion: ObstacleMotion):
        self._velocity = np.asarray(motion.velocity, dtype=float) if motion.velocity else None
        self._trajectory = motion.trajectory()
        if self._trajectory is not None:
            self._start = self._trajectory.start_time()
            self._end = self._trajectory.end_time()
            self._first = self._trajectory.value(self._start).ravel()
            self._last = self._trajectory.value(self._end).ravel()

    def __call__(self, t: float) -> np.ndarray:
        if self._velocity is not None:
            return self._velocity * max(t, 0.0)
        if not t > self._start or not math.isfinite(t):
            return self._first.copy()
        if t >= self._end:
            return self._last.copy()
        return self._trajectory.value(t).ravel()
