"""The hold's latch rule (braking/latch.py): done, and joint damping's creep under torque error."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_brake.braking import BrakingParams, make_law
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model, payload_range_plants
from drake_brake.scenario import load_scenario
from drake_brake.systems import BrakingController

PAYLOAD = "truth: {payload: {mass: 3.0, com: [0, 0, 0.05], inertia: [0.003, 0.003, 0.003]}}"
Q = np.array([0.3, 0.4, 0.0, -1.2, 0.0, 1.0, 0.0])  # rad, the arm reaching out (gravity-loaded)


@pytest.fixture(scope="module")
def parts():
    scenario = load_scenario("plane", override=f"{{{PAYLOAD}, known: {{payload_mass: [0, 3]}}}}")
    model = make_model(scenario)
    law = make_law(
        scenario.braking,
        effort_limit=model.robot.limits.effort,
        control_period=scenario.control_period,
        default_damping=model.robot.defaults.damping or None,
    )
    return scenario, model, law, payload_range_plants(scenario)


def _creep(model, law, ends, q):
    """K_d⁻¹δ at rest: the speed joint damping settles at against the worst corner's torque."""
    _, Cv, g = Dynamics(model.robot.plant).terms(q, np.zeros(7))
    delta = np.max([np.abs(g - Dynamics(p).terms(q, np.zeros(7))[2]) for p in ends], axis=0)
    return delta / law.damping


def test_joint_damping_creep_latches_only_with_the_declared_range(parts):
    scenario, model, law, ends = parts
    dynamics = Dynamics(model.robot.plant)
    creep = _creep(model, law, ends, Q)
    assert np.max(creep) > 0.01  # above rest_velocity: without the rule the hold never latches
    latch = HoldLatch(law=law, rest_velocity=0.01, uncertain=[Dynamics(p) for p in ends])
    blind = HoldLatch(law=law, rest_velocity=0.01)
    v = 0.9 * creep * np.sign(np.arange(7) % 2 - 0.5)
    M, Cv, g = dynamics.terms(Q, v)
    tau = law(M, Cv, g, v)
    assert latch(Q, v, M, Cv, g, tau) and not blind(Q, v, M, Cv, g, tau)
    v = 3.0 * creep + 0.05
    M, Cv, g = dynamics.terms(Q, v)
    assert not latch(Q, v, M, Cv, g, law(M, Cv, g, v))


def test_done_is_the_model_reaching_rest_within_a_period(parts):
    scenario, model, _, ends = parts
    law = make_law(
        BrakingParams(controller="simultaneous"),
        effort_limit=model.robot.limits.effort,
        control_period=scenario.control_period,
    )
    latch = HoldLatch(law=law, rest_velocity=0.01, uncertain=[Dynamics(p) for p in ends])
    assert latch.uncertain == ()  # creep is joint damping's: the bang-bang laws end "done"
    dynamics = Dynamics(model.robot.plant)
    for v, done in ((np.full(7, 0.002), True), (np.full(7, 0.5), False)):
        M, Cv, g = dynamics.terms(Q, v)
        assert latch(Q, v, M, Cv, g, law(M, Cv, g, v)) is done
    with pytest.raises(DrakeBrakeError, match="rest_velocity must be > 0 rad/s"):
        HoldLatch(law=law, rest_velocity=0.0)


def _holds_after(model, law, arm, uncertain) -> float | None:
    """When a BrakingController (joint damping on the 1.5 kg model) braking `arm` from a
    motion latches its hold, or None within 1.5 s."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(arm)
    controller = builder.AddSystem(
        BrakingController(plant=model.robot.plant, law=law, rest_velocity=0.01, uncertain=uncertain)
    )
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    c = controller.GetMyContextFromRoot(context)
    controller.GetInputPort("fired").FixValue(c, np.array([1.0]))
    v0 = np.array([0.5, 0.4, 0.0, -0.4, 0.0, 0.3, 0.0])
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(context), np.concatenate([Q, v0]))
    simulator.Initialize()
    for t in np.arange(0.05, 1.5, 0.05):
        simulator.AdvanceTo(t)
        if controller.GetOutputPort("holding").Eval(c)[0] > 0.5:
            return t
    return None


def test_a_heavier_arm_under_joint_damping_is_held_with_the_range_not_without(parts):
    scenario, model, law, ends = parts
    heavy = ends[-1]  # the 3 kg corner, as the truth
    assert _holds_after(model, law, heavy, uncertain=ends) is not None
    assert _holds_after(model, law, payload_range_plants(scenario)[-1], uncertain=()) is None
