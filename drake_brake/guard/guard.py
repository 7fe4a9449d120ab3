"""Guard: the SafetyLayer between a user's controller and an iiwa driver, over LCM.

    driver ──IIWA_STATUS──> MessageMonitor ─state─┬──────────────> SafetyLayer ─actuation─┐
    user ──IIWA_COMMAND_NOMINAL──^   │  └─nominal─┼─(+ g(q))──────────^  ^brake           │
                                     └─brake──────┼──────────────────────┘                │
                                     └─publish ───┴─> CommandPublisher <─(− g(q))─────────┘
                                                         └──IIWA_COMMAND──> driver

The layer is the one any user places in front of a plant (layer/safety_layer.py); what the guard
adds is the messages: reading them (MessageMonitor: a silence or a malformed message brakes, and
latches), the gravity the driver compensates itself (GuardParams.driver_gravity), and the
publishing every control period (CommandPublisher).
"""

from __future__ import annotations

from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmSubscriberSystem
from pydrake.systems.primitives import Adder, Demultiplexer, Gain

from drake_brake.guard.command_publisher import CommandPublisher
from drake_brake.guard.message_monitor import MessageMonitor
from drake_brake.guard.params import GuardParams, validate_guard_params
from drake_brake.guard.serializer import TolerantSerializer
from drake_brake.layer import SafetyLayer
from drake_brake.model import SafetyModel, make_model, resting_state
from drake_brake.scenario import Scenario

GRAVITY_ONLY = InverseDynamics.InverseDynamicsMode.kGravityCompensation

GRAVITY_ONLY = InverseDynamics.InverseDynamicsMode.kGravityCompensation


class Guard(Diagram):
    """The safety layer as a process between a controller and a driver on LCM.

    .. pydrake_system::

        name: Guard
        output_ports:
        - actuation
        - publish
        - braking
        - fired
        - fault
        - predicted_distance
        - state

    Reads ``params.status_channel`` (lcmt_iiwa_status) and ``params.nominal_channel``
    (lcmt_iiwa_command, its joint_torque) on ``lcm``, and publishes the layer's torque as an
    lcmt_iiwa_command (its positions the measured ones) on ``params.command_channel`` every
    control period of the scenario. Outputs: ``actuation`` (the torque it sends, N·m, without
    g(q) when the driver adds it), ``publish`` (1 while it sends), ``braking`` (1 once the
    trigger fired or a fault asked), ``fired`` (the trigger's decision), ``fault``
    (MessageMonitor's code), ``predicted_distance`` (d̂, m) and ``state`` (the [q; q̇] it
    read). The diagram has its own
    LcmInterfaceSystem: in a simulator it handles every subscription on ``lcm``, its own and
    those of any other system on the same ``lcm``.
    """

    def __init__(
        self,
        *,
        scenario: Scenario,
        lcm: DrakeLcmInterface,
        params: GuardParams | None = None,
        model: SafetyModel | None = None,
    ):
        super().__init__()
        params = GuardParams() if params is None else params
        self.params = validate_guard_params(params, scenario.control_period)
        self.lcm = lcm  # the Diagram's systems alias it: keep it alive as long as the guard
        model = model if model is not None else make_model(scenario)
        robot, period = model.robot, scenario.control_period
        n = robot.n
        builder = DiagramBuilder()
        builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
        self.monitor = monitor = builder.AddNamedSystem(
            "monitor",
            MessageMonitor(
                n=n,
                period=period,
                status_timeout=params.status_timeout,
                command_timeout=params.command_timeout,
                initial_state=resting_state(scenario, robot)[0],
            ),
        )
        self._subscribe(builder, params, lcm)
        self.layer = layer = builder.AddNamedSystem(
            "safety_layer", SafetyLayer(scenario=scenario, model=model, brake_input=True)
        )
        self.publisher = publisher = builder.AddNamedSystem(
            "publisher",
            CommandPublisher(lcm=lcm, channel=params.command_channel, period=period, n=n),
        )
        state = monitor.GetOutputPort("state")
        builder.Connect(state, layer.GetInputPort("state"))
        builder.Connect(monitor.GetOutputPort("brake"), layer.GetInputPort("brake"))
        torque_in = monitor.GetOutputPort("actuation_nominal")
        torque_out = layer.GetOutputPort("actuation")
        if params.driver_gravity:  # the channels' torques leave out the g(q) the driver adds
            torque_in, torque_out = self._with_gravity(builder, robot.plant, torque_in, torque_out)
        builder.Connect(torque_in, layer.GetInputPort("actuation_nominal"))
        builder.Connect(torque_out, publisher.GetInputPort("torque"))
        builder.Connect(monitor.GetOutputPort("publish"), publisher.GetInputPort("publish"))
        q = builder.AddNamedSystem("measured_position", Demultiplexer([n, n]))
        builder.Connect(state, q.get_input_port())
        builder.Connect(q.get_output_port(0), publisher.GetInputPort("position"))
        builder.ExportOutput(torque_out, "actuation")
        builder.ExportOutput(monitor.GetOutputPort("publish"), "publish")
        builder.ExportOutput(layer.GetOutputPort("braking"), "braking")
        builder.ExportOutput(layer.GetOutputPort("fired"), "fired")
        builder.ExportOutput(monitor.GetOutputPort("fault"), "fault")
        builder.ExportOutput(layer.GetOutputPort("predicted_distance"), "predicted_distance")
        builder.ExportOutput(state, "state")
        builder.BuildInto(self)
        self.set_name("guard")

    def _subscribe(self, builder: DiagramBuilder, params: GuardParams, lcm) -> None:
        """The status and the user's command, into the monitor."""
        for name, channel, lcm_type in (
            ("status", params.status_channel, lcmt_iiwa_status),
            ("nominal", params.nominal_channel, lcmt_iiwa_command),
        ):
            subscriber = builder.AddNamedSystem(
                name, LcmSubscriberSystem(channel, TolerantSerializer(lcm_type), lcm)
            )
            builder.Connect(
                subscriber.get_output_port(), self.monitor.GetInputPort(lcm_type.__name__)
            )

    def _with_gravity(self, builder: DiagramBuilder, plant, torque_in, torque_out):
        """(torque_in + g(q), torque_out − g(q)): the user's torque made whole for the layer,
        the layer's made what the driver expects; g of the model at the measured q."""
        n = plant.num_positions()
        gravity = builder.AddNamedSystem("gravity", InverseDynamics(plant, GRAVITY_ONLY))
        builder.Connect(
            self.monitor.GetOutputPort("state"), gravity.GetInputPort("estimated_state")
        )
        g = gravity.GetOutputPort("generalized_force")
        whole = builder.AddNamedSystem("add_gravity", Adder(2, n))
        builder.Connect(torque_in, whole.get_input_port(0))
        builder.Connect(g, whole.get_input_port(1))
        minus_g = builder.AddNamedSystem("minus_gravity", Gain(-1.0, n))
        builder.Connect(g, minus_g.get_input_port())
        sent = builder.AddNamedSystem("remove_gravity", Adder(2, n))
        builder.Connect(torque_out, sent.get_input_port(0))
        builder.Connect(minus_g.get_output_port(), sent.get_input_port(1))
        return whole.get_output_port(), sent.get_output_port()

    def warm_up(self) -> None:
        """The layer's one-time costs before the first tick (SafetyLayer.warm_up)."""
        self.layer.warm_up()

    def fault_text(self, root_context) -> str:
        """The first fault of the run in `root_context` (a Context of the guard or of a
        diagram containing it): when and what, '' without one."""
        return self.monitor.fault_text(self.monitor.GetMyContextFromRoot(root_context))
