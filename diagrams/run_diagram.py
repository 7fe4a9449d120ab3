"""Build a scenario's diagram and simulate it, in Drake's own terms.

    python diagrams/run_diagram.py [SCENARIO] [--meshcat]

The same as `drake-brake simulate` without the files: the one factory builds the Diagram
(MultibodyPlant + SceneGraph of the LWR, nominal controller, predictor, trigger, braking
controller), a Simulator runs it, and the loggers' data comes back as a RunResult.
"""

import argparse
import sys

from pydrake.geometry import Meshcat

from drake_brake.diagram import make_diagram
from drake_brake.runner import RunResult, collect, format_summary, make_simulator
from drake_brake.scenario import Scenario, load_scenario


def run(scenario: Scenario, *, meshcat: Meshcat | None = None) -> RunResult:
    diagram, handles = make_diagram(scenario, meshcat=meshcat)
    simulator = make_simulator(diagram, handles, scenario, realtime_rate=1.0 if meshcat else 0.0)
    simulator.AdvanceTo(scenario.duration)  # ends early, `settle` s after a braked stop
    trigger = handles.trigger
    if trigger is not None:
        context = trigger.GetMyContextFromRoot(simulator.get_context())
        print(f"trigger fired at t = {trigger.GetOutputPort('time_fired').Eval(context)[0]} s")
    return collect(scenario, handles, simulator.get_context(), wall_time=0.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="sphere")
    parser.add_argument("--meshcat", action="store_true", help="watch it live in Meshcat")
    args = parser.parse_args(argv)
    meshcat = Meshcat() if args.meshcat else None
    if meshcat is not None:
        print(f"Meshcat: {meshcat.web_url()}")
    result = run(load_scenario(args.scenario), meshcat=meshcat)
    print(format_summary(result.summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
