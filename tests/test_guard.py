"""Guard (guard/guard.py), its replay (guard/replay.py) and `drake-brake guard`
(commands/guard.py): the SafetyLayer between a user's controller and a simulated iiwa on
memq://, in simulated time (tests/iiwa_station.py)."""

import numpy as np
import pytest
from iiwa_station import DURATION, run_station
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from drake_brake.commands.cli import main as cli
from drake_brake.errors import DrakeBrakeError
from drake_brake.guard import Guard, GuardParams
from drake_brake.guard.message_monitor import BAD_STATUS, STATUS_TIMEOUT
from drake_brake.guard.replay import format_replay, replay
from drake_brake.scenario import load_scenario

SCENARIO = "iiwa14_sphere"
RUN = DURATION + 0.3  # s: the user's line into the sphere, and after


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIO)


@pytest.fixture(scope="module")
def unguarded(scenario, tmp_path_factory):
    """The user's controller alone on IIWA_COMMAND, its messages recorded in a log."""
    log = tmp_path_factory.mktemp("guard") / "unguarded.lcmlog"
    result = run_station(scenario, DrakeLcm("memq://"), guard=False, duration=RUN, log_path=log)
    return result, log


@pytest.fixture(scope="module")
def guarded(scenario):
    return run_station(scenario, DrakeLcm("memq://"), guard=True, duration=RUN)


def test_without_the_guard_the_user_drives_the_arm_into_the_sphere(unguarded):
    result, _ = unguarded
    assert result["min_distance_m"] < -0.05  # through the sphere, not grazing it


def test_with_the_guard_between_them_the_arm_stops_short(guarded, scenario):
    assert guarded["fired"] == 1.0 and guarded["braking"] == 1.0
    assert guarded["fault"] == 0.0 and guarded["fault_text"] == ""  # the trigger, not a fault
    assert 0.0 < guarded["min_distance_m"] <= scenario.threshold
    # A command every millisecond from the first status and command on (a tick or two each).
    assert RUN / 1e-3 - 5 <= guarded["commands"] <= RUN / 1e-3 + 1


def test_a_status_slower_than_its_timeout_brakes_and_silences_the_guard(scenario):
    params = GuardParams(status_timeout=0.01)
    result = run_station(
        scenario, DrakeLcm("memq://"), guard=True, duration=0.1, params=params,
        status_period=0.02,
    )  # fmt: skip
    assert result["fault"] == STATUS_TIMEOUT and result["braking"] == 1.0
    assert result["publish"] == 0.0
    assert "no valid status: none for 0.011" in result["fault_text"]
    assert 0 < result["commands"] <= 12  # from the first status until the silence


def test_replay_says_where_the_guard_would_have_braked(unguarded, scenario):
    run, log = unguarded
    first_contact = run["time"][np.argmax(run["distance"] < 0)]
    result = replay(log, scenario)
    assert result.fired_at is not None and result.fault == ""
    assert 0.0 < result.braked_at < first_contact
    assert result.braked_at == pytest.approx(result.fired_at, abs=2e-3)
    assert result.predicted_distance <= scenario.threshold < result.distance
    assert result.statuses >= round(result.braked_at / 1e-3) and result.commands > 0
    text = format_replay(result, log)
    assert f"would have braked at t = {result.braked_at:.4f} s" in text
    assert "the trigger fired" in text


def test_replay_of_a_log_without_the_status_channel_names_it(unguarded, scenario):
    _, log = unguarded
    with pytest.raises(DrakeBrakeError, match=r"no message on the status channel 'ARM_STATUS' "
                       r"\(channels in it: IIWA_COMMAND_NOMINAL, IIWA_STATUS\)"):  # fmt: skip
        replay(log, scenario, GuardParams(status_channel="ARM_STATUS"))


def test_the_command_replays_a_log(unguarded, capsys):
    _, log = unguarded
    assert cli(["guard", "--scenario", SCENARIO, "--replay", str(log)]) == 0
    out = capsys.readouterr().out
    assert "the guard would have braked at t = " in out and "the trigger fired" in out


def test_the_command_runs_live_for_its_duration(capsys):
    argv = ["guard", "--scenario", SCENARIO, "--lcm-url", "memq://", "--duration", "0.02"]
    assert cli(argv) == 0
    out = capsys.readouterr().out
    assert "publishing IIWA_COMMAND every 1 ms" in out and "did not brake" in out


@pytest.mark.parametrize(
    "argv, said",
    [
        ([], "the following arguments are required: --scenario"),
        (["--status-timeout", "0"], "--status-timeout: must be a number of seconds in [0.002, 1]"),
        (["--command-timeout", "nan"], "--command-timeout: must be a number of seconds"),
        (["--command-timeout", "x"], "argument --command-timeout: invalid float value: 'x'"),
        (
            ["--status-channel", "IIWA_COMMAND"],
            "--command-channel: 'IIWA_COMMAND' is also the status channel",
        ),  # fmt: skip
        (["--nominal-channel", "A B"], "--nominal-channel: must be an LCM channel name"),
        (["--lcm-url", "bogus://x"], "--lcm-url: 'bogus://x' is not an LCM URL"),
        (
            ["--lcm-url", "udpm://1.2.3.4:7667"],
            "--lcm-url: 'udpm://1.2.3.4:7667' needs a multicast",
        ),
        (["--duration", "-1"], "--duration: must be a number of seconds > 0"),
        (["--replay", "missing.lcmlog"], "--replay: no such file 'missing.lcmlog'"),
        (["--replay", "LOG", "--lcm-url", "memq://"], "--lcm-url: not used with --replay"),
    ],
)
def test_bad_input_exits_2_naming_the_flag(argv, said, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "LOG").write_bytes(b"\xed\xa1\xda\x01")
    scenario = [] if not argv else ["--scenario", SCENARIO]
    assert cli(["guard", *scenario, *argv]) == 2
    err = capsys.readouterr().err
    assert said in err and "Traceback" not in err


def test_a_file_that_is_not_a_log_is_refused(tmp_path, capsys):
    text = tmp_path / "notes.lcmlog"
    text.write_text("not a log\n")
    assert cli(["guard", "--scenario", SCENARIO, "--replay", str(text)]) == 2
    assert "is not an LCM log" in capsys.readouterr().err


def test_bytes_that_are_not_a_status_brake_the_guard(scenario):
    lcm = DrakeLcm("memq://")
    guard = Guard(scenario=scenario, lcm=lcm)
    simulator = Simulator(guard)
    simulator.AdvanceTo(0.003)
    lcm.Publish("IIWA_STATUS", b"not a status")
    simulator.AdvanceTo(0.006)  # no exception out of the subscriber: a fault
    context = guard.GetMyContextFromRoot(simulator.get_context())
    assert guard.GetOutputPort("fault").Eval(context)[0] == BAD_STATUS
    assert guard.GetOutputPort("braking").Eval(context)[0] == 1.0
    assert "12 bytes that are not an lcmt_iiwa_status" in guard.fault_text(simulator.get_context())
