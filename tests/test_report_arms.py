"""The stopping report on any arm: its states inside the arm's limits, its extension measured
against the arm's own reach, the rated payload from the arm's defaults file, and a clear error for
a state it cannot build (drake_brake/report/grid.py)."""

import numpy as np
import pytest

from drake_brake.commands import cli
from drake_brake.errors import DrakeBrakeError
from drake_brake.report import ReportParams, measured_extension, report_rows
from drake_brake.report.grid import (
    extension_configuration,
    initial_velocity,
    shoulder_tilt,
    stretched_configuration,
)
from drake_brake.robot import MODELS_DIR, Robot

LWR = "package://drake_brake_models/lwr4plus_drive.urdf"
IIWA14 = "package://drake_brake_models/iiwa14_drive.urdf"
PANDA = "package://drake_brake_models/panda_drive.urdf"
EXTENSIONS = (0.33, 0.66, 1.0)


@pytest.fixture(scope="module", params=[LWR, IIWA14, PANDA])
def arm(request) -> Robot:
    return Robot.load(model=request.param)


@pytest.mark.parametrize(("model", "kg"), [(LWR, 7.0), (IIWA14, 14.0), (PANDA, 3.0)])
def test_the_rated_payload_is_the_arms_own(model, kg):
    assert ReportParams(model=model).rated_payload == kg
    assert ReportParams(model=model, rated_payload=1.5).rated_payload == 1.5


def test_every_state_is_inside_the_limits_at_its_extension(arm):
    tilt = shoulder_tilt(arm)
    for e in EXTENSIONS:
        q = extension_configuration(arm, e, tilt=tilt)
        arm.check_state(q, np.zeros(arm.n))
        assert measured_extension(arm, q) == pytest.approx(e, rel=1e-9)
        for direction in ("with_gravity", "against_gravity"):
            # Every joint at its speed limit, none but the shoulder towards a limit it is at.
            v = initial_velocity(arm.plant, arm, q, 1.0, direction)
            np.testing.assert_allclose(np.abs(v), arm.limits.velocity)
            at_upper = q >= arm.limits.position_upper - 1e-9
            at_lower = q <= arm.limits.position_lower + 1e-9
            others = np.arange(arm.n) != 1
            assert not np.any((v > 0) & at_upper & others)
            assert not np.any((v < 0) & at_lower & others)


@pytest.mark.parametrize(
    ("model", "reach", "tolerance"),
    [
        (LWR, 0.40 + 0.39 + 0.078, 1e-9),  # the data sheet's DH lengths past the shoulder
        (IIWA14, 1.306 - 0.36, 1e-9),  # the flange's height at q = 0 less the shoulder's
        (PANDA, 0.855, 0.005),  # Franka's data sheet: maximum reach 855 mm
    ],
)
def test_the_reach_is_the_stretched_arm_horizontal(model, reach, tolerance):
    robot = Robot.load(model=model)
    tilt = shoulder_tilt(robot)
    assert tilt.reach == pytest.approx(reach, abs=tolerance)
    assert tilt.nearest == pytest.approx(0.0, abs=1e-6)  # upright, over the base's axis
    q = extension_configuration(robot, 1.0, tilt=tilt)
    assert robot.ee_position(q)[2] < 0.4  # out level with the shoulder (0.31-0.36 m)
    if model != PANDA:  # straight at q = 0 (the Panda: below)
        np.testing.assert_array_equal(stretched_configuration(robot), np.zeros(robot.n))


def test_the_panda_is_stretched_inside_its_ranges():
    """Joint 4 cannot be 0 ([−3.0718, −0.0698] rad) and joint 6 at 0 folds the hand back: the
    stretched Panda bends both, and its longest arm is longer than q = 0 clipped."""
    robot = Robot.load(model=PANDA)
    q = stretched_configuration(robot)
    robot.check_state(q, np.zeros(7))
    assert q[3] < -0.0698 and q[5] > 1.0
    clipped = np.clip(np.zeros(7), robot.limits.position_lower, robot.limits.position_upper)
    shoulder = np.array([0.0, 0.0, 0.333])
    assert np.linalg.norm(robot.ee_position(q) - shoulder) > (
        np.linalg.norm(robot.ee_position(clipped) - shoulder) + 0.05
    )


def _lwr_variant(folder, *, shoulder_origin_rpy="0 0 0", shoulder_limits=None) -> str:
    """The drive-train LWR with its shoulder's zero turned (rpy of joint 2's origin) or its
    shoulder's range changed, with its defaults file, written into `folder`."""
    text = (MODELS_DIR / "lwr4plus_drive.urdf").read_text()
    old = '<origin xyz="0 0 0.2085" rpy="0 0 0"/>\n    <axis xyz="0 -1 0"/>'
    assert text.count(old) == 1
    text = text.replace(old, old.replace('rpy="0 0 0"', f'rpy="{shoulder_origin_rpy}"'))
    if shoulder_limits is not None:
        limit = 'lower="-2.0943951024" upper="2.0943951024" velocity="1.9198621772" effort="176"'
        assert text.count(limit) == 1
        lo, hi = shoulder_limits
        text = text.replace(limit, limit.replace("-2.0943951024", str(lo), 1).replace(
            'upper="2.0943951024"', f'upper="{hi}"'))  # fmt: skip
    (folder / "variant.urdf").write_text(text)
    defaults = (MODELS_DIR / "lwr4plus_drive.robot.yaml").read_text()
    (folder / "variant.robot.yaml").write_text(defaults)
    return str(folder / "variant.urdf")


def test_an_arm_stretched_out_at_zero_gets_its_extension_right(tmp_path):
    """An arm whose q = 0 holds it out horizontally (as a UR5's): 100 % is that horizontal arm at
    the shoulder's height, not the arm tilted from it by asin(1)."""
    robot = Robot.load(model=_lwr_variant(tmp_path, shoulder_origin_rpy="0 1.5707963267948966 0"))
    tilt = shoulder_tilt(robot)
    assert tilt.reach == pytest.approx(0.868, abs=1e-9)
    q = extension_configuration(robot, 1.0, tilt=tilt)
    assert q[1] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(robot.ee_position(q)[2], 0.3105, atol=1e-6)  # the shoulder's
    for e in EXTENSIONS:
        assert measured_extension(robot, extension_configuration(robot, e)) == pytest.approx(e)
    # upright is the highest pose among the nearest: the flange above the shoulder
    up = stretched_configuration(robot)
    up[1] = tilt.upright
    assert robot.ee_position(up)[2] > 1.0


def test_an_extension_the_arm_cannot_build_is_an_error(tmp_path, capsys):
    """A shoulder that cannot come upright (range [0.5, 2.0] rad): the flange is never nearer
    the axis than 0.868·sin(0.5) = 0.416 m, 47.9 % of the reach."""
    model = _lwr_variant(tmp_path, shoulder_limits=(0.5, 2.0))
    robot = Robot.load(model=model)
    assert extension_configuration(robot, 0.66) is not None
    with pytest.raises(
        DrakeBrakeError,
        match=r"report\.extensions: 0\.33 cannot be built on this arm: .* no closer than 0\.416 m"
        r" to the base's axis, 47\.9% of its 0\.868 m reach; allowed: \(0\.479, 1\]",
    ):
        extension_configuration(robot, 0.33)
    out = tmp_path / "report"
    assert cli.main(["report", "--robot", model, "--out", str(out)]) == 2
    assert "--extensions: 0.33 cannot be built" in capsys.readouterr().err
    assert not out.exists()


def test_a_rated_payload_neither_given_nor_in_the_defaults_is_an_error(tmp_path, capsys):
    model = _lwr_variant(tmp_path)
    defaults = tmp_path / "variant.robot.yaml"
    text = defaults.read_text()
    assert text.count("rated_payload: 7.0") == 1
    defaults.write_text(text.replace("rated_payload: 7.0", ""))
    with pytest.raises(DrakeBrakeError, match=r"report\.rated_payload: not given, and the defau"):
        ReportParams(model=model)
    assert ReportParams(model=model, rated_payload=2.0).rated_payload == 2.0
    out = tmp_path / "report"
    assert cli.main(["report", "--robot", model, "--out", str(out)]) == 2
    assert "--rated-payload: not given" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_a_report_on_the_iiwa_carries_its_payload_and_stays_in_its_limits():
    params = ReportParams(
        model=IIWA14, speeds=[1.0], payloads=[0.33], extensions=[0.66], laws=["simultaneous"]
    )
    rows = report_rows(params)
    robot = Robot.load(model=IIWA14)
    assert len(rows) == 2  # both shoulder directions
    for r in rows:
        assert r["payload_mass"] == pytest.approx(0.33 * 14.0)
        assert r["extension_measured"] == pytest.approx(0.66, rel=1e-9)
        robot.check_state(r["q0"], r["v0"])
        assert r["stopped"], r
