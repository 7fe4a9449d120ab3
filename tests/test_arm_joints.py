"""drake_brake.arm_joints through add_robot: example-robot-data's unedited Panda and UR5 URDFs
(tests/data/example-robot-data, their licences beside them) load with only a defaults file;
what is missing is named with its fix."""

import filecmp
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from drake_brake import packages
from drake_brake.collision_meshes import prepare_urdf
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot, add_robot, make_parser

DATA = Path(__file__).parent / "data" / "example-robot-data"
PANDA = DATA / "robots" / "panda_description" / "urdf" / "panda.urdf"
UR5 = DATA / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]  # rad, Franka's ready pose


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DRAKE_BRAKE_CACHE", str(tmp_path / "cache"))
    packages.clear_package_paths()
    yield
    packages.clear_package_paths()


def _copy(tmp_path, defaults: str) -> Path:
    """The data in a folder of its own, the Panda's defaults file replaced by `defaults`."""
    root = tmp_path / "example-robot-data"
    shutil.copytree(DATA, root)
    panda = root / PANDA.relative_to(DATA)
    panda.with_name("panda.robot.yaml").write_text(defaults)
    return panda


def test_the_unedited_panda_loads_with_its_defaults_file():
    robot = Robot.load(model=str(PANDA))
    plant = robot.plant
    assert [
        plant.get_joint(j).name()
        for j in plant.GetJointIndices()
        if plant.get_joint(j).num_positions()
    ] == [f"panda_joint{i}" for i in range(1, 8)]
    # No <transmission> in the URDF: the actuators' limits are its <limit effort=...>.
    np.testing.assert_array_equal(robot.limits.effort, [87.0] * 4 + [12.0] * 3)
    np.testing.assert_array_equal(robot.limits.velocity, [2.175] * 4 + [2.61] * 3)
    # Franka's kinematics, as the project's own Panda model has them.
    shipped = Robot.load(model="package://drake_brake_models/panda_drive.urdf")
    for q in (READY, np.array(READY) + 0.3):
        np.testing.assert_allclose(robot.ee_position(q), shipped.ee_position(q), atol=1e-9)


def test_a_locked_finger_is_welded_at_its_position(tmp_path):
    panda = _copy(
        tmp_path,
        "base_frame: panda_link0\nee_frame: panda_link8\n"
        "locked_joints: {panda_finger_joint1: 0.04, panda_finger_joint2: 0.01}\n",
    )
    robot = Robot.load(model=str(panda))
    plant, context = robot.plant, robot.plant.CreateDefaultContext()
    plant.SetPositions(context, READY)
    hand = plant.GetFrameByName("panda_hand")
    left = plant.GetFrameByName("panda_leftfinger").CalcPose(context, hand).translation()
    right = plant.GetFrameByName("panda_rightfinger").CalcPose(context, hand).translation()
    # The joints' origin is 0.0584 m along the hand's z (the URDF's <origin>); axes +y and −y.
    np.testing.assert_allclose(left, [0, 0.04, 0.0584], atol=1e-12)
    np.testing.assert_allclose(right, [0, -0.01, 0.0584], atol=1e-12)


@pytest.mark.parametrize(
    ("defaults", "message"),
    [
        (
            "base_frame: panda_link0\nee_frame: panda_link8\n",
            "robot model: joint 'panda_finger_joint2' follows 'panda_finger_joint1' (<mimic>); "
            "the safety layer brakes independent joints: lock it in panda.robot.yaml: "
            "`locked_joints: {panda_finger_joint2: 0}`",
        ),
        (
            "base_frame: panda_link0\nee_frame: panda_link8\n"
            "locked_joints: {panda_finger_joint2: 0.0}\n",
            "robot model: joint 'panda_finger_joint1' is a prismatic joint; the safety layer "
            "brakes an arm's revolute joints (rad, N·m): lock it in panda.robot.yaml: "
            "`locked_joints: {panda_finger_joint1: 0}`",
        ),
        (
            "base_frame: panda_link0\nlocked_joints: {panda_finger_joint2: 0.0, finger: 0.0}\n",
            "panda.robot.yaml: locked_joints names 'finger', which the model has no joint of; "
            "its moving joints: panda_joint1, panda_joint2",
        ),
        (
            "base_frame: panda_link0\n"
            "locked_joints: {panda_finger_joint1: 0.05, panda_finger_joint2: 0.0}\n",
            "panda.robot.yaml: locked_joints: panda_finger_joint1: 0.05 is outside its limits "
            "[0, 0.04]",
        ),
        (
            "base_frame: panda_link0\n"
            "locked_joints: {panda_finger_joint1: 0.0, panda_finger_joint2: 0.0}\n"
            "effort_limits: {panda_joint1: -1.0}\n",
            "panda.robot.yaml: effort_limits: panda_joint1 must be a finite effort > 0 N·m, "
            "got -1.0",
        ),
    ],
)
def test_what_the_defaults_file_lacks_is_named_with_the_fix(tmp_path, defaults, message):
    panda = _copy(tmp_path, defaults)
    with pytest.raises(DrakeBrakeError) as e:
        add_robot(MultibodyPlant(0.0), model=str(panda))
    assert str(e.value).startswith(message)


def test_effort_limits_give_the_actuators_of_joints_without_a_transmission(tmp_path):
    panda = _copy(
        tmp_path,
        PANDA.with_name("panda.robot.yaml").read_text() + "effort_limits: {panda_joint1: 50.0}\n",
    )
    robot = Robot.load(model=str(panda))
    np.testing.assert_array_equal(robot.limits.effort, [50.0] + [87.0] * 3 + [12.0] * 3)


def test_the_unedited_ur5_welds_itself_and_keeps_its_transmissions():
    robot = Robot.load(model=str(UR5))
    plant = robot.plant
    world = plant.world_body().index()
    to_world = [
        plant.get_joint(j).name()
        for j in plant.GetJointIndices()
        if plant.get_joint(j).parent_body().index() == world
    ]
    assert to_world == ["world_joint"]  # its own, and no second weld
    assert robot.n == 6
    assert plant.GetActuatorNames(add_model_instance_prefix=False)[0] == "shoulder_pan_motor"
    np.testing.assert_array_equal(robot.limits.effort, [150.0] * 3 + [28.0] * 3)
    # UR5: shoulder 0.089159 m up; stretched along x at q = 0: upper arm 0.425 m, forearm
    # 0.39225 m (Universal Robots' DH parameters, as the URDF's origins).
    p = robot.ee_position(np.zeros(6))
    np.testing.assert_allclose(np.hypot(p[0], p[1]), 0.425 + 0.39225, atol=0.12)


def test_effort_limits_are_refused_for_a_joint_with_a_transmission(tmp_path):
    root = tmp_path / "example-robot-data"
    shutil.copytree(DATA, root)
    ur5 = root / UR5.relative_to(DATA)
    ur5.with_name("ur5_robot.robot.yaml").write_text(
        "ee_frame: tool0\neffort_limits: {elbow_joint: 10.0}\n"
    )
    with pytest.raises(DrakeBrakeError, match="effort_limits: 'elbow_joint' has an actuator"):
        add_robot(MultibodyPlant(0.0), model=str(ur5))


def _parsed_as_drake_would(plant):
    """The Panda parsed with Drake's Parser alone (no locking, no actuators added)."""
    parser = make_parser(plant, model_file=PANDA, wanted=["example-robot-data"])
    text = prepare_urdf(PANDA, PANDA.read_text(), parser.package_map())  # the visuals left out
    (instance,) = parser.AddModelsFromString(text, "urdf")
    return instance


def test_a_plant_without_actuators_is_named_by_its_first_joint():
    plant = MultibodyPlant(0.0)
    instance = _parsed_as_drake_would(plant)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("panda_link0"))
    plant.Finalize()
    assert "<transmission" not in PANDA.read_text()
    with pytest.raises(DrakeBrakeError) as e:
        Robot(plant, instance, ee_frame="panda_link8")
    assert str(e.value) == (
        "robot model: every joint must be a 1-dof actuated joint (nq=9, nv=9, actuators=0): "
        "joint 'panda_joint1' (revolute) has no actuator: give it a <transmission> in the URDF, "
        "`effort_limits` in the model's defaults file, or lock it (`locked_joints`)"
    )


def test_a_free_base_is_named_with_the_frame_to_weld():
    plant = MultibodyPlant(0.0)
    instance = _parsed_as_drake_would(plant)
    plant.Finalize()
    with pytest.raises(
        DrakeBrakeError, match="body 'panda_link0' is free .*`base_frame: panda_link0`"
    ):
        Robot(plant, instance, ee_frame="panda_link8")


def _installed() -> Path | None:
    try:
        from importlib.metadata import PackageNotFoundError, distribution

        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        return None
    for f in dist.files or ():
        if str(f).endswith("example-robot-data/package.xml"):
            return Path(dist.locate_file(f)).parent
    return None


@pytest.mark.skipif(_installed() is None, reason="example-robot-data is not installed")
def test_the_shipped_files_are_the_packages_unedited():
    installed = _installed()
    shipped = [p for p in DATA.rglob("*") if p.is_file() and not p.name.endswith(".robot.yaml")]
    ours = {"LICENSE"}  # the package's own licence (its wheel's), beside its package.xml
    compared = [p for p in shipped if str(p.relative_to(DATA)) not in ours]
    assert len(compared) >= 20
    for p in compared:
        assert filecmp.cmp(p, installed / p.relative_to(DATA), shallow=False), p
    # The installed models (visual meshes present) take the same road: no defaults file beside
    # them, so the UR5 needs only its flange, and the Panda's fingers are named.
    ur5 = Robot.load(model=str(installed / UR5.relative_to(DATA)), ee_frame="tool0")
    assert ur5.n == 6
    with pytest.raises(
        DrakeBrakeError, match="'panda_finger_joint2' follows 'panda_finger_joint1'"
    ):
        add_robot(
            MultibodyPlant(0.0),
            model=str(installed / PANDA.relative_to(DATA)),
            base_frame="panda_link0",
        )


def test_the_unedited_panda_brakes_short_of_the_sphere():
    """panda_sphere's motion on example-robot-data's Panda (convex hulls of its STL meshes, not
    the project's spheres): unguarded it runs into the sphere, guarded it stops near ε."""
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    model = f"robot: {{model: '{PANDA}'}}"
    s = run(load_scenario("panda_sphere", override=f"{model}\nbraking_enabled: false")).summary
    assert s["collided"]
    s = run(load_scenario("panda_sphere", override=model)).summary
    assert s["braked"] and not s["collided"]
    assert s["threshold_m"] - 0.005 < s["min_distance_m"] < s["threshold_m"] + 0.005
