"""safety/trigger.py: BrakingTrigger fires at d̂ ≤ ε (the bound over the motion between the
predicted rows too), latches, fails safe; the same-instant timing in a diagram; the deadline
(late ticks, the hold's refinement), the clock injected."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.clock import ManualClock
from drake_brake.distance import DistanceBound, RowTiming
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.safety import BrakingTrigger, NoiseMargin
from drake_brake.safety.deadline import HOLD_FACTOR, Previous, hold_lowering
from drake_brake.scene import Sphere
from drake_brake.systems.predictor import BrakingTrajectoryPredictor, PredictionResult

PERIOD = 0.001
THRESHOLD = 0.05
UPRIGHT = np.zeros(7)
TILT = math.atan2(0.4, 0.7 - 0.3105)  # joint 2 tilts the arm's line through the sphere centre


@pytest.fixture(scope="module")
def distance(obstacle_clearance):
    """d̂'s bound on the LWR and the thesis' sphere (Table 6.1), fixed."""
    _, clearance = obstacle_clearance([Sphere(center=[-0.4, 0.0, 0.7], radius=0.1)])
    return DistanceBound(clearance=clearance, timing=RowTiming())


@pytest.fixture(scope="module")
def clearance(distance):
    return distance.clearance


def tilted(angle):
    return np.array([0.0, angle, 0, 0, 0, 0, 0])


def result(Q, V=None, breaks=()):
    """A PredictionResult whose braking path visits the configurations Q (10 ms apart; joint
    velocities V, zero by default: the bound then takes the straight motion |Δq|)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    t = np.linspace(0.0, 0.01 * (len(Q) - 1), len(Q))
    V = np.zeros_like(Q) if V is None else np.asarray(V, dtype=float)
    prediction = Prediction(
        t=t, q=Q, v=V, stop_time=t[-1], ee=np.zeros((len(Q), 3)), breaks=tuple(breaks)
    )
    return PredictionResult(prediction, "", 1e-4, time=0.0)


def bound(distance, res, above=None, rest=False):
    """The trigger's d̂ for a PredictionResult, straight from its bound (every row measured
    unless `above`, the trigger's ε + margin, is given); `rest`: its last row measured first,
    as a tick without anchors that clear it does (an empty ring of anchors)."""
    p = res.prediction
    anchors = distance.empty_anchors() if rest else None
    above = math.inf if above is None else above
    return distance(p.q, p.v, p.t, p.breaks, now=0.0, above=above, anchors=anchors).value


FAR = [UPRIGHT, tilted(-0.1), tilted(-0.2)]  # tilting away from the sphere
NEAR = [UPRIGHT, tilted(0.3 * TILT), tilted(TILT)]  # ends inside the sphere


# A period for the deadline's tests: a fast tick (0.1 ms of d̂) overruns it only if the machine
# stalls the test for 50 ms (at 1 ms a loaded machine, or a cold first distance query, does).
DEADLINE = 0.05


def make(distance, threshold=THRESHOLD, prediction=None, period=PERIOD, **kwargs):
    # These tests hold one prediction as the input for many ticks: accept it at any age (the
    # default refuses a stale one, see test_stale_prediction_fires).
    kwargs.setdefault("max_prediction_age", math.inf)
    dut = BrakingTrigger(bound=distance, threshold=threshold, period=period, **kwargs)
    context = dut.CreateDefaultContext()
    if prediction is not None:
        dut.GetInputPort("prediction").FixValue(context, prediction)
    simulator = Simulator(dut, context)
    simulator.Initialize()
    return dut, context, simulator


def outputs(dut, context):
    return tuple(
        dut.GetOutputPort(name).Eval(context)[0]
        for name in ("fired", "time_fired", "predicted_distance")
    )


def test_ports(distance):
    dut = BrakingTrigger(bound=distance, threshold=THRESHOLD, period=PERIOD)
    assert dut.num_input_ports() == 1 and dut.get_input_port(0).get_name() == "prediction"
    names = [dut.get_output_port(i).get_name() for i in range(3)]
    assert names == ["predicted_distance", "fired", "time_fired"]
    assert all(dut.get_output_port(i).size() == 1 for i in range(3))
    np.testing.assert_array_equal(
        dut.CreateDefaultContext().get_discrete_state(0).value()[[0]], [0.0]
    )


def test_far_prediction_does_not_fire(distance, clearance):
    dut, context, simulator = make(distance, prediction=result(FAR))
    simulator.AdvanceTo(0.0035)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 0.0 and math.isnan(time_fired)
    # The first tick measures the rest first (_rests_first), and it bounds the rows before it.
    assert d == pytest.approx(bound(distance, result(FAR), THRESHOLD, rest=True), abs=1e-12)
    # Tilting away, the rows' closest is row 0; the motion bound is below it (0.1 rad of joint
    # 2 between rows may move a point by 0.093 m), and still far from ε. Far from ε the rows
    # the motion bound clears are not measured: d̂ is then a lower bound of every row's.
    exact = bound(distance, result(FAR))
    assert THRESHOLD < d <= exact < clearance.min_along(FAR)[0] == clearance.distance(UPRIGHT)


def test_exact_gives_every_row_d_hat_and_the_same_decisions(distance):
    d_hat = {}
    for path, fires in ((FAR, 0.0), (NEAR, 1.0)):
        for exact in (False, True):
            dut, context, _ = make(distance, prediction=result(path), exact=exact)
            fired, _, d_hat[len(d_hat)] = outputs(dut, context)
            assert fired == fires
        assert d_hat[len(d_hat) - 1] == pytest.approx(bound(distance, result(path)), abs=1e-12)
    # Far from ε the sparse d̂ is a lower bound of the exact one; near it they are the same.
    assert THRESHOLD < d_hat[0] < d_hat[1] and d_hat[2] == pytest.approx(d_hat[3], abs=1e-12)


def test_near_prediction_fires(distance, clearance):
    dut, context, _ = make(distance, prediction=result(NEAR))
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == 0.0
    assert d == pytest.approx(bound(distance, result(NEAR)), abs=1e-12)
    assert d <= clearance.min_along(NEAR)[0] < 0


def test_stale_prediction_fires(distance):
    """By default only a prediction of the same tick counts: a far path made 2 ticks ago fires."""
    stamped = dataclasses.replace(result(FAR), time=0.0)
    dut, context, simulator = make(distance, prediction=stamped, max_prediction_age=None)
    assert outputs(dut, context)[0] == 0.0  # fresh at t = 0
    simulator.AdvanceTo(0.0025)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.001, abs=1e-12) and math.isnan(d)


@pytest.mark.parametrize(
    "change", [{"stop_time": math.inf}, {"q": np.zeros((0, 7)), "t": np.zeros(0)}]
)
def test_prediction_without_a_stop_fires(distance, change):
    far = result(FAR)
    prediction = dataclasses.replace(far.prediction, **change)
    dut, context, _ = make(distance, prediction=dataclasses.replace(far, prediction=prediction))
    fired, _, d = outputs(dut, context)
    assert fired == 1.0 and math.isnan(d)


def test_latches(distance):
    dut, context, simulator = make(distance, prediction=result(FAR))
    simulator.AdvanceTo(0.0025)
    assert outputs(dut, context)[0] == 0.0
    dut.GetInputPort("prediction").FixValue(context, result(NEAR))
    simulator.AdvanceTo(0.0035)  # updates at 3 ms see NEAR
    fired, time_fired, _ = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.003, abs=1e-12)
    dut.GetInputPort("prediction").FixValue(context, result(FAR))
    simulator.AdvanceTo(0.0105)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.003, abs=1e-12)
    assert d > 0.1  # the distance grew again (a lower bound far from ε); the trigger stays fired


def test_the_first_row_counts(distance, clearance):
    """Row 0 is the measured configuration: inside the sphere now fires, whatever follows."""
    dut, context, _ = make(distance, prediction=result([tilted(TILT), *FAR[1:]]))
    fired, _, d = outputs(dut, context)
    assert fired == 1.0
    assert d <= clearance.distance(tilted(TILT)) < 0


@pytest.mark.parametrize(
    "prediction",
    [
        PredictionResult(None, "DrakeBrakeError: state: v[0] out of range"),
        result([UPRIGHT, [np.nan] * 7]),  # NaN distance
        result(np.zeros((2, 3))),  # wrong shape: Clearance raises
        "not a PredictionResult",
        None,  # input never given a value: Eval raises
    ],
    ids=["none", "nan", "exception", "wrong-type", "unconnected"],
)
def test_fails_safe(distance, prediction):
    dut, context, _ = make(distance, prediction=prediction)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == 0.0 and math.isnan(d)


def test_exactly_at_threshold_fires(distance, clearance):
    Q = [tilted(a) for a in np.linspace(0.0, 0.5 * TILT, 21)]
    d = bound(distance, result(Q))
    assert 0 < d < clearance.min_along(Q)[0] < clearance.distance(UPRIGHT)
    fired, _, got = outputs(*make(distance, threshold=d, prediction=result(Q))[:2])
    assert fired == 1.0 and got == d
    just_below = float(np.nextafter(d, -np.inf))
    assert outputs(*make(distance, threshold=just_below, prediction=result(Q))[:2])[0] == 0.0


def swing(angle=0.7):
    """Two configurations, joint 1 at ∓angle with the arm tilted towards the sphere: both clear
    of it by more than ε, while the swing of joint 1 between them sweeps the arm through it."""
    a, b = tilted(TILT), tilted(TILT)
    a[0], b[0] = -angle, angle
    return np.array([a, b])


def test_an_approach_between_the_rows_fires(distance, clearance):
    Q = swing()
    V = np.tile((Q[1] - Q[0]) / 0.01, (2, 1))  # constant joint velocity over the 10 ms
    assert clearance.distance(tilted(TILT)) < 0  # the middle of the motion is inside the sphere
    assert clearance.min_along(Q)[0] > THRESHOLD  # the rows alone would not fire
    fired, _, d = outputs(*make(distance, prediction=result(Q, V))[:2])
    assert fired == 1.0 and d < 0


def test_rows_across_a_break_are_not_a_motion(distance, clearance):
    """The two rows of the swing as two independent paths (breaks): nothing joins them, nothing
    fires. Rows [a, a, b]: a break at 1 keeps the swing (1, 2), one at 2 only the rest (0, 1)."""
    Q = swing()
    fired, _, d = outputs(*make(distance, prediction=result(Q, breaks=(1,)))[:2])
    assert fired == 0.0 and d == clearance.min_along(Q)[0]
    Q3 = Q[[0, 0, 1]]
    assert outputs(*make(distance, prediction=result(Q3, breaks=(1,)))[:2])[0] == 1.0
    fired, _, d = outputs(*make(distance, prediction=result(Q3, breaks=(2,)))[:2])
    assert fired == 0.0 and d == clearance.min_along(Q)[0]


@pytest.mark.parametrize("breaks", [(0,), (2,), (1.0,)])
def test_bad_breaks_fail_safe(distance, breaks):
    fired, _, d = outputs(*make(distance, prediction=result(FAR[:2], breaks=breaks))[:2])
    assert fired == 1.0 and math.isnan(d)


@pytest.mark.parametrize("threshold", [-0.01, math.nan, math.inf])
def test_bad_threshold(distance, threshold):
    with pytest.raises(DrakeBrakeError, match="threshold must be a finite number >= 0 m"):
        BrakingTrigger(bound=distance, threshold=threshold, period=PERIOD)


def test_bad_period(distance):
    with pytest.raises(DrakeBrakeError, match=r"period must be in \[0\.0001, 0\.1\] s, got 0\.0"):
        BrakingTrigger(bound=distance, threshold=THRESHOLD, period=0.0)


class StepPredictor(Predictor):
    """'Predicts' that braking from q ends at q + v (so v steers where the prediction goes)."""

    def predict(self, q, v):
        Q = np.array([q, q + v])
        return Prediction(
            t=np.array([0.0, 0.01]), q=Q, v=np.zeros_like(Q), stop_time=0.01, ee=np.zeros((2, 3))
        )


def test_decides_on_the_prediction_of_the_same_instant(distance, robot):
    """In a diagram: the predictor (unrestricted update) and the trigger (discrete update) both
    update at t_k; the trigger's decision at t_k uses the prediction from the state at t_k."""
    switch_time = 0.0045  # the 'state' starts steering the prediction into the sphere here
    builder = DiagramBuilder()
    predictor = builder.AddSystem(
        BrakingTrajectoryPredictor(predictor=StepPredictor(robot=robot, law=None), period=PERIOD)
    )
    trigger = builder.AddSystem(BrakingTrigger(bound=distance, threshold=THRESHOLD, period=PERIOD))
    far = np.concatenate([UPRIGHT, tilted(-0.2)])
    near = np.concatenate([UPRIGHT, tilted(TILT)])
    source = builder.AddSystem(
        TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold(
                [0.0, switch_time, 1.0], np.column_stack([far, near, near])
            )
        )
    )
    builder.Connect(source.get_output_port(), predictor.GetInputPort("state"))
    builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.0085)
    context = trigger.GetMyContextFromRoot(simulator.get_context())
    fired, time_fired, _ = outputs(trigger, context)
    assert fired == 1.0
    assert time_fired == pytest.approx(0.005, abs=1e-9)  # the first update after switch_time


def test_a_declared_state_error_lowers_d_hat_by_its_margin(distance, clearance):
    """3σ of the path's displacement through the lever arms: σ_q + σ_v·t_stop per joint
    (safety/margin.py); the trigger decides on d̂ lowered by it."""
    sigma_q, sigma_v = np.full(7, 1e-4), np.full(7, 0.01)
    error = NoiseMargin(lever_arms=clearance.lever_arms, state_error=(sigma_q, sigma_v))
    far = result(FAR)
    noisy, context, _ = make(distance, prediction=far, margin=error)
    stop = far.prediction.stop_time
    margin = 3.0 * np.linalg.norm(clearance.lever_arms * (sigma_q + sigma_v * stop))
    assert noisy.margin(stop) == pytest.approx(margin, rel=1e-12) and margin > 1e-3
    assert outputs(noisy, context)[2] == pytest.approx(
        bound(distance, far, above=THRESHOLD + margin, rest=True) - margin, abs=1e-12
    )
    # A prediction that clears ε by less than the margin fires only with it.
    threshold = bound(distance, far) - 0.5 * margin
    for noise, fires in ((None, 0.0), (error, 1.0)):
        dut, context, _ = make(distance, threshold=threshold, prediction=far, margin=noise)
        assert outputs(dut, context)[0] == fires
    plain, _, _ = make(distance)
    assert plain.margin(1.0) == 0.0  # none declared


def test_a_missed_deadline_fires(distance):
    """With a deadline, a tick whose prediction took longer (its compute_time) fires, whatever d̂;
    within it, or without a deadline, d̂ decides."""
    slow = dataclasses.replace(result(FAR), compute_time=2 * DEADLINE)
    fast = dataclasses.replace(result(FAR), compute_time=1e-5)
    for prediction, deadline, fires in (
        (slow, DEADLINE, 1.0),
        (fast, DEADLINE, 0.0),
        (slow, None, 0.0),
        (dataclasses.replace(result(FAR), compute_time=math.nan), DEADLINE, 1.0),
    ):
        dut, context, simulator = make(
            distance, prediction=prediction, period=DEADLINE, deadline=deadline
        )
        # (The first tick, at t = 0 after the initialization's, which has no deadline.)
        simulator.AdvanceTo(0.5 * DEADLINE)
        fired, _, d = outputs(dut, context)
        assert fired == fires and math.isnan(d) == (fires == 1.0)
        # Overruns are counted whether or not a deadline enforces them; an unmeasured compute
        # time (a prediction held after the latch, none made this tick) misses the deadline but
        # is no overrun.
        assert (dut.overruns.count > 0) == (prediction is slow)
        assert dut.overruns.first_time == (0.0 if prediction is slow else None)
    with pytest.raises(DrakeBrakeError, match="trigger: deadline must be > 0 s"):
        BrakingTrigger(bound=distance, threshold=THRESHOLD, period=PERIOD, deadline=0.0)
    with pytest.raises(DrakeBrakeError, match="trigger: max_prediction_age must be ≥ 0 s"):
        BrakingTrigger(bound=distance, threshold=THRESHOLD, period=PERIOD, max_prediction_age=-1)


def test_an_overrun_in_cpu_time_is_counted_apart_from_a_stall(distance):
    """A tick longer than the period in wall time is an overrun; of those, one longer in the
    thread's CPU time too is a CPU overrun (the rest are the machine's stalls)."""
    for cpu, counted in ((0.0, 0), (2 * DEADLINE, 1)):
        late = dataclasses.replace(result(FAR), compute_time=2 * DEADLINE, compute_cpu_time=cpu)
        dut, _, simulator = make(distance, prediction=late, period=DEADLINE)
        simulator.AdvanceTo(0.5 * DEADLINE)
        assert dut.overruns.count > 0 and dut.cpu_overruns.count == counted * dut.overruns.count


def _late(res, compute_time=2 * DEADLINE):
    return dataclasses.replace(res, compute_time=compute_time)


# FAR set off: joint 2 moved by 2 mrad and turning at 0.1 rad/s (the next tick's start state).
MOVED_Q = [q + tilted(0.002) for q in FAR]
MOVED_V = np.tile(tilted(0.1), (len(FAR), 1))
HOLD = {"overrun": "hold"}


def _ticks(distance, inputs, **kwargs):
    """The trigger's (fired, d̂) after each of `inputs`, one a tick from t = 0 (the first at
    initialization), with the deadline at the period, DEADLINE; d̂ exact (every row measured:
    above ε + margin the anchors' bound depends on what earlier ticks measured)."""
    kwargs.setdefault("exact", True)
    dut, context, simulator = make(
        distance, prediction=inputs[0], period=DEADLINE, deadline=DEADLINE, **kwargs
    )
    seen = [outputs(dut, context)]
    for k, res in enumerate(inputs[1:]):
        dut.GetInputPort("prediction").FixValue(context, res)
        simulator.AdvanceTo((k + 0.5) * DEADLINE)  # the periodic update at k periods
        seen.append(outputs(dut, context))
    return dut, context, [(fired, d) for fired, _, d in seen]


def test_a_late_tick_holds_the_previous_distance_lowered(distance, clearance):
    """overrun: hold: a late tick keeps the previous d̂ lowered by hold_lowering, and never uses
    its own (NEAR's would fire: it is not there in time); the next late one, past
    max_held_ticks, fires."""
    fast, moved = result(FAR), result(MOVED_Q, MOVED_V)
    d0 = bound(distance, fast)
    start = np.concatenate([MOVED_Q[0], MOVED_V[0]])
    lowering = hold_lowering(clearance.lever_arms, np.zeros(14), start, fast.prediction.stop_time)
    assert lowering == pytest.approx(
        HOLD_FACTOR * clearance.lever_arms[1] * (0.002 + 0.1 * fast.prediction.stop_time)
    )
    near = result([q + tilted(0.002) for q in NEAR], MOVED_V)
    for late, own_clears in ((moved, True), (near, False)):
        dut, context, seen = _ticks(distance, [fast, _late(late), _late(late)], **HOLD)
        assert seen[0] == (0.0, pytest.approx(d0, abs=1e-12))
        assert seen[1] == (0.0, pytest.approx(d0 - lowering, abs=1e-12))
        assert seen[2][0] == 1.0 and math.isnan(seen[2][1])  # two in a row: fires
        report = dut.report(context)
        assert report["held_ticks"] == 1 and report["fired_on_overrun"]
        # Its own d̂, computed but unused: whether the stop was a false one.
        own = bound(distance, late)
        assert report["own_distance_at_fire"] == pytest.approx(own, abs=1e-12)
        assert (own > THRESHOLD) == own_clears
    # Two may hold with max_held_ticks 2, the second lowered again from the first (no move).
    inputs = [fast, _late(moved), _late(moved)]
    _, _, seen = _ticks(distance, inputs, max_held_ticks=2, **HOLD)
    assert seen[2] == (0.0, pytest.approx(d0 - lowering, abs=1e-12))


def test_brake_fires_at_a_late_tick_and_hold_when_it_cannot_hold(distance, clearance):
    """overrun: brake (the default) fires at the first late tick. hold fires too where it has
    nothing to hold: a compute time not measured (no prediction made this tick), no previous
    d̂ (NaN, after a failure), a lowered d̂ ≤ ε. The initialization's update has no deadline
    (the arm at rest waits for its first d̂)."""
    fast, moved = result(FAR), result(MOVED_Q, MOVED_V)
    for inputs, kwargs, fired in (
        ([fast, _late(moved)], {}, [0.0, 1.0]),
        ([_late(fast), _late(moved)], {}, [0.0, 1.0]),
        ([fast, _late(moved)], HOLD, [0.0, 0.0]),
        ([_late(fast), _late(moved)], HOLD, [0.0, 0.0]),
        ([fast, _late(moved, math.nan)], HOLD, [0.0, 1.0]),
    ):
        dut, context, seen = _ticks(distance, inputs, **kwargs)
        assert [f for f, _ in seen] == fired
        assert dut.report(context)["fired_on_overrun"] == (fired[-1] == 1.0)
    failed = PredictionResult(None, "the predictor raised")
    dut, context, seen = _ticks(distance, [fast, failed, _late(moved)], **HOLD)
    assert seen[1][0] == 1.0 and math.isnan(seen[1][1]) and math.isnan(seen[2][1])
    report = dut.report(context)
    assert report["held_ticks"] == 0 and not report["fired_on_overrun"]
    # ε between the lowered d̂ and the late tick's own: a held stop, and a false one.
    d0 = bound(distance, fast)
    start = np.concatenate([MOVED_Q[0], MOVED_V[0]])
    lowering = hold_lowering(clearance.lever_arms, np.zeros(14), start, fast.prediction.stop_time)
    threshold = d0 - 0.5 * lowering
    dut, context, seen = _ticks(distance, [fast, _late(moved)], threshold=threshold, **HOLD)
    assert seen[1] == (1.0, pytest.approx(d0 - lowering, abs=1e-12))
    report = dut.report(context)
    assert report["fired_on_overrun"] and report["own_distance_at_fire"] > threshold


def test_bad_overrun_arguments(distance):
    for kwargs, match in (
        ({"overrun": "wait"}, "trigger: overrun must be one of brake, hold, got 'wait'"),
        ({"max_held_ticks": 0}, "trigger: max_held_ticks must be an integer ≥ 1, got 0"),
    ):
        with pytest.raises(DrakeBrakeError, match=match):
            BrakingTrigger(bound=distance, threshold=THRESHOLD, period=PERIOD, **kwargs)


def slowed(distance, clock, costs):
    """`distance` (a DistanceBound) whose row measurements advance `clock` by costs[i] s, the
    i-th measurement's (the last cost from then on); the list of costs paid, for counting."""
    paid, measure = [], distance.measure

    def measure_slowly(q, now, t_i):
        clock.advance(costs[min(len(paid), len(costs) - 1)])
        paid.append(1)
        return measure(q, now, t_i)

    slow = DistanceBound(clearance=distance.clearance, timing=distance.timing)
    slow.measure = measure_slowly
    return slow, paid


def test_with_hold_d_hat_is_refined_only_where_the_decision_left_time(distance):
    """The decision's d̂ is the bound at ε + margin; a tick done within half the period refines
    it to the headroom (d̂ exact up to there, ≥ the decision's), kept only if the refinement
    too was done within the period; a slower decision is not refined, nor one without a
    deadline; lateness is the decision's alone."""
    period = 0.001  # the refinement's budget is this period's (DEADLINE is the test's own)
    prediction = result(FAR)
    plain = bound(distance, prediction, above=THRESHOLD)
    exact = bound(distance, prediction)
    assert plain < exact - 0.01  # far from ε the decision's d̂ is a loose bound
    start = np.concatenate([prediction.prediction.q[0], prediction.prediction.v[0]])
    # A lowering large enough that the headroom reaches the exact d̂.
    previous = Previous(math.nan, 0, math.nan, start + 0.02)
    # The decision measures two of FAR's rows (0 and 2: row 1's travel bound clears it), the
    # refinement all three, each (after the decision's) first read against the period's end.
    for costs, deadline, expected, rows in (
        ([1e-4], period, exact, 5),  # refined, in time
        ([1e-4, 1e-4, 9e-4], period, plain, 3),  # a slow row: past the period's end, abandoned
        ([2.2e-4], period, plain, 5),  # refined, but the period ended first: not kept
        ([3e-4], period, plain, 2),  # the decision took over half the period: not refined
        ([1e-4], None, plain, 2),  # no deadline: nothing to hold, no refinement
    ):
        clock = ManualClock()
        slow, paid = slowed(distance, clock, costs)
        dut = BrakingTrigger(
            bound=slow, threshold=THRESHOLD, period=period, deadline=deadline,
            overrun="hold", max_prediction_age=math.inf, clock=clock,
        )  # fmt: skip
        stop = prediction.prediction.stop_time
        assert dut.overrun.headroom(dut.lever_arms, previous, start, stop) > exact - THRESHOLD
        context = dut.CreateDefaultContext()
        late = PredictionResult(prediction.prediction, "", 0.0, time=0.0)
        dut.GetInputPort("prediction").FixValue(context, late)
        own, _ = dut._own(context, None, True, previous)
        assert not own.late
        assert own.d == pytest.approx(expected, abs=1e-12)
        assert len(paid) == rows, costs


def test_a_rest_within_the_threshold_decides_the_tick_before_its_exact_d_hat(distance):
    """A path whose last row (its rest) is itself within ε + margin fires on that measurement:
    the tick's time is the decision's, the exact d̂ computed after it (the robot brakes first
    and records after); elsewhere the whole d̂ counts, as before."""

    class Slow(DistanceBound):
        """The whole d̂ takes 3 ms, after the rows are measured."""

        def __call__(self, *args, **kwargs):
            result = super().__call__(*args, **kwargs)
            clock.advance(0.003)
            return result

    slow = Slow(clearance=distance.clearance, timing=distance.timing)
    for path, late in ((NEAR, False), (FAR, True)):
        prediction = result(path)
        clock = ManualClock()
        dut = BrakingTrigger(
            bound=slow, threshold=THRESHOLD, period=0.001, deadline=0.001,
            max_prediction_age=math.inf, clock=clock,
        )  # fmt: skip
        context = dut.CreateDefaultContext()
        dut.GetInputPort("prediction").FixValue(context, prediction)
        own, _ = dut._own(context, slow.empty_anchors(), True, None)
        assert own.late is late and clock.now == 0.003
        expected = bound(distance, prediction, above=THRESHOLD, rest=True)
        assert own.d == pytest.approx(expected, abs=1e-12)
    assert own.d > THRESHOLD and bound(distance, result(NEAR)) < THRESHOLD


def test_a_row_within_the_threshold_met_in_the_walk_decides_the_tick_there(distance, clearance):
    """A path whose rest is clear but a row on the way is within ε + margin fires on that
    row's measurement: the tick's time is taken there (the walk's decided_at), not after the
    rows the walk measures next for the exact d̂ (past the period here: late without it)."""
    through = [tilted(-0.2), tilted(TILT), tilted(0.4 * TILT), tilted(0.0), tilted(-0.2)]
    assert bound(distance, result(through)) < THRESHOLD < clearance.distance(through[-1])
    for path, late in ((through, False), (FAR, False)):  # FAR: fewer rows, within the period
        clock = ManualClock()
        slow, paid = slowed(distance, clock, [0.3e-3])  # each configuration 0.3 ms
        dut = BrakingTrigger(
            bound=slow, threshold=THRESHOLD, period=0.001, deadline=0.001,
            max_prediction_age=math.inf, clock=clock,
        )  # fmt: skip
        context = dut.CreateDefaultContext()
        dut.GetInputPort("prediction").FixValue(context, result(path))
        own, _ = dut._own(context, slow.empty_anchors(), True, None)
        assert own.late is late
        if path is through:
            assert own.d < THRESHOLD and len(paid) >= 4  # fired; the walk went on past 1 ms
            assert clock.now > 0.001
