"""Braking-trajectory predictors: accuracy against the braking simulation, convergence, errors."""

import numpy as np
import pytest

from drake_brake.braking import (
    LAWS,
    BrakingLaw,
    BrakingParams,
    Propagation,
    align_modes,
    hypercube_scale,
    make_law,
    register_law,
    simultaneous_braking,
)
from drake_brake.braking_simulator import BrakingSimulator
from drake_brake.dynamics import Dynamics, decouple
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import (
    PREDICTOR_CLASSES,
    PREDICTORS,
    Prediction,
    Predictor,
    make_predictor,
    supporting,
)
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor
from drake_brake.robot import DEFAULT_MODEL, Robot, load_defaults  # noqa: E402

LWR_DAMPING = load_defaults(DEFAULT_MODEL).damping  # the LWR's own gains

NOMINAL_Q = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])


def _law(params: BrakingParams, robot: Robot) -> BrakingLaw:
    """The law as the braking simulator builds it (1 kHz, the LWR's default damping gains)."""
    return make_law(
        params,
        effort_limit=robot.limits.effort,
        control_period=0.001,
        default_damping=LWR_DAMPING,
    )


# Two coaxial vertical revolute joints, link 2 carrying an off-axis mass and the end-effector
# frame 0.5 m out: rotations about one fixed vertical axis, so M is constant (and coupled:
# [[I1 + I2, I2], [I2, I2]]), C q̇ = 0 and g = 0 — the constant-inertia model is exact here.
COAXIAL_URDF = """<?xml version="1.0"?>
<robot name="coaxial">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0.1 0 0"/><mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.3 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2.0" effort="100"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="3.0" effort="40"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link2"/><child link="tool"/>
    <origin xyz="0.5 0 0"/></joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint><actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="t2"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint><actuator name="m2"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
"""


@pytest.fixture(scope="module")
def coaxial_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "coaxial.urdf"
    path.write_text(COAXIAL_URDF)
    return str(path)


def coaxial_params(controller: str) -> BrakingParams:
    # Gains giving time constants near 0.03 s on this arm's modal inertias (~0.1–0.5 kg·m²).
    damping = [12.0, 4.0] if controller == "joint_damping" else []
    return BrakingParams(controller=controller, damping=damping)


@pytest.mark.parametrize("controller", ["simultaneous", "hypercube", "joint_damping"])
def test_constant_inertia_matches_simulation_where_inertia_is_constant(coaxial_model, controller):
    params = coaxial_params(controller)
    sim = BrakingSimulator(params, model=coaxial_model, base_frame="base", ee_frame="tool")
    robot = sim.robot
    dynamics = Dynamics(robot.plant)
    q0, v0 = np.array([0.3, -0.5]), np.array([2.0, -3.0])
    log = sim.run(q0, v0)
    assert log.stopped
    # The premise: M, C q̇ and g do not change along the braking motion.
    M0, Cv0, g0 = dynamics.terms(log.q[0], log.v[0])
    for k in (len(log.t) // 2, log.stop_index):
        M, Cv, g = dynamics.terms(log.q[k], log.v[k])
        np.testing.assert_allclose(M, M0, atol=1e-12)
        np.testing.assert_allclose(Cv, 0.0, atol=1e-12)
        np.testing.assert_allclose(g, 0.0, atol=1e-12)
    assert abs(M0[0, 1]) > 0.1  # coupled: K_d diagonal does not decouple it
    predictor = make_predictor("constant_inertia", robot=robot, law=_law(params, robot))
    p = predictor.predict(q0, v0)
    truth = log.ee[log.stop_index]
    # What is left is the 1 kHz zero-order hold of the simulated controller.
    tolerance = 2e-3 if controller == "joint_damping" else 2e-4
    np.testing.assert_allclose(p.final_ee, truth, atol=tolerance)
    assert abs(p.stop_time - log.stop_time) <= 0.004
    np.testing.assert_allclose(p.q[-1], log.q[log.stop_index], atol=tolerance)


def test_constant_inertia_matches_simulation_when_only_joint_1_moves(robot):
    """On the LWR, M does not depend on q1 (vertical first axis). Braking joint 1 alone with
    simultaneous braking keeps the motion on joint 1 (q̈ = −r q̇; only Algorithm 3's last-period
    dead-beat nudges the other joints, by ~1e-5 rad), so M stays constant."""
    params = BrakingParams(controller="simultaneous")
    sim = BrakingSimulator(params)
    dynamics = Dynamics(sim.robot.plant)
    q0 = NOMINAL_Q.copy()
    v0 = np.zeros(7)
    v0[0] = robot.limits.velocity[0]
    log = sim.run(q0, v0)
    assert log.stopped
    q_end = log.q[log.stop_index]
    assert abs(q_end[0] - q0[0]) > 0.01  # it did move
    np.testing.assert_allclose(q_end[1:], q0[1:], atol=1e-4)
    shifted = q0.copy()
    shifted[0] += 1.0
    np.testing.assert_allclose(dynamics.mass_matrix(shifted), dynamics.mass_matrix(q0), atol=1e-12)
    np.testing.assert_allclose(dynamics.mass_matrix(q_end), dynamics.mass_matrix(q0), atol=1e-4)
    law = _law(params, sim.robot)
    p = make_predictor("constant_inertia", robot=sim.robot, law=law).predict(q0, v0)
    np.testing.assert_allclose(p.final_ee, log.ee[log.stop_index], atol=2e-4)


@pytest.fixture(scope="module")
def simultaneous_setup():
    params = BrakingParams(controller="simultaneous")
    sim = BrakingSimulator(params)
    return sim, _law(params, sim.robot)


@pytest.mark.parametrize("scheme", ["start", "midpoint"])
def test_varying_inertia_converges_to_exact(simultaneous_setup, scheme):
    sim, law = simultaneous_setup
    robot = sim.robot
    states = [
        (NOMINAL_Q, robot.limits.velocity),
        (np.array([1.0, -0.6, 0.8, -1.5, -1.0, 1.2, 0.5]), -robot.limits.velocity),
    ]
    exact = make_predictor("exact", robot=robot, law=law)
    errors = []
    for step in (0.04, 0.02, 0.01, 0.005):
        predictor = VaryingInertiaPredictor(robot=robot, law=law, step=step, scheme=scheme)
        errors.append(
            max(
                np.linalg.norm(predictor.predict(q, v).final_ee - exact.predict(q, v).final_ee)
                for q, v in states
            )
        )
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 2e-3


def test_exact_matches_braking_simulation(simultaneous_setup):
    sim, law = simultaneous_setup
    q0, v0 = NOMINAL_Q, sim.robot.limits.velocity
    log = sim.run(q0, v0)
    p = make_predictor("exact", robot=sim.robot, law=law).predict(q0, v0)
    assert p.stop_time == pytest.approx(log.stop_time)
    n = log.stop_index + 1
    np.testing.assert_allclose(p.q, log.q[:n], atol=1e-6)
    np.testing.assert_allclose(p.ee, log.ee[:n], atol=1e-5)


@pytest.mark.parametrize("controller", ["simultaneous", "hypercube", "joint_damping"])
@pytest.mark.parametrize("name", PREDICTORS)
def test_prediction_is_well_formed(robot, controller, name):
    law = _law(BrakingParams(controller=controller), robot)
    predictor = make_predictor(name, robot=robot, law=law)
    assert isinstance(predictor, Predictor)
    q0, v0 = NOMINAL_Q, robot.limits.velocity
    p = predictor.predict(q0, v0)
    assert isinstance(p, Prediction)
    N = len(p.t)
    assert p.q.shape == (N, 7) and p.v.shape == (N, 7) and p.ee.shape == (N, 3)
    assert p.t[0] == 0.0 and np.all(np.diff(p.t) > 0)
    np.testing.assert_array_equal(p.q[0], q0)
    np.testing.assert_array_equal(p.v[0], v0)
    assert p.t[-1] == pytest.approx(p.stop_time)
    assert np.max(np.abs(p.v[-1])) <= 0.01 + 1e-12
    np.testing.assert_allclose(p.ee, robot.ee_positions(p.q), atol=1e-12)


@pytest.mark.parametrize("controller", ["simultaneous", "hypercube", "joint_damping"])
def test_prediction_that_does_not_stop_reports_infinite_stop_time(robot, controller):
    """Cut at max_time before rest: stop_time = inf, which the trigger treats as brake now."""
    law = _law(BrakingParams(controller=controller), robot)
    for predictor in (
        ConstantInertiaPredictor(robot=robot, law=law, max_time=0.01),
        VaryingInertiaPredictor(robot=robot, law=law, step=0.004, max_time=0.01),
        ExactPredictor(robot=robot, law=law, max_time=0.01),
    ):
        p = predictor.predict(NOMINAL_Q, robot.limits.velocity)
        assert p.stop_time == np.inf, predictor.name
        assert p.t[-1] == pytest.approx(0.01) and np.all(np.diff(p.t) > 0), predictor.name


def test_make_predictor_rejects_bad_names_and_steps(robot):
    law = _law(BrakingParams(), robot)
    with pytest.raises(
        DrakeBrakeError,
        match="predictor: unknown 'kalman'; allowed: constant_inertia, varying_inertia, exact",
    ):
        make_predictor("kalman", robot=robot, law=law)
    for step in (0.0, -0.01, float("nan"), float("inf")):
        with pytest.raises(DrakeBrakeError, match="predictor step must be > 0 s"):
            make_predictor("varying_inertia", robot=robot, law=law, step=step)
    with pytest.raises(DrakeBrakeError, match="scheme: unknown 'euler'; allowed: start, midpoint"):
        VaryingInertiaPredictor(robot=robot, law=law, scheme="euler")


@pytest.mark.parametrize("name", PREDICTORS)
def test_predict_rejects_bad_states(robot, name):
    law = _law(BrakingParams(), robot)
    predictor = make_predictor(name, robot=robot, law=law)
    v = robot.limits.velocity
    with pytest.raises(DrakeBrakeError, match=r"state: q must have shape \(7,\), got \(6,\)"):
        predictor.predict(NOMINAL_Q[:6], v)
    with pytest.raises(DrakeBrakeError, match=r"state: v must have shape \(7,\)"):
        predictor.predict(NOMINAL_Q, np.zeros(8))
    bad = NOMINAL_Q.copy()
    bad[3] = np.nan
    with pytest.raises(DrakeBrakeError, match="state: q must be finite"):
        predictor.predict(bad, v)
    with pytest.raises(DrakeBrakeError, match="state: v must be finite"):
        predictor.predict(NOMINAL_Q, np.full(7, np.inf))


@pytest.mark.parametrize("name", PREDICTORS)
def test_prediction_at_rest_is_one_row(robot, name):
    law = _law(BrakingParams(), robot)
    v = np.zeros(7)
    v[6] = 0.005  # below the rest velocity, 0.01 rad/s
    p = make_predictor(name, robot=robot, law=law).predict(NOMINAL_Q, v)
    assert p.stop_time == 0.0 and len(p.t) == 1
    np.testing.assert_array_equal(p.q[0], NOMINAL_Q)


def test_varying_inertia_default_scheme_per_law(robot):
    for controller, scheme in (
        ("simultaneous", "midpoint"),
        ("hypercube", "start"),
        ("joint_damping", "midpoint"),
    ):
        law = _law(BrakingParams(controller=controller), robot)
        assert make_predictor("varying_inertia", robot=robot, law=law).scheme == scheme


@pytest.mark.parametrize("name", ["constant_inertia", "varying_inertia"])
def test_unstable_plain_damping_fails_instead_of_predicting_a_smooth_stop(name):
    """Plain joint damping with the default gains diverges at 1 kHz where joints 1, 3 align
    (q2 near 0); a closed-form decay there would be finite and wrong, so prediction must fail
    (and the trigger brake)."""
    robot = Robot.load()
    params = BrakingParams(controller="joint_damping", smoothing="none")
    law = _law(params, robot)
    predictor = make_predictor(name, robot=robot, law=law)
    q = np.array([0.0, 0.05, 0.0, -1.2, 0.0, 0.8, 0.0])
    if name == "constant_inertia":
        with pytest.raises(DrakeBrakeError, match=r"diverges here .* oscillation_check"):
            predictor.predict(q, robot.limits.velocity)
    else:  # stepped at the control period while saturated, it never comes to rest
        assert not np.isfinite(predictor.predict(q, robot.limits.velocity).stop_time)
    # Away from the alignment the same law is stable and predicted.
    q[1] = 0.8
    assert np.isfinite(predictor.predict(q, robot.limits.velocity).stop_time)


# --- Laws the closed forms know nothing about -----------------------------------------------


@pytest.fixture
def toy_fraction():
    """A law registered for one test: half the simultaneous torque, propagation NUMERICAL."""

    @register_law
    class ToyFraction(BrakingLaw):
        name = "toy_fraction"
        propagation = Propagation.NUMERICAL

        def raw(self, M, v, u_min, u_max, modes):
            return 0.5 * simultaneous_braking(M, v, u_min, u_max)

    yield ToyFraction
    del LAWS["toy_fraction"]


def test_a_new_law_is_one_registered_class(toy_fraction, robot):
    params = BrakingParams(controller="toy_fraction")
    law = _law(params, robot)
    assert type(law) is toy_fraction and law.propagation is Propagation.NUMERICAL
    with pytest.raises(
        DrakeBrakeError, match=r"allowed: joint_damping, hypercube, simultaneous, toy_fraction$"
    ):
        BrakingParams(controller="toy")


def test_a_new_law_brakes_in_the_simulator_and_the_exact_predictor_follows(toy_fraction, dynamics):
    params = BrakingParams(controller="toy_fraction")
    sim = BrakingSimulator(params)
    q0, v0 = NOMINAL_Q, sim.robot.limits.velocity
    log = sim.run(q0, v0)
    assert log.stopped
    # The simulator held the toy's torque: half the simultaneous ũ, plus C q̇ + g.
    M, Cv, g = dynamics.terms(q0, v0)
    u_min, u_max = sim.law.box(Cv, g)
    np.testing.assert_allclose(
        log.tau[0], 0.5 * simultaneous_braking(M, v0, u_min, u_max) + Cv + g, rtol=1e-12
    )
    p = make_predictor("exact", robot=sim.robot, law=_law(params, sim.robot)).predict(q0, v0)
    # As for simultaneous braking (test_exact_matches_braking_simulation).
    assert p.stop_time == pytest.approx(log.stop_time)
    n = log.stop_index + 1
    np.testing.assert_allclose(p.ee, log.ee[:n], atol=1e-5)
    np.testing.assert_allclose(p.final_ee, log.ee[log.stop_index], atol=1e-5)


@pytest.mark.parametrize("name", ["constant_inertia", "varying_inertia"])
def test_closed_form_predictors_refuse_a_numerical_law(toy_fraction, robot, name):
    law = _law(BrakingParams(controller="toy_fraction"), robot)
    message = (
        f"prediction: predictor '{name}' cannot propagate braking law 'toy_fraction' "
        r"\(numerical\); predictors that can: exact$"
    )
    with pytest.raises(DrakeBrakeError, match=message):
        make_predictor(name, robot=robot, law=law)
    with pytest.raises(DrakeBrakeError, match=message):
        PREDICTOR_CLASSES[name](robot=robot, law=law)


def test_predictors_declare_what_they_propagate():
    assert PREDICTORS == ("constant_inertia", "varying_inertia", "exact")
    assert supporting(Propagation.NUMERICAL) == ("exact",)
    assert supporting(Propagation.DAMPING) == PREDICTORS
    assert supporting(Propagation.MODAL_BANG_BANG) == PREDICTORS


# --- The hypercube law without a hypercube (condition (3.10) fails) --------------------------


@pytest.mark.parametrize("name", ["constant_inertia", "varying_inertia"])
def test_hypercube_prediction_where_the_weight_takes_tau_max(dynamics, name):
    """At a tenth of the torque limits the shoulder (joint 2) and elbow (joint 4) cannot hold
    gravity within the scaled limit: there the law takes τ_max (BrakingLaw.torque_limit), so
    their boxes hold zero again and the hypercube exists (held to the scaled limit it did not,
    k = 0, and the law fell back on simultaneous braking's direction). The closed-form
    predictions integrate that law and land where the simulated arm comes to rest."""
    params = BrakingParams(controller="hypercube", limit_scale=0.1)
    sim = BrakingSimulator(params)
    robot = sim.robot
    # Joint 2 moving down, against the torque its box demands: every mode is braked.
    q0 = NOMINAL_Q
    v0 = 0.3 * robot.limits.velocity * np.array([1.0, -1, -1, -1, -1, -1, -1])
    hypercube = _law(params, robot)
    M, Cv, g = dynamics.terms(q0, v0)
    heavy = np.abs(g) >= hypercube.tau_limit
    assert heavy[1] and heavy[3]  # the premise: the scaled limit cannot hold them ...
    np.testing.assert_array_equal(hypercube.torque_limit(g)[heavy], robot.limits.effort[heavy])
    u_min, u_max = hypercube.box(Cv, g)
    assert np.all(u_min < 0.0) and np.all(u_max > 0.0)  # ... τ_max can: (3.10) holds
    assert hypercube_scale(align_modes(*decouple(M))[1], u_min, u_max) > 0.0
    kwargs = {"scheme": "start"} if name == "varying_inertia" else {}
    p = PREDICTOR_CLASSES[name](robot=robot, law=hypercube, **kwargs).predict(q0, v0)
    assert np.isfinite(p.stop_time)
    # The truth: the simulated hypercube controller at 1 kHz. Its stop is no later than the
    # prediction's (to a tick), and not much earlier.
    log = sim.run(q0, v0)
    assert log.stopped
    assert log.stop_time - 0.001 <= p.stop_time <= 1.1 * log.stop_time + 0.001
    error = np.linalg.norm(p.final_ee - log.ee[log.stop_index])
    assert error < 0.1 * log.stop_distance, (error, log.stop_distance)


@pytest.mark.slow
def test_a_new_law_runs_in_a_scenario(toy_fraction):
    """The toy law guards a short, fast pass through the sphere (joint 1 at 1.88 rad/s): the
    closed-form predictors refuse it when the diagram is built, the exact one keeps the arm out."""
    from drake_brake.diagram import make_diagram
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    override = """
motion:
  initial: [-0.8, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]
  waypoints: [[0.6, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]]
  durations: [1.4]
braking: {controller: toy_fraction}
duration: 1.4
"""
    with pytest.raises(DrakeBrakeError, match=r"predictor 'varying_inertia' cannot propagate"):
        make_diagram(load_scenario("sphere", override=override))
    result = run(load_scenario("sphere", override=override + "predictor: {name: exact}"))
    s = result.summary
    assert s["braked"] and not s["collided"]
    assert s["controller"] == "toy_fraction"
    assert s["final_distance_m"] == pytest.approx(0.05, abs=3e-3)  # ε, one tick's approach
    unguarded = run(load_scenario("sphere", override=override + "braking_enabled: false"))
    assert unguarded.summary["collided"]
