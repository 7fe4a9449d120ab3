"""!Person: a standing or walking adult, carrying a cup in the right hand and reaching with it.

Sizes: the 50th-percentile man (18–65 years) of DIN 33402-2:2005-12, in m: stature 1.750, eye
height 1.630, shoulder height 1.450, elbow height 1.100, body depth 0.285, elbow to grip axis
0.350. Derived: the upper arm is shoulder minus elbow height (0.350), the head a sphere from eye
height to the stature (centre 1.630, radius 0.120). Assumed (not in the standard's table used):
the limbs' radii (upper arm 0.050, forearm 0.040) and the hand with its cup, a sphere of radius
0.070 at the grip axis. Trunk and legs are one vertical cylinder from the floor to the shoulders,
of radius half the body depth (0.1425; in three stacked pieces), the shoulders beside it (the
shoulder breadth this implies, 0.485 m over the upper arms, is not checked against a source).

Shapes are spheres and cylinders only: Drake measures every pair with a sphere analytically, coal
the cylinder–cylinder pairs against the arm's cylinders (tests/test_person.py checks both against
an independent convex program); Drake 1.51 can loop on capsule–capsule distances.

Frame O: on the floor between the feet, x the direction the person faces, z up, at `position`
turned by `heading` about z; a `motion` translates it (walking). The right arm carries the cup:
the upper arm hangs and the forearm points forward (elbow at 90°); over `reach_times` [start, end]
s it reaches, the shoulder rising to `reach_angle` rad (0: hanging; π/2: forward) while the elbow
straightens, on a minimum-jerk phase. The left arm hangs.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses
import functools
import math

import numpy as np
from matplotlib.patches import Circle, Rectangle
from pydrake.geometry import Cylinder, Sphere
from pydrake.math import RigidTransform, RollPitchYaw

from drake_brake.checks import check_point, finite
from drake_brake.errors import DrakeBrakeError
from drake_brake.motion import PEAK_VELOCITY_FACTOR
from drake_brake.scene.obstacle import PLOT_STYLE, Obstacle, register_obstacle

STATURE = 1.750  # m, DIN 33402-2 P50 man
EYE_HEIGHT = 1.630
SHOULDER_HEIGHT = 1.450
ELBOW_HEIGHT = 1.100
BODY_DEPTH = 0.285
FOREARM = 0.350  # elbow to grip axis
UPPER_ARM = SHOULDER_HEIGHT - ELBOW_HEIGHT  # 0.350
HEAD_RADIUS = STATURE - EYE_HEIGHT  # 0.120
TRUNK_RADIUS = BODY_DEPTH / 2
UPPER_ARM_RADIUS = 0.050  # assumed
FOREARM_RADIUS = 0.040  # assumed
HAND_RADIUS = 0.070  # assumed: the hand with its cup
SHOULDER_Y = TRUNK_RADIUS + UPPER_ARM_RADIUS  # m, the shoulder joints beside the trunk
# The trunk's cylinder in this many stacked pieces (the same volume): their bounding spheres,
# which cull the pairs before coal measures them, are much tighter than the whole trunk's.
TRUNK_SEGMENTS = 3


def _phase(t: float, start: float, end: float) -> tuple[float, float]:
    """(s, ds/dt) of a minimum-jerk phase from 0 at `start` to 1 at `end`."""
    if t <= start:
        return 0.0, 0.0
    if t >= end:
        return 1.0, 0.0
    T = end - start
    u = (t - start) / T
    return 10 * u**3 - 15 * u**4 + 6 * u**5, (30 * u**2 - 60 * u**3 + 30 * u**4) / T


def _limb(shoulder: np.ndarray, angle: float, length: float) -> RigidTransform:
    """A limb segment from `shoulder` (in O) pitched `angle` forward from hanging: its cylinder's
    pose (the cylinder's axis z along the segment, centred on it)."""
    R = RollPitchYaw(0.0, math.pi - angle, 0.0).ToRotationMatrix()  # z down, then forward
    return RigidTransform(R, shoulder + R.col(2) * length / 2)


@functools.cache
def _still_parts() -> tuple[RigidTransform, ...]:
    """X_OG of the parts that never move in O (trunk, head, the hanging left arm): built once,
    as the poses are read at every distance query (shared: RigidTransforms are not mutated)."""
    left = np.array([0.0, SHOULDER_Y, SHOULDER_HEIGHT])
    left_elbow = left + np.array([0.0, 0.0, -UPPER_ARM])
    trunk = SHOULDER_HEIGHT / TRUNK_SEGMENTS
    return (
        *(RigidTransform([0.0, 0.0, (k + 0.5) * trunk]) for k in range(TRUNK_SEGMENTS)),
        RigidTransform([0.0, 0.0, EYE_HEIGHT]),
        _limb(left, 0.0, UPPER_ARM),
        _limb(left_elbow, 0.0, FOREARM),
    )


@functools.lru_cache(maxsize=8)
def _right_arm(shoulder: float, forearm: float) -> tuple[RigidTransform, ...]:
    """X_OG of the upper arm, forearm and cup at these pitches (rad, _angles): cached, as the
    poses are read at every distance query and the arm holds still outside the reach."""
    right = np.array([0.0, -SHOULDER_Y, SHOULDER_HEIGHT])
    upper = _limb(right, shoulder, UPPER_ARM)
    elbow = right + upper.rotation().col(2) * UPPER_ARM
    lower = _limb(elbow, forearm, FOREARM)
    grip = elbow + lower.rotation().col(2) * FOREARM
    return upper, lower, RigidTransform(grip)


@functools.lru_cache(maxsize=8)
def _floor_pose(x: float, y: float, heading: float) -> RigidTransform:
    """X_WO of a person standing at (x, y) m facing `heading` rad (cached like _right_arm)."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, heading), [x, y, 0.0])


@register_obstacle
@dataclasses.dataclass
class Person(Obstacle):
    name: str = "person"
    # m, floor x y, each within ±100.
    position: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0])
    heading: float = 0.0  # rad, about world z: where the person faces (0: along +x)
    # s, [start, end]: the right arm reaches with the cup; empty: no reach (the cup carried).
    reach_times: list[float] = dataclasses.field(default_factory=list)
    reach_angle: float = 1.0  # rad, in [0, π/2]: the shoulder's rise at the end of the reach

    def check(self, field: str) -> None:
        check_point(f"{field}.position", self.position, 2)
        if not finite(self.heading):
            raise DrakeBrakeError(
                f"{field}.heading must be a finite angle (rad), got {self.heading}"
            )
        if not (finite(self.reach_angle) and 0 <= self.reach_angle <= math.pi / 2):
            raise DrakeBrakeError(
                f"{field}.reach_angle must be in [0, π/2] rad, got {self.reach_angle}"
            )
        r = self.reach_times
        if r and not (len(r) == 2 and all(finite(x) for x in r) and 0 <= r[0] < r[1]):
            raise DrakeBrakeError(
                f"{field}.reach_times must be [start, end] s with 0 ≤ start < end, got {r}"
            )
        super().check(field)

    def moves(self) -> bool:
        return self.motion is not None or bool(self.reach_times)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        x, y = self.position
        return _floor_pose(float(x), float(y), float(self.heading))

    def collision_shape(self):
        return self.parts()[0][1], self.X_OG_at(0.0)[0]

    def parts(self):
        trunk = SHOULDER_HEIGHT / TRUNK_SEGMENTS
        return [
            *((f"_trunk_{k}", Cylinder(TRUNK_RADIUS, trunk)) for k in range(TRUNK_SEGMENTS)),
            ("_head", Sphere(HEAD_RADIUS)),
            ("_left_upper_arm", Cylinder(UPPER_ARM_RADIUS, UPPER_ARM)),
            ("_left_forearm", Cylinder(FOREARM_RADIUS, FOREARM)),
            ("_right_upper_arm", Cylinder(UPPER_ARM_RADIUS, UPPER_ARM)),
            ("_right_forearm", Cylinder(FOREARM_RADIUS, FOREARM)),
            ("_cup", Sphere(HAND_RADIUS)),
        ]

    def _angles(self, t: float) -> tuple[float, float, float, float]:
        """(shoulder, forearm) pitch of the right arm from hanging, rad, and their rates."""
        s, ds = _phase(t, *self.reach_times) if self.reach_times else (0.0, 0.0)
        shoulder = self.reach_angle * s
        forearm = math.pi / 2 + (self.reach_angle - math.pi / 2) * s  # elbow straightens
        return shoulder, forearm, self.reach_angle * ds, (self.reach_angle - math.pi / 2) * ds

    def X_OG_at(self, t: float):
        shoulder, forearm, _, _ = self._angles(t)
        return [*_still_parts(), *_right_arm(shoulder, forearm)]

    def peak_speed(self) -> float:
        """m/s: the walk's peak plus the reach's bound (the shoulder's rate times the farthest
        point of the upper arm, then the forearm's rate times the forearm and cup), summed while
        both may happen at once, the larger when the reach comes after the walk."""
        walk = super().peak_speed()
        if not self.reach_times:
            return walk
        start, end = self.reach_times
        rate = PEAK_VELOCITY_FACTOR / (end - start)  # ds/dt at its peak
        shoulder, forearm = self.reach_angle * rate, abs(self.reach_angle - math.pi / 2) * rate
        reach = max(
            shoulder * (UPPER_ARM + UPPER_ARM_RADIUS),
            shoulder * UPPER_ARM + forearm * (FOREARM + HAND_RADIUS),
        )
        walking_until = math.inf
        if self.motion is not None and not self.motion.velocity:
            walking_until = self.motion.times[-1]
        return max(walk, reach) if start >= walking_until else walk + reach

    def draw(self, ax, axes, *, center, reach) -> None:
        """The trunk where the person starts and where their walk ends (waypoints), fainter."""
        i, j = axes
        times = [0.0]
        if self.motion is not None and self.motion.times:
            times.append(self.motion.times[-1])
        for k, t in enumerate(times):
            p = self.geometry_poses(t)[0].translation()
            style = dict(PLOT_STYLE, alpha=PLOT_STYLE["alpha"] * (0.5 if k == 0 else 1.0))
            if 2 not in axes:  # seen from above: the trunk's circle
                ax.add_patch(Circle((p[i], p[j]), TRUNK_RADIUS, **style))
                continue
            h = 0 if j == 2 else 1  # seen from the side: the trunk up to the shoulders
            lo = [p[i] - TRUNK_RADIUS, 0.0] if h == 0 else [0.0, p[j] - TRUNK_RADIUS]
            size = (
                (2 * TRUNK_RADIUS, SHOULDER_HEIGHT)
                if h == 0
                else (SHOULDER_HEIGHT, 2 * TRUNK_RADIUS)
            )
            ax.add_patch(Rectangle(lo, *size, **style))
