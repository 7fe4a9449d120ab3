"""MeasuredState: consumers at t_k see x(t_{k−L}); encoder quantisation; seeded Gaussian noise."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.errors import DrakeBrakeError
from drake_brake.systems import MeasuredState

N, DT = 7, 0.001
SLOPE = np.linspace(1.0, 2.0, 2 * N)  # the input ramp x(t) = X0 + SLOPE·t
X0 = np.linspace(-0.5, 0.5, 2 * N)


def ramp(t):
    return X0 + SLOPE * t


def consumer_samples(latency, ticks=6):
    """What a discrete consumer (a ZeroOrderHold, updating at t_k like the controllers) holds
    after each tick k, with the ramp as the plant's state."""
    builder = DiagramBuilder()
    times = np.array([0.0, 1.0])
    source = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, np.column_stack([X0, ramp(1)])))
    )
    dut = builder.AddSystem(
        MeasuredState(n=N, period=DT, latency_ticks=latency, initial_state=X0 - 1.0)
    )
    hold = builder.AddSystem(ZeroOrderHold(DT, 2 * N))
    builder.Connect(source.get_output_port(), dut.GetInputPort("state"))
    builder.Connect(dut.GetOutputPort("measured_state"), hold.get_input_port())
    simulator = Simulator(builder.Build())
    out = []
    for k in range(ticks):
        simulator.AdvanceTo((k + 0.5) * DT)
        out.append(hold.get_output_port().Eval(hold.GetMyContextFromRoot(simulator.get_context())))
    return np.array(out)


def test_ports():
    dut = MeasuredState(n=N, period=DT)
    assert [dut.get_input_port(0).get_name(), dut.get_output_port(0).get_name()] == [
        "state",
        "measured_state",
    ]
    assert dut.HasDirectFeedthrough(input_port=0, output_port=0)  # latency 0: x(t_k) itself
    delayed = MeasuredState(n=N, period=DT, latency_ticks=2)
    assert not delayed.HasDirectFeedthrough(input_port=0, output_port=0)


@pytest.mark.parametrize("latency", [0, 1, 3])
def test_the_consumer_at_t_k_sees_the_state_of_t_k_minus_latency(latency):
    held = consumer_samples(latency)
    for k, y in enumerate(held):
        expected = ramp((k - latency) * DT) if k >= latency else X0 - 1.0  # before: the initial
        np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12, err_msg=f"tick {k}")


def test_latency_zero_without_resolution_or_noise_is_the_input_bit_for_bit():
    dut = MeasuredState(n=N, period=DT)
    context = dut.CreateDefaultContext()
    x = np.random.default_rng(3).normal(size=2 * N)
    dut.GetInputPort("state").FixValue(context, x)
    np.testing.assert_array_equal(dut.GetOutputPort("measured_state").Eval(context), x)


def test_quantises_positions_only():
    dut = MeasuredState(n=N, period=DT, position_resolution=0.01)
    context = dut.CreateDefaultContext()
    q = np.array([0.0, 0.004, 0.006, -0.006, 0.0149, 1.2345, -2.0])
    v = np.linspace(-1.0, 1.0, N) + 1e-4
    dut.GetInputPort("state").FixValue(context, np.concatenate([q, v]))
    y = dut.GetOutputPort("measured_state").Eval(context)
    np.testing.assert_allclose(y[:N], [0.0, 0.0, 0.01, -0.01, 0.01, 1.23, -2.0], atol=1e-15)
    np.testing.assert_array_equal(y[N:], v)
    assert np.all(np.abs(y[:N] - q) <= 0.005 + 1e-15)


def noise_run(seed, ticks, sigma_q=0.01, sigma_v=0.1, latency=0):
    """The measurement error at each of `ticks` ticks (the input held at a fixed state)."""
    dut = MeasuredState(
        n=N,
        period=DT,
        latency_ticks=latency,
        position_noise=sigma_q,
        velocity_noise=sigma_v,
        seed=seed,
    )
    context = dut.CreateDefaultContext()
    x = np.linspace(-1.0, 1.0, 2 * N)
    dut.GetInputPort("state").FixValue(context, x)
    out = dut.GetOutputPort("measured_state")
    errors = []
    for _ in range(ticks):
        errors.append(out.Eval(context) - x)
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return np.array(errors)


def test_noise_statistics():
    ticks, sigma_q, sigma_v = 2000, 0.01, 0.1
    e = noise_run(seed=5, ticks=ticks, sigma_q=sigma_q, sigma_v=sigma_v)
    samples = ticks * N
    for part, sigma in ((e[:, :N], sigma_q), (e[:, N:], sigma_v)):
        # σ within 4 standard errors (σ/√(2N)), the mean within 4 σ/√N.
        assert abs(part.std() - sigma) <= 4 * sigma / np.sqrt(2 * samples)
        assert abs(part.mean()) <= 4 * sigma / np.sqrt(samples)
    # Independent between ticks and joints.
    assert abs(np.corrcoef(e[:-1, 0], e[1:, 0])[0, 1]) < 4 / np.sqrt(ticks)
    assert abs(np.corrcoef(e[:, 0], e[:, 1])[0, 1]) < 4 / np.sqrt(ticks)


def test_noise_is_reproducible_and_seeded():
    a, b, c = noise_run(1, 50), noise_run(1, 50), noise_run(2, 50)
    np.testing.assert_array_equal(a, b)
    assert np.all(a != c)
    # The same measurements, delayed: noise belongs to the measurement, not to when it is read.
    delayed = noise_run(1, 53, latency=3)
    np.testing.assert_array_equal(delayed[3:], a)


def test_calc_has_no_side_effects():
    dut = MeasuredState(n=N, period=DT, position_noise=0.01, velocity_noise=0.1)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("state").FixValue(context, np.zeros(2 * N))
    port = dut.GetOutputPort("measured_state")
    first = port.Eval(context).copy()
    np.testing.assert_array_equal(
        dut.CreateDefaultContext().get_discrete_state(0).value()[1:], first
    )
    np.testing.assert_array_equal(port.Eval(context.Clone()), first)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"latency_ticks": -1}, "sensing.latency_ticks must be an integer ≥ 0"),
        ({"latency_ticks": 1.5}, "sensing.latency_ticks must be an integer ≥ 0"),
        ({"position_noise": -0.1}, "sensing.position_noise must be ≥ 0 rad"),
        ({"position_resolution": float("nan")}, "sensing.position_resolution must be ≥ 0"),
        ({"initial_state": [0.0] * 3}, "initial_state must be 14 finite numbers"),
    ],
)
def test_rejects_bad_settings(kwargs, match):
    with pytest.raises(DrakeBrakeError, match=match):
        MeasuredState(n=N, period=DT, **kwargs)
