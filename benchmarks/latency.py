"""Per-tick latency of the safety path on the shipped scenarios: predict + distance check.

    python benchmarks/latency.py [--scenarios sphere,sphere_constant,sphere_fast,plane] [--every 10]
                                 [--repeats 3] [--json PATH]

Each scenario is run once (drake_brake.runner.run) to get the states the arm really passes
through before the trigger fires; at every --every-th tick of that stretch the scenario's own
predictor and Clearance (as built by make_diagram) are timed: the prediction, the trigger's
distance bound over the predicted path (Clearance.min_over_motion, as the trigger calls it),
and the two together (what the 1 kHz tick must fit in 1 ms).
Wall clock medians and p99 over all timed calls, repeated --repeats times per state. The
scenario's real-time factor (simulated s per wall s) comes from the same run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "latency.json"


def measure(name: str, every: int, repeats: int) -> dict:
    scenario = load_scenario(name)
    result = run(scenario)
    _, handles = make_diagram(scenario)
    predictor, clearance = handles.predictor.predictor, handles.clearance
    end = np.searchsorted(result.t, result.trigger_time) if result.trigger_time else len(result.t)
    ticks = range(0, end, every)
    predict, distance, rows = [], [], []
    for k in ticks:
        for _ in range(repeats):
            start = time.perf_counter()
            prediction = predictor.predict(result.q[k], result.v[k])
            middle = time.perf_counter()
            clearance.min_over_motion(prediction.q, prediction.v, prediction.t, prediction.breaks)
            stop = time.perf_counter()
            predict.append(middle - start)
            distance.append(stop - middle)
            rows.append(len(prediction.q))
    predict, distance = 1e3 * np.array(predict), 1e3 * np.array(distance)
    total = predict + distance
    return {
        "scenario": name,
        "controller": scenario.braking.controller,
        "predictor": scenario.predictor.name,
        "states": len(ticks),
        "samples_median": float(np.median(rows)),
        "obstacle_pairs": len(clearance.pairs),
        "predict_ms_median": float(np.median(predict)),
        "predict_ms_p99": float(np.percentile(predict, 99)),
        "distance_ms_median": float(np.median(distance)),
        "distance_ms_p99": float(np.percentile(distance, 99)),
        "tick_ms_median": float(np.median(total)),
        "tick_ms_p99": float(np.percentile(total, 99)),
        "real_time_factor": result.summary.get("real_time_factor"),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="sphere,sphere_constant,sphere_fast,plane")
    p.add_argument("--every", type=int, default=10, help="time every N-th tick (default 10)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args(argv)
    try:
        if args.every < 1 or args.repeats < 1:
            raise DrakeBrakeError("--every and --repeats must be ≥ 1")
        names = [s for s in args.scenarios.split(",") if s]
        for name in names:
            load_scenario(name)  # validates before any run
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rows = [measure(name, args.every, args.repeats) for name in names]
    head = (
        f"{'scenario':16s} {'controller':14s} {'predictor':17s} {'states':>6s} {'samples':>7s} "
        f"{'predict ms':>15s} {'distance ms':>15s} {'tick ms':>15s} {'RTF':>5s}"
    )
    print("wall clock per tick, median / p99; RTF = simulated s per wall s of the whole run")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['scenario']:16s} {r['controller']:14s} {r['predictor']:17s} {r['states']:6d} "
            f"{r['samples_median']:7.0f} "
            f"{r['predict_ms_median']:7.3f}/{r['predict_ms_p99']:7.3f} "
            f"{r['distance_ms_median']:7.3f}/{r['distance_ms_p99']:7.3f} "
            f"{r['tick_ms_median']:7.3f}/{r['tick_ms_p99']:7.3f} {r['real_time_factor']:5.2f}"
        )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
