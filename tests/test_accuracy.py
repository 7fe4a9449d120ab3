"""The validation campaign and `drake-brake validate`."""

import json

import numpy as np
import pytest

from drake_brake.accuracy import CONTROLLER_NAMES, campaign_states, path_error, run
from drake_brake.commands import cli
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import PREDICTORS
from drake_brake.robot import Robot

SUMMARY_KEYS = {
    "controller",
    "predictor",
    "n_states",
    "max_final_error_m",
    "median_final_error_m",
    "max_path_error_m",
    "median_compute_ms",
    "p99_compute_ms",
}
# The figures (simultaneous braking), max final end-effector error, m.
FIGURES = {"constant_inertia": 0.05, "varying_inertia": 0.002, "exact": 0.0005}


@pytest.fixture(scope="module")
def campaign():
    return run(states=4, seed=3, repeats=1)


def test_campaign_states_follow_the_nominal_motion_at_max_velocity():
    robot = Robot.load()
    limits = robot.limits
    Q, V = campaign_states(robot, 50, seed=1)
    assert Q.shape == V.shape == (50, 7)
    assert np.all(Q > limits.position_lower) and np.all(Q < limits.position_upper)
    np.testing.assert_allclose(np.abs(V), np.broadcast_to(limits.velocity, V.shape))
    assert np.max(np.abs(np.diff(Q, axis=0))) < 0.8  # neighbours along one smooth motion
    Q2, V2 = campaign_states(robot, 50, seed=2)
    np.testing.assert_array_equal(Q2, Q)
    assert not np.array_equal(V2, V)


@pytest.mark.slow
def test_campaign_covers_every_controller_and_predictor(campaign):
    pairs = [(r.controller, r.predictor) for r in campaign]
    assert pairs == [(c, p) for c in CONTROLLER_NAMES for p in PREDICTORS]
    for r in campaign:
        s = r.summary()
        assert SUMMARY_KEYS <= set(s)
        assert s["n_states"] == 4
        assert s["n_truth_not_at_rest"] == s["n_prediction_not_at_rest"] == 0
        assert r.final_error.shape == (4, 3) and r.compute_ms.shape == r.cpu_ms.shape == (4,)
        assert s["max_path_error_m"] >= s["max_final_error_m"] - 1e-12


def test_campaign_stays_within_the_figures(campaign):
    by = {(r.controller, r.predictor): r.summary() for r in campaign}
    for predictor, figure in FIGURES.items():
        assert by["simultaneous", predictor]["max_final_error_m"] <= figure, predictor
    for controller in CONTROLLER_NAMES:  # the exact predictor is the reference for every law
        assert by[controller, "exact"]["max_final_error_m"] <= FIGURES["exact"], controller
        assert by[controller, "exact"]["max_path_error_m"] <= FIGURES["exact"], controller


def test_path_error_compares_at_common_times_and_holds_the_ends():
    t = np.array([0.0, 1.0])
    a = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    b = np.array([[0.0, 0, 0], [0.0, 1.0, 0]])
    assert path_error(t, a, t, a, 0.1) == 0.0
    assert path_error(t, a, t, b, 0.1) == pytest.approx(np.sqrt(2))
    # b stops at t = 0.5 and is held there; a goes on to x = 1.
    assert path_error(t, a, np.array([0.0, 0.5]), a[:, :] * 0.5, 0.1) == pytest.approx(0.5)


def test_run_rejects_bad_arguments():
    with pytest.raises(DrakeBrakeError, match=r"states must be an integer in \[1, 10000\]"):
        run(states=0)
    with pytest.raises(DrakeBrakeError, match="step must be ≥ 0.0001 s"):
        run(states=1, step=0.0)
    with pytest.raises(DrakeBrakeError, match="controller: unknown 'pid'"):
        run(states=1, controllers=["pid"])
    with pytest.raises(DrakeBrakeError, match="predictor: unknown 'oracle'"):
        run(states=1, predictors=["oracle"])


def test_validate_cli_writes_json_and_plots(tmp_path, capsys):
    out, plots = tmp_path / "v.json", tmp_path / "plots"
    argv = ["validate", "--states", "2", "--controller", "simultaneous", "--predictor", "all"]
    code = cli.main([*argv, "--repeats", "1", "--json", str(out), "--plots", str(plots)])
    assert code == 0
    doc = json.loads(out.read_text())
    assert [r["predictor"] for r in doc["results"]] == list(PREDICTORS)
    for r in doc["results"]:
        assert SUMMARY_KEYS <= set(r)
        assert r["controller"] == "simultaneous" and r["n_states"] == 2
    names = sorted(p.name for p in plots.iterdir())
    assert names == sorted(f"{k}_{p}.png" for k in ("errors", "compute") for p in PREDICTORS)
    assert "2/2 simultaneous" in capsys.readouterr().err  # the progress, one line a step here


@pytest.mark.parametrize(
    "args, message",
    [
        (["--states", "0"], "states must be an integer"),
        (["--controller", "pid"], "--controller: unknown 'pid'; allowed: joint_damping"),
        (["--predictor", "oracle"], "--predictor: unknown 'oracle'; allowed: constant_inertia"),
        (["--step", "-1"], "step must be ≥ 0.0001 s"),
        (["--repeats", "0"], "repeats must be an integer"),
        (["--scheme", "all"], "--scheme: unknown 'all'; allowed: start, midpoint"),
    ],
)
def test_validate_cli_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, message):
    out, plots = tmp_path / "v.json", tmp_path / "plots"
    code = cli.main(["validate", *args, "--json", str(out), "--plots", str(plots)])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and not plots.exists()


def test_validate_cli_rejects_a_json_path_in_a_missing_directory(tmp_path, capsys):
    out = tmp_path / "missing" / "v.json"
    assert cli.main(["validate", "--states", "1", "--json", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.parent.exists()


def test_the_campaign_runs_on_another_robot(lwr6, tmp_path):
    """A 6-joint arm without sweep defaults: the states sweep the middle of its joint ranges, and
    the exact predictor matches its own braking simulation."""
    model = lwr6(tmp_path)
    robot = Robot.load(model=model)
    Q, V = campaign_states(robot, 10)
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    assert Q.shape == (10, 6)
    np.testing.assert_allclose(Q.mean(axis=0), 0.5 * (lo + hi), atol=0.6 * 0.5 * (hi - lo).max())
    assert np.all(Q > lo + 0.3) and np.all(Q < hi - 0.3)
    (result,) = run(
        states=3, controllers=["simultaneous"], predictors=["exact"], repeats=1, model=model
    )
    assert result.final_error.shape == (3, 3)
    assert result.summary()["max_final_error_m"] < 1e-5


def test_validate_prints_and_writes_the_rows_warnings(tmp_path, capsys):
    """The Panda's constant-inertia prediction (limit_scale 0.5, docs/arms.md) misses the
    thesis' bound and, from one of these two states, never comes to rest; the LWR's
    varying-inertia one meets it."""
    out = tmp_path / "v.json"
    argv = ["validate", "--states", "2", "--controller", "simultaneous", "--repeats", "1"]
    panda = ["--robot", "package://drake_brake_models/panda_drive.urdf"]
    assert cli.main([*argv, *panda, "--predictor", "constant_inertia", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    (row,) = json.loads(out.read_text())["results"]
    codes = [w["code"] for w in row["warnings"]]
    assert codes == ["prediction_not_at_rest", "prediction_error_beyond_thesis"]
    for w in row["warnings"]:
        assert f"WARNING [{w['code']}]: {w['message']}" in printed
    assert cli.main([*argv, "--predictor", "varying_inertia", "--json", str(out)]) == 0
    assert "WARNING" not in capsys.readouterr().out
    assert json.loads(out.read_text())["results"][0]["warnings"] == []
