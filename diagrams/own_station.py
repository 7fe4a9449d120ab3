"""The safety layer in front of an arm and a controller of your own.

    python diagrams/own_station.py [--no-layer]

Your diagram has a plant and a controller; the SafetyLayer goes between them, as a Diagram with
ports: its `state` input reads the arm's [q; q̇], its `actuation_nominal` input takes your
controller's torque, and its `actuation` output goes to the arm. Here the arm is the project's
iiwa14 model parsed by Drake's own Parser into a plant of this script's, and the controller is
Drake's InverseDynamicsController tracking a straight joint-space line that drives the flange
through a sphere. The layer is built from a scenario file that declares the robot model, the
scene and the safety parameters (diagrams/iiwa14_sphere.yaml; its `motion` gives only the state
the arm starts at rest in); it does not know your plant or your controller.
"""

import argparse
import sys

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_brake import SafetyLayer
from drake_brake.model import make_model
from drake_brake.robot import exclude_self_collisions, make_parser, resolve_model_path
from drake_brake.scenario import load_scenario

SCENARIO = "iiwa14_sphere"  # the robot model, the obstacle and the safety parameters
GOAL = [0.45, 0.75, 0.0, -1.55, 0.0, 1.0, 0.0]  # rad: the controller's target, past the sphere
DURATION = 1.5  # s, of the controller's line from the start to GOAL
GAINS = (100.0, 0.0, 20.0)  # kp, ki, kd of the inverse-dynamics controller, per joint
TIME_STEP = 1e-3  # s, your discrete plant's step (Drake's default for a MultibodyPlant)


def _arm(builder: DiagramBuilder, model: str):
    """Your plant: the arm parsed from its model file, its base welded to the world, its links
    kept from touching each other (the model declares no collision filter groups)."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
    (instance,) = make_parser(plant).AddModels(str(resolve_model_path(model)))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("iiwa_link_0"))
    plant.Finalize()
    exclude_self_collisions(plant, scene_graph, instance)
    return plant


def _controller(builder: DiagramBuilder, plant, q0: np.ndarray):
    """Your controller: inverse dynamics along a line from q0 to GOAL in DURATION s, then there."""
    n = plant.num_positions()
    v = (np.asarray(GOAL) - q0) / DURATION
    knots = np.vstack([np.column_stack([q0, GOAL, GOAL]), np.column_stack([v, v, 0 * v])])
    desired = PiecewisePolynomial.FirstOrderHold([0.0, DURATION, DURATION + 1.0], knots)
    source = builder.AddSystem(TrajectorySource(desired))
    kp, ki, kd = (np.full(n, g) for g in GAINS)
    controller = builder.AddSystem(InverseDynamicsController(plant, kp, ki, kd, False))
    builder.Connect(source.get_output_port(), controller.get_input_port_desired_state())
    return controller


def run(*, layer: bool = True) -> dict:
    """Simulates your arm and controller, with the safety layer in front or not; returns the
    smallest true distance to the obstacles over the run (m) and when the layer fired (s)."""
    scenario = load_scenario(SCENARIO)
    q0 = np.asarray(scenario.motion.initial, dtype=float)
    builder = DiagramBuilder()
    plant = _arm(builder, scenario.robot.model)
    controller = _controller(builder, plant, q0)
    state = plant.get_state_output_port()
    builder.Connect(state, controller.get_input_port_estimated_state())
    torque = controller.get_output_port_control()
    safety = None
    if layer:
        safety = builder.AddSystem(SafetyLayer(scenario=scenario))
        builder.Connect(state, safety.GetInputPort("state"))
        builder.Connect(torque, safety.GetInputPort("actuation_nominal"))
        torque = safety.GetOutputPort("actuation")
    builder.Connect(torque, plant.get_actuation_input_port())
    log = LogVectorOutput(state, builder, scenario.control_period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), q0)
    if safety is not None:
        safety.warm_up()
    simulator.AdvanceTo(DURATION + 0.5)
    x = log.FindLog(simulator.get_context()).data().T
    clearance = make_model(scenario).clearance  # the true distance, on the same geometry
    distance = clearance.distances_along(x[:, : plant.num_positions()])
    fired = None
    if safety is not None:
        context = safety.GetMyContextFromRoot(simulator.get_context())
        if safety.GetOutputPort("fired").Eval(context)[0] > 0.5:
            trigger_context = safety.trigger.GetMyContextFromRoot(simulator.get_context())
            fired = float(safety.trigger.GetOutputPort("time_fired").Eval(trigger_context)[0])
    return {"min_distance_m": float(distance.min()), "fired_s": fired}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-layer", action="store_true", help="your controller alone")
    result = run(layer=not parser.parse_args(argv).no_layer)
    fired = "never" if result["fired_s"] is None else f"at {result['fired_s']:.3f} s"
    print(f"min distance to the obstacles {result['min_distance_m']:.4f} m; layer fired {fired}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
