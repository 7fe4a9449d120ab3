"""NominalController and JointMotion: the profile, the computed torque, the ports, the errors."""

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import JointLimits, Robot
from drake_brake.systems import NominalController
from drake_brake.systems.nominal_controller import PEAK_VELOCITY_FACTOR, JointMotion

Q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])
Q1 = np.array([0.6, 0.3, -0.2, -1.0, 0.3, 0.6, 0.5])
Q2 = np.array([-0.4, 0.4, 0.1, -1.3, 0.0, 0.9, 0.0])
DURATIONS = [1.0, 1.5]


@pytest.fixture(scope="module")
def dut(robot) -> NominalController:
    return NominalController(plant=robot.plant, initial=Q0, waypoints=[Q1, Q2], durations=DURATIONS)


def test_profile_passes_the_waypoints_at_rest():
    motion = JointMotion(initial=Q0, waypoints=[Q1, Q2], durations=DURATIONS)
    assert motion.end_time == pytest.approx(2.5)
    for t, q in ((0.0, Q0), (1.0, Q1), (2.5, Q2), (9.0, Q2)):
        q_d, v_d, a_d = motion(t)
        np.testing.assert_allclose(q_d, q, atol=1e-12)
        np.testing.assert_allclose(v_d, 0.0, atol=1e-12)
        np.testing.assert_allclose(a_d, 0.0, atol=1e-9)
    # Velocity and acceleration are the derivatives of the position (central differences).
    h = 1e-6
    for t in (0.3, 1.7):
        q_m, q_p = motion(t - h)[0], motion(t + h)[0]
        v_m, v_p = motion(t - h)[1], motion(t + h)[1]
        np.testing.assert_allclose(motion(t)[1], (q_p - q_m) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(motion(t)[2], (v_p - v_m) / (2 * h), atol=1e-4)
    # The peak velocity is at mid-segment, 1.875 Δq / T.
    np.testing.assert_allclose(motion(0.5)[1], PEAK_VELOCITY_FACTOR * (Q1 - Q0), atol=1e-12)
    np.testing.assert_allclose(
        motion.peak_velocity(),
        np.maximum(1.875 * np.abs(Q1 - Q0) / 1.0, 1.875 * np.abs(Q2 - Q1) / 1.5),
    )


def test_ports(dut):
    assert dut.num_input_ports() == 1 and dut.num_output_ports() == 1
    assert dut.get_input_port(0).get_name() == "state"
    assert dut.get_input_port(0).size() == 14
    assert dut.get_output_port(0).get_name() == "actuation"
    assert dut.get_output_port(0).size() == 7


def _torque(dut, t, x):
    """Runs the periodic update at time t on state input x, then evaluates the output."""
    context = dut.CreateDefaultContext()
    context.SetTime(t)
    dut.get_input_port(0).FixValue(context, x)
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context).value())
    return dut.get_output_port(0).Eval(context)


def test_on_the_path_the_torque_is_the_inverse_dynamics(dut, dynamics):
    for t in (0.0, 0.4, 1.3):
        q_d, v_d, a_d = dut.motion(t)
        M, Cv, g = dynamics.terms(q_d, v_d)
        np.testing.assert_allclose(
            _torque(dut, t, np.concatenate([q_d, v_d])), M @ a_d + Cv + g, rtol=1e-9, atol=1e-9
        )


def test_tracking_error_adds_the_pd_term(dut, dynamics):
    t = 0.7
    q_d, v_d, a_d = dut.motion(t)
    dq = np.full(7, 0.002)
    dv = np.full(7, -0.01)
    q, v = q_d - dq, v_d - dv
    M, Cv, g = dynamics.terms(q, v)
    expected = M @ (a_d + dut.kp * dq + dut.kd * dv) + Cv + g
    assert dut.kp == pytest.approx(900.0) and dut.kd == pytest.approx(60.0)
    np.testing.assert_allclose(_torque(dut, t, np.concatenate([q, v])), expected, rtol=1e-9)


def test_torque_is_clipped_to_the_effort_limits(dut, robot):
    x = np.concatenate([Q0 + 1.0, np.zeros(7)])  # 1 rad off everywhere: saturates
    tau = _torque(dut, 0.0, x)
    np.testing.assert_array_less(np.abs(tau), robot.limits.effort + 1e-12)
    assert np.any(np.isclose(np.abs(tau), robot.limits.effort))


def test_torque_is_held_between_ticks(robot):
    """Closed loop on the continuous plant: the torque changes only at the 1 kHz ticks, and the
    arm follows the motion closely."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(Robot.load().plant)
    dut = builder.AddSystem(
        NominalController(plant=plant, initial=Q0, waypoints=[Q1], durations=[1.0])
    )
    builder.Connect(plant.get_state_output_port(), dut.get_input_port(0))
    builder.Connect(dut.get_output_port(0), plant.get_actuation_input_port())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, 0.001)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ResetIntegratorFromFlags(simulator, "runge_kutta3", 0.001)
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), Q0)
    simulator.AdvanceTo(0.0105)
    held = dut.get_output_port(0).Eval(dut.GetMyContextFromRoot(context)).copy()
    simulator.AdvanceTo(0.0109)
    np.testing.assert_array_equal(
        dut.get_output_port(0).Eval(dut.GetMyContextFromRoot(context)), held
    )
    simulator.AdvanceTo(1.2)
    log = state_log.FindLog(context)
    errors = [
        np.max(np.abs(x[:7] - dut.motion(t)[0]))
        for t, x in zip(log.sample_times(), log.data().T, strict=True)
    ]
    assert max(errors) < 0.005  # rad


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            {"waypoints": [Q1, [0.0, 2.2, 0.0, 0.0, 0.0, 0.0, 0.0]]},
            r"motion\.waypoints\[1\]: lwr_a2 = 2\.2 rad is outside the joint limits",
        ),
        ({"initial": [3.0, 0, 0, 0, 0, 0, 0]}, r"motion\.initial: lwr_a1 = 3 rad is outside"),
        ({"durations": [1.0]}, r"motion\.durations: needs one duration per waypoint \(2\)"),
        ({"durations": [1.0, 0.0]}, r"motion\.durations\[1\] must be > 0 s"),
        ({"durations": [0.1, 1.5]}, r"motion\.durations\[0\] = 0\.1 s is too short: lwr_a1"),
        ({"waypoints": [Q1, Q2[:6]]}, r"motion\.waypoints\[1\] must be 7 finite angles"),
        ({"frequency": 1000.0}, r"motion\.frequency must be in \(0, 500\] rad/s"),
        ({"control_period": 0.0}, r"control_period must be in \(0, 0\.1\] s"),
        ({"effort_scale": 1.5}, r"motion\.effort_scale must be in \(0, 1\]"),
    ],
)
def test_bad_motion_raises_naming_the_field(robot, kwargs, match):
    args = {"initial": Q0, "waypoints": [Q1, Q2], "durations": DURATIONS, **kwargs}
    with pytest.raises(DrakeBrakeError, match=match):
        NominalController(plant=robot.plant, **args)


def test_joint_motion_check_names_joints_by_index_without_names():
    limits = JointLimits.from_plant(Robot.load().plant)
    with pytest.raises(DrakeBrakeError, match=r"motion\.waypoints\[0\]: joint 3 = -2\.5 rad"):
        JointMotion(
            initial=Q0, waypoints=[[0, 0, 0, -2.5, 0, 0, 0]], durations=[5.0], limits=limits
        )
