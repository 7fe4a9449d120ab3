"""Dynamics: Drake's M, C q̇, g against Pinocchio on the same URDF; decoupling; torque box."""

import numpy as np
import pinocchio as pin
import pytest

from drake_brake.dynamics import decouple, torque_box
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, resolve_model_path

N_CONFIGURATIONS = 25


@pytest.fixture(scope="module")
def pinocchio_model():
    model = pin.buildModelFromUrdf(str(resolve_model_path(DEFAULT_MODEL)))
    return model, model.createData()


@pytest.fixture(scope="module")
def samples(robot):
    """Random (q, v) within the position and velocity limits, fixed seed."""
    rng = np.random.default_rng(1234)
    lim = robot.limits
    qs = rng.uniform(lim.position_lower, lim.position_upper, size=(N_CONFIGURATIONS, 7))
    vs = rng.uniform(-lim.velocity, lim.velocity, size=(N_CONFIGURATIONS, 7))
    return list(zip(qs, vs, strict=True))


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_joint_order_matches_pinocchio(robot, pinocchio_model, data_sheet):
    model, _ = pinocchio_model
    assert model.nq == model.nv == 7
    pin_names = list(model.names)[1:]  # names[0] is the universe
    assert pin_names == data_sheet.joint_names
    plant = robot.plant
    for name in data_sheet.joint_names:
        joint = plant.GetJointByName(name)
        assert model.idx_qs[model.getJointId(name)] == joint.position_start()
        assert model.idx_vs[model.getJointId(name)] == joint.velocity_start()


def test_mass_matrix_and_gravity_match_pinocchio(dynamics, pinocchio_model, samples):
    model, data = pinocchio_model
    for q, v in samples:
        M, _, g = dynamics.terms(q, v)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T  # crba fills the upper triangle only
        g_pin = pin.computeGeneralizedGravity(model, data, q)
        assert _relative(M, M_pin) <= 1e-9, q
        assert _relative(g, g_pin) <= 1e-9, q
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-15)


def test_coriolis_matches_pinocchio(dynamics, pinocchio_model, samples):
    model, data = pinocchio_model
    for q, v in samples:
        _, Cv, g = dynamics.terms(q, v)
        # rnea(q, v, 0) = C(q, v) v + g(q): Pinocchio's nonlinear effects.
        Cv_pin = pin.rnea(model, data, q, v, np.zeros(7)) - g
        assert _relative(Cv, Cv_pin) <= 1e-9, (q, v)


def test_mass_matrix_positive_definite(dynamics, samples):
    for q, _ in samples:
        assert np.linalg.eigvalsh(dynamics.mass_matrix(q)).min() > 0.0


def test_terms_obey_plant_dynamics(robot, dynamics, samples):
    """M v̇ + C v + g = τ with the plant's own forward dynamics (the thesis' sign of g)."""
    plant = robot.plant
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(5)
    for q, v in samples[:5]:
        tau = rng.uniform(-robot.limits.effort, robot.limits.effort)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        plant.get_actuation_input_port().FixValue(context, tau)
        vdot = plant.EvalTimeDerivatives(context).get_generalized_velocity().CopyToVector()
        M, Cv, g = dynamics.terms(q, v)
        np.testing.assert_allclose(M @ vdot + Cv + g, tau, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(dynamics.mass_matrix(q), M)


def test_zero_velocity_has_no_coriolis(dynamics, samples):
    _, Cv, _ = dynamics.terms(samples[0][0], np.zeros(7))
    np.testing.assert_array_equal(Cv, np.zeros(7))


def test_decouple(dynamics, samples):
    for q, _ in samples[:5]:
        M = dynamics.mass_matrix(q)
        m_Q, Q = decouple(M)
        np.testing.assert_allclose(Q.T @ Q, np.eye(7), atol=1e-12)
        np.testing.assert_allclose(Q @ np.diag(m_Q) @ Q.T, M, rtol=0, atol=1e-12 * m_Q.max())
        assert np.all(m_Q > 0)


def test_torque_box():
    rng = np.random.default_rng(3)
    tau_max = np.array([176.0, 176, 100, 100, 100, 38, 38])
    Cv, g = rng.normal(size=7), rng.normal(scale=10, size=7)
    u_min, u_max = torque_box(tau_max, Cv, g, 0.5)
    np.testing.assert_allclose(u_min, -0.5 * tau_max - Cv - g)
    np.testing.assert_allclose(u_max, 0.5 * tau_max - Cv - g)
    # Any ũ in the box gives a joint torque within the scaled limit.
    u = rng.uniform(u_min, u_max, size=(100, 7))
    assert np.all(np.abs(u + Cv + g) <= 0.5 * tau_max * (1 + 1e-12))
    u_min, u_max = torque_box(tau_max, Cv, g)  # default scale 1
    np.testing.assert_allclose(u_max - u_min, 2 * tau_max)


@pytest.mark.parametrize("scale", [0.0, -0.1, 1.5, float("nan")])
def test_torque_box_rejects_scale(scale):
    with pytest.raises(DrakeBrakeError, match=r"limit_scale must be in \(0, 1\]"):
        torque_box(np.ones(7), np.zeros(7), np.zeros(7), scale)
