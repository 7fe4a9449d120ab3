"""scene/scan.py: the compiled row scan equals its references (clearance.joint_path_lengths,
Anchors.bound, clearance.sparse_bound), rows measured included."""

import math

import numpy as np
import pytest

from drake_brake.scene import Sphere
from drake_brake.scene.anchors import Anchors
from drake_brake.scene.clearance import joint_path_lengths, sparse_bound
from drake_brake.scene.scan import (
    NO_BREAKS,
    Unfinished,
    WalkClock,
    anchor_bounds,
    backward_bounds,
    motion_travel,
    path_travel,
    walk,
)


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


def test_motion_travel_is_path_travel_with_its_breaks_and_checks():
    rng = np.random.default_rng(4)
    r = rng.uniform(0.0, 1.0, 7)
    Q, V, t = _motion(rng, 9)
    L, bad, backwards = motion_travel(Q, V, t, r, NO_BREAKS)
    np.testing.assert_array_equal(L, path_travel(Q, V, t, r))
    assert (bad, backwards) == (-1, False)
    t2 = np.concatenate([t[:5], t[5:] - t[5]])  # a second path from row 5, restarting at 0
    L, bad, backwards = motion_travel(Q, V, t2, r, np.array([5]))
    assert L[4] == -math.inf and np.all(np.isfinite(np.delete(L, 4)))
    assert (bad, backwards) == (-1, False)
    assert motion_travel(Q, V, t2, r, NO_BREAKS)[2]  # without the break, t goes back
    for which, row in ((0, 3), (1, 6), (2, 2)):  # Q, V or t: the first row not finite
        motion = [Q.copy(), V.copy(), t.copy()]
        motion[which][row] = math.nan if which else math.inf
        assert motion_travel(*motion, r, NO_BREAKS)[1] == row


def test_anchor_bounds_are_the_anchors_bound_of_each_row():
    rng = np.random.default_rng(2)
    r = rng.uniform(0.0, 1.0, 7)
    anchors = Anchors(r, Anchors.empty(7, slots=4))
    Q, _, tau = _motion(rng, 6)
    assert np.all(anchor_bounds(Q, tau, anchors.rows, r, 0.0) == -math.inf)  # nothing bounds
    for _ in range(3):
        q = Q[0] + rng.normal(0.0, 0.1, 7)
        anchors.add(q, float(rng.uniform(0.0, 0.5)), float(rng.uniform(0.0, 0.1)))
    Q[3, 2] = math.nan
    for v_max in (0.0, 1.6):  # fixed obstacles; moving ones (the anchors' τ count)
        got = anchor_bounds(Q, tau, anchors.rows, r, v_max)
        expected = [anchors.bound(q, t, v_max) for q, t in zip(Q, tau, strict=True)]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
        assert math.isnan(got[3])
    fixed, moving = (anchor_bounds(Q, tau, anchors.rows, r, v)[[0, 1, 2, 4, 5]] for v in (0, 1.6))
    assert np.all(moving <= fixed) and np.any(moving < fixed - 1e-3)  # the motion since τ_a


@pytest.fixture(scope="module")
def clearance(obstacle_clearance):
    return obstacle_clearance([Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)])[1]


def test_without_anchors_the_compiled_walk_is_sparse_bound(clearance):
    """Clearance.min_over_motion's walk (compiled) gives sparse_bound's result from the same
    measured rows."""
    rng = np.random.default_rng(3)
    lengths = []
    for _ in range(80):
        Q, V, t = _motion(rng, int(rng.integers(1, 25)))
        above = float(rng.uniform(0.0, 0.4))
        L = path_travel(Q, V, t, clearance.lever_arms)  # the same L (held to its reference above)
        measured, reference_rows = {}, {}
        expected = sparse_bound(
            len(Q), L.tolist(), above, reference_rows, lambda row, Q=Q: clearance.distance(Q[row])
        )
        got = clearance._sparse_bound(Q, L, above, measured)
        assert got == expected
        assert measured.keys() == reference_rows.keys()
        lengths.append(len(measured))
    assert min(lengths) == 1 and max(lengths) >= 3  # some walks measure the first row only


def test_the_walk_is_exact_wherever_it_is_at_most_above(clearance):
    """min_over_motion(above=) — the walk alone, no every-row pass after it — equals the
    every-row bound where that is ≤ above (the trigger fires on it), and is a lower bound
    > above elsewhere, measuring fewer rows than all."""
    rng = np.random.default_rng(5)
    exact = fewer = 0
    for _ in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 25)))
        full = clearance.min_over_motion(Q, V, t)[0]
        above = full + float(rng.uniform(-0.05, 0.05))
        measured = {}
        L = path_travel(Q, V, t, clearance.lever_arms)
        got = clearance._sparse_bound(Q, L, above, measured)[0]
        reference = sparse_bound(
            len(Q), L.tolist(), above, {}, lambda r, Q=Q: clearance.distance(Q[r])
        )
        assert got == reference[0]
        if full <= above:
            exact += 1
            assert got == pytest.approx(full, abs=1e-12)
        else:
            assert above < got <= full + 1e-12
        assert clearance.min_over_motion(Q, V, t, above=above)[0] == got
        fewer += len(measured) < len(Q)
    assert exact >= 20 and fewer >= 20


def test_with_anchors_the_walk_keeps_its_guarantee(clearance):
    """With anchors near the path (some ticks' worth), min_over_motion's d̂ is still exact
    wherever the every-row bound is ≤ above and a lower bound > above elsewhere; the rows
    measured become anchors."""
    rng = np.random.default_rng(4)
    exact = spared = 0
    for k in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 20)))
        full = clearance.min_over_motion(Q, V, t)[0]
        above = full + float(rng.uniform(-0.05, 0.1))
        anchors = Anchors(clearance.lever_arms, Anchors.empty(7, slots=32))  # none dropped
        for _ in range(k % 5):
            q = Q[int(rng.integers(len(Q)))] + rng.normal(0.0, 0.01, 7)
            anchors.add(q, clearance.distance(q))
        held = anchors.vector().copy()
        measured = {}
        got = clearance._sparse_bound(
            Q, path_travel(Q, V, t, clearance.lever_arms), above, measured, anchors
        )
        free = clearance._sparse_bound(Q, path_travel(Q, V, t, clearance.lever_arms), above, {})
        if got[0] <= above:
            exact += 1  # the every-row bound itself (test above)
            assert free[0] <= above  # the walk never ends lower than it would measuring
        else:
            assert above < got[0] <= full + 1e-12
        spared += len(measured) < len(Q) and (k % 5) > 0
        for row, d in measured.items():  # the measured rows became anchors
            assert anchors.bound(Q[row]) == pytest.approx(d, abs=1e-12)
        d_hat = clearance.min_over_motion(
            Q, V, t, above=above, anchors=Anchors(clearance.lever_arms, held)
        )[0]
        assert (
            d_hat == pytest.approx(full, abs=1e-12)
            if full <= above
            else above < d_hat <= full + 1e-12
        )
    assert exact >= 10 and spared >= 10


def test_backward_bounds_are_each_rows_best_from_the_measured_rows_after_it():
    """backward_bounds against max over the measured rows j ≥ i of its path of d_j − the
    travel from i to j, breaks (−inf) ending a path, P's NaN kept."""
    rng = np.random.default_rng(6)
    for _ in range(50):
        rows = int(rng.integers(1, 15))
        L = rng.uniform(0.0, 0.05, rows - 1)
        L[rng.random(rows - 1) < 0.2] = -math.inf
        D = np.where(rng.random(rows) < 0.3, rng.uniform(0.0, 0.5, rows), math.nan)
        P = np.where(rng.random(rows) < 0.5, rng.uniform(0.0, 0.3, rows), -math.inf)
        P[rng.random(rows) < 0.05] = math.nan
        expected = P.copy()
        for i in range(rows):
            travel = 0.0
            for j in range(i, rows):
                if j > i:
                    if L[j - 1] == -math.inf:
                        break
                    travel += L[j - 1]
                if not math.isnan(D[j]) and not math.isnan(P[i]):
                    expected[i] = max(expected[i], D[j] - travel)
        got = backward_bounds(L, P, D)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)
        assert np.array_equal(np.isnan(got), np.isnan(P))


def test_a_row_known_before_the_walk_spares_the_rows_it_bounds(clearance):
    """A row measured before the walk (the trigger's path rest) bounds the rows before it
    too: the walk stays exact wherever it is ≤ above, a lower bound > above elsewhere, and
    some walks measure fewer rows than they would without it."""
    rng = np.random.default_rng(8)
    exact = spared = 0
    for _ in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 25)))
        full = clearance.min_over_motion(Q, V, t)[0]
        above = full + float(rng.uniform(-0.3, 0.05))  # far below it: rows to spare
        L = path_travel(Q, V, t, clearance.lever_arms)
        rest = {len(Q) - 1: clearance.distance(Q[-1])}
        known = dict(rest)
        got = clearance._sparse_bound(Q, L, above, known)[0]
        if full <= above:
            exact += 1
            assert got == pytest.approx(full, abs=1e-12)
        else:
            assert above < got <= full + 1e-12
        alone = {}
        clearance._sparse_bound(Q, L, above, alone)
        spared += len(known) < len(alone | rest)
    assert exact >= 8 and spared >= 10


def test_a_walk_past_its_stop_at_is_unfinished_and_keeps_what_it_measured(clearance):
    """WalkClock.stop_at (perf_counter s; the hold's refinement, out of time at the period's
    end): no row is measured past it, the walk raises Unfinished, and the rows measured before
    stay anchors; None never stops it, and `within` says when a row first came within."""
    rng = np.random.default_rng(11)
    Q, V, t = _motion(rng, 12)
    full = clearance.min_over_motion(Q, V, t)[0]
    L = path_travel(Q, V, t, clearance.lever_arms)
    calls = []

    def measure(row):
        calls.append(row)
        return clearance.distance(Q[row])

    with pytest.raises(Unfinished):
        walk(L, np.full(len(Q), -math.inf), full + 1.0, {}, measure, WalkClock(stop_at=0.0))
    assert calls == []
    anchors = Anchors(clearance.lever_arms, Anchors.empty(7))
    known = {len(Q) - 1: clearance.distance(Q[-1])}
    with pytest.raises(Unfinished):
        clearance.min_over_motion(
            Q, V, t, above=full + 1.0, anchors=anchors, known=known, clock=WalkClock(0.0)
        )
    assert anchors.bound(Q[-1]) == pytest.approx(known[len(Q) - 1], abs=1e-12)
    clock = WalkClock()
    assert walk(L, np.full(len(Q), -math.inf), full + 1.0, {}, measure, clock)[0] == pytest.approx(
        full
    )
    assert clock.within is not None  # its first row was within `above` already
