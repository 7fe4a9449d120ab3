"""The LWR4+ model: clean parsing, actuators, data-sheet limits and kinematics, state checks."""

import logging
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import (
    DEFAULT_MODEL,
    Robot,
    add_robot,
    exclude_self_collisions,
    make_parser,
    resolve_model_path,
)

# A URDF that Drake accepts with a warning (it ignores joint friction): the negative control.
_WARNING_URDF = """<?xml version="1.0"?>
<robot name="warns">
  <link name="a"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><dynamics friction="2"/></joint>
</robot>
"""


def _strict_parse(path: str) -> MultibodyPlant:
    plant = MultibodyPlant(time_step=0.0)
    parser = make_parser(plant)
    parser.SetStrictParsing()  # every parser warning becomes an error
    parser.AddModels(path)
    return plant


def test_model_parses_strictly(data_sheet):
    plant = _strict_parse(str(resolve_model_path(DEFAULT_MODEL)))
    assert all(plant.HasJointNamed(name) for name in data_sheet.joint_names)
    assert plant.num_actuators() == 7


def test_strict_parsing_catches_warnings(tmp_path):
    """The check above can fail: a model Drake warns about is rejected."""
    path = tmp_path / "warns.urdf"
    path.write_text(_WARNING_URDF)
    with pytest.raises(RuntimeError, match="friction"):
        _strict_parse(str(path))


def test_load_logs_no_warnings(caplog, tmp_path):
    with caplog.at_level(logging.WARNING, logger="drake"):
        Robot.load()
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []
    # The capture works: the warning model is logged.
    path = tmp_path / "warns.urdf"
    path.write_text(_WARNING_URDF)
    with caplog.at_level(logging.WARNING, logger="drake"):
        add_robot(MultibodyPlant(time_step=0.0), model=str(path), base_frame="a")
    assert any("friction" in r.getMessage() for r in caplog.records)


def test_every_joint_has_an_actuator(robot, data_sheet):
    names, effort = data_sheet.joint_names, data_sheet.effort_limit_nm
    plant = robot.plant
    assert plant.num_actuators() == 7
    actuated = {}
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        actuated[actuator.joint().name()] = actuator
    assert sorted(actuated) == names
    for i, name in enumerate(names):
        # Actuation input i drives the joint whose velocity is v[i].
        assert actuated[name].input_start() == i
        assert plant.GetJointByName(name).velocity_start() == i
        assert actuated[name].effort_limit() == pytest.approx(effort[i], rel=1e-12)


def test_limits_match_data_sheet(robot, data_sheet):
    limits = robot.limits
    q_max = np.deg2rad(data_sheet.position_limit_deg)
    np.testing.assert_allclose(limits.position_upper, q_max, rtol=1e-9)
    np.testing.assert_allclose(limits.position_lower, -q_max, rtol=1e-9)
    v_max = np.deg2rad(data_sheet.velocity_limit_deg_s)
    np.testing.assert_allclose(limits.velocity, v_max, rtol=1e-9)
    np.testing.assert_allclose(limits.effort, data_sheet.effort_limit_nm, rtol=1e-12)
    # The plant itself holds them too (what a discrete plant or an optimiser would use).
    np.testing.assert_allclose(robot.plant.GetVelocityLowerLimits(), -limits.velocity)
    np.testing.assert_allclose(robot.plant.GetEffortLowerLimits(), -data_sheet.effort_limit_nm)


def _dh_flange_position(q: np.ndarray) -> np.ndarray:
    """The data sheet's standard DH chain (a = 0), evaluated independently of the URDF."""
    d = [0.3105, 0.0, 0.40, 0.0, 0.39, 0.0, 0.078]
    alpha = np.array([1, -1, -1, 1, 1, -1, 0]) * np.pi / 2
    T = np.eye(4)
    for theta, d_i, a_i in zip(q, d, alpha, strict=True):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(a_i), np.sin(a_i)
        T = T @ np.array(
            [
                [ct, -st * ca, st * sa, 0.0],
                [st, ct * ca, -ct * sa, 0.0],
                [0.0, sa, ca, d_i],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    return T[:3, 3]


def test_kinematics_match_dh_table(robot):
    np.testing.assert_allclose(robot.ee_position(np.zeros(7)), [0.0, 0.0, 1.1785], atol=1e-12)
    rng = np.random.default_rng(7)
    qs = rng.uniform(robot.limits.position_lower, robot.limits.position_upper, size=(20, 7))
    expected = np.array([_dh_flange_position(q) for q in qs])
    np.testing.assert_allclose(robot.ee_positions(qs), expected, atol=1e-12)
    assert robot.ee_positions(qs[0]).shape == (1, 3)


def test_exclude_self_collisions_filters_every_robot_pair():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    instance = add_robot(plant)
    plant.Finalize()
    exclude_self_collisions(plant, scene_graph, instance)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    inspector = (
        scene_graph.get_query_output_port()
        .Eval(scene_graph.GetMyContextFromRoot(context))
        .inspector()
    )
    assert inspector.num_geometries() > 8  # the arm does have collision geometry
    assert inspector.GetCollisionCandidates() == set()


def test_check_state_accepts_states_at_the_limits(robot):
    lim = robot.limits
    q, v = robot.check_state(list(lim.position_upper), -lim.velocity)
    assert q.dtype == float and v.shape == (7,)
    robot.check_state(lim.position_lower, lim.velocity)


@pytest.mark.parametrize(
    ("q", "v", "match"),
    [
        (np.zeros(6), np.zeros(7), r"q must have shape \(7,\), got \(6,\)"),
        (np.zeros(7), np.zeros(14), r"v must have shape \(7,\), got \(14,\)"),
        (np.zeros((1, 7)), np.zeros(7), r"q must have shape \(7,\)"),
        ([0, 0, np.nan, 0, 0, 0, 0], np.zeros(7), "q must be finite"),
        (np.zeros(7), [0, 0, 0, np.inf, 0, 0, 0], "v must be finite"),
        ([0, 2.2, 0, 0, 0, 0, 0], np.zeros(7), r"q\[1\] = 2\.2 rad is outside the joint limits"),
        ([0, 0, 0, 0, 0, 0, -3.0], np.zeros(7), r"q\[6\] .* outside the joint limits \[-2\.96"),
        (np.zeros(7), [0, 0, 0, 0, 3.6, 0, 0], r"v\[4\] = 3\.6 rad/s is outside the velocity"),
        (np.zeros(7), [-1.93, 0, 0, 0, 0, 0, 0], r"v\[0\] .* velocity limits \[-1\.91986"),
    ],
)
def test_check_state_rejects(robot, q, v, match):
    with pytest.raises(DrakeBrakeError, match=match):
        robot.check_state(q, v)


def test_check_state_can_skip_velocity(robot):
    robot.check_state(np.zeros(7), np.full(7, 10.0), check_velocity=False)


@pytest.mark.parametrize(
    ("model", "match"),
    [
        ("/nonexistent/lwr.urdf", "robot model: no such file '/nonexistent/lwr.urdf'"),
        ("package://drake_brake_models/nope.urdf", "robot model: no such file"),
        ("package://other_models/lwr4plus.urdf", "robot model: unknown package 'other_models'"),
    ],
)
def test_bad_model_path(model, match):
    with pytest.raises(DrakeBrakeError, match=match):
        Robot.load(model=model)


def test_model_with_wrong_suffix(tmp_path):
    path = tmp_path / "lwr.txt"
    path.write_text("not a model")
    with pytest.raises(DrakeBrakeError, match="must be a URDF"):
        resolve_model_path(str(path))


def test_bad_frames():
    with pytest.raises(DrakeBrakeError, match="no base frame 'nope'"):
        Robot.load(base_frame="nope")
    with pytest.raises(DrakeBrakeError, match="no end-effector frame 'nope'"):
        Robot.load(ee_frame="nope")


def test_robot_needs_finalized_plant():
    plant = MultibodyPlant(time_step=0.0)
    instance = add_robot(plant)
    with pytest.raises(DrakeBrakeError, match="finalized"):
        Robot(plant, instance)


# --- a second robot: a model file and its defaults file, nothing else -----------------------


def test_a_second_robot_brings_its_own_defaults(lwr6, tmp_path):
    robot = Robot.load(model=lwr6(tmp_path))
    assert robot.n == 6
    assert robot.ee_frame.name() == "lwr_flange"
    assert robot.defaults.damping == [46.0, 76.0, 14.0, 16.0, 0.3, 0.14]
    lwr = Robot.load()
    assert lwr.defaults.damping == [46.0, 76.0, 14.0, 16.0, 0.3, 0.14, 0.0028]
    np.testing.assert_allclose(robot.limits.effort, lwr.limits.effort[:6])


def test_a_model_without_defaults_names_the_frames_it_needs(lwr6, tmp_path):
    model = lwr6(tmp_path)
    (tmp_path / "lwr6.robot.yaml").unlink()
    with pytest.raises(DrakeBrakeError, match=r"robot\.base_frame: not given, and '.*lwr6\.urdf'"):
        Robot.load(model=model)
    robot = Robot.load(model=model, base_frame="lwr_link_0", ee_frame="lwr_flange")
    assert robot.defaults.damping == []


@pytest.mark.parametrize("controller", ["simultaneous", "joint_damping"])
def test_a_second_robot_runs_a_scenario(lwr6, tmp_path, controller):
    """Table 6.1's sphere on the 6-joint arm (made from the data-sheet LWR), with a joint-1 sweep
    through it; joint damping takes the gains from the robot's defaults file."""
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    override = f"""
robot: {{model: '{lwr6(tmp_path)}'}}
motion:
  initial: [-0.7, 0.2, 0.0, -1.2, 0.0, 1.3]
  waypoints: [[-1.1, 0.0, 0.0, -1.401, 0.0, 1.539], [1.1, 0.0, 0.0, -1.401, 0.0, 1.539]]
  durations: [1.0, 2.5]
duration: 4.0
braking: {{controller: {controller}, smoothing: oscillation_check}}
"""
    result = run(load_scenario("sphere", override=override))
    assert result.q.shape[1] == 6
    assert result.summary["braked"] and not result.summary["collided"]
    assert result.summary["final_distance_m"] > 0.02


# --- the drive-train model: the same arm plus gear ratios, rotor inertias, joint damping ------

_DRAKE_NS = "{http://drake.mit.edu}"


def _arm_without_drive_train(text: str) -> ET.Element:
    """The URDF's XML with the drive-train elements taken out: drake:gear_ratio,
    drake:rotor_inertia, <dynamics damping>, and the robot's name (ElementTree already drops the
    header comment and the xmlns:drake declaration)."""
    root = ET.fromstring(text)
    root.attrib.pop("name")
    for parent in root.iter():
        for child in list(parent):
            if child.tag in (_DRAKE_NS + "gear_ratio", _DRAKE_NS + "rotor_inertia"):
                parent.remove(child)
            elif child.tag == "dynamics":
                child.attrib.pop("damping", None)
                if not child.attrib and not len(child):
                    parent.remove(child)
    return root


def _xml_diff(a: ET.Element, b: ET.Element, path: str = "") -> str | None:
    """Where two element trees differ (tag, attributes, text, children), None if nowhere."""
    here = f"{path}/{a.tag}[{a.attrib.get('name', '')}]"
    if a.tag != b.tag or a.attrib != b.attrib:
        return f"{here}: {a.tag} {a.attrib} != {b.tag} {b.attrib}"
    if (a.text or "").strip() != (b.text or "").strip():
        return f"{here}: text {a.text!r} != {b.text!r}"
    if len(a) != len(b):
        return f"{here}: {len(a)} children != {len(b)}: {[c.tag for c in a]} / {[c.tag for c in b]}"
    for x, y in zip(a, b, strict=True):
        if (diff := _xml_diff(x, y, here)) is not None:
            return diff
    return None


def _urdf_texts(drive_train) -> tuple[str, str]:
    return (
        resolve_model_path(DEFAULT_MODEL).read_text(),
        resolve_model_path(drive_train.model).read_text(),
    )


def test_drive_model_is_the_lwr_plus_its_drive_train(drive_train):
    lwr, drive = _urdf_texts(drive_train)
    assert ET.fromstring(drive).get("name") == "lwr4plus_drive"
    assert _xml_diff(_arm_without_drive_train(lwr), _arm_without_drive_train(drive)) is None
    # What was stripped is there: 7 gear ratios, 7 rotor inertias, 7 damped joints.
    root = ET.fromstring(drive)
    assert len(root.findall(f".//{_DRAKE_NS}gear_ratio")) == 7
    assert len(root.findall(f".//{_DRAKE_NS}rotor_inertia")) == 7
    assert len(root.findall("./joint/dynamics")) == 7


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('velocity="3.5604716741" effort="100"', 'velocity="3.5604716741" effort="90"'),
        ('<mass value="1.6006"/>', '<mass value="1.6"/>'),  # an inertial value
        ('<dynamics damping="0.12"/>', '<dynamics damping="0.12" friction="0.4"/>'),  # friction
        ('<link name="lwr_flange"/>', '<link name="lwr_tool"/>'),  # a frame's name
    ],
)
def test_drive_model_divergence_is_caught(drive_train, old, new):
    """The comparison above can fail: a change to the drive file outside its drive train shows."""
    lwr, drive = _urdf_texts(drive_train)
    assert drive.count(old) == 1
    changed = drive.replace(old, new)
    assert _xml_diff(_arm_without_drive_train(lwr), _arm_without_drive_train(changed)) is not None


def test_drive_model_parses_strictly_and_keeps_the_limits(drive_train, drive_robot, data_sheet):
    plant = _strict_parse(str(resolve_model_path(drive_train.model)))
    assert plant.num_actuators() == 7
    lwr, limits = Robot.load().limits, drive_robot.limits
    for field in ("position_lower", "position_upper", "velocity", "effort"):
        np.testing.assert_array_equal(getattr(limits, field), getattr(lwr, field))
    np.testing.assert_allclose(limits.effort, data_sheet.effort_limit_nm, rtol=1e-12)
    np.testing.assert_allclose(
        limits.velocity, np.deg2rad(data_sheet.velocity_limit_deg_s), rtol=1e-9
    )
    # Gear ratio and rotor inertia as written, per actuator (rotor side: τ_max is the joint's).
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    assert [a.joint().name() for a in actuators] == data_sheet.joint_names
    ratios = [a.default_gear_ratio() for a in actuators]
    np.testing.assert_array_equal(ratios, drive_train.gear_ratio)
    np.testing.assert_array_equal(
        [a.default_rotor_inertia() for a in actuators], drive_train.rotor_inertia
    )
    np.testing.assert_array_equal(
        [a.joint().default_damping() for a in actuators], drive_train.damping
    )


def test_drive_model_defaults(drive_robot):
    """The LWR's frames, pose and sweep; damping gains by the rule its file states, 40 /s times
    the diagonal of M (rotor inertia included) at the pose, rounded to 1 N·m·s/rad."""
    from drake_brake.dynamics import Dynamics

    lwr = Robot.load().defaults
    d = drive_robot.defaults
    assert (d.base_frame, d.ee_frame) == (lwr.base_frame, lwr.ee_frame)
    assert (d.pose, d.sweep_centre, d.sweep_amplitude) == (
        lwr.pose,
        lwr.sweep_centre,
        lwr.sweep_amplitude,
    )
    M = Dynamics(drive_robot.plant).mass_matrix(np.array(d.pose))
    np.testing.assert_allclose(d.damping, 40.0 * np.diag(M), rtol=0, atol=0.5)


def test_a_shipped_scenario_runs_on_the_drive_model(drive_train):
    """Same frame, link and joint names: the sphere scenario runs unchanged on the drive arm."""
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    result = run(load_scenario("sphere", override=f"robot: {{model: '{drive_train.model}'}}"))
    assert result.summary["braked"] and not result.summary["collided"]
    assert result.summary["final_distance_m"] > 0.045  # ε = 0.05 m, one tick's approach less
