"""predictor.overrun: hold: the held d̂ (the previous tick's, lowered by hold_lowering) never
claims more clearance than the same tick's own prediction would have given, on the states real
runs predict from (the estimator's, noise and latency compensation included)."""

import functools
import math

import numpy as np
import pytest

from drake_brake.diagram import make_diagram
from drake_brake.runner import make_simulator
from drake_brake.scenario import load_scenario
from drake_brake.systems import trigger as trigger_module
from drake_brake.systems.trigger import hold_lowering


@functools.cache
def _ticks(name: str):
    """The lever arms, and (start state, d̂, stop time) of every prediction the run of `name`
    made until the trigger fired, d̂ exact (every row measured: the fresh d̂ at its largest,
    and the held one too, the hardest case for the hold)."""
    # Off: the run, and so its states, the same whatever the machine's load.
    scenario = load_scenario(name, override="predictor: {deadline: false}")
    diagram, h = make_diagram(scenario)
    inner, seen = h.predictor.predictor, []
    predict = inner.predict

    def recording(q, v):
        seen.append(np.concatenate([q, v]))
        return predict(q, v)

    inner.predict = recording
    make_simulator(diagram, h, scenario).AdvanceTo(scenario.duration)
    inner.predict = predict
    h.trigger.exact = True
    rows = []
    for x in seen:
        p = h.predictor.predict(x).prediction
        start = np.concatenate([p.q[0], p.v[0]])
        rows.append((start, h.trigger.bound(p, now=0.0), p.stop_time))
    return h.trigger.clearance.lever_arms, rows


@pytest.fixture(scope="module", params=["sphere_real", "sphere"])
def ticks(request):
    return request.param, *_ticks(request.param)


def _worst(arms, rows, held: int = 1, velocity: bool = True) -> float:
    """m: the most a d̂ held for `held` consecutive ticks (each lowered from the one before, at
    the last fresh prediction's stop time, as the trigger does) exceeds the fresh d̂ of its
    tick; ≤ 0 when the hold is conservative everywhere."""
    worst = -math.inf
    for k in range(held, len(rows)):
        d, stop = rows[k - held][1], rows[k - held][2] if velocity else 0.0
        for j in range(k - held + 1, k + 1):
            d -= hold_lowering(arms, rows[j - 1][0], rows[j][0], stop)
        worst = max(worst, d - rows[k][1])
    return worst


def test_a_held_distance_never_exceeds_the_fresh_one(ticks):
    name, arms, rows = ticks
    assert len(rows) > 500  # every tick up to the trigger, the approach to ε included
    assert min(d for _, d, _ in rows) <= load_scenario(name).threshold
    for held in (1, 2, 3):  # up to predictor.max_held_ticks 3
        assert _worst(arms, rows, held) <= 0.0, f"{name}, {held} held"


def test_the_check_fails_without_the_factor_or_the_velocity_term(monkeypatch):
    """The test above can fail: on sphere_real the first-order bound alone (factor 1) claims
    more than the fresh d̂ where the stop time jumps (trigger.HOLD_FACTOR's comment), and so
    does the factor without the velocity term."""
    arms, rows = _ticks("sphere_real")
    assert _worst(arms, rows, velocity=False) > 0.0
    monkeypatch.setattr(trigger_module, "HOLD_FACTOR", 1.0)
    assert _worst(arms, rows) > 0.0
