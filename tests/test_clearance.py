"""distance/clearance.py: one configuration's signed distance robot–obstacles, against hand
calculations; the fast path (pairs culled by their lower bounds, compiled or not) against every
pair measured; witnesses, NaN and bad input. Each pair's engine against oracles:
tests/test_pairs.py."""

import math

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Box, Plane, Sphere

SPHERE = Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)  # thesis Table 6.1
PLANE_Y = -0.0013  # thesis Table 6.2; the obstacle is the side y < PLANE_Y
PLANE = Plane(point=[0.0, PLANE_Y, 0.0], normal=[0.0, 1.0, 0.0])
BOX = Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4], rpy=[0.3, -0.2, 0.5])
UPRIGHT = np.zeros(7)
# Joint 1 +90° about z, joint 2 −90° about −y: the arm lies horizontal along +y from joint 2.
HORIZONTAL_Y = np.array([np.pi / 2, -np.pi / 2, 0, 0, 0, 0, 0])
JOINT2_Z = 0.3105  # m, height of joint 2
TILT = math.atan2(0.4, 0.7 - JOINT2_Z)  # joint 2 tilts the arm's line through the sphere centre
INTO_SPHERE = np.array([0, TILT, 0, 0, 0, 0, 0])
# A plane is a HalfSpace: coal measures the cylinders against it, Drake (analytic) the spheres.
PLANE_TOL = 1e-9


@pytest.fixture(scope="module")
def make_world(obstacle_clearance):
    """obstacles -> the Clearance of the LWR among them (obstacle_clearance's keywords)."""
    return lambda obstacles, **kwargs: obstacle_clearance(obstacles, **kwargs)[1]


@pytest.fixture(scope="module")
def sphere_world(make_world):
    return make_world([SPHERE])


@pytest.fixture(scope="module")
def plane_world(make_world):
    return make_world([PLANE])


def test_upright_sphere_distance_by_hand(sphere_world):
    # Closest: the elbow sphere of link 3 (r 0.066) at (0, 0, 0.7105).
    expected = np.linalg.norm(np.subtract(SPHERE.center, [0.0, 0.0, 0.7105])) - 0.066 - 0.1
    assert sphere_world.distance(UPRIGHT) == pytest.approx(expected, abs=1e-9)


def test_upright_flange_link_to_sphere_by_hand(make_world):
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


def test_plane_flange_cylinder_by_hand(make_world):
    clearance = make_world([PLANE], bodies=["lwr_link_7"])
    # Upright: the cylinder's axis lies in the plane's direction, its side reaches r past y = 0.
    assert clearance.distance(UPRIGHT) == pytest.approx(-(0.04 + PLANE_Y), abs=PLANE_TOL)
    # Horizontal along +y: the axis is the normal; the near cap is 0.868 - 0.03 m from joint 2.
    expected = (1.1785 - JOINT2_Z - 0.03) - PLANE_Y
    assert clearance.distance(HORIZONTAL_Y) == pytest.approx(expected, abs=PLANE_TOL)


@pytest.mark.parametrize("compiled", [True, False])
def test_the_culled_distance_is_every_pairs_minimum(make_world, compiled):
    """distance (pairs in the order of their lower bounds, culled; the robot posed by the
    compiled chain, or by SceneGraph without it) is the minimum of pair_distances (every pair
    at SceneGraph's poses), grown by per-pair offsets too; and only what is below `bound`
    counts (a result ≥ `bound` says only that nothing is below it)."""
    clearance = make_world([SPHERE, BOX, Plane(point=[0, -0.6, 0], normal=[0, 1, 0])],
                           compiled=compiled)  # fmt: skip
    assert (clearance._robot_poses is not None) == compiled
    rng = np.random.default_rng(12)
    culled = 0
    for q in rng.uniform(-2.0, 2.0, (40, 7)):
        pairs = clearance.pair_distances(q)
        offset = rng.uniform(0.0, 0.2, len(clearance.pairs))
        for grown in (None, offset):
            every = np.array([pairs[p] for p in clearance.pairs]) - (
                0.0 if grown is None else grown
            )
            best = every.min()
            assert clearance.distance(q, offset=grown) == pytest.approx(best, abs=1e-12)
            below = clearance.distance(q, offset=grown, bound=best + 0.05)
            assert below == pytest.approx(best, abs=1e-12)
            assert clearance.distance(q, offset=grown, bound=best - 0.01) >= best - 0.01
        culled += int(np.sum(clearance._poses.lower > every.min()))
    assert culled > 40  # pairs the bounds kept from being measured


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
def test_closest_points_are_the_witnesses_of_the_distance(make_world, obstacle):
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


def test_no_obstacles_is_infinite(make_world):
    clearance = make_world([])
    assert len(clearance.pairs) == 0
    assert clearance.distance(UPRIGHT) == math.inf


def test_bad_arguments(sphere_world, make_world):
    with pytest.raises(DrakeBrakeError, match=r"Clearance: q must have shape \(7,\)"):
        sphere_world.pair_distances(np.zeros(6))
    with pytest.raises(DrakeBrakeError, match=r"Clearance: Q must have shape \(N, 7\)"):
        sphere_world.distances_along(np.zeros(7))
    with pytest.raises(DrakeBrakeError, match="Clearance: Q must have at least one row"):
        sphere_world.min_along(np.zeros((0, 7)))
    with pytest.raises(
        DrakeBrakeError, match=r"robot.monitored_bodies: \['lwr_link_9'\] are not bodies"
    ):
        make_world([SPHERE], bodies=["lwr_link_9"])
    with pytest.raises(DrakeBrakeError, match="bodies must name at least one robot body"):
        make_world([SPHERE], bodies=[])


def test_a_wrong_shape_is_refused_on_either_path(make_world):
    """q of the wrong shape: the compiled chain's RobotPoses refuses it, SceneGraph's path the
    Clearance itself."""
    with pytest.raises(DrakeBrakeError, match=r"RobotPoses: q must have shape \(7,\)"):
        make_world([SPHERE]).distance(np.zeros(6))
    with pytest.raises(DrakeBrakeError, match=r"Clearance: q must have shape \(7,\)"):
        make_world([SPHERE], compiled=False).distance(np.zeros(6))


def test_a_nan_pair_distance_is_the_configurations_whatever_the_others(
    obstacle_clearance, monkeypatch
):
    """One pair's NaN (a broken query) is the configuration's distance, for fixed and grown
    obstacles alike, even where the other pairs measure finite: the trigger brakes on it."""
    _, c = obstacle_clearance([Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4]), SPHERE])
    q = np.zeros(c.n)
    grown = np.zeros(len(c.pairs))
    assert math.isfinite(c.distance(q)) and math.isfinite(c.distance(q, offset=grown))
    measure = c._engine.distance
    calls = []

    def nan_first(shapes, X_R, X_O):
        calls.append(shapes)
        return math.nan if len(calls) == 1 else measure(shapes, X_R, X_O)

    monkeypatch.setattr(c._engine, "distance", nan_first)
    assert math.isnan(c.distance(q)) and calls
    calls.clear()
    assert math.isnan(c.distance(q, offset=grown)) and calls
