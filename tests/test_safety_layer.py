"""SafetyLayer (layer/safety_layer.py): a Diagram with ports, in front of any arm."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_brake import SafetyLayer
from drake_brake.errors import DrakeBrakeError
from drake_brake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
# The sphere scenario's arm: at rest far from the sphere, and moving straight at it.
FAR = np.array([-1.1, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0])
NEAR = np.array([-0.35, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0])  # the flange ~0.1 m from the sphere
TOWARDS = np.array([1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # rad/s, joint 1 sweeping into it


@pytest.fixture(scope="module")
def dut():
    return SafetyLayer(scenario=load_scenario("sphere"))


def _after(dut, q, v, nominal, seconds=0.003):
    """The layer's outputs after `seconds` with its inputs fixed at [q; v] and `nominal`."""
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("state").FixValue(context, np.concatenate([q, v]))
    dut.GetInputPort("actuation_nominal").FixValue(context, nominal)
    simulator.AdvanceTo(seconds)
    out = {port: dut.GetOutputPort(port).Eval(context) for port in (
        "actuation", "fired", "holding", "predicted_distance", "estimated_state")}  # fmt: skip
    braking = dut.braking.GetOutputPort("actuation")
    out["braking"] = braking.Eval(dut.braking.GetMyContextFromRoot(context))
    return out


def test_ports(dut):
    inputs = [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())]
    outputs = [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())]
    assert inputs == ["state", "actuation_nominal"]
    assert outputs == [
        "actuation",
        "fired",
        "holding",
        "predicted_distance",
        "prediction",
        "compute_time",
        "estimated_state",
    ]
    assert dut.GetInputPort("state").size() == 14 and dut.GetOutputPort("actuation").size() == 7


def test_far_from_everything_the_nominal_torque_passes(dut):
    nominal = np.arange(7.0)
    out = _after(dut, FAR, np.zeros(7), nominal)
    np.testing.assert_allclose(out["actuation"], nominal)
    assert out["fired"][0] == 0.0 and out["holding"][0] == 0.0
    assert out["predicted_distance"][0] > 0.05
    np.testing.assert_allclose(out["estimated_state"], np.concatenate([FAR, np.zeros(7)]))


def test_moving_at_the_sphere_it_fires_and_sends_the_braking_torque(dut):
    nominal = np.full(7, 5.0)
    out = _after(dut, NEAR, TOWARDS, nominal)
    assert out["fired"][0] == 1.0
    assert not out["predicted_distance"][0] > 0.05
    np.testing.assert_allclose(out["actuation"], out["braking"])
    assert not np.allclose(out["actuation"], nominal)


def test_the_layer_refuses_a_scene_with_nothing_to_brake_for():
    scenario = load_scenario("sphere", override="scene: {obstacles: []}")
    with pytest.raises(DrakeBrakeError, match="nothing to brake for"):
        SafetyLayer(scenario=scenario)


def _own_station():
    spec = importlib.util.spec_from_file_location("own_station", ROOT / "diagrams/own_station.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_in_front_of_a_users_own_plant_and_controller_it_prevents_the_collision():
    station = _own_station()
    alone = station.run(layer=False)
    guarded = station.run(layer=True)
    assert alone["min_distance_m"] < 0.0 and alone["fired_s"] is None
    assert guarded["fired_s"] is not None
    assert guarded["min_distance_m"] > 0.045  # ε, less one tick's approach at most


def test_the_brake_input_brakes_far_from_everything():
    dut = SafetyLayer(scenario=load_scenario("sphere"), brake_input=True)
    assert dut.GetInputPort("brake").size() == 1 and dut.HasOutputPort("braking")
    nominal = np.arange(7.0)
    for brake, braked in ((0.0, False), (1.0, True), (np.nan, True)):
        simulator = Simulator(dut)
        context = simulator.get_mutable_context()
        dut.GetInputPort("state").FixValue(context, np.concatenate([FAR, np.zeros(7)]))
        dut.GetInputPort("actuation_nominal").FixValue(context, nominal)
        dut.GetInputPort("brake").FixValue(context, [brake])
        simulator.AdvanceTo(0.003)
        actuation = dut.GetOutputPort("actuation").Eval(context)
        braking = dut.braking.GetOutputPort("actuation").Eval(
            dut.braking.GetMyContextFromRoot(context)
        )
        assert dut.GetOutputPort("fired").Eval(context)[0] == 0.0  # the trigger did not fire
        assert dut.GetOutputPort("braking").Eval(context)[0] == float(braked)
        np.testing.assert_allclose(actuation, braking if braked else nominal)
        assert not np.allclose(braking, nominal)
