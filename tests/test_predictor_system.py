"""BrakingTrajectoryPredictor: ports, the held prediction, failures reported as None."""

import math
import re

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.systems.predictor import BrakingTrajectoryPredictor, PredictionResult

PERIOD = 0.001


class FakePredictor(Predictor):
    """Straight-line 'braking': q + v·t for t = 0, 0.01, 0.02 s; can raise or return NaN."""

    name = "fake"

    def __init__(self, robot, mode="ok"):
        super().__init__(robot=robot, law=None)
        self.mode = mode
        self.calls = 0

    def predict(self, q, v):
        self.calls += 1
        if self.mode == "raise":
            raise DrakeBrakeError("state: v[0] = 9 rad/s is outside the velocity limits")
        t = np.array([0.0, 0.01, 0.02])
        Q = q + np.outer(t, v)
        if self.mode == "nan":
            Q[1, 2] = np.nan
        return Prediction(t=t, q=Q, v=np.tile(v, (3, 1)), stop_time=0.02, ee=np.zeros((3, 3)))


def make(robot, mode="ok"):
    dut = BrakingTrajectoryPredictor(predictor=FakePredictor(robot, mode), period=PERIOD)
    return dut, dut.CreateDefaultContext()


def test_ports(robot):
    dut, _ = make(robot)
    assert dut.num_input_ports() == 2 and dut.num_output_ports() == 2
    assert dut.get_input_port(0).get_name() == "state"
    assert dut.GetInputPort("state").size() == 14
    assert dut.GetInputPort("fired").size() == 1
    assert dut.GetOutputPort("compute_time").size() == 1
    assert dut.GetOutputPort("prediction").get_name() == "prediction"


def test_once_fired_it_stops_predicting_and_holds_the_last_prediction(robot):
    dut, context = make(robot)
    x1 = np.concatenate([np.full(7, 0.1), np.full(7, 1.0)])
    dut.GetInputPort("state").FixValue(context, x1)
    dut.GetInputPort("fired").FixValue(context, [0.0])
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(2.5 * PERIOD)
    calls, before = dut.predictor.calls, dut.GetOutputPort("prediction").Eval(context)
    dut.GetInputPort("state").FixValue(context, -x1)
    dut.GetInputPort("fired").FixValue(context, [1.0])
    simulator.AdvanceTo(5.5 * PERIOD)
    after = dut.GetOutputPort("prediction").Eval(context)
    assert dut.predictor.calls == calls  # no prediction once the trigger has latched
    assert after.prediction is before.prediction and after.time == before.time
    assert math.isnan(dut.GetOutputPort("compute_time").Eval(context)[0])  # none made


def test_nothing_before_the_first_update(robot):
    dut, context = make(robot)
    result = dut.GetOutputPort("prediction").Eval(context)
    assert isinstance(result, PredictionResult) and result.prediction is None
    assert math.isnan(dut.GetOutputPort("compute_time").Eval(context)[0])


def test_holds_the_prediction_from_the_latest_update(robot):
    dut, context = make(robot)
    x1 = np.concatenate([np.full(7, 0.1), np.full(7, 1.0)])
    x2 = np.concatenate([np.full(7, -0.2), np.full(7, 0.5)])
    dut.GetInputPort("state").FixValue(context, x1)
    simulator = Simulator(dut, context)
    simulator.Initialize()  # the initialization update predicts from x1
    result = dut.GetOutputPort("prediction").Eval(context)
    np.testing.assert_allclose(result.prediction.q[2], 0.1 + 0.02 * 1.0)
    assert result.error == ""
    compute_time = dut.GetOutputPort("compute_time").Eval(context)[0]
    assert math.isfinite(compute_time) and compute_time >= 0
    dut.GetInputPort("state").FixValue(context, x2)
    # Held: the output does not follow the input between updates.
    np.testing.assert_allclose(dut.GetOutputPort("prediction").Eval(context).prediction.q[0], 0.1)
    simulator.AdvanceTo(1.5 * PERIOD)
    result = dut.GetOutputPort("prediction").Eval(context)
    np.testing.assert_allclose(result.prediction.q[0], -0.2)
    np.testing.assert_allclose(result.prediction.q[2], -0.2 + 0.02 * 0.5)
    calls = dut.predictor.calls
    simulator.AdvanceTo(3.5 * PERIOD)  # one predict call per period
    assert dut.predictor.calls == calls + 2


@pytest.mark.parametrize(
    "mode, message",
    [
        ("raise", "DrakeBrakeError: state: v\\[0\\] = 9 rad/s"),
        ("nan", "prediction.q is not finite"),
    ],
)
def test_failure_is_none_with_the_reason(robot, mode, message):
    dut, context = make(robot, mode)
    dut.GetInputPort("state").FixValue(context, np.zeros(14))
    Simulator(dut, context).Initialize()
    result = dut.GetOutputPort("prediction").Eval(context)
    assert result.prediction is None
    assert re.search(message, result.error)
    assert math.isfinite(dut.GetOutputPort("compute_time").Eval(context)[0])


@pytest.mark.parametrize("period", [0.0, -0.001, math.nan, math.inf])
def test_bad_period(robot, period):
    with pytest.raises(
        DrakeBrakeError, match=rf"predictor: period must be in \[0\.0001, 0\.1\] s, got {period}"
    ):
        BrakingTrajectoryPredictor(predictor=FakePredictor(robot), period=period)


class BufferPredictor(FakePredictor):
    """Returns the same output buffer every call (as a predictor reusing its buffers may)."""

    def predict(self, q, v):
        prediction = super().predict(q, v)
        if not hasattr(self, "buffer"):
            self.buffer = prediction.q
        self.buffer[...] = prediction.q
        return Prediction(
            prediction.t, self.buffer, prediction.v, prediction.stop_time, prediction.ee
        )


def test_held_prediction_is_an_immutable_copy(robot):
    dut = BrakingTrajectoryPredictor(predictor=BufferPredictor(robot), period=PERIOD)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("state").FixValue(context, np.concatenate([np.full(7, 0.1), np.zeros(7)]))
    Simulator(dut, context).Initialize()
    held = dut.GetOutputPort("prediction").Eval(context).prediction
    dut.predictor.predict(np.full(7, 0.3), np.zeros(7))  # overwrites the predictor's buffer
    np.testing.assert_allclose(held.q, 0.1)
    with pytest.raises(ValueError, match="read-only"):
        held.q[0, 0] = 1.0


def test_a_state_that_cannot_be_evaluated_is_no_prediction(robot):
    """The state input may come from a system that fails (the latency compensation): the update
    stores no prediction, with the reason, so the trigger brakes; the simulation goes on."""
    from pydrake.systems.framework import DiagramBuilder, LeafSystem

    class Broken(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorOutputPort("state", 14, self._calc)

        def _calc(self, context, output):
            raise RuntimeError("no measurement")

    builder = DiagramBuilder()
    source = builder.AddSystem(Broken())
    dut = builder.AddSystem(
        BrakingTrajectoryPredictor(predictor=FakePredictor(robot), period=0.001)
    )
    builder.Connect(source.get_output_port(), dut.GetInputPort("state"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.0025)
    context = dut.GetMyContextFromRoot(simulator.get_context())
    result = dut.GetOutputPort("prediction").Eval(context)
    assert result.prediction is None
    assert result.error == "state: RuntimeError: no measurement"
    assert result.time == pytest.approx(0.002)


def test_the_end_effector_path_only_where_drawn():
    """Without Meshcat the diagram's predictions leave out Prediction.ee ((0, 3): nothing reads
    it); the rest is the same as with it, for a payload range's paths too."""
    from drake_brake.diagram import make_diagram
    from drake_brake.scenario import load_scenario

    for name in ("sphere", "sphere_real"):  # sphere_real: a payload range
        _, h = make_diagram(load_scenario(name))
        predictor = h.predictor.predictor
        q = np.array([-0.5, -0.6, 0.0, -1.0, 0.0, 1.0, 0.0])
        v = np.array([1.0, 1.0, 0.0, -1.2, 0.0, 0.0, 0.0])
        lean = predictor.predict(q, v)
        predictor.track_end_effector(True)
        full = predictor.predict(q, v)
        assert lean.ee.shape == (0, 3) and full.ee.shape == (len(full.q), 3)
        np.testing.assert_array_equal(lean.q, full.q)
        np.testing.assert_array_equal(lean.t, full.t)
        assert lean.breaks == full.breaks and (name == "sphere") == (not full.breaks)
        np.testing.assert_allclose(full.ee, h.robot.ee_positions(full.q))
        result = h.predictor.predict(np.concatenate([q, v]))  # a valid result either way
        assert result.prediction is not None
