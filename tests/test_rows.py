"""distance/rows.py: where the obstacles are for each predicted row. A configuration t_i into a
prediction is measured against the obstacles at t + latency + t_i (``known``) or their reachable
set (``bounded``); the bound between rows covers the obstacles' motion; in a closed loop an
obstacle moving away does not fire the trigger and one moving in from outside the static check's
reach fires it in time, ``bounded`` before ``known``."""

import math

import numpy as np
import pytest

from drake_brake.diagram import make_diagram
from drake_brake.distance import DistanceBound, RowTiming, reference_bound
from drake_brake.distance.anchors import bounds_numpy, empty, rows_of, with_measured
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction
from drake_brake.runner import run
from drake_brake.safety import BrakingTrigger
from drake_brake.scenario import load_scenario
from drake_brake.scene import Person, Sphere
from drake_brake.scene.obstacle_motion import ObstacleMotion
from drake_brake.systems.predictor import PredictionResult

UPRIGHT = np.zeros(7)
SPEED = 0.4  # m/s, the sphere's, along −z: it comes down onto the upright arm
START = [0.0, 0.0, 1.9]  # m: 0.7 m above the flange's top (≈ 1.2 m high)


def test_each_mode_poses_and_grows_the_rows_obstacles():
    rates = np.array([0.0, 0.5, 1.6])
    fixed = RowTiming()
    assert not fixed.moving and fixed.v_max == 0.0
    assert fixed.pose_time(3.0, 0.2) == 0.0 and fixed.offset(0.2) is None
    np.testing.assert_array_equal(fixed.anchor_times(3.0, np.array([0.0, 0.2])), [0.0, 0.0])
    known = RowTiming(mode="known", latency=0.002, reaction_time=0.003, rates=rates)
    assert known.moving and known.v_max == 1.6
    assert known.pose_time(3.0, 0.2) == 3.0 + 0.002 + 0.2 and known.offset(0.2) is None
    assert known.anchor_times(3.0, np.zeros(2)) is None  # the speed bounds need not hold
    bounded = RowTiming(mode="bounded", latency=0.002, reaction_time=0.003, rates=rates)
    assert bounded.pose_time(3.0, 0.2) == 3.0  # where they are now
    np.testing.assert_allclose(bounded.offset(0.2), rates * 0.203, rtol=1e-15)
    np.testing.assert_allclose(bounded.anchor_times(3.0, np.array([0.0, 0.2])), [3.003, 3.203])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mode": "psychic"}, "scene.moving_mode: unknown 'psychic'; allowed: known, bounded"),
        ({"latency": -0.001}, r"row timing: need 0 ≤ latency ≤ reaction_time \(s\), got -0.001"),
        ({"latency": 0.002, "reaction_time": 0.001}, "row timing: need 0 ≤ latency ≤ reaction"),
        ({"reaction_time": math.inf}, "row timing: need 0 ≤ latency ≤ reaction_time"),
        ({"latency": math.nan}, "row timing: need 0 ≤ latency ≤ reaction_time"),
        ({"rates": [0.3, -1.0]}, r"row timing: speed bounds must be ≥ 0 m/s"),
        ({"rates": [math.nan]}, r"row timing: speed bounds must be ≥ 0 m/s"),
    ],
)
def test_bad_timing_is_refused_naming_what_is_allowed(kwargs, match):
    with pytest.raises(DrakeBrakeError, match=match):
        RowTiming(**kwargs)


@pytest.fixture(scope="module")
def falling(obstacle_clearance):
    """The upright LWR and a sphere coming down on it at SPEED (constant velocity)."""
    sphere = Sphere(center=START, radius=0.1, motion=ObstacleMotion(velocity=[0, 0, -SPEED]))
    w, clearance = obstacle_clearance([sphere])
    return clearance, clearance.rates(w.moving.speed_bounds())


def test_bounded_rows_need_a_speed_per_pair(falling):
    clearance, rates = falling
    pairs = len(clearance.pairs)
    with pytest.raises(
        DrakeBrakeError, match=rf"DistanceBound: timing.rates needs one speed per pair \({pairs}\)"
    ):
        DistanceBound(clearance=clearance, timing=RowTiming(mode="bounded"))
    with pytest.raises(DrakeBrakeError, match=rf"needs one speed per pair \({pairs}\), got 2"):
        DistanceBound(clearance=clearance, timing=RowTiming(mode="known", rates=rates[:2]))
    DistanceBound(clearance=clearance, timing=RowTiming(mode="known"))  # v_max 0: none needed


def two_rows(t1):
    """A prediction of two unjoined rows (a break: no motion between them), both upright."""
    Q = np.stack([UPRIGHT, UPRIGHT])
    return Prediction(
        t=np.array([0.0, t1]), q=Q, v=np.zeros_like(Q), stop_time=t1, ee=np.zeros((2, 3)),
        breaks=(1,),
    )  # fmt: skip


def exact(clearance, timing, p, now, breaks=None):
    """The bound of prediction p made at `now` with every row measured."""
    bound = DistanceBound(clearance=clearance, timing=timing)
    breaks = p.breaks if breaks is None else breaks
    return bound(p.q, p.v, p.t, breaks, now=now, above=math.inf).value


def trigger_d_hat(clearance, timing, prediction, now):
    """The trigger's d̂ of `prediction` made at `now`, the tick at `now`."""
    dut = BrakingTrigger(
        bound=DistanceBound(clearance=clearance, timing=timing), threshold=0.05, period=0.001,
        max_prediction_age=math.inf,
    )  # fmt: skip
    context = dut.CreateDefaultContext()
    context.SetTime(now)
    dut.GetInputPort("prediction").FixValue(context, PredictionResult(prediction, "", 0.0, now))
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return dut.GetOutputPort("predicted_distance").Eval(context)[0]


def test_a_row_at_t_i_is_measured_against_the_pose_at_t_plus_t_i(falling):
    clearance, rates = falling
    known = RowTiming(mode="known", latency=0.0, reaction_time=0.001, rates=rates)
    now, t1 = 0.5, 0.8
    d_now = clearance.distance(UPRIGHT, time=now)
    d_later = clearance.distance(UPRIGHT, time=now + t1)
    assert d_now - d_later == pytest.approx(SPEED * t1, abs=1e-9)  # it came down 0.32 m
    assert trigger_d_hat(clearance, known, two_rows(t1), now) == pytest.approx(d_later, abs=1e-9)
    # The latency shifts every row: the prediction starts from the state `latency` s ahead.
    ahead = RowTiming(mode="known", latency=0.1, reaction_time=0.101, rates=rates)
    expected = clearance.distance(UPRIGHT, time=now + 0.1 + t1)
    assert exact(clearance, ahead, two_rows(t1), now) == pytest.approx(expected, abs=1e-9)
    p = two_rows(t1)
    d = reference_bound(clearance, ahead, p.q, p.v, p.t, p.breaks, now=now)
    assert d == pytest.approx(expected, abs=1e-9)


def test_bounded_grows_the_obstacle_by_its_reach(falling):
    clearance, rates = falling
    bounded = RowTiming(mode="bounded", latency=0.0, reaction_time=0.003, rates=rates)
    now, t1 = 0.5, 0.8
    expected = clearance.distance(UPRIGHT, time=now) - SPEED * (t1 + 0.003)
    assert trigger_d_hat(clearance, bounded, two_rows(t1), now) == pytest.approx(expected, abs=1e-9)
    # Row i is the distance at now less each pair's growth: the offset the Clearance subtracts.
    offset = bounded.offset(t1)
    assert clearance.distance(UPRIGHT, time=now, offset=offset) == pytest.approx(expected, abs=1e-9)


def test_between_rows_the_obstacle_motion_is_subtracted(falling):
    clearance, rates = falling
    known = RowTiming(mode="known", latency=0.0, reaction_time=0.001, rates=rates)
    p = two_rows(0.8)
    now = 0.5
    d0 = clearance.distance(UPRIGHT, time=now)
    d1 = clearance.distance(UPRIGHT, time=now + 0.8)
    # The arm does not move (L = 0); the sphere comes 0.32 m closer: the segment's bound is
    # (d0 + d1 − v·Δt)/2 = d1 exactly for a straight approach at v: conservative, not optimistic.
    assert exact(clearance, known, p, now, breaks=()) == pytest.approx(
        min(d1, 0.5 * (d0 + d1 - SPEED * 0.8)), abs=1e-9
    )


# --- closed loop: the sphere scenario's arm and a sphere that moves ------------------------

# The sphere scenario's sphere, arriving at its place (−0.4, 0, 0.7) m at 0.75 s from 0.9 m
# along −y at 1.2 m/s (linear profile), or leaving it along −y from t = 0.
ARRIVING = (
    "scene: {moving_mode: %s, obstacles: [!Sphere {center: [-0.4, 0.0, 0.7], radius: 0.1, "
    "motion: {times: [0.0, 0.75], offsets: [[0, -0.9, 0], [0, 0, 0]], profile: linear}}]}\n"
    "duration: 1.2"
)
LEAVING = (
    "scene: {obstacles: [!Sphere {center: [-0.4, 0.0, 0.7], radius: 0.1, "
    "motion: {velocity: [0, -1.2, 0]}}]}\nduration: 1.2"
)


def test_an_obstacle_moving_away_does_not_fire():
    result = run(load_scenario("sphere", override=LEAVING))
    assert not result.summary["braked"]
    assert not result.summary["collided"]


@pytest.fixture(scope="module")
def arriving():
    return {
        mode: run(load_scenario("sphere", override=ARRIVING % mode))
        for mode in ("known", "bounded")
    }


def test_an_obstacle_moving_in_fires_in_time_in_both_modes_bounded_first(arriving):
    known, bounded = arriving["known"].summary, arriving["bounded"].summary
    for s in (known, bounded):
        assert s["braked"] and not s["collided"]
        assert s["min_distance_m"] > 0.0
    assert bounded["trigger_time_s"] < known["trigger_time_s"]
    assert bounded["min_distance_m"] > known["min_distance_m"]
    # ε kept against the trajectory known (one tick's approach, as for fixed obstacles).
    assert known["min_distance_m"] == pytest.approx(0.05, abs=3e-3)
    assert bounded["separation"]["S_p_m"] > 0.0


def test_it_came_in_from_outside_the_static_checks_reach(arriving):
    """At the tick the `known` trigger fired, the same predicted path against the sphere where
    it was then (the static check) was still clear of ε: a static trigger would not have fired."""
    s = load_scenario("sphere", override=ARRIVING % "known")
    r = arriving["known"]
    k = int(np.searchsorted(r.t, r.trigger_time - 1e-9))
    _, h = make_diagram(s)
    prediction = h.predictor.predictor.predict(r.q[k], r.v[k])
    # Where it is at the tick, not moving: `bounded` with no speed.
    static = RowTiming(mode="bounded", rates=np.zeros(len(h.clearance.pairs)))
    d = exact(h.clearance, static, prediction, now=float(r.t[k]))
    assert d > 0.05 + 0.02


# --- rows culled by the motion bound (`above`, the sparse walk) -----------------------------


@pytest.fixture(scope="module")
def walking(obstacle_clearance):
    """The LWR and a person walking towards it (coal's cylinder pairs and Drake's sphere pairs)
    while reaching."""
    motion = ObstacleMotion(velocity=[0.8, 0.0, 0.0])
    person = Person(position=[-1.3, 0.05], reach_times=[0.0, 1.0], reach_angle=1.0, motion=motion)
    w, clearance = obstacle_clearance([person])
    return clearance, clearance.rates(w.moving.speed_bounds())


def random_path(rng, n_rows=12):
    """(Q, V, t, breaks): a random swing of the arm towards −x, sometimes with a break."""
    base = np.array([0.0, 0.9, 0.0, -0.5, 0.0, 0.6, 0.0]) + rng.normal(0.0, 0.3, 7)
    t = np.cumsum(rng.uniform(0.005, 0.05, n_rows)) - 0.005
    V = rng.normal(0.0, 1.0, (n_rows, 7))
    Q = base + np.cumsum(V * 0.02, axis=0)
    breaks = (int(rng.integers(1, n_rows)),) if rng.random() < 0.3 else ()
    return Q, V, t, breaks


def counted(bound, run, monkeypatch):
    """run()'s result, and how many rows it had `bound` measure."""
    calls = []
    measure = bound.measure
    monkeypatch.setattr(bound, "measure", lambda *a: calls.append(1) or measure(*a))
    try:
        return run(), len(calls)
    finally:
        monkeypatch.undo()


@pytest.mark.parametrize("mode", ["known", "bounded"])
def test_the_culled_bound_is_exact_at_or_below_above_and_a_lower_bound_over_it(
    walking, mode, monkeypatch
):
    clearance, rates = walking
    timing = RowTiming(mode=mode, latency=0.002, reaction_time=0.003, rates=rates)
    bound = DistanceBound(clearance=clearance, timing=timing)
    rng = np.random.default_rng(11)
    exact_ = skipped = 0
    for _ in range(25):
        Q, V, t, breaks = random_path(rng)
        now = float(rng.uniform(0.0, 0.6))
        dense = bound(Q, V, t, breaks, now=now, above=math.inf)
        reference = reference_bound(clearance, timing, Q, V, t, breaks, now=now)
        assert dense.value == pytest.approx(reference, abs=1e-12)
        for above in (dense.value - 0.05, dense.value, dense.value + 0.02, dense.value + 0.3, 0.05):
            culled, calls = counted(
                bound,
                lambda Q=Q, V=V, t=t, breaks=breaks, now=now, above=above: bound(
                    Q, V, t, breaks, now=now, above=above
                ),
                monkeypatch,
            )
            if dense.value <= above:
                # exact, bit for bit, and the same row
                assert (culled.value, culled.row) == (dense.value, dense.row)
                exact_ += 1
            else:
                assert above < culled.value <= dense.value  # a lower bound, but above ε + margin
            skipped += calls < len(Q)
    assert exact_ >= 50 and skipped > 0  # both cases met, and rows were culled


def test_the_culled_bound_keeps_nan(walking):
    clearance, rates = walking
    timing = RowTiming(mode="bounded", latency=0.0, reaction_time=0.001, rates=rates)
    Q, V, t, breaks = random_path(np.random.default_rng(2))
    Q[5, 2] = math.nan
    result = DistanceBound(clearance=clearance, timing=timing)(Q, V, t, now=0.1, above=0.05)
    assert math.isnan(result.value) and result.row == 5
    assert math.isnan(reference_bound(clearance, timing, Q, V, t, now=0.1))


def test_the_trigger_passes_above_unless_exact(walking):
    """The trigger's d̂ (moving obstacles) is exact with `exact`; without, a lower bound that is
    the exact one whenever it is ≤ ε (the decision every row measured would give)."""
    clearance, rates = walking
    timing = RowTiming(mode="known", latency=0.0, reaction_time=0.001, rates=rates)
    bound = DistanceBound(clearance=clearance, timing=timing)
    rng = np.random.default_rng(5)
    below = 0
    for _ in range(12):
        Q, V, t, breaks = random_path(rng)
        p = Prediction(t=t, q=Q, v=V, stop_time=float(t[-1]), ee=np.zeros((len(Q), 3)),
                       breaks=breaks)  # fmt: skip
        d = {}
        for exact_ in (True, False):
            dut = BrakingTrigger(bound=bound, threshold=0.05, period=0.001, exact=exact_)
            d[exact_] = dut.d_hat(p, now=0.3)[0]
        assert d[False] <= d[True]
        if d[True] <= 0.05:
            assert d[False] == d[True]
            below += 1
    assert 0 < below < 12


# --- anchors: rows measured at earlier ticks, against the reachable sets (bounded mode) --------


def _bounded(walking):
    clearance, rates = walking
    timing = RowTiming(mode="bounded", latency=0.002, reaction_time=0.003, rates=rates)
    return DistanceBound(clearance=clearance, timing=timing)


def test_an_earlier_ticks_row_bounds_a_later_one_in_bounded_mode(walking):
    """A row measured at tick `now_a` (its reachable set at τ_a) bounds the distance at another
    configuration and a later tick's τ: d ≥ d_a − Σ r_j|Δq_j| − v_max·max(0, τ − τ_a)."""
    bound = _bounded(walking)
    timing, r = bound.timing, bound.clearance.lever_arms
    rng = np.random.default_rng(7)
    tight = 0
    for _ in range(30):
        Q, _, t, _ = random_path(rng, n_rows=2)
        now_a = float(rng.uniform(0.0, 0.5))
        d_a = bound.measure(Q[0], now_a, float(t[0]))
        anchors = with_measured(empty(7), 7, [(0, d_a)], Q, timing.anchor_times(now_a, t))
        for later in (0.001, 0.01, 0.1):
            q = Q[0] + rng.normal(0.0, 0.01, 7)
            t_i = float(rng.uniform(0.0, 0.2))
            now = now_a + later
            d = bound.measure(q, now, t_i)
            tau = timing.anchor_times(now, np.array([t_i]))
            b = bounds_numpy(q[None], tau, rows_of(anchors, 7), r, timing.v_max)[0]
            assert b <= d + 1e-12
            tight += later == 0.001 and d - b < 0.3
    assert tight >= 10


@pytest.mark.slow
def test_the_trigger_with_anchors_decides_as_without_in_bounded_mode(walking, monkeypatch):
    """Tick by tick as the arm swings, the trigger's d̂ (bounded mode, anchors kept) is the
    anchor-free bound wherever that is ≤ ε, and > ε elsewhere, with fewer rows measured."""
    bound = _bounded(walking)
    rng = np.random.default_rng(9)
    period, ticks = 0.001, 80
    for _ in range(50):  # a swing that keeps clear of the person's reachable sets
        Q0, V0, t, _ = random_path(rng, n_rows=6)
        paths = [(Q0 + 0.004 * k * V0[0], V0, t) for k in range(ticks)]
        free = [
            bound(Q, V, t, now=0.5 + k * period, above=math.inf).value
            for k, (Q, V, t) in enumerate(paths)
        ]
        # Most ticks well above ε, as in a run (near ε every row is measured anyway).
        threshold = float(np.percentile(free, 20))
        if threshold > 0.02:
            break
    assert threshold > 0.02

    def reference():
        return [
            bound(Q, V, t, now=0.5 + k * period, above=threshold).value
            for k, (Q, V, t) in enumerate(paths)
        ]

    sparse, sparse_calls = counted(bound, reference, monkeypatch)
    dut = BrakingTrigger(bound=bound, threshold=threshold, period=period)
    context = dut.CreateDefaultContext()

    def ticks_():
        d_hat = []
        for k, (Q, V, t) in enumerate(paths):
            now = 0.5 + k * period
            p = Prediction(t=t, q=Q, v=V, stop_time=float(t[-1]), ee=np.zeros((len(Q), 3)))
            context.SetTime(now)
            dut.GetInputPort("prediction").FixValue(context, PredictionResult(p, "", 1e-5, now))
            context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
            d_hat.append(dut.GetOutputPort("predicted_distance").Eval(context)[0])
        return d_hat

    d_hat, calls = counted(bound, ticks_, monkeypatch)
    near = [k for k, d in enumerate(sparse) if d <= threshold]
    assert 5 <= len(near) <= ticks - 5
    for k, d in enumerate(d_hat):
        assert d == pytest.approx(sparse[k], abs=1e-12) if k in near else d > threshold
    assert calls < sparse_calls, (calls, sparse_calls)
