"""StateEstimator: the measured state extrapolated over the declared latency with the commanded
torques; in the closed loop, braking with latency as stable and as short of ε as without."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_brake.braking import BrakingParams, make_law
from drake_brake.diagram import make_diagram
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.layer.estimation import MIN_ACCELERATION_NOISE
from drake_brake.robot import DEFAULT_MODEL, add_robot
from drake_brake.runner import format_summary, run
from drake_brake.scenario import load_scenario
from drake_brake.systems import (
    ActuationDelay,
    BrakingController,
    JointFriction,
    MeasuredState,
    NominalController,
    StateEstimator,
)
from drake_brake.systems.state_estimator import (
    ObserverBounds,
    estimate_velocity_sigma,
    extrapolate,
    joint_gain,
)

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
    builder.Connect(estimator.GetOutputPort("estimated_state"), braking.get_input_port())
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


# --- the observer --------------------------------------------------------------------------------

SIGMA_Q, SIGMA_V = 5.0e-4, 0.05  # rad, rad/s: sphere_real's declared noise


def bounds(n=7, **changes):
    values = dict(
        position_noise=SIGMA_Q,
        velocity_noise=SIGMA_V,
        position_resolution=1.0e-5,
        acceleration_noise=np.full(n, 1.0),
        bias_time=0.02,
    )
    values.update(changes)
    return ObserverBounds(**values)


def test_the_gain_filters_and_is_stable():
    """The steady-state filter's error dynamics (I − K H) F are stable, and the velocity it
    assumes it estimates is well below the measurement's σ_v (and q's below σ_q)."""
    K, P = joint_gain(DT, SIGMA_Q, SIGMA_V, 1.0, 50.0)
    F = np.array([[1.0, DT, 0.5 * DT * DT], [0.0, 1.0, DT], [0.0, 0.0, 1.0]])
    assert np.max(np.abs(np.linalg.eigvals((np.eye(3) - K @ np.eye(3)[:2]) @ F))) < 1.0
    assert np.sqrt(P[1, 1]) < 0.3 * SIGMA_V
    assert np.sqrt(P[0, 0]) < 0.5 * SIGMA_Q
    # Told of a larger model error, it trusts the measurement more.
    K_loose, P_loose = joint_gain(DT, SIGMA_Q, SIGMA_V, 10.0, 500.0)
    assert K_loose[1, 1] > K[1, 1] and P_loose[1, 1] > P[1, 1]


def test_the_estimates_velocity_sigma_bounds_its_error_at_rest(robot):
    """estimate_velocity_sigma (the hold's latch speed, diagram.latch_velocity) against the
    estimator itself: an arm at rest measured with the declared noise, the estimate
    extrapolated over 2 ticks. Its velocity error's σ per joint is within the one derived from
    the gains, and most of it (the derivation also counts the model error the observer is
    told of, absent here: measured 0.66–0.79 of it)."""
    b = bounds(acceleration_noise=np.linspace(0.5, 1.7, 7))
    g = Dynamics(robot.plant).terms(Q0, np.zeros(7))[2]
    x0 = np.concatenate([Q0, np.zeros(7)])
    dut = StateEstimator(
        plant=robot.plant,
        period=DT,
        latency_ticks=2,
        initial_command=g,
        observer=b,
        initial_state=x0,
    )
    context = dut.CreateDefaultContext()
    dut.GetInputPort("command").FixValue(context, g)
    rng = np.random.default_rng(1)
    v = []
    for _ in range(2500):
        noise = np.concatenate([rng.normal(0, SIGMA_Q, 7), rng.normal(0, SIGMA_V, 7)])
        dut.GetInputPort("measured_state").FixValue(context, x0 + noise)
        v.append(dut.GetOutputPort("estimated_state").Eval(context)[7:].copy())
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    ratio = np.std(v[500:], axis=0) / estimate_velocity_sigma(DT, 2, b)
    assert np.all((ratio > 0.5) & (ratio < 1.0)), ratio


def test_without_an_observer_it_is_the_extrapolated_measurement_bit_for_bit(robot):
    dut = StateEstimator(plant=robot.plant, period=DT, latency_ticks=2)
    context = dut.CreateDefaultContext()
    x = np.concatenate([Q0, V0])
    dut.GetInputPort("measured_state").FixValue(context, x)
    dut.GetInputPort("command").FixValue(context, np.full(7, 5.0))
    expected = extrapolate(Dynamics(robot.plant), x, dut.commands(context), DT)
    np.testing.assert_array_equal(dut.GetOutputPort("estimated_state").Eval(context), expected)
    np.testing.assert_array_equal(dut.GetOutputPort("filtered_state").Eval(context), x)


def test_the_filter_steps_once_a_tick_for_the_output_and_the_update(robot, monkeypatch):
    dut = StateEstimator(
        plant=robot.plant,
        period=DT,
        latency_ticks=1,
        observer=bounds(),
        initial_state=np.concatenate([Q0, V0]),
    )
    steps = []
    step = StateEstimator._filter_step
    monkeypatch.setattr(
        StateEstimator, "_filter_step", lambda self, c: steps.append(1) or step(self, c)
    )
    context = dut.CreateDefaultContext()
    dut.GetInputPort("measured_state").FixValue(context, np.concatenate([Q0, V0 + 0.01]))
    dut.GetInputPort("command").FixValue(context, np.full(7, 5.0))
    estimated = dut.GetOutputPort("estimated_state").Eval(context).copy()
    filtered = dut.GetOutputPort("filtered_state").Eval(context).copy()
    updated = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector(1).get_value()
    assert len(steps) == 1  # the output, the filtered output and the update share z_k
    np.testing.assert_array_equal(updated[:14], filtered)
    assert not np.array_equal(estimated, filtered)  # extrapolated over the latency from z_k


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"bias_time": 0.0}, "sensing.filter.bias_time"),
        ({"velocity_noise": -0.1}, "sensing.velocity_noise"),
        ({"acceleration_noise": np.zeros(7)}, "sensing.filter.acceleration_noise"),
        ({"acceleration_noise": np.ones(6)}, "sensing.filter.acceleration_noise"),
    ],
)
def test_bad_observer_bounds_are_named(robot, changes, field):
    with pytest.raises(DrakeBrakeError, match=field):
        StateEstimator(plant=robot.plant, period=DT, observer=bounds(**changes))


def observe(robot, *, latency=1, viscous=None, duration=0.7, observer=None):
    """A moving arm (the nominal controller on the noisy measurement, the plant continuous)
    seen through MeasuredState (σ_q, σ_v, `latency` ticks) and an observing StateEstimator.
    `viscous` (N·m·s/rad per joint): a joint friction the model does not know. Returns the
    truth at each measurement's instant, the measurements, the filtered states and the
    estimates with their truth (n rows each, after a 50 ms transient)."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    add_robot(plant, model=DEFAULT_MODEL, base_frame="")
    plant.Finalize()
    x0 = np.concatenate([Q0, np.zeros(7)])
    measured = builder.AddSystem(
        MeasuredState(
            n=7,
            period=DT,
            latency_ticks=latency,
            position_noise=SIGMA_Q,
            velocity_noise=SIGMA_V,
            seed=3,
            initial_state=x0,
        )
    )
    g = Dynamics(robot.plant).terms(Q0, np.zeros(7))[2]
    nominal = builder.AddSystem(
        NominalController(plant=robot.plant, initial=Q0, waypoints=[Q0 + 0.6], durations=[0.6])
    )
    estimator = builder.AddSystem(
        StateEstimator(
            plant=robot.plant,
            period=DT,
            latency_ticks=latency,
            initial_command=g,
            observer=observer or bounds(),
            initial_state=x0,
        )
    )
    builder.Connect(plant.get_state_output_port(), measured.get_input_port())
    builder.Connect(measured.get_output_port(), nominal.GetInputPort("state"))
    builder.Connect(measured.get_output_port(), estimator.GetInputPort("measured_state"))
    builder.Connect(nominal.GetOutputPort("actuation"), estimator.GetInputPort("command"))
    builder.Connect(nominal.GetOutputPort("actuation"), plant.get_actuation_input_port())
    if viscous is not None:
        friction = builder.AddSystem(JointFriction(n=7, viscous=viscous))
        builder.Connect(plant.get_state_output_port(), friction.GetInputPort("state"))
        builder.Connect(
            friction.GetOutputPort("generalized_force"),
            plant.get_applied_generalized_force_input_port(),
        )
    logs = [
        LogVectorOutput(port, builder, DT)
        for port in (
            plant.get_state_output_port(),
            measured.get_output_port(),
            estimator.GetOutputPort("filtered_state"),
            estimator.GetOutputPort("estimated_state"),
        )
    ]
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_maximum_step_size(DT)
    context = simulator.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), x0)
    nominal.latch(nominal.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(duration)
    truth, y, z, est = (np.asarray(log.FindLog(context).data()).T for log in logs)
    # Logged at t_k before the updates: y_k and z_k stand for x(t_{k−L}), the estimate for
    # x(t_k) (no actuation latency here).
    k = np.arange(50, len(truth))
    return truth[k - latency], y[k], z[k], est[k], truth[k]


def rms(e):
    return np.sqrt(np.mean(np.square(e), axis=0))


def test_the_filtered_state_is_closer_to_the_truth_than_the_measurement(robot):
    truth, y, z, est, now = observe(robot)
    assert np.max(np.abs(truth[:, 7:])) > 0.5  # it did move (rad/s)
    measured_error, filtered_error = rms(y - truth), rms(z - truth)
    assert np.all(filtered_error[7:] < 0.3 * measured_error[7:])  # q̇, every joint
    assert np.all(filtered_error[:7] < 0.6 * measured_error[:7])  # q
    # And the latency's extrapolation keeps that: the estimate of x(t_k) as good.
    assert np.all(rms(est - now)[7:] < 0.3 * measured_error[7:])


def test_an_unmodelled_friction_is_taken_up_not_lagged(robot):
    """A viscous friction the model does not know, 0.5 s⁻¹ × each joint's inertia (about
    1 rad/s² of acceleration error at the motion's ≈ 1.9 rad/s, the observer's σ_a): the
    model's error term b takes it up: on average the filtered velocity lags by a fraction of
    σ_v, and it stays well closer to the truth than the measurement."""
    viscous = 0.5 * np.diag(Dynamics(robot.plant).mass_matrix(Q0))
    truth, y, z, _, _ = observe(robot, viscous=viscous)
    # Measured: 0.008–0.018 rad/s against 0.005–0.007 without the friction (the bias follows
    # the friction's changes with a lag), 0.05 measured.
    assert np.all(rms(z - truth)[7:] < 0.5 * rms(y - truth)[7:])
    assert np.max(np.abs(np.mean(z - truth, axis=0)[7:])) < 0.05 * SIGMA_V


def test_the_filter_is_on_exactly_when_noise_is_declared():
    def observer(override):
        scenario = load_scenario("sphere_real", override=override)
        return make_diagram(scenario)[1].estimator.observer

    quiet = "sensing: {position_noise: 0.0, velocity_noise: 0.0}"
    assert observer(quiet) is None
    assert observer("sensing: {filter: {enabled: false}}") is None
    bounds = observer("")
    assert bounds is not None and bounds.velocity_noise == 0.05
    # Its acceleration noise comes from the payload range [0, 3] kg around the model's 1.5 kg:
    # without a range, only the floor for what the model leaves out.
    np.testing.assert_array_equal(
        observer("known: {payload_mass: [2, 2]}").acceleration_noise,
        np.full(7, MIN_ACCELERATION_NOISE),
    )
    assert np.max(bounds.acceleration_noise) > 2 * MIN_ACCELERATION_NOISE
    assert observer("sensing: {filter: {acceleration_noise: 3.0}}").acceleration_noise[0] == 3.0


@pytest.fixture(scope="module")
def real_runs():
    """sphere_real with its observer, and with the observer off (the raw noisy measurement);
    d̂ exact at every tick (above ε + margin the trigger's is only a bound, which depends on
    what earlier ticks measured: not the prediction's jitter this studies). The deadline off:
    these compare the two runs' figures, which a wall-clock deadline would make depend on the
    machine's load (a held or fail-safe tick where one run overran)."""
    exact = "deadline: false, exact_distance: true"
    return run(load_scenario("sphere_real", override=f"predictor: {{{exact}}}")), run(
        load_scenario(
            "sphere_real",
            override=f"{{predictor: {{{exact}}}, sensing: {{filter: {{enabled: false}}}}}}",
        )
    )


@pytest.mark.slow
def test_the_real_arm_brakes_and_holds_with_the_filter(real_runs):
    filtered, raw = real_runs
    s = filtered.summary
    assert s["braked"] and not s["collided"]
    assert s["min_distance_m"] > s["threshold_m"] - 0.003  # ε, one tick's approach at most
    assert s["hold_time_s"] is not None and s["stop_time_s"] is not None

    # The hold's PD no longer turns σ_v into torque at the limits: its dither after the latch
    # (std of τ per joint) is a fraction of the raw measurement's, and the arm stays put.
    def dither(r):
        return np.std(r.tau[r.t >= r.hold_time + 0.005], axis=0)

    assert np.all(dither(filtered) < 0.5 * dither(raw))
    assert s["drift_after_rest_m"] < 0.5 * raw.summary["drift_after_rest_m"]


def test_the_filter_steadies_the_predicted_distance(real_runs):
    """d̂ tick to tick, before the trigger: the raw measurement's noise moves it by several
    times what the motion does; filtered, by little more than without noise."""

    def jitter(r):
        d = r.predicted_distance[r.predicted_t < r.trigger_time][50:]
        return np.std(np.diff(d))

    filtered, raw = real_runs
    assert jitter(filtered) < 0.4 * jitter(raw)
