"""A simulated iiwa on LCM, as the guard's tests and benchmark see a robot: the project's
iiwa14 model in a MultibodyPlant behind Drake's SimIiwaDriver (torque_only: it adds the
gravity torque, as KUKA's torque mode does), publishing IIWA_STATUS every millisecond and
reading IIWA_COMMAND; and a user's controller that reads IIWA_STATUS and drives the flange
through the scenario's sphere (Drake's InverseDynamicsController along a joint-space line),
publishing its torques (gravity left to the driver) on its own channel."""

from __future__ import annotations

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import (
    IiwaCommandReceiver,
    IiwaCommandSender,
    IiwaControlMode,
    IiwaDriver,
    IiwaStatusReceiver,
    IiwaStatusSender,
    SimIiwaDriver,
)
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics, InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import (
    Adder,
    Gain,
    LogVectorOutput,
    Multiplexer,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.guard import Guard, GuardParams
from drake_brake.model import make_model
from drake_brake.robot import make_parser, resolve_model_path

PERIOD = 1e-3  # s: the plant's step, the driver's status period, the controller's
GOAL = [0.45, 0.75, 0.0, -1.55, 0.0, 1.0, 0.0]  # rad: the user's target, past the sphere
DURATION = 1.5  # s, of the user's line from the start to GOAL
GAINS = (100.0, 0.0, 20.0)  # kp, ki, kd of the user's inverse-dynamics controller
N = 7


def _arm(plant: MultibodyPlant, model: str):
    (instance,) = make_parser(plant).AddModels(str(resolve_model_path(model)))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("iiwa_link_0"))
    plant.Finalize()
    return instance


def _robot(builder, lcm, model: str, status_period: float):
    """The simulated arm and its driver, on IIWA_STATUS / IIWA_COMMAND."""
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=PERIOD)
    instance = _arm(plant, model)
    controller_plant = MultibodyPlant(0.0)
    _arm(controller_plant, model)
    config = IiwaDriver(control_mode="torque_only", lcm_status_period=status_period)
    driver = builder.AddSystem(SimIiwaDriver(config, controller_plant))
    builder.Connect(plant.get_state_output_port(instance), driver.GetInputPort("state"))
    builder.Connect(
        plant.get_generalized_contact_forces_output_port(instance),
        driver.GetInputPort("generalized_contact_forces"),
    )
    builder.Connect(driver.GetOutputPort("actuation"), plant.get_actuation_input_port(instance))
    command = builder.AddSystem(
        LcmSubscriberSystem.Make("IIWA_COMMAND", lcmt_iiwa_command, lcm, use_cpp_serializer=True)
    )
    receiver = builder.AddSystem(IiwaCommandReceiver(N, IiwaControlMode.kTorqueOnly))
    builder.Connect(command.get_output_port(), receiver.GetInputPort("lcmt_iiwa_command"))
    builder.Connect(receiver.GetOutputPort("torque"), driver.GetInputPort("torque"))
    sender = builder.AddSystem(IiwaStatusSender(N))
    for name in ("position_commanded", "position_measured", "velocity_estimated",
                 "torque_commanded", "torque_measured", "torque_external"):  # fmt: skip
        builder.Connect(driver.GetOutputPort(name), sender.GetInputPort(name))
    status = builder.AddSystem(
        LcmPublisherSystem.Make(
            "IIWA_STATUS", lcmt_iiwa_status, lcm, publish_period=status_period,
            use_cpp_serializer=True,
        )
    )  # fmt: skip
    builder.Connect(sender.get_output_port(), status.get_input_port())
    return plant, controller_plant


def _user(builder, lcm, controller_plant, q0: np.ndarray, channel: str):
    """The user's controller: IIWA_STATUS in, torques without g(q) out on `channel`."""
    status = builder.AddSystem(
        LcmSubscriberSystem.Make("IIWA_STATUS", lcmt_iiwa_status, lcm, use_cpp_serializer=True)
    )
    receiver = builder.AddSystem(IiwaStatusReceiver(N))
    builder.Connect(status.get_output_port(), receiver.GetInputPort("lcmt_iiwa_status"))
    state = builder.AddSystem(Multiplexer([N, N]))
    builder.Connect(receiver.GetOutputPort("position_measured"), state.get_input_port(0))
    builder.Connect(receiver.GetOutputPort("velocity_estimated"), state.get_input_port(1))
    v = (np.asarray(GOAL) - q0) / DURATION
    knots = np.vstack([np.column_stack([q0, GOAL, GOAL]), np.column_stack([v, v, 0 * v])])
    desired = PiecewisePolynomial.FirstOrderHold([0.0, DURATION, DURATION + 1.0], knots)
    source = builder.AddSystem(TrajectorySource(desired))
    kp, ki, kd = (np.full(N, g) for g in GAINS)
    control = builder.AddSystem(InverseDynamicsController(controller_plant, kp, ki, kd, False))
    builder.Connect(source.get_output_port(), control.get_input_port_desired_state())
    builder.Connect(state.get_output_port(), control.get_input_port_estimated_state())
    gravity = builder.AddSystem(
        InverseDynamics(controller_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
    )
    builder.Connect(state.get_output_port(), gravity.GetInputPort("estimated_state"))
    minus_g = builder.AddSystem(Gain(-1.0, N))
    builder.Connect(gravity.GetOutputPort("generalized_force"), minus_g.get_input_port())
    torque = builder.AddSystem(Adder(2, N))
    builder.Connect(control.get_output_port_control(), torque.get_input_port(0))
    builder.Connect(minus_g.get_output_port(), torque.get_input_port(1))
    sender = builder.AddSystem(IiwaCommandSender(N, IiwaControlMode.kTorqueOnly))
    builder.Connect(torque.get_output_port(), sender.GetInputPort("torque"))
    publisher = builder.AddSystem(
        LcmPublisherSystem.Make(
            channel, lcmt_iiwa_command, lcm, publish_period=PERIOD, use_cpp_serializer=True
        )
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())


def run_station(
    scenario,
    lcm,
    *,
    guard: bool,
    duration: float = DURATION + 0.3,
    params: GuardParams | None = None,
    log_path=None,
    status_period: float = PERIOD,
) -> dict:
    """Simulates the arm, the user's controller and (guard=True) the guard between them on
    `lcm` (memq://); returns the true distance to the obstacles over the run (m), the number
    of commands on params.command_channel, and the guard's outputs at the end. `log_path`: an
    LCM log to write IIWA_STATUS and the user's commands into (as params.nominal_channel)."""
    params = GuardParams() if params is None else params
    q0 = np.asarray(scenario.motion.initial, dtype=float)
    builder = DiagramBuilder()
    plant, controller_plant = _robot(builder, lcm, scenario.robot.model, status_period)
    user_channel = params.nominal_channel if guard else params.command_channel
    _user(builder, lcm, controller_plant, q0, user_channel)
    safety = builder.AddSystem(Guard(scenario=scenario, lcm=lcm, params=params)) if guard else None
    if safety is None:  # the guard has its own: one per LCM
        builder.AddSystem(LcmInterfaceSystem(lcm))
    log = [DrakeLcm(f"file://{log_path}?mode=w")] if log_path is not None else [None]

    def logged(channel):  # the writer is dropped at the end: that closes its file
        return lambda data: log[0] is not None and log[0].Publish(channel, data)

    if log_path is not None:
        lcm.Subscribe("IIWA_STATUS", logged("IIWA_STATUS"))
        lcm.Subscribe(user_channel, logged(params.nominal_channel))
    commands = []
    lcm.Subscribe(params.command_channel, lambda data: commands.append(len(data)))
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, PERIOD)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)
    if safety is not None:
        safety.warm_up()
    simulator.AdvanceTo(duration)
    log[0] = None
    x = state_log.FindLog(simulator.get_context()).data().T
    distance = make_model(scenario).clearance.distances_along(x[:, :N])
    result = {
        "min_distance_m": float(distance.min()),
        "distance": distance,
        "time": state_log.FindLog(simulator.get_context()).sample_times(),
        "commands": len(commands),
    }
    if safety is not None:
        guard_context = safety.GetMyContextFromRoot(simulator.get_context())
        for port in ("braking", "fired", "fault", "publish"):
            result[port] = float(safety.GetOutputPort(port).Eval(guard_context)[0])
        result["fault_text"] = safety.fault_text(simulator.get_context())
    return result
