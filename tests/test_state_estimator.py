"""StateEstimator: the measured state extrapolated over the declared latency with the commanded
torques; in the closed loop, braking with latency as stable and as short of ε as without."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import format_summary, run
from drake_brake.scenario import load_scenario
from drake_brake.systems import StateEstimator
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
