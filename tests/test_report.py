"""`drake-brake report`: every law against the time-optimal stop, a reported stop
re-simulated from its state file, and bad arguments."""

import json

import numpy as np
import pytest

from drake_brake.commands import cli
from drake_brake.report import (
    ReportParams,
    measured_extension,
    pick_state_row,
    replay,
    replayed,
    report_rows,
    write_report,
)
from drake_brake.report.grid import extension_configuration
from drake_brake.report.output import FILES
from drake_brake.robot import Robot

# The TOPP-RA reference's own error: the bisection brackets the shortest feasible path within a
# relative 1e-4 and Toppra checks the torques at 400 grid points; 1e-3 relative covers both.
SOLVER_TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def small():
    """Four states (one speed, one payload, two extensions, both shoulder directions), 3 laws."""
    params = ReportParams(speeds=[1.0], payloads=[0.33], extensions=[0.33, 0.66])
    return params, report_rows(params)


@pytest.mark.slow
def test_every_law_stops_no_faster_than_the_time_optimal_stop(small):
    _, rows = small
    compared = [r for r in rows if r["stopped"] and r["optimum_rest_time"] is not None]
    # Not vacuous: most of the grid's stops have a reference to compare with.
    assert len(compared) >= 8
    for r in compared:
        assert r["braking_time"] >= r["optimum_rest_time"] * (1 - SOLVER_TOLERANCE), r
        assert r["ratio"] == pytest.approx(r["braking_time"] / r["optimum_rest_time"])
    # Simultaneous braking stops every joint together, close to the optimum along the path.
    sim = [r["ratio"] for r in compared if r["law"] == "simultaneous"]
    assert len(sim) == 4 and max(sim) < 1.05


def test_stopping_is_reaction_plus_braking(small):
    params, rows = small
    for r in (r for r in rows if r["stopped"]):
        assert r["reaction_time"] == pytest.approx(params.latency + params.control_period)
        assert r["stopping_time"] == pytest.approx(r["reaction_time"] + r["braking_time"])
        np.testing.assert_allclose(
            r["reaction_joint"], np.abs(r["v0"]) * r["reaction_time"], rtol=1e-12
        )
        assert r["stopping_flange"] == pytest.approx(
            r["reaction_flange"] + r["braking_flange_path"]
        )
        # A path is never shorter than the straight line between its ends.
        assert r["braking_flange_path"] >= r["braking_flange_displacement"] - 1e-12


def test_a_reported_stop_is_reproduced_from_its_state_file(small, tmp_path):
    params, rows = small
    written = write_report(tmp_path, params, rows, "test")
    assert {FILES[k] for k in ("json", "csv", "page", "state")} <= {
        p.name for p in written.values()
    }
    row = pick_state_row(rows)
    log, state = replay(tmp_path / FILES["state"])
    again = replayed(log)
    assert state["q0"] == row["q0"] and state["braking"]["controller"] == row["law"]
    assert abs(again["braking_time"] - row["braking_time"]) <= 1e-3
    assert abs(again["braking_flange_path"] - row["braking_flange_path"]) <= 1e-3
    np.testing.assert_allclose(again["braking_joint"], row["braking_joint"], atol=1e-3)
    data = json.loads((tmp_path / FILES["json"]).read_text())
    assert len(data["rows"]) == len(rows)


def test_the_extension_is_the_flanges_horizontal_reach_fraction():
    robot = Robot.load(model=ReportParams().model)
    for e in (0.33, 0.66, 1.0):
        assert measured_extension(robot, extension_configuration(robot, e)) == pytest.approx(e)


@pytest.mark.parametrize(
    "args, field",
    [
        (["--speeds", "0.5,1.5"], "--speeds"),
        (["--payloads", "abc"], "--payloads"),
        (["--laws", "nonsense"], "--laws"),
        (["--directions", "sideways"], "--directions"),
        (["--limit-scale", "0"], "--limit-scale"),
        (["--latency", "-1"], "--latency"),
        (["--robot", "no/such/robot.urdf"], "--robot"),
    ],
)
def test_bad_input_exits_2_naming_the_field_and_writes_nothing(tmp_path, capsys, args, field):
    out = tmp_path / "report"
    assert cli.main(["report", "--out", str(out), *args]) == 2
    assert field in capsys.readouterr().err
    assert not out.exists()


def test_an_out_that_is_a_file_exits_2(tmp_path, capsys):
    out = tmp_path / "file"
    out.write_text("")
    assert cli.main(["report", "--out", str(out)]) == 2
    assert "--out" in capsys.readouterr().err


def test_the_command_replays_a_state_file(small, tmp_path, capsys):
    params, rows = small
    write_report(tmp_path, params, rows, "test")
    assert cli.main(["report", "--replay", str(tmp_path / FILES["state"])]) == 0
    printed = capsys.readouterr().out
    assert f"braking_time: reported {pick_state_row(rows)['braking_time']}" in printed
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert cli.main(["report", "--replay", str(bad)]) == 2
    assert "--replay" in capsys.readouterr().err
