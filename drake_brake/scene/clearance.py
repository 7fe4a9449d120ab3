"""Clearance: signed distances between the robot's collision geometry and the obstacles.

The obstacles are every proximity geometry in the SceneGraph that is not on the robot. Only
(robot geometry, obstacle) pairs are measured, never robot self-pairs (Drake 1.51 can loop
forever on some capsule–capsule pairs), in one way: SceneGraph's
ComputeSignedDistancePairwiseClosestPoints, once per configuration, in a context of the
Clearance's own whose collision filters leave exactly those pairs. Its broad phase then skips
what is far: `min_along` passes the best distance so far as max_distance.

Every pair is queried once when the Clearance is built, so a shape pair Drake cannot measure is
rejected then, naming both geometries, not while the trigger runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    Role,
    SceneGraph,
    SceneGraphInspector,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram

from drake_brake.errors import DrakeBrakeError


@dataclass(frozen=True)
class GeometryPair:
    """One robot geometry against one obstacle geometry."""

    robot: GeometryId
    obstacle: GeometryId


class Clearance:
    """Signed distances between the robot and the obstacles, for any configuration.

    ``diagram`` is a built Diagram holding the finalized ``plant`` (with the robot
    ``robot_instance``) connected to ``scene_graph``, with the obstacles registered. The robot's
    geometries are the proximity geometries of its bodies (of ``bodies`` only, if given: body
    names in ``robot_instance``); the obstacles are all other proximity geometries. A pair that
    the model's collision filters exclude is not measured: the plant filters geometry welded to
    the world (the robot's base) against anchored geometry, and a fixed base cannot brake away
    from anything.

    One diagram context is created here and reused; nothing is parsed or built per call.
    Distances are in m, negative when penetrating; +inf when there is nothing to measure. A
    configuration with a non-finite entry gets a NaN distance (the trigger treats NaN as "brake").
    """

    def __init__(
        self,
        *,
        diagram: Diagram,
        plant: MultibodyPlant,
        scene_graph: SceneGraph,
        robot_instance: ModelInstanceIndex,
        bodies: Sequence[str] | None = None,
    ):
        if not plant.is_finalized():
            raise DrakeBrakeError("Clearance: plant must be finalized")
        if not plant.geometry_source_is_registered():
            raise DrakeBrakeError("Clearance: plant must be registered with scene_graph")
        self.diagram = diagram  # owns plant and scene_graph: kept alive with this Clearance
        self.plant = plant
        self.scene_graph = scene_graph
        self.robot_instance = robot_instance
        self.n = plant.num_positions(robot_instance)
        self._context = diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyMutableContextFromRoot(self._context)
        self._query_port = scene_graph.get_query_output_port()
        inspector = scene_graph.model_inspector()
        self.pairs = self._find_pairs(inspector, self._robot_bodies(bodies))
        self._keep_only_pairs()
        self._check_supported(inspector)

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

    def _find_pairs(self, inspector: SceneGraphInspector, selected: list) -> list[GeometryPair]:
        plant = self.plant
        all_bodies = [plant.get_body(i) for i in plant.GetBodyIndices(self.robot_instance)]
        proximity = set(inspector.GetAllGeometryIds(Role.kProximity))
        robot_all = {g for b in all_bodies for g in plant.GetCollisionGeometriesForBody(b)}
        robot = [g for b in selected for g in plant.GetCollisionGeometriesForBody(b)]
        obstacles = sorted(proximity - robot_all, key=lambda g: g.get_value())
        return [
            GeometryPair(r, o)
            for r in robot
            for o in obstacles
            if not inspector.CollisionFiltered(r, o)
        ]

    def _keep_only_pairs(self) -> None:
        """Filters, in this Clearance's own context only, every pair but self.pairs."""
        inspector = self._query_port.Eval(self._sg_context).inspector()
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(inspector.GetAllGeometryIds(Role.kProximity))
        )
        for p in self.pairs:
            declaration.AllowBetween(GeometrySet([p.robot]), GeometrySet([p.obstacle]))
        self.scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)

    def _check_supported(self, inspector: SceneGraphInspector) -> None:
        """Queries every pair once, so an unsupported shape pair fails here, not in a run."""
        query_object = self._query_port.Eval(self._sg_context)
        for p in self.pairs:
            try:
                query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle)
            except RuntimeError as e:
                shapes = (inspector.GetShape(p.robot), inspector.GetShape(p.obstacle))
                raise DrakeBrakeError(
                    f"Clearance: no signed distance between robot geometry "
                    f"'{inspector.GetName(p.robot)}' ({type(shapes[0]).__name__}) and obstacle "
                    f"'{inspector.GetName(p.obstacle)}' ({type(shapes[1]).__name__}); "
                    f"Drake said: {e}"
                ) from e

    def _check_rows(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.n:
            raise DrakeBrakeError(f"Clearance: Q must have shape (N, {self.n}), got {Q.shape}")
        return Q

    def _min_at(self, q: np.ndarray, bound: float = math.inf) -> float:
        """Smallest pair distance at q that is below `bound` (inf if none; NaN kept)."""
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        best = math.inf
        for r in query_object.ComputeSignedDistancePairwiseClosestPoints(max_distance=bound):
            if not r.distance >= best:  # smaller, or NaN (kept: the trigger brakes on NaN)
                best = r.distance
        return best

    def distance(self, q) -> float:
        """Minimum signed distance robot–obstacles at robot positions q (n,), m."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"Clearance: q must have shape ({self.n},), got {q.shape}")
        return self._min_at(q) if np.all(np.isfinite(q)) else math.nan

    def distances_along(self, Q) -> np.ndarray:
        """The minimum signed distance for each row of Q (N, n), shape (N,)."""
        return np.array([self.distance(q) for q in self._check_rows(Q)], dtype=float)

    def min_along(self, Q) -> tuple[float, int]:
        """The smallest distance along Q (N ≥ 1 rows) and its row; NaN and the first non-finite
        row if Q has one. Equals min(distances_along(Q)), but each row is measured only against
        the best so far, so SceneGraph's broad phase skips the pairs that cannot be closer."""
        Q = self._check_rows(Q)
        if len(Q) == 0:
            raise DrakeBrakeError("Clearance: Q must have at least one row")
        bad = np.flatnonzero(~np.all(np.isfinite(Q), axis=1))
        if bad.size:
            return math.nan, int(bad[0])
        best, best_row = math.inf, 0
        for row, q in enumerate(Q):
            d = self._min_at(q, best)
            if d != d:
                return math.nan, row
            if d < best:
                best, best_row = d, row
        return best, best_row
