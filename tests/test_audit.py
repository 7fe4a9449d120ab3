"""safety/audit.py: the reference beside the fast path. On the trigger's own ticks the audit
finds nothing (the fast d̂ is the reference's where that is ≤ ε + margin, a lower bound above
it elsewhere); a fast path broken on purpose, either way, and a reference that raises are
reported, never raised into the tick."""

import dataclasses
import math

import numpy as np
import pytest

from drake_brake.distance import DistanceBound, RowTiming
from drake_brake.prediction.base import Prediction
from drake_brake.safety import BrakingTrigger
from drake_brake.safety.audit import TOLERANCE, ReferenceAudit
from drake_brake.scene import Sphere
from drake_brake.systems.predictor import PredictionResult

THRESHOLD = 0.05
TILT = math.atan2(0.4, 0.7 - 0.3105)  # joint 2 tilts the arm's line through the sphere centre


def tilted(angle):
    return np.array([0.0, angle, 0, 0, 0, 0, 0])


def prediction(angles, spacing=0.01):
    Q = np.array([tilted(a) for a in angles])
    t = spacing * np.arange(len(Q))
    return Prediction(t=t, q=Q, v=np.zeros_like(Q), stop_time=t[-1], ee=np.zeros((len(Q), 3)))


PATHS = [
    prediction([0.0, -0.1, -0.2]),  # tilting away: far from ε
    prediction([0.0, 0.3 * TILT, TILT]),  # into the sphere
    prediction(np.linspace(0.0, 0.6 * TILT, 12)),  # crossing ε on the way
    prediction([-0.2, TILT, 0.4 * TILT, 0.0, -0.2]),  # through it and back
]


@pytest.fixture(scope="module")
def distance(obstacle_clearance):
    _, clearance = obstacle_clearance([Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)])
    return DistanceBound(clearance=clearance, timing=RowTiming())


def ticks(dut, paths):
    """Runs one tick per path (anchors kept from tick to tick, as in a run)."""
    context = dut.CreateDefaultContext()
    for k, p in enumerate(paths):
        now = 0.001 * k
        context.SetTime(now)
        dut.GetInputPort("prediction").FixValue(context, PredictionResult(p, "", 1e-5, now))
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return context


def test_the_trigger_agrees_with_its_reference(distance):
    dut = BrakingTrigger(bound=distance, threshold=THRESHOLD, period=0.001, audit=True)
    ticks(dut, PATHS + PATHS[::-1])
    report = dut.audit.report
    assert report.ticks == 2 * len(PATHS)
    assert report.decisions_differ == report.values_differ == 0, report.first
    assert report.first is None and 0.0 <= report.max_difference_m <= TOLERANCE
    assert report.as_dict()["ticks"] == report.ticks
    assert BrakingTrigger(bound=distance, threshold=THRESHOLD, period=0.001).audit is None


class Off(DistanceBound):
    """A fast path broken on purpose: its bound shifted by `shift` m where `where` holds."""

    def __init__(self, *, shift, where, **kwargs):
        super().__init__(**kwargs)
        self.shift, self.where = shift, where

    def __call__(self, *args, above, **kwargs):
        result = super().__call__(*args, above=above, **kwargs)
        if self.where(result.value, above):
            result = dataclasses.replace(result, value=result.value + self.shift)
        return result


@pytest.mark.parametrize(
    "shift, where",
    [
        (-1e-6, lambda value, above: value <= above),  # not the reference's where it decides
        (+1.0, lambda value, above: value > above),  # above the reference: not a lower bound
    ],
    ids=["inexact-below", "optimistic-above"],
)
def test_a_broken_fast_path_is_reported(distance, shift, where):
    broken = Off(shift=shift, where=where, clearance=distance.clearance, timing=distance.timing)
    dut = BrakingTrigger(bound=broken, threshold=THRESHOLD, period=0.001, audit=True)
    ticks(dut, PATHS)
    report = dut.audit.report
    assert report.values_differ > 0 and report.first.startswith("t = ")
    assert "reference" in report.first


def test_a_reference_that_raises_is_a_disagreement_not_a_failure(distance, monkeypatch):
    audit = ReferenceAudit(distance)
    dut = BrakingTrigger(bound=distance, threshold=THRESHOLD, period=0.001)
    p = PATHS[0]
    d_hat, _ = dut.d_hat(p, now=0.0)

    def broken(q, *, time=0.0):
        raise RuntimeError("the query failed")

    monkeypatch.setattr(distance.clearance, "every_pair", broken)
    audit.check(0.0, p, 0.0, d_hat, dut)  # never raises
    report = audit.report
    assert report.ticks == 1 and report.values_differ == 1 and report.decisions_differ == 1
    assert "RuntimeError: the query failed" in report.first
