"""Swap the predictor: the shipped ones, and one of your own, on the same scenario.

    python diagrams/swap_predictor.py [SCENARIO]

Each shipped predictor is a scenario value (`predictor: {name: ...}`); a predictor of your own is
a `Predictor` subclass handed to the diagram factory. The one here covers one control period of
latency: the arm keeps its velocity for `latency` s before the braking the inner predictor
foresees begins, so the path it reports starts that much further along.
"""

import argparse
import dataclasses
import sys

import numpy as np

from drake_brake.braking import BrakingLaw
from drake_brake.prediction import PREDICTORS, Prediction, Predictor, make_predictor
from drake_brake.robot import Robot
from drake_brake.runner import RunResult, run
from drake_brake.scenario import Scenario, load_scenario


class LatencyPredictor(Predictor):
    """Another predictor's braking path, started after `latency` s of motion at constant q̇."""

    name = "latency"

    def __init__(self, *, robot: Robot, law: BrakingLaw, inner: Predictor, latency: float):
        self.supports = inner.supports  # it propagates the law as the inner one does
        super().__init__(robot=robot, law=law)
        self.inner, self.latency = inner, latency

    def predict(self, q, v) -> Prediction:
        later = self.inner.predict(np.asarray(q) + self.latency * np.asarray(v), v)
        Q = np.vstack([q, later.q])
        return Prediction(
            t=np.concatenate([[0.0], self.latency + later.t]),
            q=Q,
            v=np.vstack([v, later.v]),
            stop_time=self.latency + later.stop_time,
            ee=self.robot.ee_positions(Q),
        )


def run_all(scenario: Scenario) -> dict[str, RunResult]:
    """The scenario with every shipped predictor, and with LatencyPredictor around its own."""
    results = {}
    for name in PREDICTORS:
        predictor = dataclasses.replace(scenario.predictor, name=name)
        results[name] = run(dataclasses.replace(scenario, predictor=predictor))

    def latency(robot: Robot, law: BrakingLaw) -> Predictor:
        cfg = scenario.predictor
        inner = make_predictor(cfg.name, robot=robot, law=law, step=cfg.step)
        return LatencyPredictor(robot=robot, law=law, inner=inner, latency=scenario.control_period)

    results["latency+" + scenario.predictor.name] = run(scenario, predictor_factory=latency)
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="sphere")
    results = run_all(load_scenario(parser.parse_args(argv).scenario))
    print(f"{'predictor':28s} {'trigger [s]':>12s} {'final distance [m]':>19s} {'ms median':>10s}")
    for name, r in results.items():
        s = r.summary
        print(
            f"{name:28s} {s['trigger_time_s']:12.3f} {s['final_distance_m']:19.4f} "
            f"{s['prediction_compute_ms_median']:10.3f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
