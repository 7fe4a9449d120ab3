"""StateEstimator: the measured state extrapolated over the declared latency with the commanded
torques; in the closed loop, braking with latency as stable and as short of ε as without."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_brake.braking import BrakingParams, make_law
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, add_robot
from drake_brake.runner import format_summary, run
from drake_brake.scenario import load_scenario
from drake_brake.systems import (
    ActuationDelay,
    BrakingController,
    MeasuredState,
    StateEstimator,
)
from drake_brake.systems.state_estimator import extrapolate

DT = 0.001
Q0 = np.array([0.3, 0.6, -0.2, -1.1, 0.4, 0.9, -0.3])
V0 = np.array([1.2, -1.0, 1.5, 1.4, -2.0, 1.8, -1.5])


def torques(robot, count, seed=4):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-0.02, 0.02, 7) * robot.limits.effort for _ in range(count)]


def drake_truth(robot, x0, taus):
    """The plant itself (error-controlled integration) under each torque for one period."""
    simulator = Simulator(robot.plant)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    context = simulator.get_mutable_context()
    robot.plant.SetPositionsAndVelocities(context, x0)
    for k, tau in enumerate(taus):
        robot.plant.get_actuation_input_port().FixValue(context, tau)
        simulator.AdvanceTo((k + 1) * DT)
    return robot.plant.GetPositionsAndVelocities(context)


@pytest.mark.parametrize("ticks", [1, 3])
def test_extrapolation_follows_the_plant(robot, ticks):
    x0 = np.concatenate([Q0, V0])
    taus = torques(robot, ticks)
    got = extrapolate(Dynamics(robot.plant), x0, taus, DT)
    truth = drake_truth(robot, x0, taus)
    np.testing.assert_allclose(got, truth, rtol=0, atol=1e-9)
    assert np.linalg.norm(got - x0) > 1e-3  # it did move


def test_no_latency_is_the_measurement_bit_for_bit(robot):
    dut = StateEstimator(plant=robot.plant, period=DT)
    context = dut.CreateDefaultContext()
    x = np.concatenate([Q0, V0])
    dut.GetInputPort("measured_state").FixValue(context, x)
    dut.GetInputPort("command").FixValue(context, np.full(7, 5.0))
    np.testing.assert_array_equal(dut.GetOutputPort("estimated_state").Eval(context), x)


def test_integrates_the_last_latency_commands_oldest_first(robot):
    """At t_k the command input holds u_{k−1}; the state the L − 1 before it."""
    L, initial = 3, np.full(7, -1.0)
    dut = StateEstimator(plant=robot.plant, period=DT, latency_ticks=L, initial_command=initial)
    assert dut.HasDirectFeedthrough(input_port=1, output_port=0)
    context = dut.CreateDefaultContext()
    x = np.concatenate([Q0, V0])
    dut.GetInputPort("measured_state").FixValue(context, x)
    u = torques(robot, 5)
    for k in range(5):
        dut.GetInputPort("command").FixValue(context, u[k])
        expected = ([initial] * L + u[: k + 1])[-L:]
        np.testing.assert_array_equal(np.array(dut.commands(context)), np.array(expected))
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    np.testing.assert_allclose(
        dut.GetOutputPort("estimated_state").Eval(context),
        extrapolate(Dynamics(robot.plant), x, dut.commands(context), DT),
        rtol=0,
        atol=1e-15,
    )


def test_rejects_a_negative_latency(robot):
    with pytest.raises(DrakeBrakeError, match="latency_ticks must be an integer ≥ 0"):
        StateEstimator(plant=robot.plant, period=DT, latency_ticks=-1)


# --- the closed loop -----------------------------------------------------------------------------

ONE_AND_ONE = "{sensing: {latency_ticks: 1}, actuation: {latency_ticks: 1}}"


@pytest.fixture(scope="module", params=["sphere", "sphere_fast"])
def runs(request):
    """(no latency, 1 tick measurement + 1 tick actuation latency) on one scenario."""
    return run(load_scenario(request.param)), run(
        load_scenario(request.param, override=ONE_AND_ONE)
    )


def test_one_tick_each_way_brakes_as_without_latency(runs):
    perfect, delayed = (r.summary for r in runs)
    eps = delayed["threshold_m"]
    assert delayed["latency_ticks"] == 2 and not delayed["latency_bound_exceeded"]
    assert delayed["braked"] and not delayed["collided"]
    assert abs(delayed["final_distance_m"] - eps) <= 0.002
    assert abs(delayed["final_distance_m"] - perfect["final_distance_m"]) <= 0.001
    # Stable: no joint beyond its limit during the stop, nor faster than without latency.
    assert delayed["peak_joint_velocity_ratio_braking"] <= 1.0
    assert delayed["peak_joint_velocity_ratio_braking"] <= (
        perfect["peak_joint_velocity_ratio_braking"] * 1.001
    )
    # And it did come to rest, with the braking torque within the law's box.
    assert delayed["stop_time_s"] is not None
    assert np.all(np.abs(runs[1].tau) <= runs[1].effort_limit * 1.0 + 1e-9)


def test_latency_beyond_the_declared_bound_is_reported():
    """The true measurement latency 3 ticks, the safety layer told (and compensating) 1."""
    told = run(load_scenario("sphere_fast", override="{sensing: {latency_ticks: 1}}")).summary
    beyond = run(
        load_scenario(
            "sphere_fast", override="{sensing: {latency_ticks: 3, assumed_latency_ticks: 1}}"
        )
    ).summary
    assert not told["latency_bound_exceeded"]
    assert beyond["latency_bound_exceeded"]
    assert beyond["sensing"]["latency_ticks"] == 3
    assert beyond["sensing"]["assumed_latency_ticks"] == 1
    assert "WARNING: latency beyond the declared bound" in format_summary(beyond)
    assert "WARNING" not in format_summary(told)
    # Uncompensated ticks cost distance: the arm stops measurably closer than ε.
    assert beyond["final_distance_m"] < told["final_distance_m"] - 0.002


def brake_from(robot, law, x0, *, sensing, actuation, assumed, duration=0.3):
    """The braking controller alone on a continuous plant, behind the sensing/actuation systems
    and the estimator; returns |q̇| at the end, rad/s."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    add_robot(plant, model=DEFAULT_MODEL, base_frame="")
    plant.Finalize()
    measured = builder.AddSystem(
        MeasuredState(n=7, period=DT, latency_ticks=sensing, initial_state=x0)
    )
    estimator = builder.AddSystem(
        StateEstimator(plant=robot.plant, period=DT, latency_ticks=assumed)
    )
    braking = builder.AddSystem(BrakingController(plant=robot.plant, law=law))
    delay = builder.AddSystem(ActuationDelay(n=7, period=DT, latency_ticks=actuation))
    builder.Connect(plant.get_state_output_port(), measured.get_input_port())
    builder.Connect(measured.get_output_port(), estimator.GetInputPort("measured_state"))
    builder.Connect(braking.get_output_port(), estimator.GetInputPort("command"))
    builder.Connect(estimator.get_output_port(), braking.get_input_port())
    builder.Connect(braking.get_output_port(), delay.get_input_port())
    builder.Connect(delay.get_output_port(), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_maximum_step_size(DT)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositionsAndVelocities(context, x0)
    simulator.AdvanceTo(duration)
    return np.abs(plant.GetVelocities(context))


def test_uncompensated_latency_keeps_braking_from_coming_to_rest(robot, braking_states):
    """Algorithm 3's dead-beat step on a one-tick-old velocity never brings the arm to rest;
    compensated (told the latency) it stops as without latency."""
    law = make_law(
        BrakingParams(controller="simultaneous", smoothing="oscillation_check"),
        effort_limit=robot.limits.effort,
        control_period=DT,
    )
    rest = 0.01  # rad/s, the scenarios' rest_velocity
    for q0, v0 in braking_states[:2]:
        x0 = np.concatenate([q0, v0])
        assert brake_from(robot, law, x0, sensing=0, actuation=0, assumed=0).max() < rest
        assert brake_from(robot, law, x0, sensing=1, actuation=0, assumed=0).max() > 2 * rest
        assert brake_from(robot, law, x0, sensing=1, actuation=0, assumed=1).max() < rest
        assert brake_from(robot, law, x0, sensing=1, actuation=1, assumed=2).max() < rest
