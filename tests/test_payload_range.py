"""The prediction for the payload range (prediction/payload_range.py, diagram.payload_range)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_brake.braking import make_law
from drake_brake.diagram import make_diagram, make_model, payload_range
from drake_brake.prediction import ExactPredictor, Prediction, Predictor
from drake_brake.prediction.payload_range import PayloadRangePredictor
from drake_brake.runner import run
from drake_brake.scenario import load_scenario
from drake_brake.systems import BrakingController
from drake_brake.truth import payload_plant

PAYLOAD = "payload: {mass: %g, com: [0.0, 0.0, 0.05], inertia: [0.002, 0.002, 0.002]}"
KNOWN = "known: {payload_mass: [0, 3]}"
Q = np.array([0.0, 0.35, 0.0, -0.5, 0.0, 0.5, 0.0])  # rad, sphere_fast's reach halfway
V = np.array([0.0, 1.2, 0.0, -1.2, 0.0, 0.0, 0.0])  # rad/s, down and forward, against gravity


def _scenario(mass: float, known: str = KNOWN):
    return load_scenario("sphere_fast", override=f"{{truth: {{{PAYLOAD % mass}}}, {known}}}")


def _wrapper(scenario):
    model = make_model(scenario)
    law = make_law(
        scenario.braking,
        effort_limit=model.robot.limits.effort,
        control_period=scenario.control_period,
        default_damping=model.robot.defaults.damping or None,
    )
    inner = ExactPredictor(robot=model.robot, law=law)
    return model, law, inner, payload_range(scenario, inner)


def test_zero_width_range_is_not_wrapped():
    scenario = load_scenario("sphere_fast", override=f"{{truth: {{{PAYLOAD % 2.0}}}}}")
    _, handles = make_diagram(scenario)
    assert not isinstance(handles.predictor.predictor, PayloadRangePredictor)
    _, _, inner, wrapped = _wrapper(scenario)
    assert wrapped is inner
    _, handles = make_diagram(_scenario(2.0))
    assert isinstance(handles.predictor.predictor, PayloadRangePredictor)


def test_rows_are_the_inner_prediction_then_the_ends():
    model, _, inner, wrapped = _wrapper(_scenario(3.0))
    p, p_inner = wrapped.predict(Q, V), inner.predict(Q, V)
    k = len(p_inner.t)
    np.testing.assert_allclose(p.q[:k], p_inner.q, rtol=0, atol=0)
    np.testing.assert_allclose(p.ee[:k], p_inner.ee, rtol=0, atol=0)
    t_hi, X_hi, stop_hi = wrapped.end_path(1, Q, V)
    np.testing.assert_allclose(p.q[-1], X_hi[-1, :7], rtol=0, atol=0)
    np.testing.assert_allclose(p.ee, model.robot.ee_positions(p.q), rtol=0, atol=1e-12)
    assert np.isfinite(stop_hi) and p.stop_time >= max(stop_hi, p_inner.stop_time)
    # The heavy end stops later and lower than the midpoint the model carries.
    assert stop_hi > p_inner.stop_time
    assert np.linalg.norm(p.ee[-1] - p_inner.ee[-1]) > 0.01


def test_heavy_end_against_a_continuous_simulation():
    """The arm with the 3 kg payload, a continuous plant integrated with error control, braked by
    the BrakingController of the midpoint (1.5 kg) model with its hold, against the wrapper's
    3 kg path. Bound 1 mm at the flange: both run the same zero-order-hold loop (law on the
    midpoint model, held 1 ms); the wrapper's RK4 at 1 ms is far below that, the rest is the
    hold's settling after the path's last row (≈ |q̇|/ω + (ω²M)⁻¹Δg, ~0.1 mm)."""
    scenario = _scenario(3.0)
    model, law, _, wrapped = _wrapper(scenario)
    t_hi, X_hi, stop_hi = wrapped.end_path(1, Q, V)
    assert np.isfinite(stop_hi)
    builder = DiagramBuilder()
    plant = builder.AddSystem(payload_plant(scenario, 3.0))
    controller = builder.AddSystem(
        BrakingController(plant=model.robot.plant, law=law, rest_velocity=scenario.rest_velocity)
    )
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    controller.GetInputPort("fired").FixValue(
        controller.GetMyContextFromRoot(context), np.array([1.0])
    )
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(context), np.concatenate([Q, V]))
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(1e-8)
    integrator.set_maximum_step_size(1e-3)
    simulator.Initialize()
    simulator.AdvanceTo(stop_hi + 0.2)
    q_true = plant.GetPositions(plant.GetMyContextFromRoot(context))
    ee_true, ee_hi = model.robot.ee_positions(np.stack([q_true, X_hi[-1, :7]]))
    np.testing.assert_allclose(ee_hi, ee_true, rtol=0, atol=1e-3)


class _Failing(Predictor):
    name = "failing_stub"

    def predict(self, q, v) -> Prediction:
        raise RuntimeError("inner failed")


def test_fails_safe():
    scenario = _scenario(3.0)
    model, law, inner, _ = _wrapper(scenario)
    ends = [payload_plant(scenario, 0.0), payload_plant(scenario, 3.0)]
    stub = _Failing(robot=model.robot, law=None)
    stub.law = law
    with pytest.raises(RuntimeError, match="inner failed"):
        PayloadRangePredictor(inner=stub, ends=ends).predict(Q, V)
    short = PayloadRangePredictor(inner=inner, ends=ends[1:], max_time=0.01)
    assert short.predict(Q, V).stop_time == np.inf  # not at rest within max_time: brake


@pytest.mark.parametrize("mass", [2.0, 3.0])
def test_payload_in_range_does_not_collide(mass):
    s = run(_scenario(mass)).summary
    assert s["braked"] and not s["collided"] and not s["payload_bound_exceeded"]
    assert s["final_distance_m"] > load_scenario("sphere_fast").threshold


def test_payload_beyond_range_is_flagged():
    s = run(_scenario(4.0, f"{KNOWN}, duration: 0.05")).summary
    assert s["payload_bound_exceeded"]


def test_light_end_is_unstable_under_the_midpoint_law():
    """Measured, not wanted: with [0, 3] kg on sphere_fast the 0 kg end's wrist (joint 7) has far
    less inertia than the 1.5 kg model the law is dead-beat for, and the law's braking torque
    makes it oscillate at the torque limit instead of stopping: the end path does not come to
    rest, so the wrapper's stop_time is inf and the trigger brakes at the first moving tick."""
    _, _, _, wrapped = _wrapper(_scenario(3.0))
    v = np.array([0.316, -0.53, -1.231, -1.296, 1.338, 1.591, 0.411])  # rad/s
    _, X_lo, stop_lo = wrapped.end_path(0, Q, v)
    assert stop_lo == np.inf
    assert np.max(np.abs(X_lo[-100:, 13])) > 10.0  # rad/s at joint 7, at the limit cycle
