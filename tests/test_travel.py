"""distance/travel.py: how far the monitored geometry can travel between two predicted rows. The
joint path lengths against dense sums; the compiled travel against its numpy reference, breaks
and checks included; the bound it gives (reference_bound) below the distance all along a motion
sampled densely; rows joined into motions and separated by breaks."""

import math

import numpy as np
import pytest

from drake_brake.distance import DistanceBound, RowTiming, reference_bound
from drake_brake.distance.travel import (
    NO_BREAKS,
    joint_path_lengths,
    motion_travel,
    motion_travel_numpy,
    path_travel,
    segment_travel,
)
from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Box, Plane, Sphere

SPHERE = Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)  # thesis Table 6.1
UPRIGHT = np.zeros(7)
TILT = math.atan2(0.4, 0.7 - 0.3105)  # joint 2 tilts the arm's line through the sphere centre
INTO_SPHERE = np.array([0, TILT, 0, 0, 0, 0, 0])


def _motion(rng, rows):
    t = np.cumsum(rng.uniform(0.0, 0.02, rows))
    Q = rng.uniform(-1.5, 1.5, 7) + np.cumsum(rng.normal(0.0, 0.05, (rows, 7)), axis=0)
    V = rng.normal(0.0, 1.0, (rows, 7))  # signs change between rows: the triangles' branch
    return Q, V, t


def test_joint_path_lengths_of_constant_acceleration():
    """∫|q̇| between two rows of a constant-acceleration motion, against dense sums of |Δq|,
    with and without a reversal between them; and the floor |Δq| for inconsistent rows."""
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


def test_path_travel_is_the_joint_path_lengths_times_the_lever_arms():
    """The compiled path_travel is segment_travel (the reference) to the bit, both summing the
    joints in index order, and the joint path lengths times the lever arms."""
    rng = np.random.default_rng(1)
    r = rng.uniform(0.0, 1.0, 7)
    reversals = 0
    for rows in (1, 2, 5, 30):
        Q, V, t = _motion(rng, rows)
        expected = joint_path_lengths(Q, V, t) @ r if rows > 1 else np.zeros(0)
        np.testing.assert_allclose(path_travel(Q, V, t, r), expected, rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(path_travel(Q, V, t, r), segment_travel(Q, V, t, r))
        reversals += int(np.sum(V[:-1] * V[1:] < 0))
    assert reversals > 10
    Q.flags.writeable = False  # the trigger's predictions are read-only
    assert path_travel(Q, V, t, r).shape == (29,)


def test_moving_obstacles_add_their_travel_and_a_break_ends_a_path():
    rng = np.random.default_rng(3)
    r = rng.uniform(0.0, 1.0, 7)
    Q, V, t = _motion(rng, 6)
    moved = segment_travel(Q, V, t, r, (), 1.6)
    np.testing.assert_allclose(moved, path_travel(Q, V, t, r) + 1.6 * np.diff(t), rtol=1e-15)
    broken = segment_travel(Q, V, t, r, (2, 5))
    assert broken[1] == broken[4] == -math.inf
    np.testing.assert_array_equal(broken[[0, 2, 3]], path_travel(Q, V, t, r)[[0, 2, 3]])


@pytest.mark.parametrize("travel", [motion_travel, motion_travel_numpy])
def test_motion_travel_is_path_travel_with_its_breaks_and_checks(travel):
    rng = np.random.default_rng(4)
    r = rng.uniform(0.0, 1.0, 7)
    Q, V, t = _motion(rng, 9)
    L, bad, backwards = travel(Q, V, t, r, NO_BREAKS)
    np.testing.assert_array_equal(L, path_travel(Q, V, t, r))
    assert (bad, backwards) == (-1, False)
    t2 = np.concatenate([t[:5], t[5:] - t[5]])  # a second path from row 5, restarting at 0
    L, bad, backwards = travel(Q, V, t2, r, np.array([5]))
    assert L[4] == -math.inf and np.all(np.isfinite(np.delete(L, 4)))
    assert (bad, backwards) == (-1, False)
    assert travel(Q, V, t2, r, NO_BREAKS)[2]  # without the break, t goes back
    for which, row in ((0, 3), (1, 6), (2, 2)):  # Q, V or t: the first row not finite
        motion = [Q.copy(), V.copy(), t.copy()]
        motion[which][row] = math.nan if which else math.inf
        assert travel(*motion, r, NO_BREAKS)[1] == row


def test_the_compiled_travel_is_its_numpy_reference_to_the_bit():
    """motion_travel against motion_travel_numpy over random motions, obstacles moving or not,
    breaks included (and those outside [1, rows) skipped by both)."""
    rng = np.random.default_rng(7)
    for _ in range(60):
        rows = int(rng.integers(1, 20))
        Q, V, t = _motion(rng, rows)
        r = rng.uniform(0.0, 1.0, 7)
        breaks = np.unique(rng.integers(0, rows + 2, int(rng.integers(0, 3)))).astype(np.int64)
        v_max = float(rng.choice([0.0, 1.6]))
        L, bad, backwards = motion_travel(Q, V, t, r, breaks, v_max)
        L_ref, bad_ref, backwards_ref = motion_travel_numpy(Q, V, t, r, breaks, v_max)
        np.testing.assert_array_equal(L, L_ref)
        assert (bad, backwards) == (bad_ref, backwards_ref)


MOTION_WORLDS = {
    "sphere": [SPHERE],
    "plane": [Plane(point=[0.0, -0.3, 0.0], normal=[0.2, 1.0, 0.1])],
    "box": [Box(center=[0.45, 0.3, 0.5], size=[0.2, 0.3, 0.4], rpy=[0.3, -0.2, 0.5])],
}


@pytest.mark.parametrize("world", list(MOTION_WORLDS))
def test_the_bound_holds_between_the_rows(obstacle_clearance, world):
    """Rows of a random constant-acceleration joint motion (2 rows 0.02–0.2 s apart, or 3,
    reversals included): the bound (reference_bound, its travel this module's) is below the
    distance all along the motion, sampled densely, and the rows alone often are not."""
    _, clearance = obstacle_clearance(MOTION_WORLDS[world])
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
        d = reference_bound(clearance, RowTiming(), q[rows], v[rows], s[rows, 0], now=0.0)
        assert d <= dense.min() + 1e-12
        hidden += clearance.min_along(q[rows])[0] > dense.min() + 1e-3
        cases += 1
        if cases == 60:
            break
    assert cases == 60
    assert hidden >= 10  # the rows alone miss a closer approach by a millimetre or more


@pytest.fixture(scope="module")
def sphere_bound(obstacle_clearance):
    _, clearance = obstacle_clearance([SPHERE])
    return DistanceBound(clearance=clearance, timing=RowTiming())


def test_rows_are_joined_by_their_motion_unless_a_break_separates_them(sphere_bound):
    """Through the trigger's bound (every row measured): the motion between rows lowers it below
    the rows' own minimum; breaks leave the rows only; one row is its distance; a row not finite
    is NaN at that row; bad breaks and time running backwards within a path are refused."""
    b, c = sphere_bound, sphere_bound.clearance
    Q = np.array([UPRIGHT, INTO_SPHERE, UPRIGHT])
    t = np.array([0.0, 0.01, 0.02])
    V = np.zeros_like(Q)

    def exact(Q, V, t, breaks=()):
        r = b(Q, V, t, breaks, now=0.0, above=math.inf)
        return r.value, r.row

    rows = c.min_along(Q)[0]
    assert exact(Q, V, t)[0] < rows
    assert exact(Q, V, t, breaks=(1, 2))[0] == rows  # no motion left: rows only
    assert exact(Q[:1], V[:1], t[:1])[0] == c.distance(UPRIGHT)
    bad = V.copy()
    bad[2, 0] = np.nan
    assert exact(Q, bad, t) == (pytest.approx(math.nan, nan_ok=True), 2)
    assert math.isnan(reference_bound(c, RowTiming(), Q, bad, t, now=0.0))
    with pytest.raises(DrakeBrakeError, match=r"prediction: breaks must be row indices in \[1, 2"):
        exact(Q, V, t, breaks=(3,))
    with pytest.raises(DrakeBrakeError, match="prediction: t must not decrease within a path"):
        exact(Q, V, t[[0, 2, 1]])
    exact(Q, V, t[[0, 1, 0]], breaks=(2,))  # a new path restarts at t = 0
    with pytest.raises(DrakeBrakeError, match=r"prediction: Q \(N ≥ 1, 7\) and V like it"):
        exact(Q, V[:2], t)
    with pytest.raises(DrakeBrakeError, match=r"prediction: t must have shape \(3,\)"):
        exact(Q, V, t[:2])
