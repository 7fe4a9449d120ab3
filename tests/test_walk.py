"""distance/walk.py: the compiled kernels equal their Python twins (the same functions run by
the interpreter), and the sparse walk equals the every-row bound (distance/reference.py's
reference_bound) wherever that is ≤ `above`, a lower bound > `above` elsewhere, with priors
(anchors), rows known before it, a clock and a stop time."""

import math

import numpy as np
import pytest

from drake_brake.clock import ManualClock
from drake_brake.distance import DistanceBound, RowTiming, reference_bound
from drake_brake.distance import anchors as ring
from drake_brake.distance.travel import path_travel, segment_travel
from drake_brake.distance.walk import (
    _backward_bounds,
    _sparse_scan,
    backward_bounds,
    sparse_scan,
    walk,
)
from drake_brake.scene import Plane, Sphere

SPHERE = Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)
UPRIGHT = np.zeros(7)
TILT = math.atan2(0.4, 0.7 - 0.3105)  # joint 2 tilts the arm's line through the sphere centre
INTO_SPHERE = np.array([0, TILT, 0, 0, 0, 0, 0])
FIXED = RowTiming()


def _motion(rng, rows):
    t = np.cumsum(rng.uniform(0.0, 0.02, rows))
    Q = rng.uniform(-1.5, 1.5, 7) + np.cumsum(rng.normal(0.0, 0.05, (rows, 7)), axis=0)
    V = rng.normal(0.0, 1.0, (rows, 7))  # signs change between rows: the triangles' branch
    return Q, V, t


def _braking(rng, rows):
    """(Q, V, t): a braking-like motion, to rest at its last row."""
    q0, v0 = rng.uniform(-1.5, 1.5, 7), rng.uniform(-2, 2, 7)
    t = np.linspace(0.0, rng.uniform(0.02, 0.3), rows)[:, None]
    a = -v0 / t[-1]
    return q0 + v0 * t + 0.5 * a * t * t, v0 + a * t, t[:, 0]


def _random_scan(rng):
    """(L, P, D) of a random walk's state: travel with breaks (−inf), priors (−inf: none; NaN:
    a row not finite) and rows measured (NaN: not yet)."""
    rows = int(rng.integers(1, 15))
    L = rng.uniform(0.0, 0.05, rows - 1)
    L[rng.random(rows - 1) < 0.2] = -math.inf
    D = np.where(rng.random(rows) < 0.3, rng.uniform(0.0, 0.5, rows), math.nan)
    P = np.where(rng.random(rows) < 0.5, rng.uniform(0.0, 0.3, rows), -math.inf)
    P[rng.random(rows) < 0.05] = math.nan
    return L, P, D


def test_the_compiled_kernels_are_their_python_twins():
    rng = np.random.default_rng(12)
    asked = done = 0
    for _ in range(300):
        L, P, D = _random_scan(rng)
        above = float(rng.uniform(0.0, 0.4))
        got = sparse_scan(L, P, D, above)
        assert got == _sparse_scan(L, P, D, above)
        asked += got[2] >= 0
        done += got[2] < 0
        np.testing.assert_array_equal(backward_bounds(L, P, D), _backward_bounds(L, P, D))
    assert asked > 50 and done > 20  # both outcomes of a pass met


def test_backward_bounds_are_each_rows_best_from_the_measured_rows_after_it():
    """backward_bounds against max over the measured rows j ≥ i of its path of d_j − the
    travel from i to j, breaks (−inf) ending a path, P's NaN kept."""
    rng = np.random.default_rng(6)
    for _ in range(50):
        L, P, D = _random_scan(rng)
        rows = len(D)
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


@pytest.fixture(scope="module")
def clearance(obstacle_clearance):
    return obstacle_clearance([SPHERE])[1]


@pytest.fixture(scope="module")
def plane_clearance(obstacle_clearance):
    return obstacle_clearance([Plane(point=[0.0, -0.0013, 0.0], normal=[0.0, 1.0, 0.0])])[1]


def _walk(clearance, Q, V, t, above, breaks=(), P=None, known=None, **kwargs):
    """walk over the travel of (Q, V, t), each row measured by the Clearance (fixed obstacles)."""
    L = segment_travel(Q, V, t, clearance.lever_arms, breaks)
    P = np.full(len(Q), -math.inf) if P is None else P
    return walk(L, P, above, known or {}, lambda row: clearance.distance(Q[row]), **kwargs)


def test_without_compiled_kernels_the_walk_is_the_same(clearance):
    """walk(compiled=False), its Python twins run as they are, gives the compiled walk's result
    from the same rows measured in the same order, with priors and rows known too."""
    rng = np.random.default_rng(3)
    lengths = []
    for k in range(80):
        Q, V, t = _motion(rng, int(rng.integers(1, 25)))
        above = float(rng.uniform(0.0, 0.4))
        P = np.where(rng.random(len(Q)) < 0.3 * (k % 2), rng.uniform(0.0, 0.5, len(Q)), -math.inf)
        known = {len(Q) - 1: clearance.distance(Q[-1])} if k % 3 == 0 else {}
        got, reference = (
            _walk(clearance, Q, V, t, above, P=P, known=known, compiled=compiled)
            for compiled in (True, False)
        )
        assert got == reference
        if k % 2 == 0 and known == {}:  # no rows known before: at least the first is measured
            lengths.append(len(got.measured))
    assert min(lengths) == 1 and max(lengths) >= 3  # some walks measure the first row only


def test_the_walk_is_exact_wherever_it_is_at_most_above(clearance):
    """The walk equals the every-row bound where that is ≤ above (the trigger fires on it), and
    is a lower bound > above elsewhere, measuring fewer rows than all; the trigger's bound
    (DistanceBound, no anchors) is the walk's."""
    rng = np.random.default_rng(5)
    exact = fewer = 0
    bound = DistanceBound(clearance=clearance, timing=FIXED)
    for _ in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 25)))
        full = reference_bound(clearance, FIXED, Q, V, t, now=0.0)
        above = full + float(rng.uniform(-0.05, 0.05))
        got = _walk(clearance, Q, V, t, above)
        if full <= above:
            exact += 1
            assert got.value == pytest.approx(full, abs=1e-12)
        else:
            assert above < got.value <= full + 1e-12
        assert bound(Q, V, t, now=0.0, above=above).value == got.value
        fewer += len(got.measured) < len(Q)
    assert exact >= 20 and fewer >= 20


def test_every_row_measured_the_bound_is_the_references(clearance, plane_clearance):
    """above = inf: every row that can change the bound measured, breaks included: the trigger's
    bound with `exact` is reference_bound."""
    rng = np.random.default_rng(9)
    for c in (clearance, plane_clearance):
        bound = DistanceBound(clearance=c, timing=FIXED)
        for k in range(30):
            Q, V, t = _braking(rng, int(rng.integers(2, 15)))
            breaks = () if k % 3 else tuple(sorted({int(b) for b in rng.integers(1, len(t), 2)}))
            got = bound(Q, V, t, breaks, now=0.0, above=math.inf).value
            assert got == pytest.approx(
                reference_bound(c, FIXED, Q, V, t, breaks, now=0.0), abs=1e-12
            )


def test_above_skips_only_what_stays_above(clearance, plane_clearance):
    """With `above` (the trigger's ε + margin) rows whose motion bound from the last measured
    row stays above it are not measured: the result is never above every row's, equals it
    whenever that is ≤ `above`, and is > `above` otherwise; and on paths far from the obstacles
    it measures fewer rows."""
    rng = np.random.default_rng(10)
    skipped = exact = 0
    for c in (clearance, plane_clearance):
        for k in range(60):
            Q, V, t = _braking(rng, int(rng.integers(2, 25)))
            breaks = () if k % 3 else tuple(sorted({int(b) for b in rng.integers(1, len(t), 2)}))
            full = reference_bound(c, FIXED, Q, V, t, breaks, now=0.0)
            above = float(rng.uniform(0.0, 0.3))
            got = _walk(c, Q, V, t, above, breaks)
            assert got.value <= full + 1e-12
            if full <= above:
                assert got.value == pytest.approx(full, abs=1e-12)
                exact += 1
            else:
                assert got.value > above
            skipped += len(got.measured) < len(Q)
    assert exact >= 10 and skipped >= 20
    # Braking from upright towards the sphere, against the motion sampled densely.
    s = np.linspace(0.0, 0.2, 201)[:, None]
    v0 = 0.5 * INTO_SPHERE / 0.1  # to rest half way into the sphere in 0.2 s
    Q, V = UPRIGHT + v0 * s - 0.5 * (v0 / 0.2) * s * s, v0 - (v0 / 0.2) * s
    along = clearance.distances_along(Q)
    assert along[0] > 0.2 and 0.0 < along.min() < 0.1  # it does approach
    rows = np.arange(0, 201, 20)
    full = reference_bound(clearance, FIXED, Q[rows], V[rows], s[rows, 0], now=0.0)
    for above in (0.0, 0.02, 0.05, 0.1, 0.2, 0.3):
        got = _walk(clearance, Q[rows], V[rows], s[rows, 0], above).value
        assert got <= along.min()
        assert got == pytest.approx(full, abs=1e-12) if full <= above else got > above


def test_with_anchors_the_walk_keeps_its_guarantee(clearance):
    """With anchors near the path (some ticks' worth) as priors, the walk is still exact
    wherever the every-row bound is ≤ above and a lower bound > above elsewhere; the rows
    measured become anchors."""
    rng = np.random.default_rng(4)
    exact = spared = 0
    r = clearance.lever_arms
    bound = DistanceBound(clearance=clearance, timing=FIXED)
    for k in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 20)))
        full = reference_bound(clearance, FIXED, Q, V, t, now=0.0)
        above = full + float(rng.uniform(-0.05, 0.1))
        held = ring.empty(7, slots=32)  # none dropped
        for _ in range(k % 5):
            q = Q[int(rng.integers(len(Q)))] + rng.normal(0.0, 0.01, 7)
            held = ring.with_measured(held, 7, [(0, clearance.distance(q))], q[None], [0.0])
        P = ring.bounds(Q, np.zeros(len(Q)), ring.rows_of(held, 7), r, 0.0)
        got = _walk(clearance, Q, V, t, above, P=P)
        free = _walk(clearance, Q, V, t, above)
        if got.value <= above:
            exact += 1
            assert free.value <= above  # the walk never ends lower than it would measuring
        else:
            assert above < got.value <= full + 1e-12
        spared += len(got.measured) < len(Q) and (k % 5) > 0
        rows = [row for row, _ in got.measured]
        kept = ring.with_measured(held, 7, got.measured, Q, np.zeros(len(Q)))
        b = ring.bounds_numpy(Q[rows], np.zeros(len(rows)), ring.rows_of(kept, 7), r, 0.0)
        np.testing.assert_allclose(b, [d for _, d in got.measured], rtol=0, atol=1e-12)
        d_hat = bound(Q, V, t, now=0.0, above=above, anchors=held).value
        assert (
            d_hat == pytest.approx(full, abs=1e-12)
            if full <= above
            else above < d_hat <= full + 1e-12
        )
    assert exact >= 10 and spared >= 10


def test_a_row_known_before_the_walk_spares_the_rows_it_bounds(clearance):
    """A row measured before the walk (the trigger's path rest) bounds the rows before it
    too: the walk stays exact wherever it is ≤ above, a lower bound > above elsewhere, and
    some walks measure fewer rows than they would without it."""
    rng = np.random.default_rng(8)
    exact = spared = 0
    for _ in range(80):
        Q, V, t = _motion(rng, int(rng.integers(2, 25)))
        full = reference_bound(clearance, FIXED, Q, V, t, now=0.0)
        above = full + float(rng.uniform(-0.3, 0.05))  # far below it: rows to spare
        rest = {len(Q) - 1: clearance.distance(Q[-1])}
        got = _walk(clearance, Q, V, t, above, known=rest)
        if full <= above:
            exact += 1
            assert got.value == pytest.approx(full, abs=1e-12)
        else:
            assert above < got.value <= full + 1e-12
        assert len(Q) - 1 not in dict(got.measured)  # known: not measured again
        alone = _walk(clearance, Q, V, t, above)
        spared += len(got.measured) + 1 < len(dict(alone.measured) | rest)
    assert exact >= 8 and spared >= 10


def test_a_walk_past_its_stop_at_is_unfinished_and_keeps_what_it_measured(clearance):
    """stop_at (a wall time of the clock's; the hold's refinement, out of time at the period's
    end): no row is measured past it, the walk is unfinished, and the rows measured before stay
    anchors; without it the walk ends, and decided_at is the clock's reading when a row first
    came within `above`."""
    rng = np.random.default_rng(11)
    Q, V, t = _motion(rng, 12)
    full = reference_bound(clearance, FIXED, Q, V, t, now=0.0)
    L = path_travel(Q, V, t, clearance.lever_arms)
    calls = []

    def measure(row):
        calls.append(row)
        return clearance.distance(Q[row])

    P = np.full(len(Q), -math.inf)
    late = walk(L, P, full + 1.0, {}, measure, clock=ManualClock(1.0), stop_at=0.0)
    assert not late.finished and math.isnan(late.value) and late.measured == ()
    assert calls == []
    bound = DistanceBound(clearance=clearance, timing=FIXED)
    result = bound(
        Q, V, t, now=0.0, above=full + 1.0, anchors=bound.empty_anchors(),
        clock=ManualClock(1.0), stop_at=0.0,
    )  # fmt: skip
    assert not result.finished
    assert [row for row, _ in result.measured] == [len(Q) - 1]  # the rest, measured first
    kept = ring.rows_of(result.anchors, 7)
    assert ring.bounds_numpy(Q[-1:], np.zeros(1), kept, clearance.lever_arms, 0.0)[0] == (
        pytest.approx(result.measured[0][1], abs=1e-12)
    )
    clock = ManualClock(5.0, step=1.0)
    done = walk(L, P, full + 1.0, {}, measure, clock=clock)
    assert done.finished and done.value == pytest.approx(full)
    assert done.decided_at == (5.0, 5.0)  # its first row was within `above` already
    assert walk(L, P, full + 1.0, {}, measure).decided_at is None  # no clock, no reading


WARM = """
import numpy as np
from drake_brake.distance import anchors, travel, walk

walk.warm_up(7)
kernels = (anchors.bounds, travel.motion_travel, travel.path_travel, walk.sparse_scan,
           walk.backward_bounds)
before = [len(k.signatures) for k in kernels]
r = np.ones(7)
for writeable in (True, False):  # a prediction's rows are read-only, a test's are not
    for held in (True, False):  # the Context's ring is read-only, a ring just measured is not
        Q, V, t, ring = np.zeros((3, 7)), np.zeros((3, 7)), np.arange(3.0), np.zeros((8, 9))
        for x in (Q, V, t):
            x.flags.writeable = writeable
        ring.flags.writeable = not held
        L, _, _ = travel.motion_travel(Q, V, t, r, travel.NO_BREAKS, 0.0)
        travel.motion_travel(Q, V, t, r, np.array([1]))
        P = anchors.bounds(Q, np.zeros(3), ring, r, 0.0)
        walk.sparse_scan(L, P, np.full(3, np.nan), 0.1)
        walk.backward_bounds(L, P, np.zeros(3))
print([len(k.signatures) for k in kernels] == before)
"""


def test_the_warm_up_compiles_every_signature_the_trigger_passes():
    """In a fresh process (this one's kernels have seen other arguments): after warm_up, the
    arguments a tick passes add no signature, so no tick compiles (or loads) a kernel."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", WARM], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "True", done.stdout + done.stderr
