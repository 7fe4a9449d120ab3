"""BrakingTrigger: fires at d̂ ≤ ε, latches, fails safe; the same-instant timing in a diagram."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.geometry import ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.clearance import Clearance
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.robot import add_robot, exclude_self_collisions
from drake_brake.systems.predictor import BrakingTrajectoryPredictor, PredictionResult
from drake_brake.systems.trigger import BrakingTrigger

PERIOD = 0.001
THRESHOLD = 0.05
UPRIGHT = np.zeros(7)
TILT = math.atan2(0.4, 0.7 - 0.3105)  # joint 2 tilts the arm's line through the sphere centre


class World:
    """The LWR and the thesis' sphere (Table 6.1) on a continuous plant; gravity off, so an
    unactuated arm stays where it is put."""

    def __init__(self):
        builder = DiagramBuilder()
        self.plant, self.scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        self.instance = add_robot(self.plant)
        self.plant.RegisterCollisionGeometry(
            self.plant.world_body(),
            RigidTransform([-0.4, 0.0, 0.7]),
            Sphere(0.1),
            "sphere",
            ProximityProperties(),
        )
        self.plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
        self.plant.Finalize()
        exclude_self_collisions(self.plant, self.scene_graph, self.instance)
        builder.ExportOutput(self.scene_graph.get_query_output_port(), "query_object")
        self.diagram = builder.Build()
        self.clearance = Clearance(
            diagram=self.diagram,
            plant=self.plant,
            scene_graph=self.scene_graph,
            robot_instance=self.instance,
        )

    def query_object(self, q):
        context = self.diagram.CreateDefaultContext()
        self.plant.SetPositions(self.plant.GetMyMutableContextFromRoot(context), q)
        return self.scene_graph.get_query_output_port().Eval(
            self.scene_graph.GetMyContextFromRoot(context)
        )


@pytest.fixture(scope="module")
def world():
    return World()


def tilted(angle):
    return np.array([0.0, angle, 0, 0, 0, 0, 0])


def result(Q):
    """A PredictionResult whose braking path visits the configurations Q."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    t = np.linspace(0.0, 0.01 * (len(Q) - 1), len(Q))
    prediction = Prediction(t=t, q=Q, v=np.zeros_like(Q), stop_time=t[-1], ee=np.zeros((len(Q), 3)))
    return PredictionResult(prediction, "", 1e-4, time=0.0)


FAR = [UPRIGHT, tilted(-0.1), tilted(-0.2)]  # tilting away from the sphere
NEAR = [UPRIGHT, tilted(0.3 * TILT), tilted(TILT)]  # ends inside the sphere


def make(world, threshold=THRESHOLD, live=UPRIGHT, prediction=None, **kwargs):
    # These tests hold one prediction as the input for many ticks: accept it at any age (the
    # default refuses a stale one, see test_stale_prediction_fires).
    kwargs.setdefault("max_prediction_age", math.inf)
    dut = BrakingTrigger(clearance=world.clearance, threshold=threshold, period=PERIOD, **kwargs)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("query_object").FixValue(context, world.query_object(live))
    if prediction is not None:
        dut.GetInputPort("prediction").FixValue(context, prediction)
    simulator = Simulator(dut, context)
    simulator.Initialize()
    return dut, context, simulator


def outputs(dut, context):
    return tuple(
        dut.GetOutputPort(name).Eval(context)[0]
        for name in ("fired", "time_fired", "predicted_distance")
    )


def test_ports(world):
    dut = BrakingTrigger(clearance=world.clearance, threshold=THRESHOLD, period=PERIOD)
    assert [dut.get_input_port(i).get_name() for i in range(2)] == ["query_object", "prediction"]
    names = [dut.get_output_port(i).get_name() for i in range(3)]
    assert names == ["predicted_distance", "fired", "time_fired"]
    assert all(dut.get_output_port(i).size() == 1 for i in range(3))
    np.testing.assert_array_equal(
        dut.CreateDefaultContext().get_discrete_state_vector().value()[[0]], [0.0]
    )


def test_far_prediction_does_not_fire(world):
    dut, context, simulator = make(world, prediction=result(FAR))
    simulator.AdvanceTo(0.0035)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 0.0 and math.isnan(time_fired)
    expected = min(world.clearance.distance(UPRIGHT), world.clearance.min_along(FAR)[0])
    assert d == pytest.approx(expected, abs=1e-12)
    assert d == pytest.approx(0.234138, abs=1e-6)  # the upright arm, see test_clearance


def test_near_prediction_fires(world):
    dut, context, _ = make(world, prediction=result(NEAR))
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == 0.0
    assert d == pytest.approx(world.clearance.min_along(NEAR)[0], abs=1e-12) and d < 0


def test_stale_prediction_fires(world):
    """By default only a prediction of the same tick counts: a far path made 2 ticks ago fires."""
    stamped = dataclasses.replace(result(FAR), time=0.0)
    dut, context, simulator = make(world, prediction=stamped, max_prediction_age=None)
    assert outputs(dut, context)[0] == 0.0  # fresh at t = 0
    simulator.AdvanceTo(0.0025)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.001, abs=1e-12) and math.isnan(d)


@pytest.mark.parametrize(
    "change", [{"stop_time": math.inf}, {"q": np.zeros((0, 7)), "t": np.zeros(0)}]
)
def test_prediction_without_a_stop_fires(world, change):
    far = result(FAR)
    prediction = dataclasses.replace(far.prediction, **change)
    dut, context, _ = make(world, prediction=dataclasses.replace(far, prediction=prediction))
    fired, _, d = outputs(dut, context)
    assert fired == 1.0 and math.isnan(d)


def test_latches(world):
    dut, context, simulator = make(world, prediction=result(FAR))
    simulator.AdvanceTo(0.0025)
    assert outputs(dut, context)[0] == 0.0
    dut.GetInputPort("prediction").FixValue(context, result(NEAR))
    simulator.AdvanceTo(0.0035)  # updates at 3 ms see NEAR
    fired, time_fired, _ = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.003, abs=1e-12)
    dut.GetInputPort("prediction").FixValue(context, result(FAR))
    simulator.AdvanceTo(0.0105)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == pytest.approx(0.003, abs=1e-12)
    assert d > 0.2  # the distance grew again; the trigger stays fired


def test_the_current_configuration_counts(world):
    dut, context, _ = make(world, live=tilted(TILT), prediction=result(FAR))
    fired, _, d = outputs(dut, context)
    assert fired == 1.0
    assert d == pytest.approx(world.clearance.distance(tilted(TILT)), abs=1e-12)


@pytest.mark.parametrize(
    "prediction",
    [
        PredictionResult(None, "DrakeBrakeError: state: v[0] out of range"),
        result([UPRIGHT, [np.nan] * 7]),  # NaN distance
        result(np.zeros((2, 3))),  # wrong shape: Clearance raises
        "not a PredictionResult",
        None,  # input never given a value: Eval raises
    ],
    ids=["none", "nan", "exception", "wrong-type", "unconnected"],
)
def test_fails_safe(world, prediction):
    dut, context, _ = make(world, prediction=prediction)
    fired, time_fired, d = outputs(dut, context)
    assert fired == 1.0 and time_fired == 0.0 and math.isnan(d)


def test_query_object_of_another_scene(world):
    other = World()
    # Without scene_graph, the Clearance's geometry ids are not in the other scene: fails safe.
    dut = BrakingTrigger(clearance=world.clearance, threshold=THRESHOLD, period=PERIOD)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("query_object").FixValue(context, other.query_object(UPRIGHT))
    dut.GetInputPort("prediction").FixValue(context, result(FAR))
    Simulator(dut, context).Initialize()
    assert outputs(dut, context)[0] == 1.0
    # With it, the pairs are mapped onto that scene.
    dut = BrakingTrigger(
        clearance=world.clearance,
        threshold=THRESHOLD,
        period=PERIOD,
        scene_graph=other.scene_graph,
    )
    context = dut.CreateDefaultContext()
    dut.GetInputPort("query_object").FixValue(context, other.query_object(UPRIGHT))
    dut.GetInputPort("prediction").FixValue(context, result(FAR))
    Simulator(dut, context).Initialize()
    assert outputs(dut, context)[0] == 0.0


def test_exactly_at_threshold_fires(world):
    Q = [UPRIGHT, tilted(0.5 * TILT)]
    d = world.clearance.min_along(Q)[0]
    assert 0 < d < world.clearance.distance(UPRIGHT)
    fired, _, got = outputs(*make(world, threshold=d, prediction=result(Q))[:2])
    assert fired == 1.0 and got == d
    just_below = float(np.nextafter(d, -np.inf))
    assert outputs(*make(world, threshold=just_below, prediction=result(Q))[:2])[0] == 0.0


@pytest.mark.parametrize("threshold", [-0.01, math.nan, math.inf])
def test_bad_threshold(world, threshold):
    with pytest.raises(DrakeBrakeError, match="threshold must be a finite number >= 0 m"):
        BrakingTrigger(clearance=world.clearance, threshold=threshold, period=PERIOD)


def test_bad_period(world):
    with pytest.raises(DrakeBrakeError, match="period must be a finite number > 0 s"):
        BrakingTrigger(clearance=world.clearance, threshold=THRESHOLD, period=0.0)


class StepPredictor(Predictor):
    """'Predicts' that braking from q ends at q + v (so v steers where the prediction goes)."""

    def predict(self, q, v):
        Q = np.array([q, q + v])
        return Prediction(
            t=np.array([0.0, 0.01]), q=Q, v=np.zeros_like(Q), stop_time=0.01, ee=np.zeros((2, 3))
        )


def test_decides_on_the_prediction_of_the_same_instant(world, robot):
    """In a diagram: the predictor (unrestricted update) and the trigger (discrete update) both
    update at t_k; the trigger's decision at t_k uses the prediction from the state at t_k."""
    switch_time = 0.0045  # the 'state' starts steering the prediction into the sphere here
    builder = DiagramBuilder()
    scene = builder.AddSystem(world.diagram)  # the upright arm: the live distance stays large
    predictor = builder.AddSystem(
        BrakingTrajectoryPredictor(predictor=StepPredictor(robot=robot, law=None), period=PERIOD)
    )
    trigger = builder.AddSystem(
        BrakingTrigger(clearance=world.clearance, threshold=THRESHOLD, period=PERIOD)
    )
    far = np.concatenate([UPRIGHT, tilted(-0.2)])
    near = np.concatenate([UPRIGHT, tilted(TILT)])
    source = builder.AddSystem(
        TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold(
                [0.0, switch_time, 1.0], np.column_stack([far, near, near])
            )
        )
    )
    builder.Connect(source.get_output_port(), predictor.GetInputPort("state"))
    builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
    builder.Connect(scene.GetOutputPort("query_object"), trigger.GetInputPort("query_object"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.0085)
    context = trigger.GetMyContextFromRoot(simulator.get_context())
    fired, time_fired, _ = outputs(trigger, context)
    assert fired == 1.0
    assert time_fired == pytest.approx(0.005, abs=1e-9)  # the first update after switch_time
