"""`drake-brake figures`: the four PNG files, the runs behind them, and bad arguments."""

import numpy as np
import pytest

from drake_brake.commands import cli, figures
from drake_brake.errors import DrakeBrakeError
from drake_brake.metrics import chattering

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def logs():
    return figures.run(limit_scale=0.3)


def test_figures_command_writes_the_four_pngs(tmp_path, capsys):
    out = tmp_path / "figs"
    assert cli.main(["figures", "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    # Exactly the four figures: no scratch directory left behind.
    assert names == sorted(figures.FILES.values())
    for name in names:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        assert len(data) > 10_000
    printed = capsys.readouterr().out.split()
    assert printed == [str(out / name) for name in figures.FILES.values()]


def test_run_starts_every_controller_at_the_state_at_max_velocity(logs, robot):
    assert list(logs) == list(figures.RUNS)
    for log in logs.values():
        np.testing.assert_allclose(log.q[0], figures.typical_pose(figures.Robot.load()))
        np.testing.assert_allclose(log.v[0], robot.limits.velocity)


def test_run_applies_the_limit_scale(logs, robot):
    for name, log in logs.items():
        ratio = np.max(np.abs(log.tau) / robot.limits.effort)
        assert ratio <= 0.3 + 1e-12, name
        # Braking from maximum velocity saturates at least one joint's scaled limit.
        assert ratio > 0.29, name


def test_figures_show_the_contrast_the_thesis_draws(logs, robot, dynamics):
    # What figs. 3.7 and 3.9 are about: plain bang-bang braking keeps switching at low velocity,
    # and both smoothings stop it; joint damping (fig. 3.1) is smooth but slower.
    def chatter(name):
        return chattering(logs[name], dynamics, 0.3 * robot.limits.effort)

    assert chatter("simultaneous") > 10
    assert chatter("small_region") == 0
    assert chatter("oscillation_check") == 0
    assert chatter("joint_damping") == 0
    assert logs["joint_damping"].stop_time > logs["oscillation_check"].stop_time


@pytest.mark.parametrize(
    "args, message",
    [
        (["--limit-scale", "2"], r"--limit-scale must be in \(0, 1\], got 2"),
        (["--limit-scale", "0"], r"--limit-scale must be in \(0, 1\], got 0"),
        (["--state", "0", "0", "0", "3", "0", "0", "0"], r"q\[3\] = 3 rad is outside the joint"),
        (["--state", "0", "0.5"], r"--state needs 7 joint positions"),
        (["--state", "0", "0", "0", "nan", "0", "0", "0"], r"q must be finite"),
        (["--bogus"], r"unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "figs"
    assert cli.main(["figures", "--out", str(out), *args]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    with pytest.raises(DrakeBrakeError, match=message):
        figures.main(["--out", str(out), *args])


def test_out_must_be_a_directory(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("keep me")
    with pytest.raises(DrakeBrakeError, match="--out: .* exists and is not a folder"):
        figures.main(["--out", str(path)])
    assert path.read_text() == "keep me"


def test_figures_brake_another_robot_from_its_own_pose(lwr6, tmp_path):
    model = lwr6(tmp_path)
    logs = figures.run(limit_scale=0.5, model=model)
    for log in logs.values():
        assert log.q.shape[1] == 6
        np.testing.assert_allclose(log.q[0], [0.0, 0.5, 0.0, -1.2, 0.0, 0.8])  # lwr6.robot.yaml
