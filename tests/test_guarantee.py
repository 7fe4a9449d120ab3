"""The ε guarantee's allowance on synthetic logs, by hand: one tick's approach of the stop, the
true distance's drop, the margin; the pairing table."""

import numpy as np
import pytest

from drake_brake.braking import SMOOTHINGS, law_names
from drake_brake.diagram import make_diagram
from drake_brake.distance import RowTiming, reference_bound
from drake_brake.guarantee import (
    approach_per_tick,
    distance_approach_per_tick,
    guarantee_margin,
    pairing,
    stop_distance,
)
from drake_brake.prediction import PREDICTORS, ExactPredictor, Prediction, VaryingInertiaPredictor
from drake_brake.scenario import load_scenario
from drake_brake.warnings import at_build

PERIOD = 0.001  # s
DECELERATION = 2.0  # m/s²
WALL = 1.0  # m: the obstacle's face, along the one joint


class UniformStop:
    """A 1-joint arm braking at DECELERATION from (q, v): rest after v/a, v²/(2a) further."""

    def predict(self, q, v):
        stop = v[0] / DECELERATION
        t = np.linspace(0.0, stop, 50)
        Q = q[0] + v[0] * t - 0.5 * DECELERATION * t * t
        return Prediction(
            t=t,
            q=Q[:, None],
            v=(v[0] - DECELERATION * t)[:, None],
            stop_time=stop,
            ee=np.zeros((0, 3)),
        )


def wall_distance(times, Q):
    return WALL - Q[:, 0]


def _log(speed_up: float):
    """An arm speeding up toward the wall at speed_up m/s² from 0.5 m/s, 20 ticks; its
    distance to the wall; the trigger at tick 10."""
    t = PERIOD * np.arange(20)
    v = 0.5 + speed_up * t
    q = 0.3 + 0.5 * t + 0.5 * speed_up * t * t
    return t, q[:, None], v[:, None], WALL - q, t[10]


def test_the_stop_distance_is_the_closest_row_of_the_reference_stop():
    d = stop_distance(UniformStop(), wall_distance, 0.0, np.array([0.3]), np.array([0.5]))
    assert d == pytest.approx(WALL - 0.3 - 0.5**2 / (2 * DECELERATION))


def test_the_allowance_is_the_stops_approach_over_the_tick_before_the_trigger():
    t, q, v, d, t_fire = _log(speed_up=5.0)
    allowance = approach_per_tick(UniformStop(), wall_distance, t, q, v, t_fire)
    # D(x) = WALL − q − v²/(2a), ticks 9 and 10:
    D = WALL - q[:, 0] - v[:, 0] ** 2 / (2 * DECELERATION)
    assert allowance == pytest.approx(D[9] - D[10], rel=1e-9)
    # Speeding up, the stop comes closer faster than the arm: more than the distance's drop.
    drop = distance_approach_per_tick(t, d, t_fire)
    assert drop == pytest.approx(d[9] - d[10], rel=1e-12)
    assert allowance > drop * 1.5


def test_at_constant_speed_the_stop_approaches_as_the_arm_does():
    t, q, v, d, t_fire = _log(speed_up=0.0)
    allowance = approach_per_tick(UniformStop(), wall_distance, t, q, v, t_fire)
    assert allowance == pytest.approx(0.5 * PERIOD, rel=1e-9)
    assert distance_approach_per_tick(t, d, t_fire) == pytest.approx(0.5 * PERIOD, rel=1e-9)


def test_no_trigger_no_allowance_and_the_first_tick_allows_nothing():
    t, q, v, d, _ = _log(speed_up=0.0)
    assert approach_per_tick(UniformStop(), wall_distance, t, q, v, None) is None
    assert distance_approach_per_tick(t, d, None) is None
    assert approach_per_tick(UniformStop(), wall_distance, t, q, v, 0.0) == 0.0
    assert distance_approach_per_tick(t, d, 0.0) == 0.0


def test_moving_away_allows_nothing():
    t, q, v, d, t_fire = _log(speed_up=0.0)
    assert distance_approach_per_tick(t, d[::-1], t_fire) == 0.0


def test_the_margin_is_the_closest_distance_from_the_trigger_on_against_eps_less_the_allowance():
    t = PERIOD * np.arange(6)
    d = np.array([0.09, 0.08, 0.06, 0.048, 0.049, 0.05])
    # Trigger at tick 2: min from it on 0.048; ε 0.05, allowance 0.001: 0.048 − 0.049.
    assert guarantee_margin(t, d, t[2], 0.05, 0.001) == pytest.approx(-0.001)
    assert guarantee_margin(t, d, t[2], 0.05, 0.003) == pytest.approx(0.001)
    # An approach before the trigger does not count against it.
    assert guarantee_margin(t, np.array([0.0, 0.08, 0.06, 0.06, 0.06, 0.06]), t[2], 0.05, 0.0) == (
        pytest.approx(0.01)
    )
    assert guarantee_margin(t, d, None, 0.05, 0.001) is None
    assert guarantee_margin(t, d, t[2], 0.05, None) is None


def test_a_pairing_not_in_the_table_does_not_carry_it():
    unknown = pairing("my_law", "my_predictor", "none")
    reason = "not established: no measurement of my_law (none) × my_predictor"
    assert not unknown.carried and unknown.reason.startswith(reason)
    assert unknown.as_dict() == {"carried": False, "reason": unknown.reason}


# A campaign scenario's sphere (seed 8, scenario 2) and the drive arm's state at its
# joint-damping trigger: M grows along this stop, which M held at each step's start misses.
SPHERE = "!Sphere {name: sphere_0, center: [-0.44596, -0.32647, 0.89339], radius: 0.0605}"
Q_TRIGGER = [0.952, 0.3341, 2.314, 0.1885, 1.3478, 1.0473, -2.3307]
V_TRIGGER = [-0.776, 1.4596, 1.301, 1.4911, 2.784, 0.5349, -0.9973]


def test_joint_damping_varying_inertia_is_on_the_safe_side_where_the_thesis_scheme_is_not():
    """Plain joint damping (the pairing that carries the guarantee): d̂ of the default
    varying-inertia prediction (midpoint) ≤ the exact stop's closest distance; the thesis'
    start-of-step scheme is above it here (optimistic)."""
    scenario = load_scenario(
        "sphere",
        override="{braking: {controller: joint_damping, smoothing: none}, "
        f"scene: {{obstacles: [{SPHERE}]}}}}",
    )
    _, h = make_diagram(scenario)
    q, v = np.array(Q_TRIGGER), np.array(V_TRIGGER)
    exact = ExactPredictor(robot=h.robot, law=h.law).predict(q, v)
    closest = float(np.min(h.clearance.distances_along(exact.q)))

    def d_hat(predictor):
        p = predictor.predict(q, v)
        return reference_bound(h.clearance, RowTiming(), p.q, p.v, p.t, now=0.0)

    default = VaryingInertiaPredictor(robot=h.robot, law=h.law)
    assert default.scheme == "midpoint"
    thesis = VaryingInertiaPredictor(robot=h.robot, law=h.law, scheme="start")
    assert d_hat(default) <= closest < d_hat(thesis) - 1e-4


# (law, predictor, smoothing) that carry the guarantee; "*": every smoothing.
CARRIED = {
    ("simultaneous", "varying_inertia", "oscillation_check"),
    ("joint_damping", "varying_inertia", "none"),
    ("simultaneous", "exact", "*"),
    ("hypercube", "exact", "*"),
    ("joint_damping", "exact", "*"),
}


def _carried(law, predictor, smoothing):
    return bool({(law, predictor, smoothing), (law, predictor, "*")} & CARRIED)


def test_every_shipped_law_predictor_and_smoothing_has_an_answer_and_a_reason():
    for law in law_names():
        for predictor in PREDICTORS:
            for smoothing in SMOOTHINGS:
                found = pairing(law, predictor, smoothing)
                assert found.reason, (law, predictor, smoothing)
                assert found.carried is _carried(law, predictor, smoothing), (
                    law,
                    predictor,
                    smoothing,
                )


def test_a_closed_form_pairing_carries_it_with_the_measured_smoothing_only():
    other = pairing("simultaneous", "varying_inertia", "none")
    assert not other.carried and other.reason.startswith("not established")
    assert pairing("joint_damping", "exact", "small_region").carried  # the law as it is
    assert not pairing("joint_damping", "varying_inertia", "oscillation_check").carried
    assert pairing("joint_damping", "varying_inertia", "none").carried


@pytest.mark.parametrize(
    "law, smoothing",
    [
        ("hypercube", "oscillation_check"),
        ("joint_damping", "oscillation_check"),
        ("joint_damping", "none"),
    ],
)
def test_a_baseline_pairing_warns_at_build_and_a_carried_one_does_not(law, smoothing):
    scenario = load_scenario(
        "sphere", override=f"{{braking: {{controller: {law}, smoothing: {smoothing}}}}}"
    )
    codes = [w.code for w in at_build(scenario)]
    carried = _carried(law, "varying_inertia", smoothing)
    assert codes == ([] if carried else ["baseline_pairing"])
