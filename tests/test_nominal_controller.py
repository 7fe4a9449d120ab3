"""NominalController and drake_brake.motion: the profile, the computed torque, its sample and hold,
the clip, the ports, the errors."""

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_brake.errors import DrakeBrakeError
from drake_brake.motion import (
    PEAK_VELOCITY_FACTOR,
    check_motion,
    minimum_jerk_trajectory,
    motion_end_time,
    motion_points,
    peak_velocity,
)
from drake_brake.robot import JointLimits, Robot
from drake_brake.systems import NominalController

Q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])
Q1 = np.array([0.6, 0.3, -0.2, -1.0, 0.3, 0.6, 0.5])
Q2 = np.array([-0.4, 0.4, 0.1, -1.3, 0.0, 0.9, 0.0])
DURATIONS = [1.0, 1.5]
KP, KD = 30.0**2, 2.0 * 1.0 * 30.0  # the defaults: ω = 30 rad/s, ζ = 1


@pytest.fixture(scope="module")
def dut(robot) -> NominalController:
    return NominalController(plant=robot.plant, initial=Q0, waypoints=[Q1, Q2], durations=DURATIONS)


def _desired(t):
    """(q_d, q̇_d, q̈_d) of the Q0 → Q1 (1 s) → Q2 (1.5 s) motion, from the formula."""
    if t <= 0.0:
        return Q0, np.zeros(7), np.zeros(7)
    if t >= 2.5:
        return Q2, np.zeros(7), np.zeros(7)
    a, b, t0, T = (Q0, Q1, 0.0, 1.0) if t < 1.0 else (Q1, Q2, 1.0, 1.5)
    s = (t - t0) / T
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    acc = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return a + (b - a) * pos, (b - a) * vel, (b - a) * acc


def _computed_torque(dynamics, t, q, v):
    q_d, v_d, a_d = _desired(t)
    M, Cv, g = dynamics.terms(q, v)
    return M @ (a_d + KP * (q_d - q) + KD * (v_d - v)) + Cv + g


def _tick(dut, t, x):
    """The torque the tick at time t computes from the state input x, then holds."""
    context = dut.CreateDefaultContext()
    context.SetTime(t)
    dut.GetInputPort("state").FixValue(context, x)
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context).value())
    return dut.GetOutputPort("actuation").Eval(context)


def test_trajectory_is_the_quintic_through_the_waypoints():
    trajectory = minimum_jerk_trajectory(initial=Q0, waypoints=[Q1, Q2], durations=DURATIONS)
    assert motion_end_time(trajectory) == pytest.approx(2.5)
    # Hand-computed: s = 1/4 in the first segment (T = 1 s), s = 3/4 in the second (T = 1.5 s).
    for t, a, b, pos, vel, acc in (
        (0.25, Q0, Q1, 0.103515625, 1.0546875, 5.625),
        (2.125, Q1, Q2, 0.896484375, 0.703125, -2.5),
    ):
        np.testing.assert_allclose(trajectory.value(t)[:, 0], a + (b - a) * pos, atol=1e-14)
        np.testing.assert_allclose(trajectory.EvalDerivative(t, 1)[:, 0], (b - a) * vel, atol=1e-13)
        np.testing.assert_allclose(trajectory.EvalDerivative(t, 2)[:, 0], (b - a) * acc, atol=1e-12)
    # At rest on each waypoint, exactly; after the end, the last one is held, exactly.
    for t, q in ((0.0, Q0), (1.0, Q1), (2.5, Q2), (3.0, Q2), (9.0, Q2)):
        np.testing.assert_array_equal(trajectory.value(t)[:, 0], q)
        np.testing.assert_array_equal(trajectory.EvalDerivative(t, 1)[:, 0], 0.0)
        np.testing.assert_array_equal(trajectory.EvalDerivative(t, 2)[:, 0], 0.0)
    points, durations = motion_points(trajectory)
    np.testing.assert_array_equal(points, [Q0, Q1, Q2])
    np.testing.assert_allclose(durations, DURATIONS)
    # The peak velocity is at mid-segment, 1.875 Δq / T.
    np.testing.assert_allclose(
        trajectory.EvalDerivative(0.5, 1)[:, 0], PEAK_VELOCITY_FACTOR * (Q1 - Q0), atol=1e-13
    )
    np.testing.assert_allclose(
        peak_velocity(trajectory),
        np.maximum(1.875 * np.abs(Q1 - Q0) / 1.0, 1.875 * np.abs(Q2 - Q1) / 1.5),
    )


def test_ports(dut):
    assert dut.num_input_ports() == 1 and dut.num_output_ports() == 1
    assert dut.get_input_port(0).get_name() == "state"
    assert dut.get_input_port(0).size() == 14
    assert dut.get_output_port(0).get_name() == "actuation"
    assert dut.get_output_port(0).size() == 7
    assert dut.end_time == pytest.approx(2.5)
    np.testing.assert_allclose(dut.peak_velocity(), peak_velocity(dut.trajectory))


@pytest.mark.parametrize("t", [0.0, 0.25, 0.7, 1.0, 2.125, 2.5, 4.0])
def test_tick_is_the_computed_torque(dut, dynamics, t):
    """τ = M(q)(q̈_d + K_p e + K_d ė) + C q̇ + g, off the path (errors of a few mrad), and on it
    (the inverse dynamics of the motion)."""
    q_d, v_d, _ = _desired(t)
    rng = np.random.default_rng(int(t * 1000))
    q = q_d + rng.uniform(-0.003, 0.003, 7)
    v = v_d + rng.uniform(-0.02, 0.02, 7)
    expected = _computed_torque(dynamics, t, q, v)
    assert np.all(np.abs(expected) < 0.9 * Robot.load().limits.effort)  # not clipped
    tau = _tick(dut, t, np.concatenate([q, v]))
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)
    M, Cv, g = dynamics.terms(q_d, v_d)
    np.testing.assert_allclose(
        _tick(dut, t, np.concatenate([q_d, v_d])), M @ _desired(t)[2] + Cv + g, atol=1e-9
    )


def test_torque_is_clipped_to_the_effort_limits(dut, robot, dynamics):
    x = np.concatenate([Q0 + 1.0, np.zeros(7)])  # 1 rad off everywhere: saturates
    unclipped = _computed_torque(dynamics, 0.0, x[:7], x[7:])
    limit = robot.limits.effort
    assert np.any(np.abs(unclipped) > limit) and np.any(np.abs(unclipped) < limit)
    np.testing.assert_allclose(_tick(dut, 0.0, x), np.clip(unclipped, -limit, limit), rtol=1e-9)
    half = NominalController(
        plant=robot.plant, initial=Q0, waypoints=[Q1], durations=[1.0], effort_scale=0.5
    )
    np.testing.assert_allclose(
        _tick(half, 0.0, x), np.clip(unclipped, -0.5 * limit, 0.5 * limit), rtol=1e-9
    )


def test_torque_is_sampled_at_each_tick_and_held_until_the_next(dynamics):
    """Closed loop on the continuous plant: the torque over [t_k, t_k+1) is the one computed from
    the state and time at t_k, from the first tick at t = 0 on; between ticks it does not move;
    and the arm follows the motion closely."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(Robot.load().plant)
    dut = builder.AddSystem(
        NominalController(plant=plant, initial=Q0, waypoints=[Q1, Q2], durations=DURATIONS)
    )
    builder.Connect(plant.get_state_output_port(), dut.get_input_port(0))
    builder.Connect(dut.get_output_port(0), plant.get_actuation_input_port())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, 0.001)
    torque_log = LogVectorOutput(dut.get_output_port(0), builder, 0.001)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ResetIntegratorFromFlags(simulator, "runge_kutta3", 0.001)
    context = simulator.get_mutable_context()
    dut_context = dut.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), Q0)
    simulator.Initialize()
    np.testing.assert_array_equal(dut.get_output_port(0).Eval(dut_context), 0.0)  # not latched
    simulator.AdvanceTo(0.0004)
    first = dut.get_output_port(0).Eval(dut_context).copy()
    x0 = np.concatenate([Q0, np.zeros(7)])
    np.testing.assert_allclose(first, _computed_torque(dynamics, 0.0, Q0, np.zeros(7)), atol=1e-9)
    assert np.linalg.norm(first) > 10.0  # gravity: the first tick is no zero torque
    simulator.AdvanceTo(0.0009)
    np.testing.assert_array_equal(dut.get_output_port(0).Eval(dut_context), first)
    simulator.AdvanceTo(2.8)
    t = torque_log.FindLog(context).sample_times()
    tau = torque_log.FindLog(context).data().T
    x = state_log.FindLog(context).data().T
    np.testing.assert_allclose(t, state_log.FindLog(context).sample_times())
    # A logger samples at t_k before the tick at t_k: its τ at t_k+1 is the one held since t_k.
    for k in (0, 1, 400, 1000, 1700, 2600):
        expected = _computed_torque(dynamics, t[k], x[k, :7], x[k, 7:])
        np.testing.assert_allclose(tau[k + 1], expected, rtol=1e-9, atol=1e-9)
    assert not np.allclose(tau[401], tau[402])
    np.testing.assert_allclose(x[0], x0)
    errors = [np.max(np.abs(xk[:7] - _desired(tk)[0])) for tk, xk in zip(t, x, strict=True)]
    assert max(errors) < 0.005  # rad
    np.testing.assert_allclose(x[-1, :7], Q2, atol=1e-4)


def test_latch_sets_the_held_torque_to_the_tick_at_the_current_time(dut, dynamics):
    q, v = Q1 + 0.002, np.full(7, 0.01)
    context = dut.CreateDefaultContext()
    context.SetTime(1.3)
    dut.GetInputPort("state").FixValue(context, np.concatenate([q, v]))
    np.testing.assert_array_equal(dut.GetOutputPort("actuation").Eval(context), 0.0)
    dut.latch(context)
    np.testing.assert_allclose(
        dut.GetOutputPort("actuation").Eval(context),
        _computed_torque(dynamics, 1.3, q, v),
        rtol=1e-9,
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            {"waypoints": [Q1, [0.0, 2.2, 0.0, 0.0, 0.0, 0.0, 0.0]]},
            r"motion\.waypoints\[1\]: lwr_a2 = 2\.2 rad is outside the joint limits "
            r"\[-2\.0944, 2\.0944\] rad",
        ),
        ({"initial": [3.0, 0, 0, 0, 0, 0, 0]}, r"motion\.initial: lwr_a1 = 3 rad is outside"),
        ({"initial": [0.0, np.nan, 0, 0, 0, 0, 0]}, r"motion\.initial must be a list of finite"),
        ({"durations": [1.0]}, r"motion\.durations: needs one duration per waypoint \(2\)"),
        ({"durations": [1.0, 0.0]}, r"motion\.durations\[1\] must be > 0 s, got 0\.0"),
        ({"durations": [1.0, np.inf]}, r"motion\.durations\[1\] must be > 0 s, got inf"),
        (
            {"durations": [0.1, 1.5]},
            r"motion\.durations\[0\] = 0\.1 s is too short: lwr_a1 would peak at 11\.25 rad/s, "
            r"over its velocity limit 1\.92 rad/s; allowed: ≥ 0\.586 s",
        ),
        ({"waypoints": [Q1, Q2[:6]]}, r"motion\.waypoints\[1\] must be 7 finite angles"),
        ({"waypoints": [], "durations": []}, r"motion\.waypoints: needs at least one waypoint"),
        ({"initial": Q0[:6], "waypoints": [Q1[:6]], "durations": [1.0]}, r"needs 7 joint angles"),
        ({"frequency": 1000.0}, r"motion\.frequency must be in \(0, 500\] rad/s"),
        ({"control_period": 0.0}, r"control_period must be in \[0\.0001, 0\.1\] s"),
        ({"damping_ratio": 0.0}, r"motion\.damping_ratio must be > 0"),
        ({"effort_scale": 1.5}, r"motion\.effort_scale must be in \(0, 1\]"),
    ],
)
def test_bad_motion_raises_naming_the_field(robot, kwargs, match):
    args = {"initial": Q0, "waypoints": [Q1, Q2], "durations": DURATIONS, **kwargs}
    with pytest.raises(DrakeBrakeError, match=match):
        NominalController(plant=robot.plant, **args)


def test_check_motion_names_joints_by_index_without_names():
    limits = JointLimits.from_plant(Robot.load().plant)
    trajectory = minimum_jerk_trajectory(
        initial=Q0, waypoints=[[0, 0, 0, -2.5, 0, 0, 0]], durations=[5.0]
    )
    with pytest.raises(DrakeBrakeError, match=r"motion\.waypoints\[0\]: joint 3 = -2\.5 rad"):
        check_motion(trajectory, limits)
    check_motion(minimum_jerk_trajectory(initial=Q0, waypoints=[Q1], durations=[1.0]), limits)
