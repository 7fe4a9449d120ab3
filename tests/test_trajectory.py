"""The trajectory log: every simulate run writes trajectory.npz, and it agrees with the summary."""

import json

import numpy as np
import pytest

from drake_brake.commands import cli


@pytest.fixture(scope="module")
def sphere_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("trajectory") / "out"
    assert cli.main(["simulate", "sphere", "--no-plots", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "trajectory.npz") as log:  # numpy alone, no pickles
        return summary, dict(log), out


def test_the_log_reloads_and_matches_the_summary(sphere_run):
    s, log, out = sphere_run
    assert s["trajectory"] == str(out / "trajectory.npz")
    t, n = log["t"], len(log["joint_names"])
    assert n == 7 and log["q"].shape == log["v"].shape == log["tau"].shape == (len(t), n)
    assert log["ee"].shape == (len(t), 3)
    np.testing.assert_allclose(np.diff(t), float(log["control_period"]), atol=1e-9)
    assert t[-1] == pytest.approx(s["simulated_time_s"])
    k = int(np.argmin(log["distance"]))
    assert log["distance"][k] == pytest.approx(s["min_distance_m"])
    assert t[k] == pytest.approx(s["min_distance_time_s"])
    assert log["distance"][-1] == pytest.approx(s["final_distance_m"])
    np.testing.assert_allclose(log["ee"][-1], s["final_ee_m"])
    # The trigger's decision, per tick: it first fires at the summary's trigger time, on the
    # d̂ the summary reports, and stays fired.
    fired = np.flatnonzero(log["fired"] > 0.5)
    assert t[fired[0]] == pytest.approx(s["trigger_time_s"])
    assert np.all(log["fired"][fired[0] :] == 1.0) and np.all(log["fired"][: fired[0]] == 0.0)
    assert log["predicted_distance"][fired[0]] == pytest.approx(
        s["predicted_distance_at_trigger_m"]
    )
    assert log["predicted_distance"][fired[0] - 1] > float(log["threshold"])
    holding = np.flatnonzero(log["holding"] > 0.5)
    assert t[holding[0]] == pytest.approx(s["hold_time_s"])
    # Every tick until the trigger has a prediction and its timing; once it has latched the
    # predictor stops (predictor.after_trigger: false), and both are NaN.
    d_hat, compute = log["predicted_distance"], log["compute_time"]
    assert np.all(np.isfinite(d_hat[: fired[0] + 1])) and np.all(np.isnan(d_hat[fired[0] + 1 :]))
    assert np.all(compute[: fired[0] + 1] > 0) and np.all(np.isnan(compute[fired[0] + 1 :]))
    assert np.all(np.isfinite(log["q"])) and np.all(np.isfinite(log["tau"]))


def test_an_unguarded_run_logs_no_trigger_and_no_hold():
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario
    from drake_brake.trajectory import trajectory_columns

    r = run(load_scenario("sphere", override="{braking_enabled: false, duration: 0.05}"))
    columns = trajectory_columns(r)
    assert "holding" not in columns and np.all(columns["fired"] == 0.0)
    assert np.all(np.isnan(columns["predicted_distance"]))
    assert all(len(c) == len(r.t) for c in columns.values())
