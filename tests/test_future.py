"""The trigger against the future (issue 11): a predicted configuration at t_i is measured
against the obstacles at t + t_i (`known`) or their reachable set (`bounded`); the bound between
rows covers the obstacle's motion; in a closed loop an obstacle moving away does not fire it and
one moving in from outside the static check's reach fires it in time, `bounded` before `known`."""

import math

import numpy as np
import pytest

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction
from drake_brake.runner import run
from drake_brake.scenario import load_scenario
from drake_brake.scene import Person, Sphere
from drake_brake.scene.anchors import Anchors
from drake_brake.scene.future import FutureClearance
from drake_brake.scene.obstacle_motion import ObstacleMotion
from drake_brake.systems.predictor import PredictionResult
from drake_brake.systems.trigger import BrakingTrigger

UPRIGHT = np.zeros(7)
SPEED = 0.4  # m/s, the sphere's, along −z: it comes down onto the upright arm
START = [0.0, 0.0, 1.9]  # m: 0.7 m above the flange's top (≈ 1.2 m high)


@pytest.fixture(scope="module")
def falling(obstacle_clearance):
    """The upright LWR and a sphere coming down on it at SPEED (constant velocity)."""
    sphere = Sphere(center=START, radius=0.1, motion=ObstacleMotion(velocity=[0, 0, -SPEED]))
    w, clearance = obstacle_clearance([sphere])
    return clearance, w.moving.speed_bounds()


def at(clearance, q, t):
    clearance.set_time(t)
    return clearance.distance(q)


def two_rows(t1):
    """A prediction of two unjoined rows (a break: no motion between them), both upright."""
    Q = np.stack([UPRIGHT, UPRIGHT])
    return Prediction(
        t=np.array([0.0, t1]), q=Q, v=np.zeros_like(Q), stop_time=t1, ee=np.zeros((2, 3)),
        breaks=(1,),
    )  # fmt: skip


def trigger_d_hat(clearance, future, prediction, now):
    dut = BrakingTrigger(
        clearance=clearance, threshold=0.05, period=0.001, max_prediction_age=math.inf,
        future=future,
    )  # fmt: skip
    context = dut.CreateDefaultContext()
    context.SetTime(now)
    dut.GetInputPort("prediction").FixValue(context, PredictionResult(prediction, "", 0.0, now))
    return dut.predicted_distance(context)


def test_a_row_at_t_i_is_measured_against_the_pose_at_t_plus_t_i(falling):
    clearance, speeds = falling
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="known", latency=0.0, reaction_time=0.001
    )
    now, t1 = 0.5, 0.8
    d_now, d_later = at(clearance, UPRIGHT, now), at(clearance, UPRIGHT, now + t1)
    assert d_now - d_later == pytest.approx(SPEED * t1, abs=1e-9)  # it came down 0.32 m
    assert trigger_d_hat(clearance, future, two_rows(t1), now) == pytest.approx(d_later, abs=1e-9)
    # The latency shifts every row: the prediction starts from the state `latency` s ahead.
    ahead = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="known", latency=0.1, reaction_time=0.101
    )
    d = ahead.min_over_motion(*_rows(two_rows(t1)), now=now)[0]
    assert d == pytest.approx(at(clearance, UPRIGHT, now + 0.1 + t1), abs=1e-9)


def _rows(p):
    return p.q, p.v, p.t, p.breaks


def test_bounded_grows_the_obstacle_by_its_reach(falling):
    clearance, speeds = falling
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="bounded", latency=0.0, reaction_time=0.003
    )
    now, t1 = 0.5, 0.8
    d_now = at(clearance, UPRIGHT, now)
    expected = d_now - SPEED * (t1 + 0.003)
    assert trigger_d_hat(clearance, future, two_rows(t1), now) == pytest.approx(expected, abs=1e-9)


def test_between_rows_the_obstacle_motion_is_subtracted(falling):
    clearance, speeds = falling
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="known", latency=0.0, reaction_time=0.001
    )
    p = two_rows(0.8)
    joined = (p.q, p.v, p.t, ())
    now = 0.5
    d0, d1 = at(clearance, UPRIGHT, now), at(clearance, UPRIGHT, now + 0.8)
    # The arm does not move (L = 0); the sphere comes 0.32 m closer: the segment's bound is
    # (d0 + d1 − v·Δt)/2 = d1 exactly for a straight approach at v: conservative, not optimistic.
    assert future.min_over_motion(*joined, now=now)[0] == pytest.approx(
        min(d1, 0.5 * (d0 + d1 - SPEED * 0.8)), abs=1e-9
    )
    with pytest.raises(DrakeBrakeError, match="moving_mode: unknown 'psychic'"):
        FutureClearance(
            clearance=clearance, speed_bounds=speeds, mode="psychic", latency=0, reaction_time=0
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
    h.clearance.set_time(r.t[k])
    static, _ = h.clearance.min_over_motion(prediction.q, prediction.v, prediction.t)
    assert static > 0.05 + 0.02


# --- rows culled by the motion bound (`above`, clearance.sparse_bound) ----------------------


@pytest.fixture(scope="module")
def walking(obstacle_clearance):
    """The LWR and a person walking towards it (coal's cylinder pairs and Drake's sphere pairs)
    while reaching."""
    motion = ObstacleMotion(velocity=[0.8, 0.0, 0.0])
    person = Person(position=[-1.3, 0.05], reach_times=[0.0, 1.0], reach_angle=1.0, motion=motion)
    w, clearance = obstacle_clearance([person])
    return clearance, w.moving.speed_bounds()


def random_path(rng, n_rows=12):
    """(Q, V, t, breaks): a random swing of the arm towards −x, sometimes with a break."""
    base = np.array([0.0, 0.9, 0.0, -0.5, 0.0, 0.6, 0.0]) + rng.normal(0.0, 0.3, 7)
    t = np.cumsum(rng.uniform(0.005, 0.05, n_rows)) - 0.005
    V = rng.normal(0.0, 1.0, (n_rows, 7))
    Q = base + np.cumsum(V * 0.02, axis=0)
    breaks = (int(rng.integers(1, n_rows)),) if rng.random() < 0.3 else ()
    return Q, V, t, breaks


@pytest.mark.parametrize("mode", ["known", "bounded"])
def test_the_culled_bound_is_exact_at_or_below_above_and_a_lower_bound_over_it(walking, mode):
    clearance, speeds = walking
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode=mode, latency=0.002, reaction_time=0.003
    )
    rng = np.random.default_rng(11)
    exact = skipped = 0
    for _ in range(25):
        Q, V, t, breaks = random_path(rng)
        now = float(rng.uniform(0.0, 0.6))
        dense, row = future.min_over_motion(Q, V, t, breaks, now=now)
        for above in (dense - 0.05, dense, dense + 0.02, dense + 0.3, 0.05):
            calls = []
            measure = future.row_distance
            future.row_distance = lambda *a, _m=measure, _c=calls: _c.append(1) or _m(*a)
            try:
                culled = future.min_over_motion(Q, V, t, breaks, now=now, above=above)
            finally:
                del future.row_distance
            if dense <= above:
                assert culled == (dense, row)  # exact, bit for bit, and the same row
                exact += 1
            else:
                assert above < culled[0] <= dense  # a lower bound, but above ε + margin
            skipped += len(calls) < len(Q)
    assert exact >= 50 and skipped > 0  # both cases met, and rows were culled


def test_the_culled_bound_keeps_nan(walking):
    clearance, speeds = walking
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="bounded", latency=0.0, reaction_time=0.001
    )
    Q, V, t, breaks = random_path(np.random.default_rng(2))
    Q[5, 2] = math.nan
    d, row = future.min_over_motion(Q, V, t, now=0.1, above=0.05)
    assert math.isnan(d) and row == 5


def test_the_trigger_passes_above_unless_exact(walking):
    """The trigger's d̂ (moving obstacles) is exact with `exact`; without, a lower bound that is
    the exact one whenever it is ≤ ε (the decision every row measured would give)."""
    clearance, speeds = walking
    future = FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="known", latency=0.0, reaction_time=0.001
    )
    rng = np.random.default_rng(5)
    below = 0
    for _ in range(12):
        Q, V, t, breaks = random_path(rng)
        p = Prediction(t=t, q=Q, v=V, stop_time=float(t[-1]), ee=np.zeros((len(Q), 3)),
                       breaks=breaks)  # fmt: skip
        d = {}
        for exact in (True, False):
            dut = BrakingTrigger(clearance=clearance, threshold=0.05, period=0.001,
                                 future=future, exact=exact)  # fmt: skip
            d[exact] = dut.bound(p, now=0.3)
        assert d[False] <= d[True]
        if d[True] <= 0.05:
            assert d[False] == d[True]
            below += 1
    assert 0 < below < 12


# --- anchors: rows measured at earlier ticks, against the reachable sets (bounded mode) --------


def _bounded(walking):
    clearance, speeds = walking
    return FutureClearance(
        clearance=clearance, speed_bounds=speeds, mode="bounded", latency=0.002, reaction_time=0.003
    )


def test_an_earlier_ticks_row_bounds_a_later_one_in_bounded_mode(walking):
    """A row measured at tick `now_a` (its reachable set at τ_a) bounds the distance at another
    configuration and a later tick's τ: d ≥ d_a − Σ r_j|Δq_j| − v_max·max(0, τ − τ_a)."""
    future = _bounded(walking)
    rng = np.random.default_rng(7)
    tight = 0
    for _ in range(30):
        Q, _, t, _ = random_path(rng, n_rows=2)
        now_a = float(rng.uniform(0.0, 0.5))
        d_a = future.row_distance(Q[0], now_a, float(t[0]))
        anchors = Anchors(future.clearance.lever_arms, Anchors.empty(7))
        anchors.add(Q[0], d_a, now_a + future.reaction_time + float(t[0]))
        for later in (0.001, 0.01, 0.1):
            q = Q[0] + rng.normal(0.0, 0.01, 7)
            t_i = float(rng.uniform(0.0, 0.2))
            now = now_a + later
            d = future.row_distance(q, now, t_i)
            b = anchors.bound(q, now + future.reaction_time + t_i, future.v_max)
            assert b <= d + 1e-12
            tight += later == 0.001 and d - b < 0.3
    assert tight >= 10


def test_the_trigger_with_anchors_decides_as_without_in_bounded_mode(walking):
    """Tick by tick as the arm swings, the trigger's d̂ (bounded mode, anchors kept) is the
    anchor-free bound wherever that is ≤ ε, and > ε elsewhere, with fewer rows measured."""
    future = _bounded(walking)
    clearance = future.clearance
    rng = np.random.default_rng(9)
    period, ticks = 0.001, 80
    for _ in range(50):  # a swing that keeps clear of the person's reachable sets
        Q0, V0, t, _ = random_path(rng, n_rows=6)
        paths = [(Q0 + 0.004 * k * V0[0], V0, t) for k in range(ticks)]
        free = [
            future.min_over_motion(Q, V, t, now=0.5 + k * period)[0]
            for k, (Q, V, t) in enumerate(paths)
        ]
        # Most ticks well above ε, as in a run (near ε every row is measured anyway).
        threshold = float(np.percentile(free, 20))
        if threshold > 0.02:
            break
    assert threshold > 0.02

    def counted(run):
        calls = []
        measure = future.row_distance
        future.row_distance = lambda *a: calls.append(1) or measure(*a)
        try:
            return run(), len(calls)
        finally:
            del future.row_distance

    def reference():
        return [
            future.min_over_motion(Q, V, t, now=0.5 + k * period, above=threshold)[0]
            for k, (Q, V, t) in enumerate(paths)
        ]

    sparse, sparse_calls = counted(reference)
    dut = BrakingTrigger(clearance=clearance, threshold=threshold, period=period, future=future)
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

    d_hat, calls = counted(ticks_)
    near = [k for k, d in enumerate(sparse) if d <= threshold]
    assert 5 <= len(near) <= ticks - 5
    for k, d in enumerate(d_hat):
        assert d == pytest.approx(sparse[k], abs=1e-12) if k in near else d > threshold
    assert calls < sparse_calls, (calls, sparse_calls)
