"""Joint-damping prediction with and without the numba kernel (drake_brake/kernel/damping.py).

    python benchmarks/kernel_damping.py [--states 60] [--repeats 5] [--json PATH]

The `plane` scenario's arm, law and predictor (diagrams/plane.yaml: the drive-train LWR,
joint_damping without smoothing, constant_inertia), from states along its nominal motion (q_d,
q̇_d of the minimum-jerk segment, the moving ones). Per predictor (plane's constant_inertia, and
varying_inertia with either scheme for comparison), compiled False and True: the median and p99
wall time of a whole predict() (forward kinematics of the samples included) and the median of
the joint-damping part alone, M, C q̇ and g included ("damping": constant_inertia's
_damping_path for the whole prediction, varying_inertia's _damping_step for one step of Δ). numba's
compilation is done (or loaded from its cache) before timing. Every compiled prediction is
checked against the Python one first (same rows, t/q/v to 1e-9).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.braking import make_law
from drake_brake.motion import minimum_jerk_trajectory, motion_end_time
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor
from drake_brake.robot import Robot
from drake_brake.scenario import load_scenario

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "kernel_damping.json"
PREDICTORS = {
    "constant_inertia": (ConstantInertiaPredictor, {}),
    "varying_inertia/start": (VaryingInertiaPredictor, {"scheme": "start"}),
    "varying_inertia/midpoint": (VaryingInertiaPredictor, {"scheme": "midpoint"}),
}


def plane_setup(count: int):
    """(robot, law, states) of the plane scenario: `count` states along its nominal motion."""
    scenario = load_scenario("plane")
    robot = Robot.load(model=scenario.robot.model)
    law = make_law(
        scenario.braking,
        effort_limit=robot.limits.effort,
        control_period=scenario.control_period,
        default_damping=robot.defaults.damping or None,
    )
    m = scenario.motion
    path = minimum_jerk_trajectory(initial=m.initial, waypoints=m.waypoints, durations=m.durations)
    speed = path.derivative(1)
    end = motion_end_time(path)
    times = np.linspace(0.0, end, count + 2)[1:-1]  # not the rest poses at either end
    states = [(path.value(t)[:, 0], speed.value(t)[:, 0]) for t in times]
    return robot, law, states


def _timed(function, states, repeats: int) -> np.ndarray:
    """Wall time of function(q, v) per call, s, over repeats × states."""
    out = []
    for _ in range(repeats):
        for q, v in states:
            start = time.perf_counter()
            function(q, v)
            out.append(time.perf_counter() - start)
    return np.array(out)


def _damping_part(predictor):
    """The joint-damping part of a prediction from (q, v), what the kernel replaces."""
    if isinstance(predictor, ConstantInertiaPredictor):

        def part(q, v):
            M, Cv, g = predictor._dynamics.terms(q, v)
            return predictor._damping_path(M, *predictor.law.box(Cv, g), v)

        return part
    return lambda q, v: predictor._damping_step(q, v, predictor._window)


def _check(reference, compiled, states) -> None:
    for q, v in states:
        a, b = reference.predict(q, v), compiled.predict(q, v)
        assert len(a.t) == len(b.t), "compiled prediction has other rows"
        for x, y in ((a.t, b.t), (a.q, b.q), (a.v, b.v)):
            np.testing.assert_allclose(y, x, rtol=1e-9, atol=1e-12)


def measure(robot, law, states, repeats: int) -> list[dict]:
    rows = []
    for name, (cls, options) in PREDICTORS.items():
        built = {c: cls(robot=robot, law=law, compiled=c, **options) for c in (False, True)}
        _check(built[False], built[True], states)  # also compiles (or loads) the kernel
        for compiled, predictor in built.items():
            whole = _timed(predictor.predict, states, repeats)
            part = _timed(_damping_part(predictor), states, repeats)
            rows.append(
                {
                    "predictor": name,
                    "compiled": compiled,
                    "median_ms": 1e3 * float(np.median(whole)),
                    "p99_ms": 1e3 * float(np.percentile(whole, 99)),
                    "damping_median_ms": 1e3 * float(np.median(part)),
                    "rows_median": float(
                        np.median([len(predictor.predict(q, v).t) for q, v in states])
                    ),
                }
            )
    return rows


def print_table(rows) -> None:
    head = (
        f"{'predictor':26s} {'compiled':>8s} {'med ms':>8s} {'p99 ms':>8s} "
        f"{'damping med ms':>15s} {'rows':>5s}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['predictor']:26s} {str(r['compiled']):>8s} {r['median_ms']:8.3f} "
            f"{r['p99_ms']:8.3f} {r['damping_median_ms']:15.3f} {r['rows_median']:5.0f}"
        )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = parser.parse_args(argv)
    robot, law, states = plane_setup(args.states)
    rows = measure(robot, law, states, args.repeats)
    print(f"plane: {len(states)} states × {args.repeats} repeats, wall clock per call")
    print_table(rows)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, {"states": len(states), "repeats": args.repeats, "rows": rows})
    print(f"written: {args.json}")


if __name__ == "__main__":
    main()
