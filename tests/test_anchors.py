"""distance/anchors.py: measured configurations as lower bounds on the distance elsewhere (the
compiled bounds against their numpy reference), the ring that keeps them, and the trigger's use
of them (the same decisions with far fewer configurations measured)."""

import math

import numpy as np
import pytest

from drake_brake.distance import DistanceBound, RowTiming
from drake_brake.distance.anchors import SLOTS, bounds, bounds_numpy, empty, rows_of, with_measured
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction
from drake_brake.safety import BrakingTrigger
from drake_brake.scene import Box, Plane, Sphere
from drake_brake.systems.predictor import PredictionResult

OBSTACLES = {
    "sphere": [Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)],
    "plane": [Plane(point=[0.0, -0.6, 0.0], normal=[0.0, 1.0, 0.0])],  # a wall: y < −0.6 m
    "box": [Box(center=[0.45, 0.2, 0.5], size=[0.2, 0.3, 0.4])],
}


@pytest.fixture(scope="module", params=sorted(OBSTACLES))
def clearance(request, obstacle_clearance):
    return obstacle_clearance(OBSTACLES[request.param])[1]


def kept(n, measured, slots=SLOTS):
    """A ring holding `measured` [(q, d, τ)], oldest first."""
    vector = empty(n, slots)
    for q, d, tau in measured:
        vector = with_measured(vector, n, [(0, d)], np.atleast_2d(q), [tau])
    return vector


def bound(vector, r, q, tau=0.0, v_max=0.0):
    """The ring's bound at one configuration q (at τ), the reference's."""
    n = len(r)
    return float(bounds_numpy(np.atleast_2d(q), np.array([tau]), rows_of(vector, n), r, v_max)[0])


def test_an_anchor_bounds_the_distance_at_other_configurations(clearance):
    """d(q) ≥ d_a − Σ r_j |q_j − q_a,j|, measured at configurations up to 0.3 rad per joint away;
    at the anchor itself the bound is its distance; the best anchor decides."""
    rng = np.random.default_rng(3)
    n, r = clearance.n, clearance.lever_arms
    tight = 0
    for _ in range(40):
        q_a = rng.uniform(-1.5, 1.5, n)
        d_a = clearance.distance(q_a)
        anchors = kept(n, [(q_a, d_a, 0.0)])
        assert bound(anchors, r, q_a) == d_a
        for scale in (0.003, 0.03, 0.3):
            q = q_a + rng.uniform(-scale, scale, n)
            d, b = clearance.distance(q), bound(anchors, r, q)
            assert b <= d + 1e-12, (q_a, q)
            tight += scale == 0.003 and d - b < 0.01
    assert tight >= 20  # a small step loses little: the bound is worth having
    far = rng.uniform(-1.5, 1.5, n)
    anchors = with_measured(anchors, n, [(0, clearance.distance(far))], far[None], [0.0])
    assert bound(anchors, r, q_a) == d_a  # the newer, farther anchor does not weaken it


def test_the_ring_keeps_the_newest_exact_measurements():
    r = np.array([1.0, 0.5])
    anchors = empty(2, slots=2)
    assert bound(anchors, r, [0.0, 0.0]) == -math.inf  # nothing bounds an empty ring
    anchors = kept(2, [([0.0, 0.0], 0.3, 0.0)], slots=2)
    # inf: nothing within reach of the query, not a bound; NaN: never one. Nothing added:
    # the very same vector.
    Q = np.array([[1.0, 0.0], [1.0, 0.0]])
    assert with_measured(anchors, 2, [(0, math.inf), (1, math.nan)], Q, [0.0, 0.0]) is anchors
    assert bound(anchors, r, [0.1, 0.2]) == pytest.approx(0.3 - 0.1 - 0.1)
    before = anchors.copy()
    Q = np.array([[0.0, 1.0], [9.0, 9.0], [2.0, 0.0]])
    newer = with_measured(anchors, 2, [(0, 0.2), (1, math.nan), (2, 0.5)], Q, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(anchors, before)  # a new ring: the old one unchanged
    np.testing.assert_array_equal(rows_of(newer, 2), [[0.0, 1.0, 0.2, 0.0], [2.0, 0.0, 0.5, 0.0]])
    assert bound(newer, r, [0.0, 0.0]) == pytest.approx(max(0.2 - 0.5, 0.5 - 2.0))  # first gone
    assert math.isnan(bound(newer, r, [math.nan, 0.0]))  # never a bound, so the row is measured
    assert len(empty(7)) == SLOTS * 9  # [q, d, τ] a slot
    with pytest.raises(DrakeBrakeError, match="anchors: slots must be an integer >= 1, got 0"):
        empty(2, slots=0)


def test_the_compiled_bounds_are_the_numpy_references():
    """bounds (compiled, the trigger's hot path) against bounds_numpy for every row, fixed and
    moving obstacles (the anchors' τ counted), a row not finite NaN; the motion since τ_a only
    lowers the bound."""
    rng = np.random.default_rng(2)
    r = rng.uniform(0.0, 1.0, 7)
    Q = rng.uniform(-1.5, 1.5, 7) + np.cumsum(rng.normal(0.0, 0.05, (6, 7)), axis=0)
    tau = np.cumsum(rng.uniform(0.0, 0.02, 6))
    anchors = rows_of(empty(7, slots=4), 7)
    assert np.all(bounds(Q, tau, anchors, r, 0.0) == -math.inf)  # nothing bounds
    for _ in range(3):
        q = Q[0] + rng.normal(0.0, 0.1, 7)
        vector = with_measured(anchors.ravel(), 7, [(0, float(rng.uniform(0.0, 0.5)))], q[None],
                               [float(rng.uniform(0.0, 0.1))])  # fmt: skip
        anchors = rows_of(vector, 7)
    Q[3, 2] = math.nan
    for v_max in (0.0, 1.6):  # fixed obstacles; moving ones (the anchors' τ count)
        got = bounds(Q, tau, anchors, r, v_max)
        np.testing.assert_array_equal(got, bounds_numpy(Q, tau, anchors, r, v_max))
        assert math.isnan(got[3])
    fixed, moving = (bounds(Q, tau, anchors, r, v)[[0, 1, 2, 4, 5]] for v in (0, 1.6))
    assert np.all(moving <= fixed) and np.any(moving < fixed - 1e-3)  # the motion since τ_a


def _approach(clearance, steps=60):
    """Braking paths from a start that moves a little each tick, nowhere touching the obstacle:
    consecutive predictions much alike, as in a run."""
    rng = np.random.default_rng(5)
    for _ in range(100):
        q0, v0 = rng.uniform(-1.0, 1.0, clearance.n), rng.uniform(-1.5, 1.5, clearance.n)
        ends = [q0, q0 + 0.02 * steps * v0]
        if min(clearance.distance(q) for q in ends) > 0.1:
            break
    else:
        raise AssertionError("no start clear of the obstacle")
    t = np.linspace(0.0, 0.12, 9)[:, None]
    paths = []
    for k in range(steps):
        start = q0 + 0.02 * k * v0
        a = -v0 / t[-1]
        Q, V = start + v0 * t + 0.5 * a * t * t, v0 + a * t
        paths.append(Prediction(t=t[:, 0], q=Q, v=V, stop_time=0.12, ee=np.zeros((9, 3))))
    return paths


def _counted(clearance, run, monkeypatch):
    """run()'s result, and how many configurations it had the Clearance measure."""
    calls = []
    measure = clearance.distance
    monkeypatch.setattr(clearance, "distance", lambda *a, **k: calls.append(1) or measure(*a, **k))
    try:
        return run(), len(calls)
    finally:
        monkeypatch.undo()


def test_the_trigger_decides_as_without_anchors_with_fewer_queries(clearance, monkeypatch):
    """Tick by tick along changing predictions, the trigger's d̂ is the anchor-free bound's
    wherever that is ≤ ε (and > ε where it is above): the same decisions; fewer configurations
    are measured."""
    paths, period = _approach(clearance), 0.001
    b = DistanceBound(clearance=clearance, timing=RowTiming())
    exact = [b(p.q, p.v, p.t, now=0.0, above=math.inf).value for p in paths]
    threshold = float(np.median(exact))  # ticks on both sides of ε
    assert threshold > 0.0
    free, free_calls = _counted(
        clearance,
        lambda: [b(p.q, p.v, p.t, now=0.0, above=threshold).value for p in paths],
        monkeypatch,
    )
    dut = BrakingTrigger(bound=b, threshold=threshold, period=period)
    context = dut.CreateDefaultContext()

    def ticks():
        d_hat = []
        for k, p in enumerate(paths):
            context.SetTime(k * period)
            dut.GetInputPort("prediction").FixValue(
                context, PredictionResult(p, "", 1e-5, k * period)
            )
            context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
            d_hat.append(dut.GetOutputPort("predicted_distance").Eval(context)[0])
        return d_hat

    d_hat, calls = _counted(clearance, ticks, monkeypatch)
    near = [k for k, d in enumerate(free) if d <= threshold]
    assert 5 <= len(near) <= len(paths) - 5
    for k, d in enumerate(d_hat):
        assert d == pytest.approx(free[k], abs=1e-12) if k in near else d > threshold
    assert calls < free_calls, (calls, free_calls)
