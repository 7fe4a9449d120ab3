"""The command line: dispatch, and unwritable output paths refused before any run."""

import os
import signal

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
        (["campaign", "--n", "1", "--serial", "--out", UNWRITABLE], "--out"),
    ],
)
def test_unwritable_output_exits_2_naming_the_flag(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # any default output would land here
    assert cli.main(argv) == 2
    assert f"error: {flag}: cannot write under '/proc'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


LONG_NAME = "x" * 300


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--no-plots"],
        ["report", "--quick"],
        ["campaign", "--n", "1", "--serial"],
    ],
)
@pytest.mark.parametrize(
    "out, message",
    [
        ("loop", "--out: 'loop' is a symlink loop; give a folder path"),
        ("file", "--out: 'file' exists and is not a folder"),
        ("file/out", "--out: cannot make 'file/out': 'file' is a file, not a folder"),
        (LONG_NAME, "--out: 'xxxxxxxxxxxxxxxxxxxx…(300 characters)' is a name too long"),
        (f"{LONG_NAME}/out", "--out: 'xxxxxxxxxxxxxxxxxxxx…(300 characters)/out' is a name too"),
    ],
)
def test_a_bad_out_exits_2_before_the_run(command, out, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "loop").symlink_to("loop")
    (tmp_path / "file").write_text("")
    assert cli.main([*command, "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "loop"]


@pytest.mark.parametrize("flag", ["--json", "--plots"])
def test_validate_refuses_an_output_in_a_symlink_loop(flag, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "loop").symlink_to("loop")
    assert cli.main(["validate", "--states", "1", flag, "loop"]) == 2
    kind = "file" if flag == "--json" else "folder"
    assert (
        capsys.readouterr().err == f"error: {flag}: 'loop' is a symlink loop; give a {kind} path\n"
    )
    assert [p.name for p in tmp_path.iterdir()] == ["loop"]


def test_check_writable(tmp_path):
    common.check_writable(tmp_path / "new" / "deeper", "--out", folder=True)  # creatable
    common.check_writable(tmp_path / "x.json", "--json", folder=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(DrakeBrakeError, match="--out: .* exists and is not a folder"):
        common.check_writable(tmp_path / "file", "--out", folder=True)
    with pytest.raises(DrakeBrakeError, match="--json: .* is a folder"):
        common.check_writable(tmp_path, "--json", folder=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # nothing created


@pytest.mark.parametrize(
    "signum, said",
    [
        (signal.SIGTERM, "terminated (SIGTERM): nothing written\n"),
        (signal.SIGINT, "interrupted (SIGINT): nothing written\n"),
    ],
)
@pytest.mark.slow
def test_a_killed_run_leaves_no_temp_folder_and_no_output(tmp_path, signum, said):
    """SIGTERM (what `timeout` and a scheduler send) or SIGINT (Ctrl-C) mid-run: the command
    ends with 128 + the signal, says so in one line, and leaves neither a drake_brake_* temp
    folder nor a half-written --out. The run is a long one: it reports its progress on stderr
    first."""
    import subprocess
    import sys

    temp, out = tmp_path / "tmp", tmp_path / "out"
    temp.mkdir()
    argv = ["simulate", "--scenario-text", "{duration: 1000.0, braking_enabled: false}"]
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
        process.send_signal(signum)
        err = process.stderr.read()
        assert process.wait(timeout=120) == 128 + signum
    finally:
        process.kill()
    assert err.endswith(said) and "Traceback" not in err, err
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


def _inputs(folder):
    """Bad scenario files, each (name, bytes); a FIFO and a folder."""
    from drake_brake.scenario import MAX_SCENARIO_BYTES

    os.mkfifo(folder / "fifo")
    (folder / "folder").mkdir()
    files = {
        "big.yaml": b"name: big\n" + b"#" * (MAX_SCENARIO_BYTES - 10) + b"\n",
        "binary.yaml": b"\x7fELF\x02\x01\x01\x00\xd0\xff",
        "latin1.yaml": "name: caf\xe9\n".encode("latin-1"),
        "nul.yaml": b"name: a\x00b\n",
        "empty.yaml": b"",
        "comments.yaml": b"# a scenario\n\n   # nothing else\n",
        "duplicate.yaml": b"name: one\nthreshold: 0.1\nthreshold: 0.2\n",
    }
    for name, data in files.items():
        (folder / name).write_bytes(data)
    return folder


# Each: the arguments after `simulate` ({inputs}: the bad files' folder), the message.
BAD_INPUT = [
    (["{inputs}/binary.yaml"], "is not a UTF-8 text file (byte 0xd0 at offset 8)"),
    (["{inputs}/latin1.yaml"], "is not a UTF-8 text file (byte 0xe9 at offset 9)"),
    (["{inputs}/nul.yaml"], "is a binary file (a NUL byte at offset 7)"),
    (["{inputs}/empty.yaml"], "empty.yaml: empty (no keys, only blanks or comments)"),
    (["{inputs}/comments.yaml"], "comments.yaml: empty (no keys, only blanks or comments)"),
    (["{inputs}/duplicate.yaml"], "threshold: duplicate key (line 3, first on line 2)"),
    (["{inputs}"], "is a folder; give a scenario YAML file"),
    (
        ["--scenario-text", "{threshold: 0.1, threshold: 0.2}"],
        "--scenario-text: threshold: duplicate key",
    ),
    (
        ["--scenario-text", 'threshold: "0.1"'],
        "threshold: must be a number, got '0.1'; a quoted value is a string",
    ),
    (["--scenario-text", "predictor: {step: '1e-3'}"], "predictor.step: must be a number"),
    (["--out", ""], "--out: must be a path, got ''"),
    (["--json", " "], "--json: must be a path, got ' '"),
    (["--sweep-threshold", "0.05,,0.1"], "--sweep-threshold: entry 2 of '0.05,,0.1' is empty"),
    (["--sweep-threshold", "0.05,0.0501"], "thresholds must differ by at least 1 mm"),
    (["--sweep-threshold", "1e308"], "every threshold ε must be in [0, 100] m, got '1e308'"),
    (
        ["--sweep-threshold", "-0.1,0.05"],
        "--sweep-threshold: needs a value; '-0.1,0.05' reads as an option (write "
        "--sweep-threshold=-0.1,0.05 for a value that starts with '-')",
    ),
    (["--sweep-threshold=-0.1,0.05"], "every threshold ε must be in [0, 100] m, got '-0.1,0.05'"),
    (
        ["--scenario-text", "scene: {obstacles: [!Sphere {radius: 1.0e308}]}"],
        "scene.obstacles[0].radius must be in (0, 100] m, got 1e+308",
    ),
    (["{inputs}/big.yaml"], "big.yaml' has 1,000,001 bytes; at most 1,000,000 allowed"),
    (["--scenario-text", "#" * 1_000_001], "--scenario-text: 1,000,001 bytes; at most 1,000,000"),
    (["/dev/zero"], "scenario: '/dev/zero' is a character device; give a scenario YAML file"),
    (["{inputs}/fifo"], "fifo' is a named pipe (FIFO); give a scenario YAML file"),
    (
        ["--scenario-text", "robot: {model: /dev/zero}"],
        "robot model: '/dev/zero' is a character device; give a URDF (.urdf) or SDFormat",
    ),
    (["--scenario-text", "robot: {model: {inputs}/fifo}"], "fifo' is a named pipe (FIFO); give a"),
    (["--scenario-text", "robot: {model: {inputs}/folder}"], "folder' is a folder; give a URDF"),
    (
        ["--scenario-text", "robot: {model: {inputs}/broken.urdf}"],
        "robot model: cannot parse '{inputs}/broken.urdf': {inputs}/broken.urdf:1: error: "
        "Failed to parse XML file",
    ),
    (["--scenario-text", "control_period: 1.0e-7"], "control_period must be in [0.0001, 0.1] s"),
    (
        ["--scenario-text", "control_period: 0.1"],
        "control_period = 0.1 s conflicts with motion.frequency = 30 rad/s (must be ≤ 0.5 / "
        "control_period = 5 rad/s); hold.frequency = 200 rad/s (must be ≤ 0.5 / control_period "
        "= 5 rad/s); visualization.ghost_period = 0.01 s (must be ≥ control_period): with their "
        "values, control_period must be in [0.0001, 0.0025] s",
    ),
    (
        ["--scenario-text", "predictor: {step: 1.0e-9}"],
        "predictor.step must be ≥ 0.0001 s (finer steps make a prediction last hours), got 1e-09",
    ),
    (
        ["--scenario-text", "simulator: {max_step_size: 1.0e-9}"],
        "simulator.max_step_size must be ≥ 1e-06 s",
    ),
    (
        ["--scenario-text", "robot: {model: {inputs}/continuous.urdf}"],
        "robot model: every joint needs finite position limits (<limit lower=... upper=...>, "
        "not a continuous joint); position 6 has [-inf, inf] rad",
    ),
]


@pytest.mark.parametrize("args, message", BAD_INPUT)
def test_bad_input_exits_2_names_the_field_and_writes_nothing(
    args, message, tmp_path_factory, tmp_path, capsys, monkeypatch
):
    from pathlib import Path

    inputs = _inputs(tmp_path_factory.mktemp("inputs"))
    urdf = (Path(__file__).parents[1] / "models" / "lwr4plus.urdf").read_text()
    urdf = urdf.replace(
        '<joint name="lwr_a7" type="revolute">', '<joint name="lwr_a7" type="continuous">'
    )
    (inputs / "continuous.urdf").write_text(
        urdf.replace(
            'lower="-2.9670597284" upper="2.9670597284" velocity="3.2114058237"',
            'velocity="3.2114058237"',
        )
    )
    models = Path(__file__).parents[1] / "models"
    (inputs / "continuous.robot.yaml").write_text((models / "lwr4plus.robot.yaml").read_text())
    (inputs / "broken.urdf").write_text(urdf[: len(urdf) // 2])  # and no broken.robot.yaml
    monkeypatch.chdir(tmp_path)  # where --out '' would have written
    argv = [a.replace("{inputs}", str(inputs)) for a in args]
    flags = [] if "--out" in args or "--json" in args else ["--out", "out", "--json", "s.json"]
    assert cli.main(["simulate", *argv, *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message.replace("{inputs}", str(inputs)) in err, err
    assert err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_validate_refuses_a_step_that_would_not_finish(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["validate", "--step", "1e-7", "--states", "1"]) == 2
    assert (
        "error: step must be ≥ 0.0001 s (finer steps make a prediction last hours), got 1e-07"
        in (capsys.readouterr().err)
    )


def test_messages_show_plain_numbers():
    import numpy as np

    from drake_brake.checks import check_vector, require

    with pytest.raises(DrakeBrakeError, match=r"got \[0\.5, 1\.0\]$"):
        check_vector("x", [np.float64(0.5), np.float64(1.0)])
    with pytest.raises(DrakeBrakeError, match=r"x must be > 0, got -1\.5$"):
        require(False, "x must be > 0", np.float64(-1.5))


def test_a_new_run_leaves_none_of_the_previous_runs_outputs(tmp_path):
    out = tmp_path / "out"
    (out / "eps_0.050").mkdir(parents=True)
    for stale in ("distance.png", "joints.png", "eps_0.050/ee_path.png", "mine.txt"):
        (out / stale).write_text("from before")
    argv = ["simulate", "--no-plots", "--scenario-text", "duration: 0.02", "--out", str(out)]
    assert cli.main(argv) == 0
    names = sorted(p.name for p in out.iterdir())
    # The user's own file stays; the previous run's plots and its sweep folder are gone.
    assert names == [
        "mine.txt",
        "recording.html",
        "scenario.yaml",
        "summary.json",
        "trajectory.npz",
    ]


@pytest.mark.parametrize(
    "override, field, warning",
    [
        (
            "scene: {obstacles: [!Sphere {radius: 0.3, center: [0, 0, 0.8]}]}",
            "starts_in_collision",
            "WARNING: the arm starts in collision (-0.0119 m)",
        ),
        (
            "threshold: 0.8",
            "starts_within_threshold",
            "WARNING: the arm starts within ε (0.3923 m ≤ 0.8 m): the trigger fires at once",
        ),
    ],
)
def test_a_degenerate_start_is_warned_and_flagged(override, field, warning):
    from drake_brake.runner import format_summary, run
    from drake_brake.scenario import load_scenario

    s = run(load_scenario("sphere", override=f"{{{override}, duration: 0.02}}")).summary
    assert s[field] and warning in format_summary(s)
    assert s["starts_within_threshold"]  # in collision is within ε too


def test_a_normal_start_is_not_flagged_and_the_unmeasured_base_is_named():
    from drake_brake.runner import format_summary, run
    from drake_brake.scenario import load_scenario

    s = run(load_scenario("sphere", override="duration: 0.02")).summary
    assert not s["starts_in_collision"] and not s["starts_within_threshold"]
    assert s["initial_distance_m"] == pytest.approx(0.3923, abs=1e-4)
    # The base is welded to the world: the plant filters it against the anchored obstacles.
    assert s["unmonitored_bodies"] == ["lwr_link_0"]
    assert "not measured: lwr_link_0" in format_summary(s) and "WARNING" not in format_summary(s)


def test_a_run_into_an_out_another_run_holds_is_refused(tmp_path, capsys):
    """Two runs into one --out: the second is refused before it simulates, and leaves the
    first one's folder as it is (before the lock, both ended 0 and one's outputs vanished)."""
    from drake_brake.commands.common import output_lock

    out = tmp_path / "out"
    argv = ["simulate", "--no-plots", "--scenario-text", "duration: 0.02", "--out", str(out)]
    with output_lock(out, "--out"):  # what the first run holds while it runs
        (out / "summary.json").write_text("the first run's")
        assert cli.main(argv) == 2
        assert [p.name for p in out.iterdir()] == ["summary.json"]
    assert capsys.readouterr().err == (
        f"error: --out: another run is writing into '{out}'; wait for it to end or give "
        "another --out\n"
    )
    assert (out / "summary.json").read_text() == "the first run's"


def test_without_meshcat_a_run_starts_no_announced_meshcat(tmp_path, caplog, capsys):
    """The recording's Meshcat says nothing (it serves no one); --meshcat's says where it is."""
    import logging

    from drake_brake.commands.simulate import _meshcat

    argv = ["simulate", "--no-plots", "--scenario-text", "duration: 0.02", "--out", str(tmp_path)]
    with caplog.at_level(logging.INFO, logger="drake"):
        assert cli.main(argv) == 0
        assert (tmp_path / "recording.html").is_file()
        assert not [r for r in caplog.records if "Meshcat" in r.getMessage()]
        live = _meshcat(live=True)
    assert [r.getMessage() for r in caplog.records] == [
        f"Meshcat listening for connections at {live.web_url()}"
    ]
    assert live.web_url().startswith("http://localhost:")  # never on every interface


def test_no_recording_starts_no_meshcat(tmp_path, monkeypatch):
    from drake_brake.commands import simulate

    def refused(**kwargs):
        raise AssertionError("a Meshcat was started")

    monkeypatch.setattr(simulate, "_meshcat", refused)
    argv = ["--no-plots", "--no-recording", "--scenario-text", "duration: 0.02", "--out"]
    assert simulate.main([*argv, str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "scenario.yaml",
        "summary.json",
        "trajectory.npz",
    ]


@pytest.mark.slow
def test_a_campaign_that_keeps_no_scenario_says_why_and_writes_nothing(tmp_path, capsys):
    """ε = 1.5 m: every candidate starts within it (or has its obstacle at the base)."""
    from drake_brake.scenario import DIAGRAMS_DIR

    template = tmp_path / "wide.yaml"
    text = (DIAGRAMS_DIR / "sphere.yaml").read_text()
    template.write_text(text.replace("threshold: 0.05", "threshold: 1.5"))
    out = tmp_path / "out"
    argv = ["campaign", "--n", "1", "--serial", "--template", str(template), "--out", str(out)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert err.startswith(
        f"error: --template: no scenario could be drawn from '{template}': all 200 candidates "
        "were dropped ("
    )
    assert "starts within ε (+ margin) or in collision" in err
    assert err.endswith("); give another template (or --seed)")
    assert not out.exists()


def test_report_help_describes_its_lists(capsys):
    from drake_brake.braking import law_names
    from drake_brake.report.grid import DIRECTIONS

    with pytest.raises(SystemExit) as exit:
        cli.main(["report", "--help"])
    assert exit.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"--laws LAWS comma-separated, of: {', '.join(law_names())}" in text
    assert f"--directions DIRECTIONS comma-separated, of: {', '.join(DIRECTIONS)}" in text
    assert "--speeds SPEEDS comma-separated fractions of every joint's velocity limit" in text
    assert "issue" not in text


@pytest.mark.parametrize(
    "name, kind",
    [("/dev/zero", "a character device"), ("fifo", "a named pipe (FIFO)"), ("gone", "missing")],
)
def test_report_replay_names_what_is_not_a_state_file(name, kind, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.mkfifo("fifo")  # reading it would wait for a writer for ever
    assert cli.main(["report", "--replay", name]) == 2
    assert capsys.readouterr().err == (
        f"error: --replay: '{name}' is {kind}; give a report's stop.json\n"
    )
