"""ActuationDelay: the command computed at t_k reaches the motors at t_{k+L}, exactly."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.errors import DrakeBrakeError
from drake_brake.systems import ActuationDelay

N, DT = 7, 0.001
SLOPE = np.linspace(10.0, 20.0, N)
INITIAL = np.full(N, -3.0)


def command(k):
    """The command computed at tick k (a controller's held torque)."""
    return SLOPE * k * DT + 1.0


@pytest.mark.parametrize("latency", [0, 1, 2, 5])
def test_the_command_of_t_k_reaches_the_motors_at_t_k_plus_latency(latency):
    builder = DiagramBuilder()
    times = np.array([0.0, 1.0])
    ramp = builder.AddSystem(
        TrajectorySource(
            PiecewisePolynomial.FirstOrderHold(times, np.column_stack([command(0), command(1000)]))
        )
    )
    controller = builder.AddSystem(ZeroOrderHold(DT, N))  # computes at t_k, holds to t_{k+1}
    dut = builder.AddSystem(ActuationDelay(n=N, period=DT, latency_ticks=latency, initial=INITIAL))
    builder.Connect(ramp.get_output_port(), controller.get_input_port())
    builder.Connect(controller.get_output_port(), dut.GetInputPort("actuation"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    # The command "before t_0" (what the diagram's nominal controller is latched to).
    controller.SetVectorState(controller.GetMyMutableContextFromRoot(root), INITIAL)
    context = dut.GetMyContextFromRoot(root)
    for k in range(8):
        for fraction in (0.01, 0.5, 0.99):  # all through [t_k, t_{k+1})
            simulator.AdvanceTo((k + fraction) * DT)
            got = dut.GetOutputPort("delayed_actuation").Eval(context)
            expected = command(k - latency) if k >= latency else INITIAL
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=f"t_{k}")


def test_no_latency_is_feedthrough_bit_for_bit():
    dut = ActuationDelay(n=N, period=DT)
    assert dut.HasDirectFeedthrough(input_port=0, output_port=0)
    assert dut.num_discrete_state_groups() == 0
    context = dut.CreateDefaultContext()
    u = np.random.default_rng(0).normal(size=N)
    dut.GetInputPort("actuation").FixValue(context, u)
    np.testing.assert_array_equal(dut.GetOutputPort("delayed_actuation").Eval(context), u)
    assert not ActuationDelay(n=N, period=DT, latency_ticks=1).HasDirectFeedthrough(0, 0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"latency_ticks": -2}, "actuation.latency_ticks must be an integer ≥ 0"),
        ({"initial": [1.0, np.nan] + [0.0] * 5}, "initial must be 7 finite numbers"),
        ({"period": 0.0}, "period must be in"),
    ],
)
def test_rejects_bad_settings(kwargs, match):
    kwargs = {"n": N, "period": DT} | kwargs
    with pytest.raises(DrakeBrakeError, match=match):
        ActuationDelay(**kwargs)
