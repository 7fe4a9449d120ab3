"""Where every geometry of the pairs is, for one configuration and one time: X_WG as a [R | p]
array per geometry, the robot's from q, the obstacles' from time. The pairs' axis-segment lower
bounds (segments.py) are computed from these poses in one call; coal measures from them too.

The robot's geometries are posed by the compiled chain (robot_poses.py) where it models the
plant, else read from SceneGraph with the plant's positions set; fixed obstacles once, when
built; moving obstacles at the time asked, from their own geometry_poses (Clearance.
pose_moving_by, checked against SceneGraph's) or read from SceneGraph at that time.
"""

from __future__ import annotations

import math

import coal
import numpy as np
from pydrake.geometry import SceneGraphInspector

from drake_brake.distance.pairs import GeometryPair
from drake_brake.distance.robot_poses import RobotPoses
from drake_brake.distance.segments import pair_lower_bounds, pair_lower_bounds_numpy
from drake_brake.distance.shapes import axis_of


class GeometryPoses:
    """Every pair's geometries posed (self.X) and the pairs' lower bounds at those poses."""

    def __init__(
        self,
        pairs: list[GeometryPair],
        inspector: SceneGraphInspector,
        query_object,
        moving: set,
        *,
        compiled: bool,
    ):
        geometries = sorted(
            {g for p in pairs for g in (p.robot, p.obstacle)}, key=lambda g: g.get_value()
        )
        at = {g: i for i, g in enumerate(geometries)}
        self.row_of = at
        self.ia = np.array([at[p.robot] for p in pairs], dtype=np.int64)
        self.ib = np.array([at[p.obstacle] for p in pairs], dtype=np.int64)
        robot = {p.robot for p in pairs}
        self.robot = [(i, g) for i, g in enumerate(geometries) if g in robot]
        self.robot_rows = np.array([i for i, _ in self.robot], dtype=np.int64)
        self.moving = [(i, g) for i, g in enumerate(geometries) if g in moving]
        self.axes = np.array(
            [(*axis_of(inspector.GetShape(p.robot)), *axis_of(inspector.GetShape(p.obstacle)))
             for p in pairs], dtype=float,
        ).reshape(len(pairs), 4)  # fmt: skip
        self.X = np.zeros((len(geometries), 3, 4))
        for i, g in enumerate(geometries):
            self.X[i] = query_object.GetPoseInWorld(g).GetAsMatrix34()
        self._robot_X = np.zeros((len(self.robot), 3, 4))
        self.sources = None  # [(rows of each part, obstacle)]: moving obstacles' own poses
        self.time = math.nan  # s: the moving obstacles are posed at this time
        self.lower = np.zeros(len(pairs))
        self._bounds = pair_lower_bounds if compiled else pair_lower_bounds_numpy
        self.lower_bounds(np.zeros(len(pairs)))  # compiles (or loads) the kernel now

    def pose_robot(self, query_object, q, poses: RobotPoses | None) -> None:
        """The robot's geometries at q: by `poses`, or SceneGraph's (its positions set at q)."""
        if poses is not None:
            poses.into(q, self._robot_X)
            self.X[self.robot_rows] = self._robot_X
            return
        for i, g in self.robot:
            self.X[i] = query_object.GetPoseInWorld(g).GetAsMatrix34()

    def pose_moving(self, query_object, time: float) -> None:
        """The moving obstacles at `time` s (SceneGraph's context at that time), unless there."""
        if time == self.time:
            return
        if self.sources is not None:
            for rows, obstacle in self.sources:
                for i, X_WG in zip(rows, obstacle.geometry_poses(time), strict=True):
                    if i >= 0:
                        self.X[i] = X_WG.GetAsMatrix34()
        else:
            for i, g in self.moving:
                self.X[i] = query_object.GetPoseInWorld(g).GetAsMatrix34()
        self.time = time

    def lower_bounds(self, offset: np.ndarray) -> np.ndarray:
        """The pairs in increasing order of their lower bound (self.lower, m, at the poses set,
        less each pair's offset, m); empty if a bound is NaN (a pose not finite)."""
        return self._bounds(self.X, self.ia, self.ib, self.axes, offset, self.lower)

    def transform(self, k: int, robot: bool) -> coal.Transform3s:
        """Pair k's robot (or obstacle) geometry pose, as coal wants it."""
        X = self.X[self.ia[k] if robot else self.ib[k]]
        return coal.Transform3s(X[:, :3], X[:, 3])
