"""The shipped arms besides the LWR, models/iiwa14_drive.urdf and models/panda_drive.urdf: each
parses cleanly and loads as a Robot; its limits, masses and drive train are the published figures
(written here by hand from their sources: RobotLocomotion/models' iiwa14_primitive_collision.urdf
and panda_arm.urdf and their READMEs); Drake's M(q), C q̇ and g equal Pinocchio's on the same URDF
with the armature ρ²·I_r; its defaults file follows the LWR's rules."""

import logging
import shutil
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_brake.accuracy import SWEEP_MARGIN, sweep
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import MODELS_DIR, Robot, add_robot, make_parser, resolve_model_path

IIWA14 = SimpleNamespace(
    model="package://drake_brake_models/iiwa14_drive.urdf",
    joints=[f"iiwa_joint_{i}" for i in range(1, 8)],
    links=[f"iiwa_link_{i}" for i in range(8)],
    base_frame="iiwa_link_0",
    ee_frame="iiwa_link_ee",
    mass=[5.0, 5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2],  # kg, links 0-7
    # KUKA's brochure (the source's README): ±170, 120, 170, 120, 170, 120, 175 deg.
    position_upper=np.deg2rad([170, 120, 170, 120, 170, 120, 175]),
    position_lower=-np.deg2rad([170, 120, 170, 120, 170, 120, 175]),
    velocity=np.deg2rad([85, 85, 100, 75, 130, 135, 135]),  # rad/s
    effort=[320, 320, 176, 176, 110, 40, 40],  # N·m
    acceleration=[8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72],  # rad/s²
    gear_ratio=[160, 160, 160, 160, 100, 160, 160],
    rotor_inertia=[1.321e-4] * 5 + [4.54e-5] * 2,  # kg·m²
    damping=[0.5] * 7,  # N·m·s/rad
    rated_payload=14.0,  # kg
    # kg·m², M(0)'s diagonal with the reflected inertias (the source model, to two decimals).
    mass_matrix_diagonal_at_zero=[3.45, 8.56, 3.41, 4.26, 1.33, 1.18, 1.16],
)
PANDA = SimpleNamespace(
    model="package://drake_brake_models/panda_drive.urdf",
    joints=[f"panda_joint{i}" for i in range(1, 8)],
    links=[f"panda_link{i}" for i in range(8)],
    base_frame="panda_link0",
    ee_frame="panda_link8",
    mass=[2.92, 2.74, 2.74, 2.38, 2.38, 2.74, 1.55, 0.54],  # kg, links 0-7
    position_lower=[-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    position_upper=[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    velocity=[2.175] * 4 + [2.61] * 3,
    effort=[87] * 4 + [12] * 3,
    acceleration=[15, 7.5, 10, 12.5, 15, 20, 20],
    gear_ratio=[100] * 7,
    # Franka's FR3 reflected inertias / 100², as in the source.
    rotor_inertia=[6.05721456e-5] * 2 + [4.62474144e-5] * 2 + [2.05544064e-5] * 3,
    damping=[0.0] * 7,
    rated_payload=3.0,
    mass_matrix_diagonal_at_zero=None,  # q = 0 is outside joint 4's and joint 6's ranges
)
ARMS = {"iiwa14": IIWA14, "panda": PANDA}
N_CONFIGURATIONS = 25


@pytest.fixture(scope="module", params=list(ARMS))
def arm(request):
    """The arm's published figures, its Robot, Dynamics and Pinocchio model (with armature)."""
    figures = ARMS[request.param]
    robot = Robot.load(model=figures.model)
    model = pin.buildModelFromUrdf(str(resolve_model_path(figures.model)))
    assert np.all(model.armature == 0)  # Pinocchio reads no drake:rotor_inertia: ours below
    model.armature = np.multiply(figures.gear_ratio, figures.gear_ratio) * figures.rotor_inertia
    rng = np.random.default_rng(2024)
    lim = robot.limits
    samples = list(
        zip(
            rng.uniform(lim.position_lower, lim.position_upper, size=(N_CONFIGURATIONS, 7)),
            rng.uniform(-lim.velocity, lim.velocity, size=(N_CONFIGURATIONS, 7)),
            strict=True,
        )
    )
    return SimpleNamespace(
        figures=figures,
        robot=robot,
        dynamics=Dynamics(robot.plant),
        pin_model=model,
        pin_data=model.createData(),
        samples=samples,
    )


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _pin_mass_matrix(model, data, q) -> np.ndarray:
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle only


@pytest.mark.parametrize("name", list(ARMS))
def test_parses_strictly_and_loads_without_warnings(name, caplog):
    figures = ARMS[name]
    plant = MultibodyPlant(time_step=0.0)
    parser = make_parser(plant)
    parser.SetStrictParsing()  # every parser warning is an error
    parser.AddModels(str(resolve_model_path(figures.model)))
    assert plant.num_actuators() == 7
    with caplog.at_level(logging.WARNING, logger="drake"):
        robot = Robot.load(model=figures.model)
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []
    assert robot.n == 7
    assert robot.ee_frame.name() == figures.ee_frame
    assert robot.defaults.base_frame == figures.base_frame


def test_joints_actuators_and_drive_train_are_the_published(arm):
    f, plant = arm.figures, arm.robot.plant
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    assert [a.joint().name() for a in actuators] == f.joints
    for i, a in enumerate(actuators):
        assert a.input_start() == i and a.joint().velocity_start() == i
    np.testing.assert_array_equal([a.default_gear_ratio() for a in actuators], f.gear_ratio)
    np.testing.assert_array_equal([a.default_rotor_inertia() for a in actuators], f.rotor_inertia)
    np.testing.assert_allclose(
        [a.default_reflected_inertia() for a in actuators],
        np.multiply(f.gear_ratio, f.gear_ratio) * f.rotor_inertia,
        rtol=1e-12,
    )
    np.testing.assert_array_equal(arm.dynamics.damping, f.damping)
    # Pinocchio's joint order is Drake's (the comparisons below depend on it).
    assert list(arm.pin_model.names)[1:] == f.joints


def test_limits_are_the_published(arm):
    f, lim, plant = arm.figures, arm.robot.limits, arm.robot.plant
    np.testing.assert_allclose(lim.position_lower, f.position_lower, rtol=0, atol=1e-10)
    np.testing.assert_allclose(lim.position_upper, f.position_upper, rtol=0, atol=1e-10)
    np.testing.assert_allclose(lim.velocity, f.velocity, rtol=1e-12)
    np.testing.assert_array_equal(lim.effort, f.effort)
    np.testing.assert_array_equal(plant.GetAccelerationUpperLimits(), f.acceleration)
    np.testing.assert_array_equal(plant.GetEffortLowerLimits(), -np.asarray(f.effort, float))


def test_link_masses_are_the_published(arm):
    plant = arm.robot.plant
    masses = [plant.GetBodyByName(link).default_mass() for link in arm.figures.links]
    np.testing.assert_array_equal(masses, arm.figures.mass)


def test_mass_matrix_and_gravity_match_pinocchio_with_armature(arm):
    model, data = arm.pin_model, arm.pin_data
    for q, v in arm.samples:
        M, Cv, g = arm.dynamics.terms(q, v)
        assert _relative(M, _pin_mass_matrix(model, data, q)) <= 1e-9, q
        assert _relative(g, pin.computeGeneralizedGravity(model, data, q)) <= 1e-9, q
        # C q̇ + D q̇: Pinocchio's nonlinear effects less gravity, plus the joints' damping.
        coriolis = pin.rnea(model, data, q, v, np.zeros(7)) - g
        expected = coriolis + np.asarray(arm.figures.damping) * v
        assert _relative(Cv, expected) <= 1e-9, (q, v)


def test_the_pinocchio_comparison_sees_the_rotors(arm):
    """The check above can fail: without the armature, Pinocchio's M differs by ρ²·I_r."""
    bare = pin.buildModelFromUrdf(str(resolve_model_path(arm.figures.model)))
    data = bare.createData()
    q = arm.samples[0][0]
    M = arm.dynamics.mass_matrix(q)
    assert _relative(M, _pin_mass_matrix(bare, data, q)) > 1e-2
    np.testing.assert_allclose(
        np.diag(M - _pin_mass_matrix(bare, data, q)), arm.pin_model.armature, rtol=1e-9
    )


def test_iiwa_mass_matrix_at_zero_is_the_source_models():
    robot = Robot.load(model=IIWA14.model)
    M = Dynamics(robot.plant).mass_matrix(np.zeros(7))
    # The published figures are given to two decimals.
    np.testing.assert_allclose(np.diag(M), IIWA14.mass_matrix_diagonal_at_zero, rtol=0, atol=0.006)


def test_iiwa_flange_is_where_its_kinematics_put_it():
    """At q = 0 the iiwa stands straight up: 0.1575 + 0.2025 + 0.2045 + 0.2155 + 0.1845 + 0.2155
    + 0.081 + 0.045 = 1.306 m (the joint origins' published offsets)."""
    robot = Robot.load(model=IIWA14.model)
    np.testing.assert_allclose(robot.ee_position(np.zeros(7)), [0, 0, 1.306], atol=1e-12)


def test_panda_flange_is_where_its_kinematics_put_it():
    """Franka's DH table (Craig's convention): d1 0.333, d3 0.316, a3 0.0825, a4 −0.0825,
    d5 0.384, a6 0.088, flange d 0.107; evaluated independently of the URDF."""
    robot = Robot.load(model=PANDA.model)
    a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0]
    d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0, 0.107]
    alpha = [0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, 0.0]

    def flange(q):
        T = np.eye(4)
        for a_i, d_i, al, th in zip(a, d, alpha, [*q, 0.0], strict=True):
            ca, sa, ct, st = np.cos(al), np.sin(al), np.cos(th), np.sin(th)
            T = T @ np.array(
                [
                    [ct, -st, 0, a_i],
                    [st * ca, ct * ca, -sa, -d_i * sa],
                    [st * sa, ct * sa, ca, d_i * ca],
                    [0, 0, 0, 1],
                ]
            )
        return T[:3, 3]

    rng = np.random.default_rng(3)
    lim = robot.limits
    qs = rng.uniform(lim.position_lower, lim.position_upper, size=(20, 7))
    np.testing.assert_allclose(robot.ee_positions(qs), [flange(q) for q in qs], atol=1e-9)


def test_panda_rejects_a_state_at_zero():
    robot = Robot.load(model=PANDA.model)
    with pytest.raises(DrakeBrakeError, match=r"q\[3\] = 0 rad is outside the joint limits"):
        robot.check_state(np.zeros(7), np.zeros(7))


@pytest.mark.parametrize("name", list(ARMS))
def test_collision_geometry_is_cylinders_and_spheres_on_every_moving_link(name):
    """Primitives only (no capsule: Drake 1.51's capsule-capsule distance can loop; no mesh:
    none is shipped), and every link the joints move has some."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    add_robot(plant, model=ARMS[name].model)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    for link in ARMS[name].links[1:]:
        ids = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(link))
        assert ids, link
        kinds = {inspector.GetShape(i).__class__.__name__ for i in ids}
        assert kinds <= {"Cylinder", "Sphere"}, (link, kinds)
        assert all(inspector.GetProperties(i, Role.kProximity) is not None for i in ids)


def test_defaults_follow_the_lwr_rules(arm):
    """Gains 40 /s times M's diagonal at the pose (rounded to 1 N·m·s/rad); pose and sweep inside
    the limits (the sweep by the campaign's margin); the rated payload."""
    robot, d = arm.robot, arm.robot.defaults
    M = arm.dynamics.mass_matrix(np.array(d.pose))
    np.testing.assert_allclose(d.damping, 40.0 * np.diag(M), rtol=0, atol=0.5)
    robot.check_state(d.pose, np.zeros(7))
    centre, amplitude = sweep(robot)  # raises if the sweep leaves the margin
    assert np.all(centre - amplitude >= robot.limits.position_lower + SWEEP_MARGIN)
    assert d.rated_payload == arm.figures.rated_payload


@pytest.mark.parametrize(
    ("line", "match"),
    [
        ("rated_payload: -1.0", r"rated_payload must be a finite mass ≥ 0 kg .* got -1\.0"),
        ("rated_payload: .nan", r"rated_payload must be a finite mass ≥ 0 kg .* got nan"),
        ("rated_payload: heavy", "robot defaults: cannot read"),
    ],
)
def test_bad_rated_payload_is_named(tmp_path, line, match):
    shutil.copy(MODELS_DIR / "panda_drive.urdf", tmp_path / "panda_drive.urdf")
    text = (MODELS_DIR / "panda_drive.robot.yaml").read_text()
    assert text.count("rated_payload: 3.0") == 1
    (tmp_path / "panda_drive.robot.yaml").write_text(text.replace("rated_payload: 3.0", line))
    with pytest.raises(DrakeBrakeError, match=match):
        Robot.load(model=str(tmp_path / "panda_drive.urdf"))
