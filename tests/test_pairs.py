"""distance/pairs.py: the pairs are robot against obstacle geometry only, filtered as the model
filters them; each is measured by the engine exact for it (coal, or SceneGraph's analytic
sphere pairs), held to closed forms and a convex program; a pair no engine measures is refused
when the Clearance is built, naming both geometries."""

import math

import numpy as np
import pytest
from pydrake.geometry import Convex, Cylinder, ProximityProperties, Role
from pydrake.math import RigidTransform
from scipy.optimize import minimize

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Box, Plane, Sphere

SPHERE = Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)  # thesis Table 6.1
PLANE = Plane(point=[0.0, -0.0013, 0.0], normal=[0.0, 1.0, 0.0])  # thesis Table 6.2
BOX = Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4], rpy=[0.3, -0.2, 0.5])
# A plane is a HalfSpace: coal measures the cylinders against it, Drake (analytic) the spheres.
PLANE_TOL = 1e-9


@pytest.fixture(scope="module")
def make_world(obstacle_clearance):
    """obstacles -> the Clearance of the LWR among them (obstacle_clearance's keywords)."""
    return lambda obstacles, **kwargs: obstacle_clearance(obstacles, **kwargs)[1]


def test_pairs_are_robot_against_obstacles_only(make_world):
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


def test_plane_distances_match_the_closed_form_half_space(make_world):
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


@pytest.mark.slow
def test_box_distances_match_a_convex_program(make_world):
    """The Clearance's cylinder/sphere–box distances (coal for the cylinders: Drake 1.51's GJK
    over-estimates some by millimetres) against an independent convex program, where the robot
    geometry is within 0.3 m of a box, over random configurations."""
    clearance = make_world([BOX])
    rng = np.random.default_rng(5)
    errors = []
    for q in rng.uniform(-2.0, 2.0, (120, 7)):
        for d, X_WG, shape in pair_distances(clearance, q):
            if 0.0 < d < 0.3:
                errors.append(d - convex_distance(shape, X_WG, BOX))
    assert len(errors) > 100
    np.testing.assert_allclose(errors, 0.0, atol=1e-6)


def tetrahedron_tool(tmp_path):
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


def test_unsupported_pair_is_rejected_at_construction(make_world, tmp_path):
    """A convex mesh on the robot against a plane: neither Drake 1.51 nor coal (as wired here)
    measures it, and the Clearance says so when it is built, naming both geometries."""
    with pytest.raises(
        DrakeBrakeError,
        match=r"Clearance: no signed distance between robot geometry '.*tool' \(Convex\) and "
        r"obstacle '.*plane' \(HalfSpace\)",
    ):
        make_world([PLANE], extra=tetrahedron_tool(tmp_path))
