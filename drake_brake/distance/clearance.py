"""Clearance: the signed distance between the robot's monitored geometry and the obstacles, at
one configuration and one time, m (negative: penetrating; +inf: nothing to measure; NaN: the
configuration is not finite, which the trigger treats as "brake").

Two ways, with the same answer:

- ``pair_distances`` measures every pair (pairs.py: SceneGraph or coal, whichever is exact for
  it) at SceneGraph's poses: the obviously correct one, which the reference d̂ uses
  (reference.py);
- ``distance`` is the fast path: every pair's axis-segment lower bound first, in one call
  (poses.py, segments.py), then the pairs in its order, each measured exactly, until the next
  bound is no lower than the best so far (sorted: that pair and every later one cannot be
  closer). Most pairs cost a bound (a person's 90 against the arm). With ``compiled`` the robot
  is posed by the compiled chain (robot_poses.py) and the bounds are compiled; without it both
  are SceneGraph's and numpy's.

A row of a predicted braking path may measure the obstacles grown by an offset per pair
(obstacles that move within speed bounds, rows.py): ``distance(q, offset=...)`` is then
min over pairs of (distance − offset).

One diagram context is created here and reused; nothing is parsed or built per call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import coal
import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometryId, GeometrySet, Role
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram

from drake_brake.distance.lever_arms import lever_arms
from drake_brake.distance.pairs import (
    CoalEngine,
    GeometryPair,
    check_supported,
    coal_shapes,
    find_pairs,
)
from drake_brake.distance.poses import GeometryPoses
from drake_brake.distance.robot_poses import robot_poses
from drake_brake.errors import DrakeBrakeError


def _tf(X) -> coal.Transform3s:
    return coal.Transform3s(X.rotation().matrix(), X.translation())


class Clearance:
    """Signed distances robot–obstacles for any configuration (see the module).

    ``diagram`` is a built Diagram holding the finalized ``plant`` (with the robot
    ``robot_instance``) connected to ``scene_graph``, with the obstacles registered. The robot's
    geometries are the proximity geometries of its bodies (of ``bodies`` only, if given: body
    names in ``robot_instance``); the obstacles are all other proximity geometries; obstacles on
    the plant's bodies are fixed, any other frame may move (scene/world.py).
    """

    def __init__(
        self,
        *,
        diagram: Diagram,
        plant: MultibodyPlant,
        scene_graph,
        robot_instance: ModelInstanceIndex,
        bodies: Sequence[str] | None = None,
        compiled: bool = True,
    ):
        if not plant.is_finalized():
            raise DrakeBrakeError("Clearance: plant must be finalized")
        if not plant.geometry_source_is_registered():
            raise DrakeBrakeError("Clearance: plant must be registered with scene_graph")
        self.diagram = diagram  # owns plant and scene_graph: kept alive with this Clearance
        self.plant, self.scene_graph, self.robot_instance = plant, scene_graph, robot_instance
        self.compiled = bool(compiled)
        self.n = plant.num_positions(robot_instance)
        self._context = diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyMutableContextFromRoot(self._context)
        self._query_port = scene_graph.get_query_output_port()
        inspector = scene_graph.model_inspector()
        all_bodies = [plant.get_body(i) for i in plant.GetBodyIndices(robot_instance)]
        robot_all = {g for b in all_bodies for g in plant.GetCollisionGeometriesForBody(b)}
        selected = [
            g for b in self._robot_bodies(bodies) for g in plant.GetCollisionGeometriesForBody(b)
        ]
        self.pairs = find_pairs(inspector, robot_all, selected)
        source = plant.get_source_id()
        anchored = {
            g for g in inspector.GetAllGeometryIds() if inspector.BelongsToSource(g, source)
        }
        # Obstacle geometries that move (their poses depend on time).
        self.moving = {p.obstacle for p in self.pairs if p.obstacle not in anchored}
        self._coal = coal_shapes(inspector, self.pairs)
        query_object = self._query_port.Eval(self._sg_context)
        self._fixed_tf = [
            None if p.obstacle in self.moving else _tf(query_object.GetPoseInWorld(p.obstacle))
            for p in self.pairs
        ]
        self._poses = GeometryPoses(
            self.pairs, inspector, query_object, self.moving, compiled=self.compiled
        )
        self._geometries = self._poses.row_of
        self._pair_rows = list(zip(self._poses.ia.tolist(), self._poses.ib.tolist(), strict=True))
        robot = [g for _, g in self._poses.robot]
        self._robot_poses = (
            robot_poses(plant, self._plant_context, query_object, inspector, robot)
            if self.compiled
            else None
        )
        self._no_offsets = np.zeros(len(self.pairs))
        self._engine = CoalEngine()
        self._keep_only_scene_graph_pairs()
        check_supported(inspector, self._query_port.Eval(self._sg_context), self.pairs, self._coal)
        monitored = sorted({p.robot for p in self.pairs}, key=lambda g: g.get_value())
        # m per rad of joint path (lever_arms.py): the motion bound between rows.
        self.lever_arms = lever_arms(plant, robot_instance, inspector, monitored)

    # --- building -------------------------------------------------------------------------

    def _robot_bodies(self, bodies: Sequence[str] | None) -> list:
        plant, instance = self.plant, self.robot_instance
        all_bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
        if bodies is None:
            return all_bodies
        if len(bodies) == 0:
            raise DrakeBrakeError(
                "Clearance: bodies must name at least one robot body (or be None for all)"
            )
        names = {body.name() for body in all_bodies}
        unknown = [b for b in bodies if b not in names]
        if unknown:
            raise DrakeBrakeError(
                f"robot.monitored_bodies: {unknown} are not bodies of the robot; "
                f"allowed: {sorted(names)}"
            )
        return [plant.GetBodyByName(b, instance) for b in bodies]

    def _keep_only_scene_graph_pairs(self) -> None:
        """Filters, in this Clearance's own context only, every pair SceneGraph does not measure."""
        inspector = self._query_port.Eval(self._sg_context).inspector()
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(inspector.GetAllGeometryIds(Role.kProximity))
        )
        for p, shapes in zip(self.pairs, self._coal, strict=True):
            if shapes is None:
                declaration.AllowBetween(GeometrySet([p.robot]), GeometrySet([p.obstacle]))
        self.scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)

    def pose_moving_by(self, obstacles: Sequence[tuple[object, Sequence[GeometryId]]]) -> None:
        """Poses the moving obstacles' geometries for `distance` from each obstacle's own
        geometry_poses(t) (scene/obstacle.py; one geometry per part, at the identity in its
        frame), not SceneGraph's pose update, which then runs only when a SceneGraph pair is
        measured. Checked here against SceneGraph's poses (DrakeBrakeError if they differ:
        they are the same functions of time)."""
        index = self._poses
        sources = [
            ([index.row_of.get(g, -1) for g in ids], obstacle) for obstacle, ids in obstacles
        ]
        query_object = self._query_port.Eval(self._sg_context)
        for t in (0.0, 0.7, 1.9):
            self._set_time(t)
            for obstacle, ids in obstacles:
                for g, X_WG in zip(ids, obstacle.geometry_poses(t), strict=True):
                    error = np.max(np.abs(
                        query_object.GetPoseInWorld(g).GetAsMatrix34() - X_WG.GetAsMatrix34()
                    ))  # fmt: skip
                    if not error <= 1e-12:
                        raise DrakeBrakeError(
                            f"Clearance: obstacle '{obstacle.name}' is posed {error:.3g} m "
                            f"away from SceneGraph's pose of its geometry at t = {t} s"
                        )
        index.sources, index.time = sources, math.nan

    def rates(self, speed_bounds: dict) -> np.ndarray:
        """Each pair's obstacle speed bound (geometry -> m/s; 0 where absent), per pair."""
        return np.array([speed_bounds.get(p.obstacle, 0.0) for p in self.pairs], dtype=float)

    # --- measuring --------------------------------------------------------------------------

    def _set_time(self, t: float) -> None:
        if t != self._context.get_time():  # setting it again would recompute the poses
            self._context.SetTime(t)

    def _check_q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"Clearance: q must have shape ({self.n},), got {q.shape}")
        return q

    def distance(self, q, *, time: float = 0.0, offset=None, bound: float = math.inf) -> float:
        """min over the pairs of (signed distance − offset[k]) at robot positions q (n,) and
        obstacles at `time` s (fixed ones do not depend on it), m. Exact where it is below
        `bound`; a result ≥ `bound` says only that the distance is ≥ `bound` (the pairs that
        cannot be below it are not measured). NaN kept: q not finite, or a pair's NaN."""
        offset = self._no_offsets if offset is None else offset
        index, poses = self._poses, self._robot_poses
        placed = poses is None  # SceneGraph poses the robot: its positions first
        if placed:
            q = self._check_q(q)
            if not np.all(np.isfinite(q)):
                return math.nan
            self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        self._set_time(time)
        query_object = self._query_port.Eval(self._sg_context)
        index.pose_robot(query_object, q, poses)  # q not finite: NaN poses, no order below
        index.pose_moving(query_object, time)
        order, lower = index.lower_bounds(offset), index.lower
        if len(order) < len(lower):
            return math.nan  # a pose that is not finite
        best = math.inf
        for k in order:
            if lower[k] >= min(best, bound):
                break  # sorted: no later pair can be closer
            if self._coal[k] is None and not placed:
                self.plant.SetPositions(self._plant_context, self.robot_instance, q)
                placed = True
            d = self._fast_pair(query_object, int(k)) - offset[k]
            if d != d:
                return math.nan
            best = min(best, d)
        return best

    def _fast_pair(self, query_object, k: int) -> float:
        """Pair k's signed distance at the index's poses (SceneGraph's positions set for its)."""
        shapes = self._coal[k]
        if shapes is not None:
            X_O = self._fixed_tf[k]
            if X_O is None:
                X_O = self._poses.transform(k, False)
            return self._engine.distance(shapes, self._poses.transform(k, True), X_O)
        p = self.pairs[k]
        return query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle).distance

    def _query_at(self, q, time: float):
        """SceneGraph's query object with the robot at q and the obstacles at `time`."""
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        self._set_time(time)
        return self._query_port.Eval(self._sg_context)

    def pair_distances(self, q, *, time: float = 0.0) -> dict[GeometryPair, float]:
        """Every pair's signed distance at robot positions q (n,) and obstacles at `time`, m."""
        return dict(zip(self.pairs, self.every_pair(q, time=time), strict=True))

    def every_pair(self, q, *, time: float = 0.0) -> np.ndarray:
        """(pairs,) every pair's signed distance (self.pairs' order) at robot positions q (n,)
        and obstacles at `time`, m, at SceneGraph's poses, nothing culled: the reference's
        measurement (reference.py)."""
        query_object = self._query_at(self._check_q(q), time)
        poses = [None] * len(self._geometries)  # each geometry's pose, read once
        out = np.empty(len(self.pairs))
        for k, (p, shapes) in enumerate(zip(self.pairs, self._coal, strict=True)):
            if shapes is None:
                r = query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle)
                out[k] = r.distance
                continue
            a, b = self._pair_rows[k]
            for i, g in ((a, p.robot), (b, p.obstacle)):
                if poses[i] is None:
                    poses[i] = _tf(query_object.GetPoseInWorld(g))
            out[k] = self._engine.distance(shapes, poses[a], poses[b])
        return out

    def closest_points(self, q, *, time: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
        """(distance, p_WR, p_WO) of the closest pair at robot positions q (n,): the signed
        distance (m) and the witness points on the robot and on the obstacle, in world. For
        drawing (not on the trigger's path): every pair is measured. NaN and NaN points when q
        is not finite, (inf, NaN points) when there is no pair."""
        q = self._check_q(q)
        nowhere = np.full(3, math.nan)
        if not np.all(np.isfinite(q)):
            return math.nan, nowhere, nowhere
        best = (math.inf, nowhere, nowhere)
        query_object = self._query_at(q, time)
        for p, shapes in zip(self.pairs, self._coal, strict=True):
            if shapes is None:
                r = query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle)
                X_WA, X_WB = (query_object.GetPoseInWorld(g) for g in (r.id_A, r.id_B))
                p_A, p_B = X_WA @ r.p_ACa, X_WB @ r.p_BCb
                found = (r.distance, *((p_A, p_B) if r.id_A == p.robot else (p_B, p_A)))
            else:
                X_R, X_O = (_tf(query_object.GetPoseInWorld(g)) for g in (p.robot, p.obstacle))
                found = self._engine.witnesses(shapes, X_R, X_O)
            if found[0] < best[0]:
                best = found
        return float(best[0]), np.asarray(best[1], float), np.asarray(best[2], float)

    def distances_along(self, Q, *, time: float = 0.0) -> np.ndarray:
        """The signed distance of each row of Q (N, n), shape (N,)."""
        return np.array([self.distance(q, time=time) for q in self._rows(Q)], dtype=float)

    def min_along(self, Q, *, time: float = 0.0) -> tuple[float, int]:
        """(min(distances_along(Q)), its row), each row measured only below the best so far;
        NaN and the first non-finite row if Q has one."""
        best, best_row = math.inf, 0
        for row, q in enumerate(self._rows(Q)):
            d = self.distance(q, time=time, bound=best)
            if d != d:
                return math.nan, row
            if d < best:
                best, best_row = d, row
        return best, best_row

    def _rows(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.n:
            raise DrakeBrakeError(f"Clearance: Q must have shape (N, {self.n}), got {Q.shape}")
        if len(Q) == 0:
            raise DrakeBrakeError("Clearance: Q must have at least one row")
        return Q

    def warm_up(self, q) -> None:
        """Measures every pair once at q (n,) by each path a query may take, so that no first
        call of a shape pair or of a path comes in a run (coal's first call of a shape pair
        costs more)."""
        self.pair_distances(q)
        query_object = self._query_at(q, self._context.get_time())
        self._poses.pose_robot(query_object, q, self._robot_poses)
        self._poses.pose_moving(query_object, self._context.get_time())
        for k in range(len(self.pairs)):
            self._fast_pair(query_object, k)
        self.distance(q, time=self._context.get_time())
