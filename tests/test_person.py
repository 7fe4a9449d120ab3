"""!Person: its parts, and every shape pair it meets the arm with against an independent oracle
(closed forms for the pairs with a sphere, a convex program for cylinder–cylinder)."""

import math

import numpy as np
import pytest
from pydrake.geometry import Cylinder, Sphere
from scipy.optimize import minimize

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Person
from drake_brake.scene.person import SHOULDER_HEIGHT, STATURE

# Arm configurations leaning towards −x, where the person stands.
CONFIGURATIONS = [
    np.array([0.0, 0.9, 0.0, -0.5, 0.0, 0.6, 0.0]),
    np.array([0.3, 1.1, 0.4, -0.9, 0.2, 0.8, 0.0]),
    np.array([-0.2, 0.6, 0.0, -0.3, 0.0, 0.3, 0.0]),
]


@pytest.fixture(scope="module")
def person_clearance(obstacle_clearance):
    person = Person(position=[-0.95, 0.05], heading=0.1, reach_times=[0.0, 1.0], reach_angle=1.0)
    _, clearance = obstacle_clearance([person])
    return person, clearance


def test_its_parts_are_spheres_and_cylinders_of_the_stated_sizes():
    person = Person(position=[0.0, 0.0])
    shapes = [s for _, s in person.parts()]
    assert all(isinstance(s, Sphere | Cylinder) for s in shapes)  # no capsules (Drake 1.51)
    poses = person.geometry_poses(0.0)
    head = [X for (n, _), X in zip(person.parts(), poses, strict=True) if n == "_head"][0]
    assert head.translation()[2] + 0.12 == pytest.approx(STATURE)
    trunk_top = max(
        X.translation()[2] + s.length() / 2
        for (n, s), X in zip(person.parts(), poses, strict=True)
        if n.startswith("_trunk")
    )
    assert trunk_top == pytest.approx(SHOULDER_HEIGHT)
    assert person.moves() is False and Person(reach_times=[0, 1]).moves()


def _inside(shape, offset):
    """SLSQP inequality constraints (≥ 0) keeping x[offset:offset + 3] inside the cylinder."""
    r, h = shape.radius(), 0.5 * shape.length()
    return [
        {"type": "ineq", "fun": lambda x: r**2 - x[offset] ** 2 - x[offset + 1] ** 2},
        {"type": "ineq", "fun": lambda x: h**2 - x[offset + 2] ** 2},
    ]


def oracle(a, X_a, b, X_b) -> float:
    """The distance between two separated convex solids: for cylinder–cylinder the convex
    program min |p − q|², p in one, q in the other (SLSQP, as tests/test_scene.py's box oracle);
    with a sphere, the closed form: the centre's distance to the solid less the radius."""
    if isinstance(a, Sphere) or isinstance(b, Sphere):
        sphere, X_s, other, X_o = (a, X_a, b, X_b) if isinstance(a, Sphere) else (b, X_b, a, X_a)
        p = X_o.inverse() @ X_s.translation()
        if isinstance(other, Sphere):
            return float(np.linalg.norm(p)) - sphere.radius() - other.radius()
        radial = max(math.hypot(p[0], p[1]) - other.radius(), 0.0)
        axial = max(abs(p[2]) - 0.5 * other.length(), 0.0)
        return math.hypot(radial, axial) - sphere.radius()
    Ra, pa = X_a.rotation().matrix(), X_a.translation()
    Rb, pb = X_b.rotation().matrix(), X_b.translation()

    def squared(x):
        gap = Ra @ x[:3] + pa - Rb @ x[3:] - pb
        return float(gap @ gap)

    constraints = _inside(a, 0) + _inside(b, 3)
    starts = [np.zeros(6), np.concatenate([Ra.T @ (pb - pa), Rb.T @ (pa - pb)]) * 0.1]
    return min(
        math.sqrt(minimize(squared, x0, constraints=constraints, method="SLSQP", tol=1e-14).fun)
        for x0 in starts
    )


@pytest.mark.slow
def test_every_pair_with_the_arm_matches_the_oracle(person_clearance):
    person, clearance = person_clearance
    inspector = clearance.scene_graph.model_inspector()
    checked = set()
    for t in (0.0, 0.5, 1.0):
        for q in CONFIGURATIONS:
            distances = clearance.pair_distances(q, time=t)
            query = clearance.scene_graph.get_query_output_port().Eval(
                clearance.scene_graph.GetMyContextFromRoot(clearance._context)
            )  # posed at q and t by pair_distances
            for pair, d in distances.items():
                if not 0.0 < d < 0.4:  # the near, separated pairs: where the trigger decides
                    continue
                a, b = inspector.GetShape(pair.robot), inspector.GetShape(pair.obstacle)
                X_a, X_b = query.GetPoseInWorld(pair.robot), query.GetPoseInWorld(pair.obstacle)
                assert d == pytest.approx(oracle(a, X_a, b, X_b), abs=2e-6), (
                    inspector.GetName(pair.robot),
                    inspector.GetName(pair.obstacle),
                )
                checked.add((type(a).__name__, type(b).__name__))
    # The arm's cylinders and spheres against the person's cylinders and spheres.
    assert {("Cylinder", "Cylinder"), ("Sphere", "Cylinder"), ("Cylinder", "Sphere")} <= checked


def _support(n, X, shape):
    """The solid cylinder's support function h(n) = max over its points of p·n, for rows n."""
    u = X.rotation().matrix()[:, 2]
    un = n @ u
    radial = np.sqrt(np.maximum(1.0 - un**2, 0.0))
    return n @ X.translation() + 0.5 * shape.length() * np.abs(un) + shape.radius() * radial


def test_a_penetration_depth_matches_the_support_functions(person_clearance):
    """Two cylinders overlapping (an unguarded arm through the person): coal's depth against
    min over directions n of h_B(n) + h_A(−n), the least translation separating them
    (200 000 directions: the oracle over-estimates by at most ~1e-4 m)."""
    _, clearance = person_clearance
    inspector = clearance.scene_graph.model_inspector()
    k = np.arange(200_000) + 0.5
    phi, theta = np.arccos(1 - 2 * k / len(k)), np.pi * (1 + 5**0.5) * k
    n = np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], 1)
    found = 0
    for q in (np.array([0.0, 1.2, 0.0, -0.2, 0.0, 0.3, 0.0]), np.array([0.1, 1.3, 0, 0, 0, 0, 0])):
        distances = clearance.pair_distances(q, time=1.0)
        query = clearance.scene_graph.get_query_output_port().Eval(
            clearance.scene_graph.GetMyContextFromRoot(clearance._context)
        )  # posed at q and t by pair_distances
        for pair, d in distances.items():
            a, b = inspector.GetShape(pair.robot), inspector.GetShape(pair.obstacle)
            if d >= -0.005 or not (isinstance(a, Cylinder) and isinstance(b, Cylinder)):
                continue
            X_a, X_b = query.GetPoseInWorld(pair.robot), query.GetPoseInWorld(pair.obstacle)
            depth = np.min(_support(-n, X_a, a) + _support(n, X_b, b))
            assert -d == pytest.approx(depth, abs=3e-4)
            found += 1
    assert found >= 2


def test_the_grown_minimum_culls_exactly(person_clearance):
    """Clearance.distance with offsets (the bounded mode's row distance, coal pairs culled by
    their axis segments) against every pair measured, grown by its offset."""
    _, clearance = person_clearance
    rng = np.random.default_rng(3)
    for t in (0.0, 0.6):
        for q in [*CONFIGURATIONS, *rng.uniform(-1.5, 1.5, (6, 7))]:
            pairs = clearance.pair_distances(q, time=t)
            grown = {p.obstacle: float(rng.uniform(0.0, 0.3)) for p in pairs}
            offset = np.array([grown[p.obstacle] for p in clearance.pairs])
            brute = min(d - grown[p.obstacle] for p, d in pairs.items())
            d = clearance.distance(q, time=t, offset=offset)
            assert d == pytest.approx(brute, abs=1e-12)
            bound = brute + 0.05
            d = clearance.distance(q, time=t, offset=offset, bound=bound)
            assert d == pytest.approx(brute, abs=1e-12)
            assert clearance.distance(q, time=t, offset=offset, bound=brute - 0.01) >= brute - 0.01


def test_the_hot_paths_poses_give_scenegraphs_distances(obstacle_clearance):
    """Clearance.distance with the robot posed by the compiled chain and the person by its own
    poses (Clearance.pose_moving_by, as the diagram's safety model) equals the SceneGraph-posed
    path (compiled: false); a person posed elsewhere than SceneGraph's is refused."""
    person = Person(position=[-0.9, 0.1], heading=0.2, reach_times=[0.2, 1.0])
    w, fast = obstacle_clearance([person])
    _, slow = obstacle_clearance([person], compiled=False)
    fast.pose_moving_by(list(zip(w.moving.obstacles, w.moving.geometry_ids, strict=True)))
    assert slow._robot_poses is None
    assert fast._robot_poses is not None and fast._poses.sources is not None
    rng = np.random.default_rng(9)
    rates = fast.rates({p.obstacle: 1.6 for p in fast.pairs})
    for t in (0.0, 0.5, 1.2):
        for q in [*CONFIGURATIONS, *rng.uniform(-1.5, 1.5, (6, 7))]:
            grow = rates * float(rng.uniform(0.0, 0.2))
            d = fast.distance(q, time=t, offset=grow)
            assert d == pytest.approx(slow.distance(q, time=t, offset=grow), abs=1e-12)
    elsewhere = Person(position=[-0.5, 0.1], heading=0.2, reach_times=[0.2, 1.0])
    with pytest.raises(DrakeBrakeError, match="obstacle 'person' is posed 0.4 m away"):
        fast.pose_moving_by([(elsewhere, w.moving.geometry_ids[0])])
