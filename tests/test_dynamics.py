"""Dynamics: Drake's M, C q̇, g against Pinocchio on the same URDF; decoupling; torque box."""

import numpy as np
import pinocchio as pin
import pytest

from drake_brake.dynamics import Dynamics, decouple, torque_box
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


# --- the drive-train model: reflected rotor inertia and joint damping --------------------------


@pytest.fixture(scope="module")
def drive_pinocchio(drive_train):
    """Pinocchio's model of the drive URDF, its armature set by hand to ρ²·I_r (Pinocchio reads
    no drake:rotor_inertia from URDF, so the armature comes from the test's own figures)."""
    model = pin.buildModelFromUrdf(str(resolve_model_path(drive_train.model)))
    assert np.all(model.armature == 0)  # the URDF gave Pinocchio nothing: the figures are ours
    model.armature = drive_train.gear_ratio**2 * drive_train.rotor_inertia
    return model, model.createData()


@pytest.fixture(scope="module")
def drive_dynamics(drive_robot) -> Dynamics:
    return Dynamics(drive_robot.plant)


def test_drive_mass_matrix_matches_pinocchio_with_armature(
    drive_dynamics, drive_pinocchio, samples
):
    model, data = drive_pinocchio
    for q, v in samples:
        M, _, g = drive_dynamics.terms(q, v)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert _relative(M, M_pin) <= 1e-9, q
        assert _relative(g, pin.computeGeneralizedGravity(model, data, q)) <= 1e-9, q


def test_drive_reflected_inertia_is_rho_squared_rotor_inertia(
    dynamics, drive_dynamics, drive_robot, samples
):
    """M_drive − M_lwr = diag(ρ²·I_r), by hand: 3.38176 (j1–4), 1.321 (j5), 1.16224 (j6–7)."""
    by_hand = np.array([3.38176] * 4 + [1.321] + [1.16224] * 2)
    for q, _ in samples:
        np.testing.assert_allclose(
            drive_dynamics.mass_matrix(q) - dynamics.mass_matrix(q),
            np.diag(by_hand),
            rtol=0,
            atol=1e-12,
        )
    plant = drive_robot.plant
    reflected = [
        plant.get_joint_actuator(i).default_reflected_inertia()
        for i in plant.GetJointActuatorIndices()
    ]
    np.testing.assert_allclose(reflected, by_hand, rtol=1e-12)


def test_drive_bias_term_adds_joint_damping(drive_dynamics, drive_pinocchio, drive_train, samples):
    """C q̇ of the drive model is Pinocchio's Coriolis term plus D q̇ (D: the test's figures)."""
    model, data = drive_pinocchio
    np.testing.assert_array_equal(drive_dynamics.damping, drive_train.damping)
    for q, v in samples:
        _, Cv, g = drive_dynamics.terms(q, v)
        coriolis = pin.rnea(model, data, q, v, np.zeros(7)) - g
        assert _relative(Cv, coriolis + drive_train.damping * v) <= 1e-9, (q, v)
        # and it is not Coriolis alone: the damping is a visible part of it
        assert _relative(Cv, coriolis) > 1e-6, (q, v)


def test_lwr_has_no_damping(robot, dynamics, samples):
    """The data-sheet arm's C q̇ is Drake's bias term exactly, as before the drive model."""
    np.testing.assert_array_equal(dynamics.damping, np.zeros(7))
    context = robot.plant.CreateDefaultContext()
    for q, v in samples[:5]:
        robot.plant.SetPositions(context, q)
        robot.plant.SetVelocities(context, v)
        np.testing.assert_array_equal(dynamics.terms(q, v)[1], robot.plant.CalcBiasTerm(context))


def test_mass_matrix_positive_definite(dynamics, samples):
    for q, _ in samples:
        assert np.linalg.eigvalsh(dynamics.mass_matrix(q)).min() > 0.0


@pytest.mark.parametrize("which", ["lwr", "drive"])
def test_terms_obey_plant_dynamics(which, request, samples):
    """M v̇ + C v + g = τ with the plant's own forward dynamics (the thesis' sign of g); on the
    drive model the plant applies −D q̇ itself, so this holds only with D q̇ inside C v."""
    robot = request.getfixturevalue("robot" if which == "lwr" else "drive_robot")
    dynamics = Dynamics(robot.plant)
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


def test_the_fast_kernels_are_numpys_and_scipys_and_refuse_what_they_refuse(dynamics, samples):
    """dynamics' eigh, solve and generalized eigenvalue skip the public wrappers: the same
    results, and a non-finite state, a non-finite or singular matrix still raise (the
    fail-safes turn that into "brake"), never a NaN passed on."""
    import scipy.linalg

    from drake_brake.dynamics import largest_generalized_eigenvalue, solve

    for q, v in samples[:5]:
        M, Cv, g = dynamics.terms(q, v)
        M_w = dynamics.terms(q[::-1].copy(), v)[0]
        w, Q = decouple(M)
        w_np, Q_np = np.linalg.eigh(M)
        np.testing.assert_array_equal(w, w_np)
        np.testing.assert_array_equal(Q, Q_np)
        np.testing.assert_array_equal(solve(M, Cv + g), np.linalg.solve(M, Cv + g))
        assert largest_generalized_eigenvalue(M, M_w) == float(
            scipy.linalg.eigh(M, M_w, eigvals_only=True)[-1]
        )
    q, v = samples[0]
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(DrakeBrakeError, match="the state must be finite"):
            dynamics.terms(np.where(np.arange(7) == 3, bad, q), v)
        with pytest.raises(DrakeBrakeError, match="the state must be finite"):
            dynamics.terms(q, np.where(np.arange(7) == 5, bad, v))
    M = dynamics.terms(q, v)[0]
    with np.errstate(invalid="ignore"), pytest.raises(np.linalg.LinAlgError):
        decouple(np.full((7, 7), np.nan))
    with np.errstate(invalid="ignore"), pytest.raises(np.linalg.LinAlgError):
        solve(np.zeros((7, 7)), np.ones(7))
    with pytest.raises((np.linalg.LinAlgError, ValueError)):
        largest_generalized_eigenvalue(M, -M)  # B not positive definite
