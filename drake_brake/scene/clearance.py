"""Clearance: signed distances between the robot's collision geometry and the obstacles.

The obstacles are every proximity geometry in the SceneGraph that is not on the robot. Only
(robot geometry, obstacle) pairs are measured, never robot self-pairs (Drake 1.51 can loop
forever on some capsule–capsule pairs). The poses come from SceneGraph, in a context of the
Clearance's own; the distances from whichever of two implementations is exact for the pair:

- a pair with a sphere on either side: SceneGraph's ComputeSignedDistancePairClosestPoints
  (analytic in Drake), its collision filters leaving exactly those pairs;
- every other pair (cylinder, capsule, box, ellipsoid against box, cylinder, half-space, ...):
  coal. Drake 1.51 measures those with GJK, and its cylinder–box and capsule–box distances
  over-estimate (0.5 mm in benchmarks/distances.py, 19 mm in a case reported in issue 8: the
  unsafe direction), and it has no
  distance at all between a HalfSpace and anything but a sphere; coal agrees with the closed
  forms to 1e-9 m there.

A configuration's distance (min_grown; with obstacles grown by offsets for scene/future.py):
every pair's lower bound from the shapes' axis segments first, in one compiled call, then the
pairs in its order, each measured as above, until no later one can be closer: most pairs cost a
bound each (a person's 90 against the arm). The poses for it: the robot's from q by the
compiled chain (robot_poses.py, checked against SceneGraph's; SceneGraph's own where the chain
does not model the robot), moving obstacles' from their own poses once per time
(pose_moving_by, checked too); SceneGraph is given the robot's positions only when one of its
pairs is measured.

Every pair is queried once when the Clearance is built, so a shape pair Drake cannot measure is
rejected then, naming both geometries, not while the trigger runs.

Between sampled configurations: `min_over_motion` bounds the distance over the motion joining
them, from per-joint lever arms computed once here (`lever_arms`) and each segment's joint path
lengths (`joint_path_lengths`); the argument and its assumptions are in its docstring.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Convex,
    Cylinder,
    Ellipsoid,
    GeometryId,
    GeometrySet,
    HalfSpace,
    Mesh,
    Role,
    SceneGraph,
    SceneGraphInspector,
    Sphere,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import scan
from drake_brake.scene.robot_poses import RobotPoses, robot_poses
from drake_brake.scene.scan import NO_BREAKS, anchor_bounds, motion_travel
from drake_brake.scene.segments import axis_of, pair_lower_bounds

# Drake shapes coal measures, as coal geometry (full lengths, like Drake's).
_COAL_SHAPES = {
    Box: lambda s: coal.Box(s.width(), s.depth(), s.height()),
    Cylinder: lambda s: coal.Cylinder(s.radius(), s.length()),
    Capsule: lambda s: coal.Capsule(s.radius(), s.length()),
    Ellipsoid: lambda s: coal.Ellipsoid(s.a(), s.b(), s.c()),
    HalfSpace: lambda s: coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0),  # z ≤ 0 in its frame
    Sphere: lambda s: coal.Sphere(s.radius()),
}


def distance_request() -> coal.DistanceRequest:
    """coal's request with GJK/EPA converged to 1e-9 m (its default 1e-6 over-estimates by as
    much, benchmarks/distances.py)."""
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-9
    request.epa_tolerance = 1e-9
    return request


# Penetrations are measured with EPA at 1e-6 m: at 1e-9 coal's EPA returned -DBL_MAX, or a
# depth ten times too deep (0.434 m for 0.044 m: a support-function oracle and coal at 1e-7 m
# agree, tests/test_person.py) on cylinder–cylinder pairs. Only the depth: a brake anyway.
_LOOSE_EPA = distance_request()
_LOOSE_EPA.epa_tolerance = 1e-6


def bounding_radius(shape) -> float:
    """Radius of a sphere about the shape's origin that holds it, m."""
    if isinstance(shape, Sphere):
        return shape.radius()
    if isinstance(shape, Box):
        return 0.5 * math.sqrt(shape.width() ** 2 + shape.depth() ** 2 + shape.height() ** 2)
    if isinstance(shape, Cylinder):
        return math.hypot(shape.radius(), 0.5 * shape.length())
    if isinstance(shape, Capsule):
        return shape.radius() + 0.5 * shape.length()
    if isinstance(shape, Ellipsoid):
        return max(shape.a(), shape.b(), shape.c())
    if isinstance(shape, Convex | Mesh):  # both hold their (scaled) convex hull
        hull = shape.GetConvexHull()
        return max(float(np.linalg.norm(hull.vertex(i))) for i in range(hull.num_vertices()))
    return math.inf  # HalfSpace: unbounded, never culled


def measured_by_coal(robot_shape, obstacle_shape) -> bool:
    """Whether a pair is measured with coal: both shapes coal knows, neither a sphere."""
    return (
        type(robot_shape) in _COAL_SHAPES
        and type(obstacle_shape) in _COAL_SHAPES
        and not isinstance(robot_shape, Sphere)
        and not isinstance(obstacle_shape, Sphere)
    )


@dataclass(frozen=True)
class _CoalPair:
    robot: GeometryId
    obstacle: GeometryId
    robot_shape: object  # coal geometry
    obstacle_shape: object
    # The obstacle's pose as coal wants it; fixed unless `moving` (then the pose at the
    # context's time is read at every query).
    obstacle_tf: object
    moving: bool = False

    def at(self, query_object) -> _CoalPair:
        """This pair with a moving obstacle's pose at the query's time (itself when fixed)."""
        if not self.moving:
            return self
        X_WO = query_object.GetPoseInWorld(self.obstacle)
        tf = coal.Transform3s(X_WO.rotation().matrix(), X_WO.translation())
        return dataclasses.replace(self, obstacle_tf=tf)


class _PairIndex:
    """Every pair's geometries, posed once per configuration, and their axis-segment lower
    bounds (segments.pair_lower_bounds; a sphere is a point and its radius, so a sphere pair's
    bound is its distance): the order min_grown measures pairs in, and where it stops.
    Fixed obstacles are posed here once; the robot's geometries per configuration (by the
    compiled chain, robot_poses.py, where it models the plant; else read from SceneGraph); the
    moving obstacles once per time (their poses depend on nothing else, ObstaclePoses)."""

    def __init__(self, pairs: list[GeometryPair], inspector: SceneGraphInspector, query_object,
                 moving: set):  # fmt: skip
        geometries = sorted(
            {g for p in pairs for g in (p.robot, p.obstacle)}, key=lambda g: g.get_value()
        )
        at = {g: i for i, g in enumerate(geometries)}
        self.ia = np.array([at[p.robot] for p in pairs], dtype=np.int64)
        self.ib = np.array([at[p.obstacle] for p in pairs], dtype=np.int64)
        robot = {p.robot for p in pairs}
        self.robot = [(i, g) for i, g in enumerate(geometries) if g in robot]
        self.robot_rows = np.array([i for i, _ in self.robot], dtype=np.int64)
        self.moving = [(i, g) for i, g in enumerate(geometries) if g in moving]
        self.axes = np.array(
            [(*_axis(inspector.GetShape(p.robot)), *_axis(inspector.GetShape(p.obstacle)))
             for p in pairs], dtype=float,
        ).reshape(len(pairs), 4)  # fmt: skip
        self.X = np.zeros((len(geometries), 3, 4))  # X_WG of each geometry: [R | p]
        for i, g in enumerate(geometries):
            self.X[i] = query_object.GetPoseInWorld(g).GetAsMatrix34()
        self._robot_X = np.zeros((len(self.robot), 3, 4))
        self.sources = None  # (rows of each part, obstacle) that pose the moving ones
        self.row_of = at
        self.time = math.nan  # the moving obstacles' poses are those at this time, s
        self.lower = np.zeros(len(pairs))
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
        """The moving obstacles at the query's time, `time` s, unless already there: from
        their own poses where given (Clearance.pose_moving_by), else SceneGraph's."""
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
        """The pairs in increasing order of their lower bound (self.lower, m, at the poses
        set, less each pair's offset, m); empty if a bound is NaN (a pose not finite)."""
        return pair_lower_bounds(self.X, self.ia, self.ib, self.axes, offset, self.lower)

    def transform(self, k: int, robot: bool) -> coal.Transform3s:
        """Pair k's robot (or obstacle) geometry pose, as coal wants it."""
        X = self.X[self.ia[k] if robot else self.ib[k]]
        return coal.Transform3s(X[:, :3], X[:, 3])


def _axis(shape) -> tuple[float, float]:
    """(half length, radius) of the segment a shape lies within (segments.axis_of)."""
    return axis_of(shape, bounding_radius(shape))


def _point_to_line(p: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> float:
    """Distance from p to the line through origin along the unit vector axis, m."""
    r = p - origin
    return float(np.linalg.norm(r - (r @ axis) * axis))


def _joint_offsets(joint) -> tuple[np.ndarray, np.ndarray, float]:
    """(p_P, p_C, stroke): a point of the joint in its parent's frame and in its child's, that
    coincide in every configuration up to `stroke` (a prismatic joint's largest travel)."""
    X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
    X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
    kind = joint.type_name()
    if kind == "weld":
        return (X_PF @ joint.X_FM() @ X_CM.inverse()).translation(), np.zeros(3), 0.0
    if kind == "revolute":
        return X_PF.translation(), X_CM.translation(), 0.0
    if kind == "prismatic":
        limits = (joint.position_lower_limits()[0], joint.position_upper_limits()[0])
        stroke = max(abs(limits[0]), abs(limits[1]))
        if math.isfinite(stroke):
            return X_PF.translation(), X_CM.translation(), stroke
        raise DrakeBrakeError(
            f"Clearance: prismatic joint '{joint.name()}' needs finite position limits, got "
            f"{limits} (they bound how far the geometry outboard of it can be)"
        )
    raise DrakeBrakeError(
        f"Clearance: joint '{joint.name()}' is {kind}; the motion bound allows revolute, "
        "prismatic and weld joints"
    )


class _Reach:
    """How far the monitored geometry outboard of a body can be from a point or a line fixed in
    that body, in any configuration: the triangle inequality at every joint of the chain (each
    joint's origin a point of both bodies it connects) plus each geometry's bounding radius.
    -inf when nothing monitored lies outboard."""

    def __init__(self, plant: MultibodyPlant, instance: ModelInstanceIndex, geometries: dict):
        self.children: dict = {}
        for index in plant.GetJointIndices(instance):
            joint = plant.get_joint(index)
            self.children.setdefault(joint.parent_body().index(), []).append(joint)
        self.geometries = geometries  # body index -> [(centre in the body's frame, radius)]

    def from_point(self, body, p: np.ndarray) -> float:
        reach = -math.inf
        for centre, radius in self.geometries.get(body.index(), ()):
            reach = max(reach, float(np.linalg.norm(p - centre)) + radius)
        for joint in self.children.get(body.index(), ()):
            p_P, p_C, stroke = _joint_offsets(joint)
            beyond = self.from_point(joint.child_body(), p_C)
            reach = max(reach, float(np.linalg.norm(p - p_P)) + stroke + beyond)
        return reach

    def from_line(self, body, origin: np.ndarray, axis: np.ndarray) -> float:
        reach = -math.inf
        for centre, radius in self.geometries.get(body.index(), ()):
            reach = max(reach, _point_to_line(centre, origin, axis) + radius)
        for joint in self.children.get(body.index(), ()):
            p_P, p_C, stroke = _joint_offsets(joint)
            beyond = self.from_point(joint.child_body(), p_C)
            reach = max(reach, _point_to_line(p_P, origin, axis) + stroke + beyond)
        return reach


def lever_arms(
    plant: MultibodyPlant,
    instance: ModelInstanceIndex,
    inspector: SceneGraphInspector,
    geometries: Sequence[GeometryId],
) -> np.ndarray:
    """r (m/rad; m/m for a prismatic joint), one per position of `instance`: moving joint j
    alone by dq_j moves no point of `geometries` by more than r_j·|dq_j|, in any configuration.

    A revolute joint moves a point at distance ρ from its axis along an arc of length ρ·|dq_j|;
    r_j bounds ρ over the points outboard of j, from the chain's fixed offsets (_Reach) — not the
    joint's own rotation, which keeps ρ. A prismatic joint moves every outboard point by |dq_j|."""
    by_body: dict = {}
    for g in geometries:
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        radius = bounding_radius(inspector.GetShape(g))
        if not math.isfinite(radius):
            raise DrakeBrakeError(
                f"Clearance: robot geometry '{inspector.GetName(g)}' "
                f"({type(inspector.GetShape(g)).__name__}) is unbounded: the motion between "
                "prediction samples cannot be bounded; use a bounded shape"
            )
        centre = inspector.GetPoseInFrame(g).translation()
        by_body.setdefault(body.index(), []).append((centre, radius))
    reach = _Reach(plant, instance, by_body)
    everywhere = np.arange(plant.num_positions(), dtype=float)
    local = {int(k): i for i, k in enumerate(plant.GetPositionsFromArray(instance, everywhere))}
    r = np.zeros(plant.num_positions(instance))
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.num_positions() == 0:
            continue
        p_P, p_C, _ = _joint_offsets(joint)  # refuses joints it cannot bound
        i = local[joint.position_start()]
        if joint.type_name() == "prismatic":
            r[i] = 1.0 if reach.from_point(joint.child_body(), p_C) > -math.inf else 0.0
            continue
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        axis = X_CM.rotation().matrix() @ joint.revolute_axis()
        r[i] = max(reach.from_line(joint.child_body(), p_C, axis), 0.0)
    return r


def joint_path_lengths(Q, V, t) -> np.ndarray:
    """∫|q̇_j| dt between consecutive rows (N−1, n) of a sampled motion (t, q, q̇): with q̇ linear
    between the rows (piecewise-constant acceleration), never below |Δq_j|. Exact for any motion
    in which q̇_j keeps its sign between the rows (∫|q̇_j| = |Δq_j| then); where it reverses,
    exact for constant acceleration."""
    t = np.asarray(t, dtype=float)
    half = 0.5 * (t[1:] - t[:-1])[:, None]
    v0, v1 = np.abs(V[:-1]), np.abs(V[1:])
    # q̇ linear from v0 to v1: a trapezoid, or two triangles if it changes sign in between.
    mean = v0 + v1
    reverses = V[:-1] * V[1:] < 0.0
    if reverses.any():  # rare while braking: the hot path skips it
        mean[reverses] = (v0[reverses] ** 2 + v1[reverses] ** 2) / mean[reverses]
    return np.maximum(half * mean, np.abs(Q[1:] - Q[:-1]))


def sparse_bound(
    rows: int, L: list[float], above: float, known: dict[int, float], measure
) -> tuple[float, int]:
    """A lower bound G ≤ _min_rows' result F (Clearance._min_rows), from the rows the motion
    bound cannot clear, and F itself when F ≤ `above`; measure(row): row's distance, m (NaN
    kept).

    Along a joined path no monitored point travels further than L_a + … + L_{i−1} from row a
    to row i, so d_i ≥ d_a − that travel (1-Lipschitz, min_over_motion). A row whose bound
    from the last known row a is > `above` is not measured and takes that bound; every term of
    F's formula is then taken no larger than it is, so G ≤ F. Should a segment next to such a
    row fall to ≤ `above`, the row is measured and the walk starts again: at the end every term
    ≤ `above` is one of measured rows, an exact term of F, so G = F when G ≤ `above`. Measured
    rows' exact distances go into `known`. The reference of scene/scan.py's compiled walk
    (which also takes the anchors' bounds)."""
    while True:
        best, best_row, row = _sparse_pass(rows, L, above, known)
        if row < 0:
            return best, best_row
        d = known[row] = measure(row)
        if d != d:
            return math.nan, row


def _sparse_pass(rows: int, L: list[float], above: float, known: dict[int, float]):
    """One walk of sparse_bound over the rows known so far: (best, best_row, the row to
    measure before it can go on, or −1)."""
    best, best_row, previous, anchor = math.inf, 0, math.inf, math.nan
    bounded_before = False
    for row in range(rows):
        back = L[row - 1] if row else -math.inf
        anchor = anchor - back if back > -math.inf else math.nan  # NaN: measure
        bounded = row not in known
        if not bounded:
            d = known[row]
        elif anchor > above:
            d = anchor
        else:
            return best, best_row, row
        anchor = d
        if d < best:
            best, best_row = d, row
        segment = 0.5 * (previous + d - back)  # +inf when not joined
        if not segment > above and (bounded or bounded_before):
            return best, best_row, row if bounded else row - 1
        if segment < best:
            best, best_row = segment, row - 1
        previous, bounded_before = d, bounded
    return best, best_row, -1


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
        # Obstacles on the plant's bodies are fixed (world.py); any other frame may move.
        source = plant.get_source_id()
        self._anchored = {
            g for g in inspector.GetAllGeometryIds() if inspector.BelongsToSource(g, source)
        }
        self._coal_pairs = self._make_coal_pairs(inspector)
        coal_ids = {(c.robot, c.obstacle): c for c in self._coal_pairs}
        self._drake_pairs = [p for p in self.pairs if (p.robot, p.obstacle) not in coal_ids]
        # Per pair of self.pairs: its _CoalPair, or None where SceneGraph measures it.
        self._coal_of = [coal_ids.get((p.robot, p.obstacle)) for p in self.pairs]
        moving = {p.obstacle for p in self.pairs if p.obstacle not in self._anchored}
        self._index = _PairIndex(
            self.pairs, inspector, self._query_port.Eval(self._sg_context), moving
        )
        robot = [g for _, g in self._index.robot]
        self._robot_poses = robot_poses(
            plant, self._plant_context, self._query_port.Eval(self._sg_context), inspector, robot
        )
        self._no_offsets = np.zeros(len(self.pairs))
        self._coal_request = distance_request()
        self._keep_only_pairs()
        self._check_supported(inspector)
        monitored = sorted({p.robot for p in self.pairs}, key=lambda g: g.get_value())
        # m per rad of joint path: see lever_arms and min_over_motion.
        self.lever_arms = lever_arms(plant, robot_instance, inspector, monitored)
        scan.warm_up(self.n)  # the trigger's compiled row scan, compiled now

    def set_time(self, t: float) -> None:
        """Poses moving obstacles (scene/world.py's ObstaclePoses) at time t, s, for the queries
        that follow; fixed obstacles do not depend on it."""
        if t != self._context.get_time():  # setting it again would recompute their poses
            self._context.SetTime(t)

    def pose_moving_by(self, obstacles: Sequence[tuple[object, Sequence[GeometryId]]]) -> None:
        """Poses the moving obstacles' geometries for min_grown from each obstacle's
        own geometry_poses(t) (scene/obstacle.py; one geometry per part, at the identity in
        its frame: world.add_moving_obstacles), not SceneGraph's pose update, which then runs
        only when a SceneGraph pair is measured. Checked here against SceneGraph's poses
        (DrakeBrakeError if they differ: they are the same functions of time)."""
        index = self._index
        sources = [
            ([index.row_of.get(g, -1) for g in ids], obstacle) for obstacle, ids in obstacles
        ]
        query_object = self._query_port.Eval(self._sg_context)
        time = self._context.get_time()
        for t in (0.0, 0.7, 1.9):
            self.set_time(t)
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
        self.set_time(time)
        index.sources, index.time = sources, math.nan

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

    def _make_coal_pairs(self, inspector: SceneGraphInspector) -> list[_CoalPair]:
        query_object = self._query_port.Eval(self._sg_context)
        coal_pairs = []
        for p in self.pairs:
            a, b = inspector.GetShape(p.robot), inspector.GetShape(p.obstacle)
            if measured_by_coal(a, b):
                X_WO = query_object.GetPoseInWorld(p.obstacle)
                coal_pairs.append(
                    _CoalPair(
                        p.robot,
                        p.obstacle,
                        _COAL_SHAPES[type(a)](a),
                        _COAL_SHAPES[type(b)](b),
                        coal.Transform3s(X_WO.rotation().matrix(), X_WO.translation()),
                        p.obstacle not in self._anchored,
                    )
                )
        return coal_pairs

    def _keep_only_pairs(self) -> None:
        """Filters, in this Clearance's own context only, every pair but self.pairs."""
        inspector = self._query_port.Eval(self._sg_context).inspector()
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(inspector.GetAllGeometryIds(Role.kProximity))
        )
        for p in self._drake_pairs:
            declaration.AllowBetween(GeometrySet([p.robot]), GeometrySet([p.obstacle]))
        self.scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)

    def _check_supported(self, inspector: SceneGraphInspector) -> None:
        """Queries every pair once, so an unsupported shape pair fails here, not in a run."""
        query_object = self._query_port.Eval(self._sg_context)
        for p in self._drake_pairs:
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
        return self.min_grown(q, self._no_offsets, bound)

    def _coal_distance(self, query_object, pair: _CoalPair) -> float:
        """coal's signed distance of one pair at SceneGraph's poses (pair_distances')."""
        X_WR = query_object.GetPoseInWorld(pair.robot)
        X_WO = query_object.GetPoseInWorld(pair.obstacle) if pair.moving else None
        X = coal.Transform3s(X_WR.rotation().matrix(), X_WR.translation())
        X_O = (
            pair.obstacle_tf
            if X_WO is None
            else coal.Transform3s(X_WO.rotation().matrix(), X_WO.translation())
        )
        return self._coal_exact(pair, X, X_O)

    def _coal_exact(self, pair: _CoalPair, X_R, X_O) -> float:
        """coal's signed distance of a pair posed at X_R, X_O (coal.Transform3s)."""
        args = (pair.robot_shape, X_R, pair.obstacle_shape, X_O)
        d = coal.distance(*args, self._coal_request, coal.DistanceResult())
        if d < 0.0:  # a penetration: EPA at 1e-6 m (at 1e-9 it may fail, _LOOSE_EPA)
            d = coal.distance(*args, _LOOSE_EPA, coal.DistanceResult())
        return d

    def min_with_offsets(self, q, offsets: dict, bound: float = math.inf) -> float:
        """min over the pairs at robot positions q (n,) of (distance − offsets[obstacle]), m:
        each obstacle geometry grown by its offset (≥ 0; 0 where absent; scene/future.py's
        bounded mode), counting only what is below `bound` (inf if nothing is). NaN kept (q not
        finite gives NaN). min_grown with pair_offsets(offsets)."""
        return self.min_grown(q, self.pair_offsets(offsets), bound)

    def pair_offsets(self, offsets: dict) -> np.ndarray:
        """Each pair's (self.pairs') obstacle offset from `offsets` (geometry -> m; 0 where
        absent): min_grown's argument."""
        return np.array([offsets.get(p.obstacle, 0.0) for p in self.pairs], dtype=float)

    def min_grown(self, q, offset: np.ndarray, bound: float = math.inf) -> float:
        """min_with_offsets with the offsets per pair (pair_offsets), the hot path.

        The pairs are measured in the order of their lower bounds (_PairIndex, every pair's at
        once), each by what is exact for it (SceneGraph's pair query, or coal), until the next
        bound is no lower than the best so far: that pair and every later one cannot be closer.
        SceneGraph gets the robot's positions only if one of its pairs is measured."""
        index, poses = self._index, self._robot_poses
        placed = poses is None  # SceneGraph poses the robot: its positions first
        if placed:
            q = np.asarray(q, dtype=float)
            if not np.all(np.isfinite(q)):
                return math.nan
            self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        index.pose_robot(query_object, q, poses)  # q not finite: NaN poses, no order below
        index.pose_moving(query_object, self._context.get_time())
        order, lower = index.lower_bounds(offset), index.lower
        if len(order) < len(lower):
            return math.nan  # a pose that is not finite: the trigger brakes on NaN
        best = math.inf
        for k in order:
            if lower[k] >= min(best, bound):
                break  # sorted: no later pair can be closer
            pair = self._coal_of[k]
            if pair is None and not placed:
                self.plant.SetPositions(self._plant_context, self.robot_instance, q)
                placed = True
            d = self._pair_distance(query_object, int(k)) - offset[k]
            if d != d:
                return math.nan  # kept: the trigger brakes on NaN
            best = min(best, d)
        return best

    def warm_up(self, q) -> None:
        """Measures every pair once at q (n,) by each way a query may take (pair_distances',
        min_grown's), so that no first call of a shape pair or of a path comes in a run
        (measured: coffee's first coal pair in min_grown took 0.5 ms more in a process's
        first run)."""
        self.pair_distances(q)
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        self._index.pose_robot(query_object, q, self._robot_poses)
        self._index.pose_moving(query_object, self._context.get_time())
        for k in range(len(self.pairs)):
            self._pair_distance(query_object, k)
        self.min_grown(q, np.zeros(len(self.pairs)))

    def _pair_distance(self, query_object, k: int) -> float:
        """Pair k's (of self.pairs) signed distance at the index's poses: coal's or
        SceneGraph's (its positions set)."""
        pair = self._coal_of[k]
        if pair is not None:
            X_O = self._index.transform(k, False) if pair.moving else pair.obstacle_tf
            return self._coal_exact(pair, self._index.transform(k, True), X_O)
        p = self.pairs[k]
        return query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle).distance

    def pair_distances(self, q) -> dict[GeometryPair, float]:
        """Every pair's signed distance at robot positions q (n,), m (for tests and reports)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"Clearance: q must have shape ({self.n},), got {q.shape}")
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        out = {}
        for p in self._drake_pairs:
            out[p] = query_object.ComputeSignedDistancePairClosestPoints(
                p.robot, p.obstacle
            ).distance
        for c in self._coal_pairs:
            out[GeometryPair(c.robot, c.obstacle)] = self._coal_distance(query_object, c)
        return out

    def closest_points(self, q) -> tuple[float, np.ndarray, np.ndarray]:
        """(distance, p_WR, p_WO) of the closest pair at robot positions q (n,): the signed
        distance (m) and the witness points on the robot and on the obstacle, in world. For
        drawing (not on the trigger's path): every pair is measured, nothing culled. NaN and
        NaN points when q is not finite, (inf, NaN points) when there is no pair."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"Clearance: q must have shape ({self.n},), got {q.shape}")
        nowhere = np.full(3, math.nan)
        if not np.all(np.isfinite(q)):
            return math.nan, nowhere, nowhere
        best = (math.inf, nowhere, nowhere)
        self.plant.SetPositions(self._plant_context, self.robot_instance, q)
        query_object = self._query_port.Eval(self._sg_context)
        for p in self._drake_pairs:
            r = query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle)
            if r.distance < best[0]:
                X_WA = query_object.GetPoseInWorld(r.id_A)
                X_WB = query_object.GetPoseInWorld(r.id_B)
                p_A, p_B = X_WA @ r.p_ACa, X_WB @ r.p_BCb
                best = (r.distance, *((p_A, p_B) if r.id_A == p.robot else (p_B, p_A)))
        for c in self._coal_pairs:
            X_WR = query_object.GetPoseInWorld(c.robot)
            c = c.at(query_object)
            result = coal.DistanceResult()
            args = (
                c.robot_shape,
                coal.Transform3s(X_WR.rotation().matrix(), X_WR.translation()),
                c.obstacle_shape,
                c.obstacle_tf,
            )
            d = coal.distance(*args, self._coal_request, result)
            if d < 0.0:  # as _coal_distance: a penetration's depth with EPA at 1e-6 m
                result = coal.DistanceResult()
                d = coal.distance(*args, _LOOSE_EPA, result)
            if d < best[0]:
                best = (d, np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2()))
        return float(best[0]), np.asarray(best[1], float), np.asarray(best[2], float)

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
        the best so far, so the pairs whose bounds cannot be closer are not measured."""
        Q = self._check_rows(Q)
        return self._min_rows(Q, [-math.inf] * max(len(Q) - 1, 0))

    def min_over_motion(
        self,
        Q,
        V,
        t,
        breaks: Sequence[int] = (),
        above: float | None = None,
        anchors=None,
        known: dict[int, float] | None = None,
        clock=None,
    ) -> tuple[float, int]:
        """A lower bound on the signed distance over the whole motion through the rows (t, Q, V)
        (N ≥ 1; s, rad, rad/s), not only at them; and the row (or segment's first row) where it
        is attained. NaN, with the offending row, if any entry is not finite.

        Rows i and i+1 are joined by a motion, unless i+1 is in `breaks` (the rows of a new,
        independent path). Over a segment no point of the monitored geometry travels further
        than L_i = Σ_j r_j·∫|q̇_j| (lever_arms, joint_path_lengths: q̇ assumed linear between
        the rows). The distance between the robot and a fixed obstacle is 1-Lipschitz in the
        positions of the robot's points (no point moves by δ without the distance changing by
        at most δ), so at a point of the segment reached after a travel λ ∈ [0, L_i],
        d ≥ max(d_i − λ, d_{i+1} − (L_i − λ)) ≥ (d_i + d_{i+1} − L_i)/2. The result is
        min(min_i d_i, min_i (d_i + d_{i+1} − L_i)/2) over the joined segments, exactly: rows
        are culled as in min_along, only as far as they cannot change it (_min_rows).

        `above` (m, the trigger's ε plus its margin): only whether the bound exceeds it is
        needed. A row is then measured only where the bound could reach it (_sparse_bound):
        the result is the exact one when that is ≤ `above`, else a lower bound > `above`.
        `anchors` (scene/anchors.py, with `above`): configurations measured before, which spare
        the rows they bound above `above`; the rows measured here are added to them. `known`
        (with `above`): rows already measured (row -> exact distance), not measured again.
        `clock` (with `above`): scan.walk's (the rows measured stay anchors). (For
        penetration the Lipschitz argument holds for convex pairs; where the bound is positive
        the robot is clear, which is what the trigger needs.)"""
        Q = self._check_rows(Q)
        V, t = np.asarray(V, dtype=float), np.asarray(t, dtype=float)
        if V.shape != Q.shape or t.shape != Q.shape[:1]:
            raise DrakeBrakeError(
                f"Clearance: V must have the shape of Q {Q.shape} and t ({len(Q)},), got "
                f"{V.shape} and {t.shape}"
            )
        if len(Q) == 0:
            raise DrakeBrakeError("Clearance: Q must have at least one row")
        for b in breaks:  # (motion_travel skips those outside, these are refused)
            if not (isinstance(b, int | np.integer) and 0 < b < len(Q)):
                raise DrakeBrakeError(
                    f"Clearance: breaks must be row indices in [1, {len(Q) - 1}], got {b!r}"
                )
        # The travel (−inf where a break starts a new path), with the checks, in one call.
        L, bad, backwards = motion_travel(
            Q, V, t, self.lever_arms, np.array(breaks, dtype=np.int64) if breaks else NO_BREAKS
        )
        if bad >= 0:
            return math.nan, int(bad)
        if backwards:
            raise DrakeBrakeError("Clearance: t must not decrease within a path")
        if above is not None and math.isfinite(above):  # exact where ≤ above
            known = {} if known is None else known
            return self._sparse_bound(Q, L, float(above), known, anchors, clock)
        return self._min_rows(Q, L.tolist())

    def _sparse_bound(
        self, Q, L: np.ndarray, above: float, known: dict[int, float], anchors=None, clock=None
    ) -> tuple[float, int]:
        """sparse_bound with rows measured by _min_at (its walk compiled: scene/scan.py); with
        `anchors`, rows they bound above `above` are not measured, and the rows measured are
        added to them."""
        if anchors is None:
            P = np.full(len(Q), -math.inf)
        else:
            P = anchor_bounds(Q, np.zeros(len(Q)), anchors.rows, self.lever_arms, 0.0)
        try:
            return scan.walk(L, P, above, known, lambda row: self._min_at(Q[row]), clock)
        finally:  # unfinished too: what was measured is exact
            if anchors is not None:
                for row, d in known.items():
                    anchors.add(Q[row], d)

    def _min_rows(self, Q, L: list[float]) -> tuple[float, int]:
        """min(min_i d_i, min_i (d_i + d_{i+1} − L_i)/2) (L_i = −inf: rows i, i+1 not joined),
        measuring row i only below a limit ℓ_i, past which it cannot change the result.

        If d_i ≥ ℓ_i, all that is known is that, and d_i is taken as ℓ_i. With B the smallest
        term so far (B ≥ F, the final result) and ℓ_i = max(B, 2B + L_{i−1} − d_{i−1},
        B + L_i): row i's term is ≥ B; the segment before it, ≥ (ℓ_i + d_{i−1} − L_{i−1})/2
        ≥ B; the one after, ≥ (B + L_i + d_{i+1} − L_i)/2 ≥ F as every d ≥ F. So a culled row
        only enters terms ≥ F, each taken no larger than it is: the minimum is F exactly."""
        if len(Q) == 0:
            raise DrakeBrakeError("Clearance: Q must have at least one row")
        if not np.isfinite(Q).all():
            return math.nan, int(np.flatnonzero(~np.isfinite(Q).all(1))[0])
        best, best_row, previous = math.inf, 0, math.inf
        reach = [-math.inf, *L, -math.inf]  # reach[i], reach[i + 1]: the segments around row i
        for row, q in enumerate(Q):
            back, ahead = reach[row], reach[row + 1]
            # max() keeps `best` over a NaN (inf − inf: nothing measured yet, nothing culled).
            limit = max(best, 2.0 * best + back - previous, best + ahead)
            d = self._min_at(q, limit)
            if d != d:
                return math.nan, row
            d = min(d, limit)  # culled: d ≥ limit is all that is known
            if d < best:
                best, best_row = d, row
            segment = 0.5 * (previous + d - back)  # +inf when not joined
            if segment < best:
                best, best_row = segment, row - 1
            previous = d
        return best, best_row
