"""truth.py: the simulated arm (the truth) differs from the safety model — a payload welded to
the end effector, link masses scaled — and the safety model carries the payload it is told of."""

import numpy as np
import pytest

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model
from drake_brake.scenario import load_scenario
from drake_brake.truth import PAYLOAD_BODY, PAYLOAD_INSTANCE, known_payload_mass

Q = np.array([0.4, 0.7, -0.3, -1.1, 0.5, 0.9, 0.2])  # a pose with every joint loaded
PAYLOAD = "payload: {mass: 2.0, com: [0.02, -0.01, 0.06], inertia: [0.003, 0.002, 0.004]}"


def _scenario(text: str):
    return load_scenario("sphere", override=text)


def _terms(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context), plant.CalcGravityGeneralizedForces(context), context


def _payload_gravity_by_hand(plant, context, ee_frame, mass, com):
    """Each joint's generalized gravity force of a point mass m at p_EC: the joint axis ·
    (lever arm × m·g), the lever arm from a point on the axis to the mass, all in world."""
    X_WE = ee_frame.CalcPoseInWorld(context)
    p_WC = X_WE @ np.asarray(com)
    force = mass * plant.gravity_field().gravity_vector()
    tau = []
    for joint in (plant.get_joint(j) for j in plant.GetJointIndices()):
        if joint.num_velocities() == 0:
            continue
        X_WJ = joint.frame_on_child().CalcPoseInWorld(context)
        axis_W = X_WJ.rotation() @ joint.revolute_axis()
        tau.append(axis_W @ np.cross(p_WC - X_WJ.translation(), force))
    return np.array(tau)


def test_the_payload_adds_its_weight_to_the_simulated_arm_only():
    s = _scenario(f"{{truth: {{{PAYLOAD}}}, known: {{payload_mass: [0, 0]}}}}")
    _, h = make_diagram(s)
    _, g_sim, _ = _terms(h.plant, Q)
    _, g_model, model_context = _terms(h.robot.plant, Q)
    by_hand = _payload_gravity_by_hand(
        h.robot.plant, model_context, h.robot.ee_frame, 2.0, [0.02, -0.01, 0.06]
    )
    assert np.max(np.abs(by_hand)) > 1.0  # N·m: the test can see a payload
    np.testing.assert_allclose(g_sim, g_model + by_hand, rtol=0, atol=1e-10)
    assert h.plant.HasBodyNamed(PAYLOAD_BODY) and not h.robot.plant.HasBodyNamed(PAYLOAD_BODY)
    body = h.plant.GetBodyByName(PAYLOAD_BODY)
    assert h.plant.GetModelInstanceName(body.model_instance()) == PAYLOAD_INSTANCE
    assert body.default_mass() == 2.0


@pytest.mark.parametrize("scale", [0.7, 1.3])
def test_mass_scale_scales_M_and_g_of_the_simulated_arm_exactly(scale, drive_train):
    """The links' masses and inertias scale; the motors' reflected inertias (on the diagonal of
    the drive-train arm's M) are no link's, and do not."""
    scenario = _scenario(f"truth: {{mass_scale: {scale}}}")
    assert scenario.robot.model == drive_train.model
    _, h = make_diagram(scenario)
    M_sim, g_sim, _ = _terms(h.plant, Q)
    M_model, g_model, _ = _terms(h.robot.plant, Q)
    reflected = np.diag(drive_train.gear_ratio**2 * drive_train.rotor_inertia)
    np.testing.assert_allclose(
        M_sim - reflected, scale * (M_model - reflected), rtol=1e-12, atol=1e-14
    )
    np.testing.assert_allclose(g_sim, scale * g_model, rtol=1e-12, atol=1e-12)


def test_the_safety_model_carries_the_midpoint_of_the_known_range():
    s = _scenario(f"{{truth: {{{PAYLOAD}}}, known: {{payload_mass: [1.0, 3.0]}}}}")
    assert known_payload_mass(s.known) == 2.0
    model = make_model(s)
    body = model.robot.plant.GetBodyByName(PAYLOAD_BODY)
    assert body.default_mass() == 2.0
    np.testing.assert_allclose(body.default_com(), [0.02, -0.01, 0.06])
    # Told the truth (midpoint = truth mass): the model's M and g are the simulated arm's.
    _, h = make_diagram(s)
    M_sim, g_sim, _ = _terms(h.plant, Q)
    M_model, g_model, _ = _terms(model.robot.plant, Q)
    np.testing.assert_allclose(M_model, M_sim, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(g_model, g_sim, rtol=1e-12, atol=1e-12)


def test_a_lighter_known_payload_has_the_same_shape_scaled():
    s = _scenario(f"{{truth: {{{PAYLOAD}}}, known: {{payload_mass: [0.0, 1.0]}}}}")
    body = make_model(s).robot.plant.GetBodyByName(PAYLOAD_BODY)
    assert body.default_mass() == 0.5
    I_Bcm = body.default_spatial_inertia().Shift(body.default_com()).CalcRotationalInertia()
    np.testing.assert_allclose(np.diag(I_Bcm.CopyToFullMatrix3()), [0.00075, 0.0005, 0.001])


def test_the_perfect_world_adds_nothing():
    diagram, h = make_diagram(load_scenario("sphere"))
    assert h.plant.num_bodies() == h.robot.plant.num_bodies()
    assert h.friction is None
    names = {system.get_name() for system in diagram.GetSystems()}
    assert "joint_friction" not in names


def test_friction_is_wired_to_the_simulated_plant():
    diagram, h = make_diagram(_scenario("truth: {friction: {coulomb: [2, 2, 2, 2, 2, 2, 2]}}"))
    connections = {
        (dst.get_name(), dst.get_input_port(i).get_name()): (
            src.get_name(),
            src.get_output_port(o).get_name(),
        )
        for (dst, i), (src, o) in diagram.connection_map().items()
    }
    plant = h.plant.get_name()
    assert connections[(plant, "applied_generalized_force")] == (
        "joint_friction",
        "generalized_force",
    )
    assert connections[("joint_friction", "state")] == (plant, "state")


@pytest.mark.parametrize(
    "text, message",
    [
        ("truth: {friction: {coulomb: [1, 2, 3]}}", "truth.friction.coulomb: needs 7 values"),
        ("truth: {friction: {viscous: [1]}}", "truth.friction.viscous: needs 7 values"),
        (
            "truth: {payload: {mass: 1.0, inertia: [0.01, 0.001, 0.001]}}",
            "truth.payload.inertia: each principal moment must be at most",
        ),
        ("truth: {payload: {inertia: [0.01, 0.01, 0.01]}}", "truth.payload.inertia: must be 0"),
        ("truth: {payload: {mass: -1.0}}", "truth.payload.mass must be ≥ 0"),
        ("truth: {mass_scale: 0}", "truth.mass_scale must be > 0"),
        ("known: {payload_mass: [2, 1]}", "known.payload_mass must be"),
        ("hold: {frequency: 600}", r"hold\.frequency = 600 rad/s \(must be ≤ 0\.5 / control_"),
    ],
)
def test_errors_name_the_field(text, message):
    with pytest.raises(DrakeBrakeError, match=message):
        make_diagram(_scenario(text))


def test_the_truth_may_be_another_model_of_the_arm(lwr6, tmp_path, drive_train):
    """truth.model: the simulated arm is the drive-train LWR while the safety layer believes the
    data-sheet one: the simulated M carries the reflected rotor inertias, the model's does not.
    A model with other joints is refused, naming the field."""
    data_sheet = "package://drake_brake_models/lwr4plus.urdf"
    drive = drive_train.model
    scenario = load_scenario(
        "sphere", override=f"{{robot: {{model: '{data_sheet}'}}, truth: {{model: '{drive}'}}}}"
    )
    _, h = make_diagram(scenario)
    q = np.array(scenario.motion.initial)
    context = h.plant.CreateDefaultContext()
    h.plant.SetPositions(context, q)
    M_truth = h.plant.CalcMassMatrix(context)
    reflected = np.array(
        [160.0**2 * 1.321e-4] * 4 + [100.0**2 * 1.321e-4] + [160.0**2 * 4.54e-5] * 2
    )
    context_model = h.robot.plant.CreateDefaultContext()
    h.robot.plant.SetPositions(context_model, q)
    M_model = h.robot.plant.CalcMassMatrix(context_model)
    np.testing.assert_allclose(np.diag(M_truth - M_model), reflected, rtol=1e-9)
    with pytest.raises(DrakeBrakeError, match=r"truth\.model: its joints .* must be the robot"):
        make_diagram(load_scenario("sphere", override=f"truth: {{model: '{lwr6(tmp_path)}'}}"))


JOINT_2 = '<child link="lwr_link_2"/>\n    <origin xyz="0 0 0.2085"'
LINK_3_CYLINDER = (
    '<collision name="lwr_link_3_collision_0">\n      <origin xyz="0 0 0.11425" rpy="0 0 0"/>\n'
    '      <geometry><cylinder radius="0.062"'
)


@pytest.mark.parametrize(
    "edit, match",
    [
        (  # a longer upper arm: other kinematics
            (JOINT_2, JOINT_2.replace("0.2085", "0.2285")),
            r"truth\.model: body '.*' is elsewhere than in the robot model",
        ),
        (  # a thicker link: other collision geometry
            (LINK_3_CYLINDER, LINK_3_CYLINDER.replace("0.062", "0.08")),
            r"truth\.model: body 'lwr_link_3' has other collision geometry",
        ),
    ],
)
def test_the_truth_model_may_differ_in_its_dynamics_only(tmp_path, edit, match):
    """The run's true distances are measured on the model's geometry, so a truth.model whose
    kinematics or collision geometry differ is refused."""
    from drake_brake.robot import DEFAULT_MODEL, resolve_model_path

    text = resolve_model_path(DEFAULT_MODEL).read_text()
    assert edit[0] in text
    model = tmp_path / "other.urdf"
    model.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(DrakeBrakeError, match=match):
        make_diagram(load_scenario("sphere", override=f"truth: {{model: '{model}'}}"))
