"""The warnings as data: each code appears in a summary's warnings exactly when its condition
holds, the printed summary shows that same list, and a baseline pairing is logged at build."""

import dataclasses
import logging

import pytest

from drake_brake import warnings
from drake_brake.diagram import make_diagram
from drake_brake.scenario import load_scenario
from drake_brake.warnings import RunWarning, announce, at_build, format_warnings, from_summary

# A summary with nothing to warn of (the fields from_summary reads, as runner.summarize writes).
CLEAN = {
    "controller": "simultaneous",
    "smoothing": "oscillation_check",
    "predictor": "varying_inertia",
    "threshold_m": 0.05,
    "initial_distance_m": 0.39,
    "starts_in_collision": False,
    "starts_within_threshold": False,
    "braking_gravity_ratio": 0.6,
    "braking_gravity_joint": "lwr_a2",
    "effort_gravity_ratio": 0.3,
    "effort_gravity_joint": "lwr_a2",
    "safety_failures": {},
    "latency_bound_exceeded": False,
    "latency_ticks": 0,
    "assumed_latency_ticks": 0,
    "baseline_prediction": False,
    "payload_bound_exceeded": False,
    "payload_mass_kg": 0.0,
    "known_payload_mass_kg": [0.0, 0.0],
    "mass_scale_bound_exceeded": False,
    "mass_scale": 1.0,
    "known_mass_scale": [1.0, 1.0],
    "model_bound_exceeded": False,
    "guarantee": {"carried": True, "reason": "measured"},
    "approach_per_tick_m": 0.0012,
    "guarantee_margin_m": 0.0004,
}

# code: the summary's fields that make it hold.
CONDITIONS = {
    "starts_in_collision": {
        "starts_in_collision": True,
        "starts_within_threshold": True,
        "initial_distance_m": -0.01,
    },
    "starts_within_threshold": {"starts_within_threshold": True, "initial_distance_m": 0.04},
    "gravity_beyond_limit_scale": {"braking_gravity_ratio": 1.11},
    # Beyond τ_max: said once, as that (it is beyond the scaled limit too).
    "gravity_beyond_effort": {"braking_gravity_ratio": 2.2, "effort_gravity_ratio": 1.1},
    "safety_failure": {"safety_failures": {"predictor": {"count": 3, "first": 0.012}}},
    "latency_bound_exceeded": {
        "latency_bound_exceeded": True,
        "latency_ticks": 3,
        "assumed_latency_ticks": 1,
    },
    "baseline_pairing": {
        "controller": "hypercube",
        "predictor": "constant_inertia",
        "baseline_prediction": True,
    },
    "payload_bound_exceeded": {"payload_bound_exceeded": True, "payload_mass_kg": 4.0},
    "mass_scale_bound_exceeded": {"mass_scale_bound_exceeded": True, "mass_scale": 1.1},
    "model_bound_exceeded": {"model_bound_exceeded": True},
    "guarantee_missed": {"guarantee_margin_m": -0.0003},
    "speed_bound_exceeded": {
        "separation": {
            "speed_bound_exceeded": True,
            "human_speed_m_s": 0.5,
            "human_peak_speed_m_s": 1.25,
        }
    },
}


def _codes(summary: dict) -> list[str]:
    return [w.code for w in from_summary(summary)]


def test_a_clean_run_has_no_warning():
    assert from_summary(CLEAN) == []


@pytest.mark.parametrize("code", sorted(CONDITIONS))
def test_each_code_appears_when_its_condition_holds_and_only_then(code):
    assert _codes({**CLEAN, **CONDITIONS[code]}) == [code]


def test_the_ratio_at_one_is_not_warned_and_codes_are_snake_case():
    assert _codes({**CLEAN, "braking_gravity_ratio": 1.0}) == []
    assert _codes({**CLEAN, "braking_gravity_ratio": None}) == []
    assert _codes({**CLEAN, "braking_gravity_ratio": 2.0, "effort_gravity_ratio": 1.0}) == [
        "gravity_beyond_limit_scale"
    ]
    assert _codes({**CLEAN, "guarantee_margin_m": 0.0}) == []
    assert _codes({**CLEAN, "guarantee_margin_m": None}) == []  # no trigger
    for code in CONDITIONS:
        assert code == code.lower() and " " not in code


def test_a_missed_allowance_says_whether_the_pairing_promised_it():
    (w,) = from_summary({**CLEAN, **CONDITIONS["guarantee_missed"]})
    assert w.message == (
        "from the trigger on the arm came 0.30 mm further inside ε than one tick's approach "
        "(1.20 mm) allows, although its pairing carries the ε guarantee"
    )
    baseline = {**CLEAN, **CONDITIONS["guarantee_missed"], **CONDITIONS["baseline_pairing"]}
    baseline["guarantee"] = {"carried": False, "reason": "frozen"}
    missed, pairing = from_summary(baseline)
    assert missed.message.endswith("(1.20 mm) allows") and pairing.code == "baseline_pairing"


def test_the_message_carries_the_runs_figures_and_prints_as_a_warning():
    (w,) = from_summary({**CLEAN, **CONDITIONS["payload_bound_exceeded"]})
    assert w.message == (
        "payload 4 kg outside the declared range [0, 0] kg: this run is outside what the "
        "safety layer covers"
    )
    assert w.as_dict() == {"code": "payload_bound_exceeded", "message": w.message}
    assert format_warnings([w.as_dict()]) == [f"  WARNING: {w.message}"]


def test_an_obstacle_faster_than_its_bound_is_warned_from_the_separation(monkeypatch):
    """separation_summary's flag (a declared speed_bound below the motion's peak) becomes the
    speed_bound_exceeded warning; within the bound, none."""
    from drake_brake.separation import separation_summary

    scenario = load_scenario("coffee")
    (person,) = [o for o in scenario.scene.obstacles if o.moves()]
    figures = {"t": [], "ee": None, "distance": None, "trigger_time": None, "stop_time": None}
    within = separation_summary(scenario, **figures, noise_margin=0.0)
    assert _codes({**CLEAN, **within}) == []
    slow = dataclasses.replace(person.motion, speed_bound=0.1)
    monkeypatch.setattr(person, "motion", slow)
    beyond = separation_summary(scenario, **figures, noise_margin=0.0)
    (w,) = from_summary({**CLEAN, **beyond})
    peak = beyond["separation"]["human_peak_speed_m_s"]
    assert w.code == "speed_bound_exceeded" and peak > 0.1
    assert w.message == (
        f"a moving obstacle is faster than its declared speed_bound (peak {peak:.2f} m/s): "
        "this run is outside what the safety layer covers"
    )


@pytest.fixture
def fresh_log(monkeypatch):
    """The once-per-process filter as if nothing had been logged yet (other tests build
    baseline diagrams before these)."""
    monkeypatch.setattr(warnings.ONCE, "seen", set())


def test_a_baseline_pairing_is_known_at_build_and_logged_once(caplog, fresh_log):
    baseline = load_scenario(
        "sphere", override="{braking: {controller: hypercube}, predictor: {name: constant_inertia}}"
    )
    assert [w.code for w in at_build(baseline)] == ["baseline_pairing"]
    assert at_build(load_scenario("sphere")) == []
    assert at_build(dataclasses.replace(baseline, braking_enabled=False)) == []
    with caplog.at_level(logging.WARNING, logger="drake_brake.warnings"):
        make_diagram(baseline)
        make_diagram(baseline)  # built twice (checked, then run): said once
    lines = [r.getMessage() for r in caplog.records if r.name == "drake_brake.warnings"]
    assert lines == [f"WARNING [baseline_pairing]: {at_build(baseline)[0].message}"]


def test_announce_logs_each_distinct_warning(caplog, fresh_log):
    with caplog.at_level(logging.WARNING, logger="drake_brake.warnings"):
        announce([RunWarning("a_code", "first, distinct"), RunWarning("a_code", "second")])
        announce([RunWarning("a_code", "first, distinct")])
    lines = [r.getMessage() for r in caplog.records if r.name == "drake_brake.warnings"]
    assert lines == ["WARNING [a_code]: first, distinct", "WARNING [a_code]: second"]


# A validate row with nothing to warn of (accuracy.CampaignResult.summary's fields it reads).
ROW = {
    "controller": "simultaneous",
    "predictor": "varying_inertia",
    "n_states": 20,
    "max_final_error_m": 0.0035,  # the thesis' bound itself passes
    "n_truth_not_at_rest": 0,
    "n_prediction_not_at_rest": 0,
}


def _row_codes(row, step=0.01):
    return [w.code for w in warnings.prediction_accuracy(row, step=step)]


def test_a_validate_row_within_the_thesis_bounds_warns_of_nothing():
    assert _row_codes(ROW) == []
    assert _row_codes({**ROW, "predictor": "constant_inertia", "max_final_error_m": 0.0538}) == []
    assert _row_codes({**ROW, "predictor": "exact", "max_final_error_m": 1.0}) == []  # no bound
    assert _row_codes({**ROW, "max_final_error_m": None}) == []  # no state came to rest: counted


@pytest.mark.parametrize(
    ("change", "code", "message"),
    [
        (
            {"n_prediction_not_at_rest": 2},
            "prediction_not_at_rest",
            "simultaneous × varying_inertia: 2 of 20 predictions never came to rest",
        ),
        (
            {"n_truth_not_at_rest": 1},
            "truth_not_at_rest",
            "simultaneous × varying_inertia: the simulated arm never came to rest in 1 of 20",
        ),
        (
            {"max_final_error_m": 0.00351},
            "prediction_error_beyond_thesis",
            "simultaneous × varying_inertia: max final error 0.0035 m exceeds the thesis' 0.0035 "
            "m for varying_inertia prediction: a stop",
        ),
        (
            {"predictor": "constant_inertia", "max_final_error_m": float("nan")},
            "prediction_error_beyond_thesis",
            "simultaneous × constant_inertia: max final error nan m exceeds the thesis' 0.0538 m",
        ),
    ],
)
def test_a_validate_row_warns_of_what_it_does_not_vouch_for(change, code, message):
    (w,) = warnings.prediction_accuracy({**ROW, **change}, step=0.01)
    assert w.code == code
    assert w.message.startswith(message)


def test_the_varying_inertia_bound_names_another_step():
    (w,) = warnings.prediction_accuracy({**ROW, "max_final_error_m": 0.01}, step=0.02)
    assert "(its Δ = 0.01 s; this run's 0.02 s)" in w.message
