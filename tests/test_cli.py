"""The command line: dispatch, and unwritable output paths refused before any run."""

import pytest

from drake_brake.commands import cli, common
from drake_brake.errors import DrakeBrakeError

# Nothing can create files in /proc, not even root (who passes every permission check).
UNWRITABLE = "/proc/drake_brake_test"


def test_help_lists_the_commands(capsys):
    assert cli.main(["--help"]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in cli.COMMANDS)


def test_unknown_command_exits_2(capsys):
    assert cli.main(["simualte"]) == 2
    assert "unknown command 'simualte'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["simulate", "--json", f"{UNWRITABLE}.json"], "--json"),
        (["simulate", "--out", UNWRITABLE], "--out"),
        (["validate", "--states", "1", "--json", f"{UNWRITABLE}.json"], "--json"),
        (["validate", "--states", "1", "--plots", UNWRITABLE], "--plots"),
        (["figures", "--out", UNWRITABLE], "--out"),
    ],
)
def test_unwritable_output_exits_2_naming_the_flag(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # any default output would land here
    assert cli.main(argv) == 2
    assert f"error: {flag}: cannot write under '/proc'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_check_writable(tmp_path):
    common.check_writable(tmp_path / "new" / "deeper", "--out", folder=True)  # creatable
    common.check_writable(tmp_path / "x.json", "--json", folder=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(DrakeBrakeError, match="--out: .* exists and is not a folder"):
        common.check_writable(tmp_path / "file", "--out", folder=True)
    with pytest.raises(DrakeBrakeError, match="--json: .* is a folder"):
        common.check_writable(tmp_path, "--json", folder=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # nothing created


def test_a_killed_run_leaves_no_temp_folder_and_no_output(tmp_path):
    """SIGTERM (what `timeout` and a scheduler send) mid-run: the command ends with 128 + 15,
    says so, and leaves neither a drake_brake_* temp folder nor a half-written --out. The run
    is a long one: it reports its progress on stderr first."""
    import os
    import signal
    import subprocess
    import sys

    temp, out = tmp_path / "tmp", tmp_path / "out"
    temp.mkdir()
    argv = ["simulate", "--scenario-text", "{duration: 1.0e6, braking_enabled: false}"]
    process = subprocess.Popen(
        [sys.executable, "-m", "drake_brake.commands.cli", *argv, "--no-plots", "--out", str(out)],
        env={**os.environ, "TMPDIR": str(temp)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for line in process.stderr:  # the first progress line, after 10 s of the run
            if "s simulated" in line:
                break
        process.send_signal(signal.SIGTERM)
        err = process.stderr.read()
        assert process.wait(timeout=120) == 128 + signal.SIGTERM
    finally:
        process.kill()
    assert "terminated (SIGTERM): nothing written" in err
    assert list(temp.iterdir()) == [] and not out.exists()


def test_a_long_run_reports_its_progress():
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    seen = []
    scenario = load_scenario("sphere", override="{braking_enabled: false, duration: 0.05}")
    run(scenario, progress=lambda t, wall: seen.append((t, wall)), progress_every=0.0)
    times = [t for t, _ in seen]
    assert len(times) >= 50 and times == sorted(times) and 0.0 <= times[0] < times[-1] <= 0.05
    assert all(wall >= 0 for _, wall in seen)


def test_show_progress_line(capsys):
    from drake_brake.commands.simulate import _show_progress
    from drake_brake.scenario import load_scenario

    _show_progress(load_scenario("sphere", override="duration: 1000"), "", 10.0, 20.0)
    assert capsys.readouterr().err == (
        "  sphere: 10.000 of 1000 s simulated (1.0 %) in 20 s; at most 1.98e+03 s to go "
        "(a braked run ends sooner)\n"
    )
