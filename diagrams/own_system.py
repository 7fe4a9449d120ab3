"""Add a system of your own to the diagram: a monitor of the flange's speed.

    python diagrams/own_system.py [SCENARIO]

`add_to_builder` puts the whole closed loop into a DiagramBuilder of yours; here a LeafSystem
reads the plant's state, computes the flange's translational speed (the quantity ISO/TS 15066
limits near people) and a logger records it.
"""

import argparse
import sys

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_brake.diagram import add_to_builder
from drake_brake.robot import Robot
from drake_brake.runner import make_simulator
from drake_brake.scenario import Scenario, load_scenario


class FlangeSpeed(LeafSystem):
    """|v_WE|, the end-effector frame's translational speed in world, m/s.

    .. pydrake_system::

        name: FlangeSpeed
        input_ports:
        - state
        output_ports:
        - speed
    """

    def __init__(self, *, robot: Robot):
        super().__init__()
        self._robot = robot
        self._context = robot.plant.CreateDefaultContext()
        self._state = self.DeclareVectorInputPort("state", 2 * robot.n)
        self.DeclareVectorOutputPort("speed", 1, self._calc)

    def _calc(self, context, output) -> None:
        plant, frame = self._robot.plant, self._robot.ee_frame
        plant.SetPositionsAndVelocities(self._context, self._state.Eval(context))
        V_WE = frame.CalcSpatialVelocityInWorld(self._context)
        output.SetAtIndex(0, float(np.linalg.norm(V_WE.translational())))


def run(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, float | None]:
    """(t, flange speed) at every control tick, and when the trigger fired (None: never)."""
    builder = DiagramBuilder()
    handles = add_to_builder(builder, scenario)
    speed = builder.AddNamedSystem("flange_speed", FlangeSpeed(robot=handles.robot))
    builder.Connect(handles.plant.get_state_output_port(), speed.GetInputPort("state"))
    logger = LogVectorOutput(speed.GetOutputPort("speed"), builder, scenario.control_period)
    diagram = builder.Build()
    simulator = make_simulator(diagram, handles, scenario)
    simulator.AdvanceTo(scenario.duration)
    log = logger.FindLog(simulator.get_context())
    fired = None
    if handles.trigger is not None:
        context = handles.trigger.GetMyContextFromRoot(simulator.get_context())
        value = handles.trigger.GetOutputPort("time_fired").Eval(context)[0]
        fired = None if np.isnan(value) else float(value)
    return log.sample_times().copy(), log.data()[0].copy(), fired


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="sphere")
    t, speed, fired = run(load_scenario(parser.parse_args(argv).scenario))
    print(f"peak flange speed {speed.max():.3f} m/s at t = {t[np.argmax(speed)]:.3f} s")
    if fired is not None:
        k = int(np.searchsorted(t, fired))
        print(f"trigger at {fired:.3f} s, flange at {speed[k]:.3f} m/s; final {speed[-1]:.4f} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
