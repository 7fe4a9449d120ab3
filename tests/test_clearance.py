"""Clearance: signed distances robot–obstacles against hand calculations and independent queries."""

import math

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Convex, HalfSpace, ProximityProperties, Role, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_brake.clearance import Clearance
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import add_robot, exclude_self_collisions

SPHERE_CENTER = np.array([-0.4, 0.0, 0.7])  # thesis Table 6.1
SPHERE_RADIUS = 0.1
PLANE_Y = -0.0013  # thesis Table 6.2; the obstacle is the side y < PLANE_Y
UPRIGHT = np.zeros(7)
# Joint 1 +90° about z, joint 2 −90° about −y: the arm lies horizontal along +y from joint 2.
HORIZONTAL_Y = np.array([np.pi / 2, -np.pi / 2, 0, 0, 0, 0, 0])
# Joint 2 tilts the arm towards −x until its line passes through the sphere's centre.
JOINT2_Z = 0.3105  # m, height of joint 2
TILT = math.atan2(0.4, SPHERE_CENTER[2] - JOINT2_Z)
INTO_SPHERE = np.array([0, TILT, 0, 0, 0, 0, 0])


def plane_pose(y: float = PLANE_Y) -> RigidTransform:
    return RigidTransform(HalfSpace.MakePose(np.array([0.0, 1.0, 0.0]), np.array([0.0, y, 0.0])))


def make_world(obstacles, *, bodies=None, extra=None):
    """The LWR on a continuous plant + SceneGraph, with `obstacles` [(name, shape, X_WG)] anchored
    on the world body; returns (Clearance, diagram, plant, scene_graph)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    instance = add_robot(plant)
    for name, shape, X in obstacles:
        plant.RegisterCollisionGeometry(plant.world_body(), X, shape, name, ProximityProperties())
    if extra is not None:
        extra(plant, instance)
    plant.Finalize()
    exclude_self_collisions(plant, scene_graph, instance)
    diagram = builder.Build()
    clearance = Clearance(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        robot_instance=instance,
        bodies=bodies,
    )
    return clearance, diagram, plant, scene_graph


# The Clearance's own distances (one pairwise query; a HalfSpace stands in as a 10 m Box there)
# agree with exact values to GJK's tolerance; the per-pair path (as the trigger uses on the
# simulated SceneGraph; HalfSpace pairs computed in closed form) is exact.
BATCHED_TOL = 2e-6


def per_pair_distance(world, q):
    """The minimum distance at q by Clearance.min_distance on a fresh context of the world."""
    clearance, diagram, plant, scene_graph = world
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q)
    query_object = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    return Clearance.min_distance(query_object, clearance.pairs)


def check(world, q, expected, tol=1e-9):
    """Both paths give `expected`: the per-pair one to `tol`, the batched one to BATCHED_TOL."""
    assert per_pair_distance(world, q) == pytest.approx(expected, abs=tol)
    assert world[0].distance(q) == pytest.approx(expected, abs=max(tol, BATCHED_TOL))


SPHERE = ("sphere", Sphere(SPHERE_RADIUS), RigidTransform(SPHERE_CENTER))
PLANE = ("plane", HalfSpace(), plane_pose())


@pytest.fixture(scope="module")
def sphere_world():
    return make_world([SPHERE])


@pytest.fixture(scope="module")
def plane_world():
    return make_world([PLANE])


@pytest.fixture(scope="module")
def both():
    return make_world([SPHERE, PLANE])


def test_pairs_are_robot_against_obstacles_only(both):
    clearance, _, plant, scene_graph = both
    inspector = scene_graph.model_inspector()
    robot = {
        g
        for b in plant.GetBodyIndices(clearance.robot_instance)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    obstacles = set(inspector.GetAllGeometryIds(Role.kProximity)) - robot
    assert {inspector.GetName(g) for g in obstacles} == {"sphere", "plane"}
    for pair in clearance.pairs:
        assert pair.robot in robot and pair.obstacle in obstacles
    # 11 robot geometries; the base link's (welded to the world) is filtered against the
    # anchored obstacles by the plant, so 10 x 2 pairs.
    base = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("lwr_link_0"))
    assert len(robot) == 11 and len(clearance.pairs) == 20
    assert not any(p.robot in base for p in clearance.pairs)
    # Every Cylinder–HalfSpace pair (unsupported by Drake) is computed, the rest queried.
    assert len(clearance.pairs.queried) == 10 + 3  # sphere: all 10; plane: the 3 spheres


def test_upright_sphere_distance_by_hand(sphere_world):
    # Closest: the elbow sphere of link 3 (r 0.066) at (0, 0, 0.7105).
    elbow = np.array([0.0, 0.0, 0.7105])
    expected = np.linalg.norm(SPHERE_CENTER - elbow) - 0.066 - SPHERE_RADIUS
    check(sphere_world, UPRIGHT, expected)
    assert sphere_world[0].batched
    assert expected == pytest.approx(0.234138, abs=1e-6)


def test_upright_flange_link_to_sphere_by_hand():
    world = make_world([SPHERE], bodies=["lwr_link_7"])
    # Flange-link cylinder r 0.04, z in [1.1485, 1.1785] on the z axis: its nearest point to the
    # sphere's centre is the lower rim's (-0.04, 0, 1.1485).
    expected = np.linalg.norm(SPHERE_CENTER - [-0.04, 0.0, 1.1485]) - SPHERE_RADIUS
    check(world, UPRIGHT, expected)


def test_penetrating_the_sphere_is_negative_by_hand(sphere_world):
    # The sphere's centre lies on link 4's cylinder axis (r 0.062, upper cap 0.5915 m from joint
    # 2), 0.5583 m from joint 2: the centre is 0.0332 m inside the cap, depth 0.1 + that.
    centre_along = np.linalg.norm(SPHERE_CENTER - [0.0, 0.0, JOINT2_Z])
    expected = -(SPHERE_RADIUS + (0.5915 - centre_along))
    check(sphere_world, INTO_SPHERE, expected, tol=1e-6)
    assert expected < -0.13


def test_plane_upright_by_hand(plane_world):
    # The arm stands in the plane: the spheres (r 0.066) on the z axis reach 0.066 - 0.0013 past it.
    check(plane_world, UPRIGHT, -(0.066 + PLANE_Y))
    assert plane_world[0].batched


def test_plane_flange_cylinder_by_hand():
    world = make_world([PLANE], bodies=["lwr_link_7"])
    # Upright: the cylinder's axis lies in the plane's direction, its side reaches r past y = 0.
    check(world, UPRIGHT, -(0.04 + PLANE_Y), tol=1e-12)
    # Horizontal along +y: the axis is the normal; the near cap is 0.868 - 0.03 m from joint 2.
    check(world, HORIZONTAL_Y, (1.1785 - JOINT2_Z - 0.03) - PLANE_Y)


def test_cylinder_halfspace_matches_drake_box_face():
    """The closed-form Cylinder–HalfSpace distance (per-pair path) against Drake's Cylinder–Box
    query with a box 20 m wide whose face is the plane (y = -0.3), over random configurations."""
    bodies = ["lwr_link_3", "lwr_link_4", "lwr_link_5", "lwr_link_6", "lwr_link_7"]
    plane = make_world([("plane", HalfSpace(), plane_pose(-0.3))], bodies=bodies)
    box = make_world([("box", Box(20, 20, 20), RigidTransform([0, -10.3, 0]))], bodies=bodies)
    # 5 cylinders computed in closed form, the 2 spheres queried.
    assert (len(plane[0].pairs), len(plane[0].pairs.queried)) == (7, 2)
    Q = np.random.default_rng(1).uniform(-1.5, 1.5, (60, 7))
    d_plane = np.array([per_pair_distance(plane, q) for q in Q])
    d_box = np.array([per_pair_distance(box, q) for q in Q])
    separated = d_box > 0
    assert 10 < separated.sum() < len(Q)  # both sides of the face are exercised
    np.testing.assert_allclose(d_plane[separated], d_box[separated], atol=2e-6)
    np.testing.assert_allclose(d_plane[~separated], d_box[~separated], atol=1e-4)


def tool_world(shape):
    """The flange link carrying `shape` 0.1 m along its z axis, against the plane."""

    def tool(plant, instance):
        link7 = plant.GetBodyByName("lwr_link_7", instance)
        X = RigidTransform([0.0, 0.0, 0.1])
        plant.RegisterCollisionGeometry(link7, X, shape, "tool", ProximityProperties())

    return make_world([PLANE], extra=tool, bodies=["lwr_link_7"])


def test_box_and_capsule_against_halfspace_are_computed():
    """Box and Capsule on the robot against a half-space (Drake throws for both): the lowest point
    by hand. Each reaches deeper than the flange cylinder (-(0.04 + PLANE_Y)), so it is the min."""
    box = tool_world(Box(0.1, 0.2, 0.3))
    assert box[0].pairs.queried == []
    check(box, UPRIGHT, -(0.1 + PLANE_Y), tol=1e-12)  # half its depth (0.2 m, along y)
    # Horizontal along +y: the box's z (0.3 m) along the normal, centre 0.868 + 0.1 from joint 2.
    expected = (1.1785 - JOINT2_Z + 0.1 - 0.15) - PLANE_Y
    flange = (1.1785 - JOINT2_Z - 0.03) - PLANE_Y
    assert expected < flange
    check(box, HORIZONTAL_Y, expected)
    capsule = tool_world(Capsule(0.08, 0.2))
    check(capsule, UPRIGHT, -(0.08 + PLANE_Y), tol=1e-12)
    expected = (1.1785 - JOINT2_Z + 0.1 - 0.1 - 0.08) - PLANE_Y
    assert expected < flange
    check(capsule, HORIZONTAL_Y, expected)


def test_along_and_min_along(sphere_world):
    clearance = sphere_world[0]
    Q = np.array([UPRIGHT, INTO_SPHERE, UPRIGHT])
    d = clearance.distances_along(Q)
    assert d.shape == (3,)
    np.testing.assert_allclose(d, [clearance.distance(q) for q in Q])
    assert clearance.min_along(Q) == (pytest.approx(d[1]), 1)


def test_batched_agrees_with_per_pair():
    """The Clearance's batched distances, min_along's bounded search and the per-pair path agree,
    on random configurations and on braking-like paths (rows close together)."""
    box = ("box", Box(0.2, 0.3, 0.4), RigidTransform([0.5, 0.5, 0.5]))
    both = make_world([SPHERE, ("plane", HalfSpace(), plane_pose(-0.3)), box])
    clearance = both[0]
    assert clearance.batched
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.5, 1.5, (40, 7))
    reference = np.array([per_pair_distance(both, q) for q in Q])
    assert (reference < 0).any() and (reference > 0).any()
    np.testing.assert_allclose(clearance.distances_along(Q), reference, atol=BATCHED_TOL)
    for _ in range(10):
        q0, v = rng.uniform(-1.5, 1.5, 7), rng.uniform(-2, 2, 7)
        path = q0 + np.outer(np.linspace(0.0, 0.1, 12), v)
        d = clearance.distances_along(path)
        assert clearance.min_along(path) == (pytest.approx(d.min(), abs=1e-12), np.argmin(d))


def test_non_finite_configuration_is_nan(sphere_world):
    clearance = sphere_world[0]
    bad = UPRIGHT.copy()
    bad[3] = np.nan
    assert math.isnan(clearance.distance(bad))
    d, i = clearance.min_along(np.array([UPRIGHT, bad, INTO_SPHERE]))
    assert math.isnan(d) and i == 1


def test_no_obstacles_is_infinite():
    clearance = make_world([])[0]
    assert len(clearance.pairs) == 0
    assert clearance.distance(UPRIGHT) == math.inf


def test_pairs_for_maps_onto_an_identical_scene(both):
    clearance = both[0]
    _, diagram, plant, scene_graph = make_world([SPHERE, PLANE])
    pairs = clearance.pairs_for(scene_graph.model_inspector())
    assert len(pairs) == len(clearance.pairs)
    assert {p.robot for p in pairs}.isdisjoint({p.robot for p in clearance.pairs})
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), INTO_SPHERE)
    query_object = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    assert Clearance.min_distance(query_object, pairs) == pytest.approx(
        clearance.distance(INTO_SPHERE), abs=1e-12
    )


def test_pairs_for_rejects_a_different_scene(both):
    scene_graph = make_world([SPHERE])[3]
    with pytest.raises(DrakeBrakeError, match="'plane' on frame 'world' is not in the other"):
        both[0].pairs_for(scene_graph.model_inspector())


def test_bad_arguments(sphere_world):
    clearance = sphere_world[0]
    with pytest.raises(DrakeBrakeError, match=r"q must have shape \(7,\)"):
        clearance.distance(np.zeros(6))
    with pytest.raises(DrakeBrakeError, match=r"Q must have shape \(N, 7\)"):
        clearance.distances_along(np.zeros(7))
    with pytest.raises(DrakeBrakeError, match="at least one row"):
        clearance.min_along(np.zeros((0, 7)))
    with pytest.raises(DrakeBrakeError, match=r"bodies \['lwr_link_9'\] are not in the robot"):
        make_world([SPHERE], bodies=["lwr_link_9"])
    with pytest.raises(DrakeBrakeError, match="bodies must name at least one robot body"):
        make_world([SPHERE], bodies=[])


def test_falls_back_to_per_pair_when_the_batched_check_fails(monkeypatch):
    """A stand-in box too small to match the half-space fails the construction check: the
    Clearance then measures pair by pair, with the same results as the reference."""
    monkeypatch.setattr("drake_brake.clearance.HALFSPACE_BOX_SIZE", 0.001)
    world = make_world([SPHERE, PLANE])
    assert not world[0].batched
    Q = np.random.default_rng(4).uniform(-1.5, 1.5, (5, 7))
    reference = [per_pair_distance(world, q) for q in Q]
    np.testing.assert_allclose(world[0].distances_along(Q), reference, atol=1e-12)
    d = world[0].distances_along(Q)
    assert world[0].min_along(Q) == (d.min(), np.argmin(d))


def test_unsupported_pair_is_rejected_at_construction(tmp_path):
    """Convex–HalfSpace: neither Drake (1.51, double) nor the closed form measures it."""
    mesh = tmp_path / "tetrahedron.obj"
    mesh.write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )

    def tool(plant, instance):
        link7 = plant.GetBodyByName("lwr_link_7", instance)
        X = RigidTransform([0.0, 0.0, 0.1])
        plant.RegisterCollisionGeometry(link7, X, Convex(str(mesh)), "tool", ProximityProperties())

    with pytest.raises(
        DrakeBrakeError, match=r"no signed distance between robot geometry '.*tool' \(Convex\) "
    ):
        make_world([PLANE], extra=tool)
