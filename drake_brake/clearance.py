"""Clearance: signed distances between the robot's collision geometry and the obstacles.

The obstacles are every proximity geometry in the SceneGraph that is not on the robot. Only
(robot geometry, obstacle) pairs are ever measured, never robot self-pairs (Drake 1.51 can loop
forever on some capsule–capsule pairs).

Two ways to measure, with the same pairs:

- per pair, on any QueryObject of a SceneGraph holding the scene (``Clearance.min_distance``, as
  the trigger does on the simulated SceneGraph, whose filters it does not own): SceneGraph's
  pair query, which ignores collision filters. Drake 1.51's signed distance (double) supports a
  HalfSpace only against a Sphere; Cylinder, Box, Capsule and Ellipsoid against a HalfSpace
  throw. Those pairs are computed here in closed form: a convex shape's signed distance to a
  half-space is the signed height of its lowest point, n·(c − p₀) − h(Rᵀn), n the outward normal
  through p₀, c and R the shape's centre and orientation, h its support function (cylinder of
  radius r, half length l: r·√(nₓ² + n_y²) + l·|n_z|; box: Σ hᵢ|nᵢ|; capsule: r + l·|n_z|;
  ellipsoid: ‖diag(a) n‖). Exact.
- batched, in the Clearance's own context (``distance``, ``distances_along``, ``min_along``): one
  ComputeSignedDistancePairwiseClosestPoints call per configuration, with SceneGraph's broad
  phase, after filtering that context down to exactly the pairs, and with each HalfSpace
  replaced there by a HALFSPACE_BOX_SIZE box whose face is the plane (Drake measures Box against
  every robot shape). Agrees with the closed form to GJK's tolerance (≈ 1e-6 m; tested); checked
  at construction, falling back to the per-pair path on any mismatch. ``min_along`` passes the
  best distance so far as max_distance, so far pairs cost only the broad phase.

A pair that neither handles is rejected when the Clearance is built, not when the trigger runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Cylinder,
    Ellipsoid,
    GeometryId,
    GeometryInstance,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
    QueryObject,
    Role,
    SceneGraph,
    SceneGraphInspector,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram

from drake_brake.errors import DrakeBrakeError

# m: side of the Box that stands in for a HalfSpace in the Clearance's own context, its top face
# the plane, centred under the robot's base: the same signed distance (to GJK's tolerance) for
# robot geometry within a few metres of the base, which the construction check confirms.
HALFSPACE_BOX_SIZE = 10.0
# m: how far each pair's batched distance may be from the per-pair one at construction.
BATCHED_CHECK_TOLERANCE = 1e-6


@dataclass(frozen=True)
class GeometryPair:
    """One robot geometry against one obstacle geometry."""

    robot: GeometryId
    obstacle: GeometryId


class PairSet:
    """The (robot, obstacle) pairs to measure, split by how they are measured.

    Pairs go to Drake's pair query, except (Cylinder | Box | Capsule | Ellipsoid)–HalfSpace pairs,
    which are computed together, vectorized, from the geometries' poses (module docstring).
    """

    def __init__(self, pairs: Sequence[GeometryPair], inspector: SceneGraphInspector):
        self.pairs = list(pairs)
        self.queried = []  # (robot, obstacle) for Drake's pair query
        shapes: dict[GeometryId, int] = {}
        halfspaces: dict[GeometryId, int] = {}
        support, rows, cols = [], [], []
        for p in self.pairs:
            params = _support_params(inspector.GetShape(p.robot))
            if params is not None and isinstance(inspector.GetShape(p.obstacle), HalfSpace):
                if p.robot not in shapes:
                    shapes[p.robot] = len(shapes)
                    support.append(params)
                halfspaces.setdefault(p.obstacle, len(halfspaces))
                rows.append(shapes[p.robot])
                cols.append(halfspaces[p.obstacle])
            else:
                self.queried.append((p.robot, p.obstacle))
        self.computed_shapes = list(shapes)
        self.halfspaces = list(halfspaces)
        self._rows = np.array(rows, dtype=int)
        self._cols = np.array(cols, dtype=int)
        # Per computed pair: h(m) = w·|m| + ρ·√(mₓ² + m_y²) + κ + ‖e∘m‖, m = Rᵀn.
        params = np.array(support, dtype=float).reshape(-1, 8)[self._rows]
        self._w, self._rho, self._kappa, self._e = (
            params[:, 0:3],
            params[:, 3],
            params[:, 4],
            params[:, 5:8],
        )

    def __len__(self) -> int:
        return len(self.pairs)

    def __iter__(self):
        return iter(self.pairs)

    def distances(self, query_object: QueryObject) -> np.ndarray:
        """Signed distance of every pair (m): the queried pairs first, then the computed ones."""
        f = query_object.ComputeSignedDistancePairClosestPoints
        queried = np.array([f(a, b).distance for a, b in self.queried], dtype=float)
        return np.concatenate([queried, self.computed_distances(query_object)])

    def keyed_distances(self, query_object: QueryObject) -> dict[tuple[int, int], float]:
        """{(robot id value, obstacle id value): signed distance (m)} for every pair."""
        computed = [
            (self.computed_shapes[i], self.halfspaces[j])
            for i, j in zip(self._rows, self._cols, strict=True)
        ]
        keys = [(a.get_value(), b.get_value()) for a, b in self.queried + computed]
        return dict(zip(keys, self.distances(query_object).tolist(), strict=True))

    def computed_distances(self, query_object: QueryObject) -> np.ndarray:
        """Signed distances of the pairs computed here (shape–HalfSpace), m."""
        if not self.computed_shapes:
            return np.zeros(0)
        pose = query_object.GetPoseInWorld
        G = np.array([pose(g).GetAsMatrix34() for g in self.computed_shapes])[self._rows]
        H = np.array([pose(g).GetAsMatrix34() for g in self.halfspaces])[self._cols]
        n = H[:, :, 2]  # outward normal: the half-space is z <= 0 in its own frame
        m = np.einsum("kji,kj->ki", G[:, :, :3], n)  # n in the shape's frame
        support = (
            np.einsum("ki,ki->k", self._w, np.abs(m))
            + self._rho * np.hypot(m[:, 0], m[:, 1])
            + self._kappa
            + np.sqrt(np.einsum("ki,ki->k", self._e * m, self._e * m))
        )
        return np.einsum("ki,ki->k", n, G[:, :, 3] - H[:, :, 3]) - support

    def min_distance(self, query_object: QueryObject) -> float:
        if not self.pairs:
            return math.inf
        return float(np.min(self.distances(query_object)))  # NaN propagates


class Clearance:
    """Signed distances between the robot and the obstacles, for any configuration.

    ``diagram`` is a built Diagram holding the finalized ``plant`` (with the robot
    ``robot_instance``) connected to ``scene_graph``, with the obstacles registered. The robot's
    geometries are the proximity geometries of its bodies (of ``bodies`` only, if given: body
    names in ``robot_instance``); the obstacles are all other proximity geometries except the
    robot's own. A pair that SceneGraph's collision filters exclude is not measured: the plant
    filters geometry welded to the world (the robot's base) against anchored geometry, and a
    fixed base cannot brake away from anything.

    One diagram context is created here and reused (its SceneGraph context is set up for the
    batched query, see the module docstring; the model and other contexts are untouched):
    ``distance`` poses the plant in it and queries its SceneGraph; nothing is parsed or built
    per call.
    Distances are in m, negative when penetrating; +inf when there is nothing to measure.
    A configuration with a non-finite entry gets a NaN distance (the trigger treats NaN as
    "brake").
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
        self.plant = plant
        self.scene_graph = scene_graph
        self.robot_instance = robot_instance
        self.n = plant.num_positions(robot_instance)
        self._bind_context(diagram.CreateDefaultContext())
        self._query_port = scene_graph.get_query_output_port()
        inspector = scene_graph.model_inspector()
        self.pairs = PairSet(self._find_pairs(inspector, bodies), inspector)
        self._check_supported()
        self._batched = self._prepare_batched(diagram, inspector)

    def _find_pairs(
        self, inspector: SceneGraphInspector, bodies: Sequence[str] | None
    ) -> list[GeometryPair]:
        plant, instance = self.plant, self.robot_instance
        all_bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
        if bodies is None:
            selected = all_bodies
        else:
            names = {body.name() for body in all_bodies}
            if len(bodies) == 0:
                raise DrakeBrakeError(
                    "Clearance: bodies must name at least one robot body (or be None for all)"
                )
            unknown = [b for b in bodies if b not in names]
            if unknown:
                raise DrakeBrakeError(
                    f"Clearance: bodies {unknown} are not in the robot; allowed: {sorted(names)}"
                )
            selected = [plant.GetBodyByName(b, instance) for b in bodies]
        proximity = set(inspector.GetAllGeometryIds(Role.kProximity))
        robot_all = {g for b in all_bodies for g in plant.GetCollisionGeometriesForBody(b)}
        robot = [g for b in selected for g in plant.GetCollisionGeometriesForBody(b)]
        obstacles = sorted(proximity - robot_all, key=lambda g: g.get_value())
        pairs = []
        for r in robot:
            for o in obstacles:
                if inspector.CollisionFiltered(r, o):
                    continue
                pairs.append(GeometryPair(r, o))
        return pairs

    def _check_supported(self) -> None:
        """Queries every pair once, so an unsupported shape pair fails here, not in a run."""
        query_object = self._query_port.Eval(self._sg_context)
        inspector = self.scene_graph.model_inspector()
        for robot, obstacle in self.pairs.queried:
            try:
                query_object.ComputeSignedDistancePairClosestPoints(robot, obstacle)
            except RuntimeError as e:
                shapes = (inspector.GetShape(robot), inspector.GetShape(obstacle))
                raise DrakeBrakeError(
                    f"Clearance: no signed distance between robot geometry "
                    f"'{inspector.GetName(robot)}' ({type(shapes[0]).__name__}) and obstacle "
                    f"'{inspector.GetName(obstacle)}' ({type(shapes[1]).__name__}); Drake said: {e}"
                ) from e

    def _prepare_batched(self, diagram: Diagram, inspector: SceneGraphInspector) -> bool:
        """Makes this Clearance's own SceneGraph context (not the model, not any other context)
        measure exactly self.pairs in one ComputeSignedDistancePairwiseClosestPoints call, with
        its broad phase: every other pair is filtered out, and each HalfSpace obstacle becomes a
        Box of side HALFSPACE_BOX_SIZE whose top face is the plane, centred under the robot's
        base (Drake measures Box against every robot shape). Checked against the per-pair
        reference at construction; on any mismatch, falls back to a fresh context and the
        per-pair path. Returns whether the batched path is in use."""
        reference = self.pairs.keyed_distances(self._query_port.Eval(self._sg_context))
        sg_context = self.scene_graph.GetMyMutableContextFromRoot(self._context)
        source = self.plant.get_source_id()
        base = self.plant.EvalBodyPoseInWorld(
            self._plant_context,
            self.plant.get_body(self.plant.GetBodyIndices(self.robot_instance)[0]),
        ).translation()
        stand_in = {}
        for h in {p.obstacle for p in self.pairs}:
            if not isinstance(inspector.GetShape(h), HalfSpace):
                continue
            X_WH = self._query_port.Eval(self._sg_context).GetPoseInWorld(h)
            p_H = X_WH.inverse() @ base
            X_WB = X_WH @ RigidTransform([p_H[0], p_H[1], -HALFSPACE_BOX_SIZE / 2])
            name = f"clearance_stand_in_{h.get_value()}"
            box = GeometryInstance(X_WB, Box(*[HALFSPACE_BOX_SIZE] * 3), name)
            stand_in[h] = self.scene_graph.RegisterGeometry(
                sg_context, source, inspector.world_frame_id(), box
            )
            self.scene_graph.AssignRole(sg_context, source, stand_in[h], ProximityProperties())
        pairs = [(p.robot, stand_in.get(p.obstacle, p.obstacle)) for p in self.pairs]
        query_object = self._query_port.Eval(self._sg_context)
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(query_object.inspector().GetAllGeometryIds(Role.kProximity))
        )
        for robot, obstacle in pairs:
            declaration.AllowBetween(GeometrySet([robot]), GeometrySet([obstacle]))
        self.scene_graph.collision_filter_manager(sg_context).Apply(declaration)
        query_object = self._query_port.Eval(self._sg_context)
        original = {b.get_value(): o.get_value() for o, b in stand_in.items()}
        robot_ids = {p.robot.get_value() for p in self.pairs}
        batched = {}
        for r in query_object.ComputeSignedDistancePairwiseClosestPoints():
            a, b = r.id_A.get_value(), r.id_B.get_value()
            robot, obstacle = (a, b) if a in robot_ids else (b, a)
            batched[(robot, original.get(obstacle, obstacle))] = r.distance
        if batched.keys() == reference.keys() and all(
            abs(batched[k] - reference[k]) <= BATCHED_CHECK_TOLERANCE for k in reference
        ):
            return True
        self._bind_context(diagram.CreateDefaultContext())
        return False

    @property
    def batched(self) -> bool:
        """Whether distances come from one pairwise query per configuration (else per pair)."""
        return self._batched

    def _bind_context(self, context) -> None:
        self._context = context
        self._plant_context = self.plant.GetMyMutableContextFromRoot(context)
        self._sg_context = self.scene_graph.GetMyContextFromRoot(context)

    @staticmethod
    def min_distance(query_object: QueryObject, pairs: PairSet) -> float:
        """Minimum signed distance over ``pairs`` in ``query_object``'s configuration (m);
        +inf for no pairs, NaN if any pair's distance is NaN."""
        return pairs.min_distance(query_object)

    def pairs_for(self, inspector: SceneGraphInspector) -> PairSet:
        """The same pairs in another SceneGraph that holds the same scene (e.g. the simulated
        diagram's, while this Clearance has a diagram of its own), matched by frame and
        geometry names."""
        own = self.scene_graph.model_inspector()
        by_name = {
            (inspector.GetName(inspector.GetFrameId(g)), inspector.GetName(g)): g
            for g in inspector.GetAllGeometryIds(Role.kProximity)
        }

        def match(g: GeometryId) -> GeometryId:
            key = (own.GetName(own.GetFrameId(g)), own.GetName(g))
            if key not in by_name:
                raise DrakeBrakeError(
                    f"Clearance: geometry '{key[1]}' on frame '{key[0]}' is not in the other "
                    "SceneGraph; it must hold the same robot and obstacles"
                )
            return by_name[key]

        pairs = [GeometryPair(match(p.robot), match(p.obstacle)) for p in self.pairs]
        return PairSet(pairs, inspector)

    def distance(self, q) -> float:
        """Minimum signed distance robot–obstacles at robot positions q (n,), m."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"Clearance: q must have shape ({self.n},), got {q.shape}")
        return self._distance(q)

    def _distance(self, q: np.ndarray) -> float:
        if not np.all(np.isfinite(q)):
            return math.nan
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        if not self._batched:
            return self.min_distance(query_object, self.pairs)
        best = math.inf
        for r in query_object.ComputeSignedDistancePairwiseClosestPoints():
            if not r.distance >= best:  # smaller, or NaN (kept: the trigger brakes on NaN)
                best = r.distance
        return best

    def distances_along(self, Q) -> np.ndarray:
        """The minimum signed distance for each row of Q (N, n), shape (N,)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.n:
            raise DrakeBrakeError(f"Clearance: Q must have shape (N, {self.n}), got {Q.shape}")
        return np.array([self._distance(q) for q in Q], dtype=float)

    def min_along(self, Q) -> tuple[float, int]:
        """The smallest distance along Q (N ≥ 1 rows) and its row; NaN and the first non-finite
        row if Q has one.

        Equals min(distances_along(Q)) but measures each row only against the best so far: one
        pairwise query with max_distance = that bound, so SceneGraph's broad phase skips the
        pairs that cannot be closer (a predicted path's rows are near one another).
        """
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.n:
            raise DrakeBrakeError(f"Clearance: Q must have shape (N, {self.n}), got {Q.shape}")
        if len(Q) == 0:
            raise DrakeBrakeError("Clearance: Q must have at least one row")
        bad = np.flatnonzero(~np.all(np.isfinite(Q), axis=1))
        if bad.size:
            return math.nan, int(bad[0])
        if not self._batched:
            d = self.distances_along(Q)
            i = int(np.argmin(d))
            return float(d[i]), i
        best, best_row = math.inf, 0
        for row, q in enumerate(Q):
            self.plant.SetPositions(self._plant_context, self.robot_instance, q)
            query_object = self._query_port.Eval(self._sg_context)
            for r in query_object.ComputeSignedDistancePairwiseClosestPoints(max_distance=best):
                if r.distance < best:
                    best, best_row = r.distance, row
                elif r.distance != r.distance:
                    return math.nan, row
        return best, best_row


def _support_params(shape) -> tuple[float, ...] | None:
    """(w, ρ, κ, e) of the shape's support function, see PairSet; None if not handled here."""
    if isinstance(shape, Cylinder):
        return (0.0, 0.0, shape.length() / 2, shape.radius(), 0.0, 0.0, 0.0, 0.0)
    if isinstance(shape, Box):
        return (shape.width() / 2, shape.depth() / 2, shape.height() / 2, 0.0, 0.0, 0, 0, 0)
    if isinstance(shape, Capsule):
        return (0.0, 0.0, shape.length() / 2, 0.0, shape.radius(), 0.0, 0.0, 0.0)
    if isinstance(shape, Ellipsoid):
        return (0.0, 0.0, 0.0, 0.0, 0.0, shape.a(), shape.b(), shape.c())
    return None
