"""Anchors: measured configurations as lower bounds on the distance elsewhere, and the trigger's
use of them (the same decisions with far fewer SceneGraph queries)."""

import math

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction
from drake_brake.scene import Box, Plane, Sphere
from drake_brake.scene.anchors import SLOTS, Anchors
from drake_brake.systems.predictor import PredictionResult
from drake_brake.systems.trigger import BrakingTrigger

OBSTACLES = {
    "sphere": [Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)],
    "plane": [Plane(point=[0.0, -0.6, 0.0], normal=[0.0, 1.0, 0.0])],  # a wall: y < −0.6 m
    "box": [Box(center=[0.45, 0.2, 0.5], size=[0.2, 0.3, 0.4])],
}


@pytest.fixture(scope="module", params=sorted(OBSTACLES))
def clearance(request, obstacle_clearance):
    return obstacle_clearance(OBSTACLES[request.param])[1]


def test_an_anchor_bounds_the_distance_at_other_configurations(clearance):
    """d(q) ≥ d_a − Σ r_j |q_j − q_a,j|, measured at configurations up to 0.3 rad per joint away;
    at the anchor itself the bound is its distance; the best anchor decides."""
    rng = np.random.default_rng(3)
    n = clearance.n
    tight = 0
    for _ in range(40):
        q_a = rng.uniform(-1.5, 1.5, n)
        d_a = clearance.distance(q_a)
        anchors = Anchors(clearance.lever_arms, Anchors.empty(n))
        anchors.add(q_a, d_a)
        assert anchors.bound(q_a) == d_a
        for scale in (0.003, 0.03, 0.3):
            q = q_a + rng.uniform(-scale, scale, n)
            d, b = clearance.distance(q), anchors.bound(q)
            assert b <= d + 1e-12, (q_a, q)
            tight += scale == 0.003 and d - b < 0.01
    assert tight >= 20  # a small step loses little: the bound is worth having
    far = rng.uniform(-1.5, 1.5, n)
    anchors.add(far, clearance.distance(far))
    assert anchors.bound(q_a) == d_a  # the newer, farther anchor does not weaken it


def test_the_ring_keeps_the_newest_exact_measurements():
    r = np.array([1.0, 0.5])
    anchors = Anchors(r, Anchors.empty(2, slots=2))
    assert anchors.bound([0.0, 0.0]) == -math.inf  # nothing bounds an empty ring
    anchors.add([0.0, 0.0], 0.3)
    anchors.add([1.0, 0.0], math.inf)  # nothing within reach of the query: not a bound
    anchors.add([1.0, 0.0], math.nan)
    assert anchors.bound([0.1, 0.2]) == pytest.approx(0.3 - 0.1 - 0.1)
    anchors.add([0.0, 1.0], 0.2)
    anchors.add([2.0, 0.0], 0.5)  # the first one goes
    again = Anchors(r, anchors.vector())
    np.testing.assert_array_equal(again.vector(), anchors.vector())
    assert again.bound([0.0, 0.0]) == pytest.approx(max(0.2 - 0.5, 0.5 - 2.0))
    assert math.isnan(again.bound([math.nan, 0.0]))  # never a bound, so the row is measured
    assert len(Anchors.empty(7)) == SLOTS * 9  # [q, d, τ] a slot
    with pytest.raises(DrakeBrakeError, match="anchors: slots must be an integer >= 1, got 0"):
        Anchors.empty(2, slots=0)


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


def _counted(clearance, run):
    """run()'s result, and how many configurations it had SceneGraph measure."""
    calls = []
    measure = clearance._min_at
    clearance._min_at = lambda q, bound=math.inf: calls.append(1) or measure(q, bound)
    try:
        return run(), len(calls)
    finally:
        del clearance._min_at


def test_the_trigger_decides_as_without_anchors_with_fewer_queries(clearance):
    """Tick by tick along changing predictions, the trigger's d̂ is the anchor-free bound's
    wherever that is ≤ ε (and > ε where it is above): the same decisions; SceneGraph is asked
    for fewer configurations."""
    paths, period = _approach(clearance), 0.001
    exact = [clearance.min_over_motion(p.q, p.v, p.t)[0] for p in paths]
    threshold = float(np.median(exact))  # ticks on both sides of ε
    assert threshold > 0.0
    free, free_calls = _counted(
        clearance,
        lambda: [clearance.min_over_motion(p.q, p.v, p.t, above=threshold)[0] for p in paths],
    )
    dut = BrakingTrigger(clearance=clearance, threshold=threshold, period=period)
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

    d_hat, calls = _counted(clearance, ticks)
    near = [k for k, d in enumerate(free) if d <= threshold]
    assert 5 <= len(near) <= len(paths) - 5
    for k, d in enumerate(d_hat):
        assert d == pytest.approx(free[k], abs=1e-12) if k in near else d > threshold
    assert calls < free_calls, (calls, free_calls)
