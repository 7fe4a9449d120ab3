"""The scene: obstacle types, the world builder and the Clearance's signed distances, against
hand calculations and independent oracles (closed forms, coal)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.geometry import Convex, Cylinder, ProximityProperties, Role
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from scipy.optimize import minimize

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import (
    OBSTACLE_TYPES,
    Box,
    Clearance,
    Obstacle,
    Plane,
    Sphere,
    add_world,
    register_obstacle,
    unregister_obstacle,
)

SPHERE = Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)  # thesis Table 6.1
PLANE_Y = -0.0013  # thesis Table 6.2; the obstacle is the side y < PLANE_Y
PLANE = Plane(point=[0.0, PLANE_Y, 0.0], normal=[0.0, 1.0, 0.0])
UPRIGHT = np.zeros(7)
# Joint 1 +90° about z, joint 2 −90° about −y: the arm lies horizontal along +y from joint 2.
HORIZONTAL_Y = np.array([np.pi / 2, -np.pi / 2, 0, 0, 0, 0, 0])
JOINT2_Z = 0.3105  # m, height of joint 2
TILT = math.atan2(0.4, 0.7 - JOINT2_Z)  # joint 2 tilts the arm's line through the sphere centre
INTO_SPHERE = np.array([0, TILT, 0, 0, 0, 0, 0])
# A plane is a HalfSpace: coal measures the cylinders against it, Drake (analytic) the spheres.
PLANE_TOL = 1e-9


def make_world(obstacles, *, bodies=None, extra=None):
    """The LWR with `obstacles` in the safety layer's world (robot–obstacle pairs kept); `extra`
    (plant, robot instance) may add geometry before the plant is finalized."""
    builder = DiagramBuilder()
    world = add_world(
        builder,
        model="package://drake_brake_models/lwr4plus.urdf",
        base_frame="",
        obstacles=obstacles,
        robot_pushed=True,
        before_finalize=extra,
    )
    diagram = builder.Build()
    clearance = Clearance(
        diagram=diagram,
        plant=world.plant,
        scene_graph=world.scene_graph,
        robot_instance=world.robot_instance,
        bodies=bodies,
    )
    return clearance


@pytest.fixture(scope="module")
def sphere_world():
    return make_world([SPHERE])


@pytest.fixture(scope="module")
def plane_world():
    return make_world([PLANE])


def test_pairs_are_robot_against_obstacles_only():
    clearance = make_world([SPHERE, PLANE])
    inspector = clearance.scene_graph.model_inspector()
    plant = clearance.plant
    robot = {
        g
        for b in plant.GetBodyIndices(clearance.robot_instance)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    obstacles = set(inspector.GetAllGeometryIds(Role.kProximity)) - robot
    assert len(obstacles) == 2
    assert all(p.robot in robot and p.obstacle in obstacles for p in clearance.pairs)
    # The base (welded to the world) is filtered against the anchored obstacles by the plant.
    assert 0 < len(clearance.pairs) < len(robot) * len(obstacles)


def test_upright_sphere_distance_by_hand(sphere_world):
    # Closest: the elbow sphere of link 3 (r 0.066) at (0, 0, 0.7105).
    expected = np.linalg.norm(np.subtract(SPHERE.center, [0.0, 0.0, 0.7105])) - 0.066 - 0.1
    assert sphere_world.distance(UPRIGHT) == pytest.approx(expected, abs=1e-9)


def test_upright_flange_link_to_sphere_by_hand():
    clearance = make_world([SPHERE], bodies=["lwr_link_7"])
    # Flange-link cylinder r 0.04, z in [1.1485, 1.1785] on the z axis: its nearest point to the
    # sphere's centre is the lower rim's (-0.04, 0, 1.1485).
    expected = np.linalg.norm(np.subtract(SPHERE.center, [-0.04, 0.0, 1.1485])) - 0.1
    assert clearance.distance(UPRIGHT) == pytest.approx(expected, abs=1e-6)


def test_penetrating_the_sphere_is_negative_by_hand(sphere_world):
    # The sphere's centre lies on link 4's cylinder axis (r 0.062, upper cap 0.5915 m from joint
    # 2), 0.5583 m from joint 2: the centre is 0.0332 m inside the cap, depth 0.1 + that.
    along = np.linalg.norm(np.subtract(SPHERE.center, [0.0, 0.0, JOINT2_Z]))
    expected = -(0.1 + (0.5915 - along))
    assert sphere_world.distance(INTO_SPHERE) == pytest.approx(expected, abs=1e-6)
    assert expected < -0.13


def test_plane_upright_by_hand(plane_world):
    # The arm stands in the plane: the spheres (r 0.066) on the z axis reach 0.066 - 0.0013 past it.
    assert plane_world.distance(UPRIGHT) == pytest.approx(-(0.066 + PLANE_Y), abs=PLANE_TOL)


def test_plane_flange_cylinder_by_hand():
    clearance = make_world([PLANE], bodies=["lwr_link_7"])
    # Upright: the cylinder's axis lies in the plane's direction, its side reaches r past y = 0.
    assert clearance.distance(UPRIGHT) == pytest.approx(-(0.04 + PLANE_Y), abs=PLANE_TOL)
    # Horizontal along +y: the axis is the normal; the near cap is 0.868 - 0.03 m from joint 2.
    expected = (1.1785 - JOINT2_Z - 0.03) - PLANE_Y
    assert clearance.distance(HORIZONTAL_Y) == pytest.approx(expected, abs=PLANE_TOL)


def pair_distances(clearance, q):
    """[(Clearance's distance, pose of the robot geometry, its shape)] for every pair at q."""
    distances = clearance.pair_distances(q)
    query = clearance._query_port.Eval(clearance._sg_context)  # posed at q by pair_distances
    inspector = query.inspector()
    return [
        (d, query.GetPoseInWorld(p.robot), inspector.GetShape(p.robot))
        for p, d in distances.items()
    ]


def halfspace_distance(shape, X_WG, n, p0) -> float:
    """Closed form: a convex shape's signed distance to the half-space {x: n·(x − p0) ≤ 0} is
    the height of its lowest point, n·(c − p0) − h(Rᵀn) with h the shape's support function."""
    m = X_WG.rotation().matrix().T @ n
    if isinstance(shape, Cylinder):
        h = shape.radius() * math.hypot(m[0], m[1]) + shape.length() / 2 * abs(m[2])
    else:  # Sphere
        h = shape.radius()
    return float(n @ (X_WG.translation() - p0)) - h


def test_plane_distances_match_the_closed_form_half_space():
    """Every robot geometry (cylinders and spheres) against the plane, over random
    configurations, where they come within 0.3 m, against the closed form."""
    plane = Plane(point=[0.0, -0.3, 0.0], normal=[0.2, 1.0, 0.1])
    clearance = make_world([plane])
    n, p0 = plane.unit_normal(), np.asarray(plane.point)
    rng = np.random.default_rng(3)
    lo, hi = clearance.plant.GetPositionLowerLimits(), clearance.plant.GetPositionUpperLimits()
    errors = []
    for q in rng.uniform(lo, hi, (300, 7)):
        for d, X_WG, shape in pair_distances(clearance, q):
            exact = halfspace_distance(shape, X_WG, n, p0)
            if -0.05 < exact < 0.3:
                errors.append(d - exact)
    assert len(errors) > 300
    assert np.max(np.abs(errors)) < PLANE_TOL


def convex_distance(shape, X_WG, box: Box) -> float:
    """Oracle: the distance between a convex robot shape and the box, a convex program solved by
    SLSQP over points x of the shape (in its frame) of the point-to-box distance."""
    X_BG = box.X_WO().inverse() @ X_WG
    R, p = X_BG.rotation().matrix(), X_BG.translation()
    h = 0.5 * np.asarray(box.size)

    def squared(x):
        return float(np.sum(np.maximum(np.abs(R @ x + p) - h, 0.0) ** 2))

    if isinstance(shape, Cylinder):
        r, half = shape.radius(), shape.length() / 2
        inside = [
            {"type": "ineq", "fun": lambda x: r * r - x[0] ** 2 - x[1] ** 2},
            {"type": "ineq", "fun": lambda x: half - abs(x[2])},
        ]
    else:  # Sphere
        r = shape.radius()
        inside = [{"type": "ineq", "fun": lambda x: r * r - x @ x}]
    # Convex: any start reaches the minimum; a few starts guard against a stalled step.
    starts = [np.zeros(3), np.linalg.solve(R, -p) * 0.1]
    best = min(
        minimize(squared, x0, constraints=inside, method="SLSQP", tol=1e-14).fun for x0 in starts
    )
    return math.sqrt(max(best, 0.0))


def test_box_distances_match_a_convex_program():
    """The Clearance's cylinder/sphere–box distances (coal for the cylinders: Drake 1.51's GJK
    over-estimates some by millimetres) against an independent convex program, where the robot
    geometry is within 0.3 m of a box, over random configurations."""
    box = Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4], rpy=[0.3, -0.2, 0.5])
    clearance = make_world([box])
    rng = np.random.default_rng(5)
    errors = []
    for q in rng.uniform(-2.0, 2.0, (120, 7)):
        for d, X_WG, shape in pair_distances(clearance, q):
            if 0.0 < d < 0.3:
                errors.append(d - convex_distance(shape, X_WG, box))
    assert len(errors) > 100
    np.testing.assert_allclose(errors, 0.0, atol=1e-6)


def test_along_and_min_along(sphere_world):
    Q = np.array([UPRIGHT, INTO_SPHERE, UPRIGHT])
    d = sphere_world.distances_along(Q)
    np.testing.assert_allclose(d, [sphere_world.distance(q) for q in Q])
    assert d[1] < 0 < d[0]
    assert sphere_world.min_along(Q) == (pytest.approx(d[1]), 1)
    rng = np.random.default_rng(4)
    for _ in range(10):  # braking-like paths: rows close together
        q0, v = rng.uniform(-1.5, 1.5, 7), rng.uniform(-2, 2, 7)
        path = q0 + np.outer(np.linspace(0.0, 0.1, 12), v)
        d = sphere_world.distances_along(path)
        assert sphere_world.min_along(path) == (pytest.approx(d.min(), abs=1e-12), np.argmin(d))


@pytest.mark.parametrize("obstacle", [SPHERE, Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4])])
def test_closest_points_are_the_witnesses_of_the_distance(obstacle):
    """Drake's (sphere) and coal's (cylinder–box) witnesses: as far apart as the distance, the
    obstacle's on its surface, and the distance the Clearance's own."""
    clearance = make_world([obstacle])
    rng = np.random.default_rng(6)
    checked = 0
    for q in rng.uniform(-2.0, 2.0, (40, 7)):
        d, p_R, p_O = clearance.closest_points(q)
        assert d == pytest.approx(clearance.distance(q), abs=1e-9)
        if d > 0:
            assert np.linalg.norm(p_R - p_O) == pytest.approx(d, abs=1e-6)
            if obstacle is SPHERE:
                gap = np.linalg.norm(p_O - np.array(SPHERE.center)) - SPHERE.radius
                assert gap == pytest.approx(0.0, abs=1e-9)
            else:  # on the axis-aligned box's surface: one coordinate at a face, all within
                half = 0.5 * np.array(obstacle.size)
                offset = np.abs(p_O - np.array(obstacle.center))
                assert np.all(offset <= half + 1e-6) and np.any(np.abs(offset - half) < 1e-6)
            checked += 1
    assert checked > 20
    bad = UPRIGHT.copy()
    bad[0] = np.nan
    assert math.isnan(clearance.closest_points(bad)[0])


def test_non_finite_configuration_is_nan(sphere_world):
    bad = UPRIGHT.copy()
    bad[3] = np.nan
    assert math.isnan(sphere_world.distance(bad))
    d, i = sphere_world.min_along(np.array([UPRIGHT, bad, INTO_SPHERE]))
    assert math.isnan(d) and i == 1


def test_no_obstacles_is_infinite():
    clearance = make_world([])
    assert len(clearance.pairs) == 0
    assert clearance.distance(UPRIGHT) == math.inf


def test_bad_arguments(sphere_world):
    with pytest.raises(DrakeBrakeError, match=r"q must have shape \(7,\)"):
        sphere_world.distance(np.zeros(6))
    with pytest.raises(DrakeBrakeError, match=r"Q must have shape \(N, 7\)"):
        sphere_world.distances_along(np.zeros(7))
    with pytest.raises(DrakeBrakeError, match="at least one row"):
        sphere_world.min_along(np.zeros((0, 7)))
    with pytest.raises(
        DrakeBrakeError, match=r"robot.monitored_bodies: \['lwr_link_9'\] are not bodies"
    ):
        make_world([SPHERE], bodies=["lwr_link_9"])
    with pytest.raises(DrakeBrakeError, match="bodies must name at least one robot body"):
        make_world([SPHERE], bodies=[])


def _tetrahedron_tool(tmp_path):
    """A before_finalize hook: a convex tetrahedron (0.1 m edges) 0.1 m past the flange."""
    mesh = tmp_path / "tetrahedron.obj"
    mesh.write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )

    def tool(plant, instance):
        link7 = plant.GetBodyByName("lwr_link_7", instance)
        X = RigidTransform([0.0, 0.0, 0.1])
        plant.RegisterCollisionGeometry(link7, X, Convex(str(mesh)), "tool", ProximityProperties())

    return tool


def test_unsupported_pair_is_rejected_at_construction(tmp_path):
    """A convex mesh on the robot against a plane: neither Drake 1.51 nor coal (as wired here)
    measures it, and the Clearance says so when it is built, naming both geometries."""
    tool = _tetrahedron_tool(tmp_path)

    with pytest.raises(
        DrakeBrakeError,
        match=r"no signed distance between robot geometry '.*tool' \(Convex\) and obstacle "
        r"'.*plane' \(HalfSpace\)",
    ):
        make_world([PLANE], extra=tool)


@pytest.mark.parametrize(
    "obstacle, match",
    [
        (Sphere(radius=-0.1), r"obst\.radius must be in \(0, 100\] m, got -0\.1"),
        (Sphere(radius=1e308), r"obst\.radius must be in \(0, 100\] m, got 1e\+308"),
        (Sphere(center=[0, 0, 1e308]), r"obst\.center must have every coordinate in \[-100, 100\]"),
        (Sphere(center=[0, 0]), r"obst\.center must be 3 finite numbers"),
        (Box(size=[0.1, 0, 0.1]), r"obst\.size\[1\] must be in \(0, 100\] m, got 0"),
        (Box(size=[1e308, 1, 1]), r"obst\.size\[0\] must be in \(0, 100\] m, got 1e\+308"),
        (Box(center=[-101, 0, 0]), r"obst\.center must have every coordinate in \[-100, 100\]"),
        (Plane(normal=[0, 0, 0]), r"obst\.normal must be non-zero"),
        (Plane(normal=[0, 0, 1e308]), r"obst\.normal must be non-zero and of finite length"),
        (Plane(point=[0, 0, -1e308]), r"obst\.point must have every coordinate in \[-100, 100\]"),
        (Plane(extent=0.0), r"obst\.extent must be in \(0, 100\] m"),
        (Sphere(name=""), r"obst\.name must be non-empty"),
    ],
)
def test_obstacle_checks_name_the_field(obstacle, match):
    with pytest.raises(DrakeBrakeError, match=match):
        obstacle.check("obst")


# --- a new obstacle type is one file: a toy one, defined here ---------------------------------


@dataclasses.dataclass
class Pillar(Obstacle):
    """A vertical cylinder standing on the floor."""

    name: str = "pillar"
    base: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m
    radius: float = 0.05  # m
    height: float = 1.0  # m

    def check(self, field: str) -> None:
        if not self.radius > 0:
            raise DrakeBrakeError(f"{field}.radius must be > 0 m, got {self.radius}")
        super().check(field)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        return RigidTransform(np.asarray(self.base, dtype=float))

    def collision_shape(self):
        return Cylinder(self.radius, self.height), RigidTransform([0.0, 0.0, self.height / 2])


@pytest.fixture
def pillar():
    register_obstacle(Pillar)
    yield Pillar
    unregister_obstacle(Pillar)
    assert "Pillar" not in OBSTACLE_TYPES


def test_a_toy_obstacle_type_runs_in_a_scenario(pillar):
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    # A pillar where the sphere scenario's flange passes (joint 1 = 0 puts it at x = -0.4 m).
    override = (
        "scene: {obstacles: [!Pillar {base: [-0.4, 0.0, 0.3], radius: 0.05, height: 0.6}]}\n"
        "duration: 2.6"
    )
    scenario = load_scenario("sphere", override=override)
    assert isinstance(scenario.scene.obstacles[0], Pillar)
    with pytest.raises(DrakeBrakeError, match=r"scene\.obstacles\[0\]\.radius must be > 0 m"):
        load_scenario("sphere", override="scene: {obstacles: [!Pillar {radius: -1}]}")
    result = run(scenario)
    assert result.summary["braked"]
    assert not result.summary["collided"]
    # The trigger's d̂ came from the pillar: it fired at ε (one tick's approach below at most).
    assert result.summary["predicted_distance_at_trigger_m"] == pytest.approx(0.05, abs=3e-3)
    unguarded = run(load_scenario("sphere", override=override + "\nbraking_enabled: false"))
    assert unguarded.summary["collided"]


# --- the motion between rows: lever arms, path lengths, the bound over a segment --------------


def geometry_points(shape, X_WG, rng, k=40):
    """k points on the surface of a robot geometry (sphere or cylinder) posed at X_WG."""
    u = rng.normal(size=(k, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    if isinstance(shape, Cylinder):
        phi, z = rng.uniform(0, 2 * np.pi, k), rng.uniform(-0.5, 0.5, k) * shape.length()
        z[: k // 2] = np.sign(z[: k // 2]) * 0.5 * shape.length()  # rims: the farthest points
        local = np.column_stack([shape.radius() * np.cos(phi), shape.radius() * np.sin(phi), z])
    else:  # Sphere
        local = shape.radius() * u
    return (X_WG.rotation().matrix() @ local.T).T + X_WG.translation()


def test_lever_arms_bound_the_distance_from_each_axis(sphere_world):
    """No point of the monitored geometry outboard of a joint is farther from its axis than the
    joint's lever arm, over random configurations."""
    c = sphere_world
    plant, inspector = c.plant, c.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    joints = sorted(
        (plant.get_joint(j) for j in plant.GetJointIndices(c.robot_instance)),
        key=lambda j: j.position_start(),
    )
    joints = [j for j in joints if j.num_positions() == 1]
    outboard = [set(plant.GetBodiesKinematicallyAffectedBy([j.index()])) for j in joints]
    geometries = {p.robot for p in c.pairs}
    rng = np.random.default_rng(8)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    observed = np.zeros(len(joints))
    for q in rng.uniform(lo, hi, (100, 7)):
        plant.SetPositions(context, q)
        for g in geometries:
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
            X_WG = plant.EvalBodyPoseInWorld(context, body) @ inspector.GetPoseInFrame(g)
            points = geometry_points(inspector.GetShape(g), X_WG, rng)
            for i, joint in enumerate(joints):
                if body.index() not in outboard[i]:
                    continue
                X_WC = plant.EvalBodyPoseInWorld(context, joint.child_body())
                X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
                o = X_WC @ X_CM.translation()
                a = X_WC.rotation().matrix() @ X_CM.rotation().matrix() @ joint.revolute_axis()
                r = points - o
                rho = np.linalg.norm(r - np.outer(r @ a, a), axis=1)
                observed[i] = max(observed[i], rho.max())
    assert np.all(observed > 0)
    assert np.all(observed <= c.lever_arms + 1e-12), (observed, c.lever_arms)


def test_a_convex_tool_gets_a_lever_arm(tmp_path):
    """A convex mesh on the flange (measured against a sphere by Drake) is bounded by its hull:
    joint 7's lever arm reaches its farthest vertex from the flange axis (0.1 m)."""
    tool = _tetrahedron_tool(tmp_path)

    clearance = make_world([SPHERE], extra=tool)
    without = make_world([SPHERE])
    assert np.all(np.isfinite(clearance.lever_arms))
    assert clearance.lever_arms[6] >= 0.1 > without.lever_arms[6]


def test_joint_path_lengths_of_constant_acceleration():
    """∫|q̇| between two rows of a constant-acceleration motion, against dense sums of |Δq|,
    with and without a reversal between them; and the floor |Δq| for inconsistent rows."""
    from drake_brake.scene.clearance import joint_path_lengths

    rng = np.random.default_rng(6)
    for _ in range(50):
        q0, v0, a = rng.normal(size=7), rng.normal(size=7), rng.normal(scale=40.0, size=7)
        h = rng.uniform(0.01, 0.1)
        s = np.linspace(0.0, h, 20001)[:, None]
        q = q0 + v0 * s + 0.5 * a * s * s
        dense = np.abs(np.diff(q, axis=0)).sum(axis=0)
        rows = joint_path_lengths(q[[0, -1]], (v0 + a * s)[[0, -1]], [0.0, h])
        np.testing.assert_allclose(rows[0], dense, rtol=1e-6, atol=1e-12)
    # Rows that disagree with their velocities (v = 0, q moved): never below the straight motion.
    assert joint_path_lengths(np.array([[0.0], [0.3]]), np.zeros((2, 1)), [0.0, 1.0])[0, 0] == 0.3


MOTION_WORLDS = {
    "sphere": [SPHERE],
    "plane": [Plane(point=[0.0, -0.3, 0.0], normal=[0.2, 1.0, 0.1])],
    "box": [Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4], rpy=[0.3, -0.2, 0.5])],
}


@pytest.mark.parametrize("world", list(MOTION_WORLDS))
def test_the_bound_holds_between_the_rows(world):
    """Rows of a random constant-acceleration joint motion (2 rows 0.02–0.2 s apart, or 3,
    reversals included): min_over_motion is below the distance all along the motion, sampled
    densely, and the rows alone often are not."""
    clearance = make_world(MOTION_WORLDS[world])
    rng = np.random.default_rng(list(MOTION_WORLDS).index(world))
    hidden = cases = 0
    for _ in range(3000):
        q0, v0 = rng.uniform(-2.0, 2.0, 7), rng.uniform(-2.0, 2.0, 7)
        a, h = rng.uniform(-60.0, 60.0, 7), rng.uniform(0.01, 0.1)
        s = np.linspace(0.0, 2 * h, 101)[:, None]
        q, v = q0 + v0 * s + 0.5 * a * s * s, v0 + a * s
        if not 0.0 < clearance.distance(q[50]) < 0.2:  # near an obstacle, not in it
            continue
        dense = clearance.distances_along(q)
        if not dense.min() > 0.0:  # clear all along (coal may answer -DBL_MAX when inside)
            continue
        rows = [0, 50, 100] if cases % 3 == 0 else [0, 100]
        d, _ = clearance.min_over_motion(q[rows], v[rows], s[rows, 0])
        assert d <= dense.min() + 1e-12
        hidden += clearance.min_along(q[rows])[0] > dense.min() + 1e-3
        cases += 1
        if cases == 60:
            break
    assert cases == 60
    assert hidden >= 10  # the rows alone miss a closer approach by a millimetre or more


def brute_force(clearance, Q, V, t, breaks=()):
    """min_over_motion's formula, every row measured in full."""
    from drake_brake.scene.clearance import joint_path_lengths

    d = clearance.distances_along(Q)
    L = joint_path_lengths(Q, V, t) @ clearance.lever_arms
    segments = [0.5 * (d[i] + d[i + 1] - L[i]) for i in range(len(Q) - 1) if i + 1 not in breaks]
    return min([d.min(), *segments])


def test_min_over_motion_culls_exactly(sphere_world, plane_world):
    """Culling rows (as min_along does, widened by the neighbouring segments' motion) leaves the
    bound exactly what measuring every row gives, breaks included."""
    rng = np.random.default_rng(9)
    for clearance in (sphere_world, plane_world):
        for k in range(30):
            q0, v0 = rng.uniform(-1.5, 1.5, 7), rng.uniform(-2, 2, 7)
            t = np.linspace(0.0, rng.uniform(0.02, 0.3), int(rng.integers(2, 15)))[:, None]
            a = -v0 / t[-1]
            Q, V = q0 + v0 * t + 0.5 * a * t * t, v0 + a * t  # braking-like: to rest
            breaks = () if k % 3 else tuple(sorted({int(b) for b in rng.integers(1, len(t), 2)}))
            got, _ = clearance.min_over_motion(Q, V, t[:, 0], breaks)
            assert got == pytest.approx(brute_force(clearance, Q, V, t[:, 0], breaks), abs=1e-12)


def test_min_over_motion_above_skips_only_what_stays_above(sphere_world, plane_world):
    """With `above` (the trigger's ε + margin) rows whose motion bound from the last measured
    row stays above it are not measured: the result is never above every-row's (conservative,
    also against the motion sampled densely), equals it whenever that is ≤ `above`, and is
    > `above` otherwise; and on paths far from the obstacles it measures fewer rows."""
    rng = np.random.default_rng(10)
    skipped = exact = 0
    for clearance in (sphere_world, plane_world):
        for k in range(60):
            q0, v0 = rng.uniform(-1.5, 1.5, 7), rng.uniform(-2, 2, 7)
            t = np.linspace(0.0, rng.uniform(0.02, 0.3), int(rng.integers(2, 25)))[:, None]
            a = -v0 / t[-1]
            Q, V = q0 + v0 * t + 0.5 * a * t * t, v0 + a * t
            breaks = () if k % 3 else tuple(sorted({int(b) for b in rng.integers(1, len(t), 2)}))
            full = brute_force(clearance, Q, V, t[:, 0], breaks)
            above = float(rng.uniform(0.0, 0.3))
            calls = []
            measure = clearance._min_at
            clearance._min_at = lambda q, bound=math.inf, calls=calls, measure=measure: (
                calls.append(1) or measure(q, bound)
            )
            try:
                got, _ = clearance.min_over_motion(Q, V, t[:, 0], breaks, above=above)
            finally:
                del clearance._min_at
            assert got <= full + 1e-12
            if full <= above:
                assert got == pytest.approx(full, abs=1e-12)
                exact += 1
            else:
                assert got > above
            skipped += len(calls) < len(Q)
    assert exact >= 10 and skipped >= 20
    # Braking from upright towards the sphere, against the motion sampled densely.
    c = sphere_world
    s = np.linspace(0.0, 0.2, 201)[:, None]
    v0 = 0.5 * INTO_SPHERE / 0.1  # to rest half way into the sphere in 0.2 s
    Q, V = UPRIGHT + v0 * s - 0.5 * (v0 / 0.2) * s * s, v0 - (v0 / 0.2) * s
    along = c.distances_along(Q)
    assert along[0] > 0.2 and 0.0 < along.min() < 0.1  # it does approach
    rows = np.arange(0, 201, 20)
    full = brute_force(c, Q[rows], V[rows], s[rows, 0])
    for above in (0.0, 0.02, 0.05, 0.1, 0.2, 0.3):
        got, _ = c.min_over_motion(Q[rows], V[rows], s[rows, 0], above=above)
        assert got <= along.min()
        assert got == pytest.approx(full, abs=1e-12) if full <= above else got > above


def test_min_over_motion_breaks_and_bad_input(sphere_world):
    c = sphere_world
    Q = np.array([UPRIGHT, INTO_SPHERE, UPRIGHT])
    t = np.array([0.0, 0.01, 0.02])
    V = np.zeros_like(Q)
    rows = c.min_along(Q)[0]
    assert c.min_over_motion(Q, V, t)[0] < rows
    assert c.min_over_motion(Q, V, t, breaks=(1, 2))[0] == rows  # no motion left: rows only
    assert c.min_over_motion(Q[:1], V[:1], t[:1])[0] == c.distance(UPRIGHT)
    bad = V.copy()
    bad[2, 0] = np.nan
    assert c.min_over_motion(Q, bad, t) == (pytest.approx(math.nan, nan_ok=True), 2)
    with pytest.raises(DrakeBrakeError, match=r"breaks must be row indices in \[1, 2\]"):
        c.min_over_motion(Q, V, t, breaks=(3,))
    with pytest.raises(DrakeBrakeError, match="t must not decrease within a path"):
        c.min_over_motion(Q, V, t[[0, 2, 1]])
    c.min_over_motion(Q, V, t[[0, 1, 0]], breaks=(2,))  # a new path restarts at t = 0
    with pytest.raises(DrakeBrakeError, match=r"V must have the shape of Q"):
        c.min_over_motion(Q, V[:2], t)


def test_a_nan_pair_distance_is_the_configurations_whatever_the_others(
    obstacle_clearance, monkeypatch
):
    """One pair's NaN (a broken query) is the configuration's distance, for fixed and grown
    obstacles alike, even where the other pairs measure finite: the trigger brakes on it."""
    _, c = obstacle_clearance([Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4]), SPHERE])
    q = np.zeros(c.n)
    assert math.isfinite(c.distance(q)) and math.isfinite(c.min_with_offsets(q, {}))
    measure = c._coal_exact
    calls = []

    def nan_first(pair, X_R, X_O):
        calls.append(pair)
        return math.nan if len(calls) == 1 else measure(pair, X_R, X_O)

    monkeypatch.setattr(c, "_coal_exact", nan_first)
    assert math.isnan(c.distance(q)) and calls
    calls.clear()
    assert math.isnan(c.min_with_offsets(q, {})) and calls
