"""scene/scan.py: the compiled row scan equals its references (clearance.joint_path_lengths,
Anchors.bound, clearance.sparse_bound), rows measured included."""

import math

import numpy as np
import pytest

from drake_brake.scene import Sphere
from drake_brake.scene.anchors import Anchors
from drake_brake.scene.clearance import joint_path_lengths, sparse_bound
from drake_brake.scene.scan import anchor_bounds, path_travel


def _motion(rng, rows):
    t = np.cumsum(rng.uniform(0.0, 0.02, rows))
    Q = rng.uniform(-1.5, 1.5, 7) + np.cumsum(rng.normal(0.0, 0.05, (rows, 7)), axis=0)
    V = rng.normal(0.0, 1.0, (rows, 7))  # signs change between rows: the triangles' branch
    return Q, V, t


def test_path_travel_is_the_joint_path_lengths_times_the_lever_arms():
    rng = np.random.default_rng(1)
    r = rng.uniform(0.0, 1.0, 7)
    reversals = 0
    for rows in (1, 2, 5, 30):
        Q, V, t = _motion(rng, rows)
        expected = joint_path_lengths(Q, V, t) @ r if rows > 1 else np.zeros(0)
        np.testing.assert_allclose(path_travel(Q, V, t, r), expected, rtol=1e-14, atol=1e-15)
        reversals += int(np.sum(V[:-1] * V[1:] < 0))
    assert reversals > 10
    Q.flags.writeable = False  # the trigger's predictions are read-only
    assert path_travel(Q, V, t, r).shape == (29,)


def test_anchor_bounds_are_the_anchors_bound_of_each_row():
    rng = np.random.default_rng(2)
    r = rng.uniform(0.0, 1.0, 7)
    anchors = Anchors(r, Anchors.empty(7, slots=4))
    Q, _, _ = _motion(rng, 6)
    assert np.all(anchor_bounds(Q, anchors.rows, r) == -math.inf)  # nothing bounds
    for _ in range(3):
        anchors.add(Q[0] + rng.normal(0.0, 0.1, 7), float(rng.uniform(0.0, 0.5)))
    Q[3, 2] = math.nan
    got = anchor_bounds(Q, anchors.rows, r)
    expected = [anchors.bound(q) for q in Q]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
    assert math.isnan(got[3])


@pytest.fixture(scope="module")
def clearance(obstacle_clearance):
    return obstacle_clearance([Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)])[1]


def test_the_compiled_walk_is_sparse_bound(clearance):
    """Clearance.min_over_motion with `above` (the compiled walk) gives sparse_bound's result,
    from the same measured rows, with and without anchors."""
    rng = np.random.default_rng(3)
    lengths = []
    for k in range(80):
        Q, V, t = _motion(rng, int(rng.integers(1, 25)))
        above = float(rng.uniform(0.0, 0.4))
        anchors = Anchors(clearance.lever_arms, Anchors.empty(7, slots=32))  # none dropped
        for _ in range(k % 4):  # 0–3 anchors near the path
            q = Q[int(rng.integers(len(Q)))] + rng.normal(0.0, 0.02, 7)
            anchors.add(q, clearance.distance(q))
        before = Anchors(clearance.lever_arms, anchors.vector().copy())
        L = (joint_path_lengths(Q, V, t) @ clearance.lever_arms).tolist()
        measured, reference_rows = {}, {}
        expected = sparse_bound(
            len(Q),
            L,
            above,
            reference_rows,
            lambda row, Q=Q: clearance.distance(Q[row]),
            lambda row, Q=Q, before=before: before.bound(Q[row]),
        )
        got = clearance._sparse_bound(
            Q, path_travel(Q, V, t, clearance.lever_arms), above, measured, anchors
        )
        assert got[1] == expected[1]
        assert got[0] == pytest.approx(expected[0], abs=1e-12)
        assert measured.keys() == reference_rows.keys()
        lengths.append(len(measured))
        for row, d in measured.items():  # the measured rows became anchors
            assert anchors.bound(Q[row]) == pytest.approx(d, abs=1e-12)
    assert 0 in lengths and max(lengths) >= 3  # some walks measure nothing, some several
