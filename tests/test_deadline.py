"""safety/deadline.py: what a late tick does. ``brake`` fires; ``hold`` (experimental) keeps the
previous d̂ lowered by hold_lowering (and the obstacles' travel over a period), for at most
max_held_ticks, and fires without a previous d̂, without a measured overrun or when its own
check failed; the headroom it asks of the tick before; the diagram warns when hold is
selected. How the trigger applies it: tests/test_trigger.py."""

import logging
import math

import numpy as np
import pytest

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.safety.deadline import (
    EXPERIMENTAL,
    HOLD_FACTOR,
    HoldOnOverrun,
    OverrunPolicy,
    Own,
    Previous,
    hold_lowering,
    make_overrun_policy,
)
from drake_brake.scenario import load_scenario
from drake_brake.warnings import ONCE, from_summary

ARMS = np.array([0.9, 0.8, 0.6, 0.5, 0.3, 0.2, 0.1])  # m/rad
PERIOD = 0.001  # s
BEFORE = np.zeros(14)  # [q; v] the previous prediction started from
# This tick's start: joint 2 moved by 2 mrad and turning at 0.1 rad/s.
MOVED = np.zeros(14)
MOVED[1], MOVED[7 + 1] = 0.002, 0.1
STOP = 0.02  # s, the previous prediction's stop time


def previous(d=0.3, held_run=0, stop_time=STOP, start=BEFORE):
    return Previous(d, held_run, stop_time, start)


def late(d=0.25, holdable=True, start=MOVED, stop_time=0.5):
    """A late tick's own prediction (its d̂ and stop time never used)."""
    return Own(d, True, holdable, start, stop_time)


def test_the_lowering_is_the_first_order_path_distance_times_the_factor():
    """HOLD_FACTOR × Σ_j r_j (|δq_j| + |δq̇_j|·t_stop); NaN propagates."""
    by_hand = HOLD_FACTOR * ARMS[1] * (0.002 + 0.1 * STOP)
    assert hold_lowering(ARMS, BEFORE, MOVED, STOP) == pytest.approx(by_hand, rel=1e-15)
    assert hold_lowering(ARMS, MOVED, BEFORE, STOP) == pytest.approx(by_hand, rel=1e-15)
    assert hold_lowering(ARMS, BEFORE, BEFORE, STOP) == 0.0
    assert math.isnan(hold_lowering(ARMS, np.full(14, math.nan), MOVED, STOP))
    assert HOLD_FACTOR == 2.0


def test_brake_fires_at_every_late_tick():
    policy = make_overrun_policy("brake")
    assert isinstance(policy, OverrunPolicy) and not policy.experimental
    d, held_run, stop_time = policy.held(ARMS, previous(), late(), 0.0, PERIOD)
    assert math.isnan(d) and held_run == 0 and stop_time == 0.5
    assert policy.headroom(ARMS, previous(), MOVED, STOP) == 0.0


def test_hold_keeps_the_previous_d_hat_lowered():
    """The previous d̂ less hold_lowering at the previous stop time (this tick's is not there in
    time), less the obstacles' travel over a period; one more held tick."""
    policy = make_overrun_policy("hold", max_held_ticks=2)
    assert isinstance(policy, HoldOnOverrun) and policy.experimental
    lowering = hold_lowering(ARMS, BEFORE, MOVED, STOP)
    d, held_run, stop_time = policy.held(ARMS, previous(), late(), 0.0, PERIOD)
    assert d == pytest.approx(0.3 - lowering, abs=1e-15)
    assert (held_run, stop_time) == (1, STOP)
    # The tick after, held again: lowered again from the held one, the run one longer.
    again = policy.held(ARMS, previous(d, held_run, stop_time, MOVED), late(), 0.0, PERIOD)
    assert again == (pytest.approx(d, abs=1e-15), 2, STOP)  # no move since
    moving = policy.held(ARMS, previous(), late(), 1.6, PERIOD)[0]
    assert moving == pytest.approx(0.3 - lowering - 1.6 * PERIOD, abs=1e-15)


@pytest.mark.parametrize(
    "before, own",
    [
        (previous(held_run=2), late()),  # max_held_ticks held already
        (previous(d=math.nan), late()),  # no previous d̂ (the first tick, after a failure)
        (previous(), late(holdable=False)),  # no measured overrun (no prediction made)
        (previous(), late(d=math.nan)),  # this tick's own check failed
        (previous(start=np.full(14, math.nan)), late()),  # no previous start: NaN lowering
    ],
    ids=["beyond-max", "no-previous", "not-measured", "own-failed", "no-start"],
)
def test_hold_fires_where_it_has_nothing_to_hold(before, own):
    d, _, _ = make_overrun_policy("hold", max_held_ticks=2).held(ARMS, before, own, 0.0, PERIOD)
    assert math.isnan(d)  # NaN fires


def test_the_headroom_is_twice_the_lowering_for_each_tick_that_may_hold():
    """A d̂ known only to clear ε + margin would fire at the first held tick: hold asks the
    tick before for an exact d̂ up to 2 × max_held_ticks × the lowering above it; none without
    a previous tick, or with a lowering that is not finite; none for brake."""
    lowering = hold_lowering(ARMS, BEFORE, MOVED, STOP)
    assert HoldOnOverrun(3).headroom(ARMS, previous(), MOVED, STOP) == pytest.approx(
        6.0 * lowering, rel=1e-15
    )
    assert HoldOnOverrun(1).headroom(ARMS, previous(), MOVED, STOP) == pytest.approx(
        2.0 * lowering, rel=1e-15
    )
    assert HoldOnOverrun(3).headroom(ARMS, None, MOVED, STOP) == 0.0
    nowhere = previous(start=np.full(14, math.nan))
    assert HoldOnOverrun(3).headroom(ARMS, nowhere, MOVED, STOP) == 0.0
    assert OverrunPolicy().headroom(ARMS, previous(), MOVED, STOP) == 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mode": "wait"}, "trigger: overrun must be one of brake, hold, got 'wait'"),
        ({"mode": "hold", "max_held_ticks": 0}, "max_held_ticks must be an integer ≥ 1, got 0"),
        ({"mode": "brake", "max_held_ticks": 0}, "max_held_ticks must be an integer ≥ 1, got 0"),
        ({"mode": "hold", "max_held_ticks": 1.5}, "max_held_ticks must be an integer ≥ 1"),
    ],
)
def test_bad_overrun_arguments(kwargs, match):
    with pytest.raises(DrakeBrakeError, match=match):
        make_overrun_policy(**kwargs)


def test_the_diagram_warns_that_hold_is_experimental(caplog):
    for override, warned in (
        ("predictor: {deadline: true, overrun: hold}", True),
        ("predictor: {deadline: true}", False),
    ):
        caplog.clear()
        ONCE.seen.clear()  # logged once per process: another test may have built one
        with caplog.at_level(logging.WARNING, logger="drake_brake.warnings"):
            make_diagram(load_scenario("sphere", override=override))
        messages = [r.getMessage() for r in caplog.records]
        expected = f"WARNING [experimental_overrun_hold]: {EXPERIMENTAL}"
        assert (expected in messages) == warned, messages
    assert "hold is experimental" in EXPERIMENTAL and "no guarantee" in EXPERIMENTAL


def test_the_summary_carries_the_experimental_hold_warning():
    warned = from_summary({"deadline_enforced": True, "overrun_mode": "hold"})
    assert [w.code for w in warned] == ["experimental_overrun_hold"]
    assert from_summary({"deadline_enforced": False, "overrun_mode": None}) == []
