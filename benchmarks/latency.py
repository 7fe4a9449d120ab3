"""Per-tick latency of the safety path on the shipped scenarios, and what part of it is overhead.

    python benchmarks/latency.py [--scenarios sphere,sphere_constant,sphere_fast,sphere_real,plane]
                                 [--every 10] [--repeats 3] [--clock wall|thread] [--json PATH]
                                 [--scenario-text YAML]

Each scenario is run three times (drake_brake.runner.run, no recording): the first for the
states the arm really passes through before the trigger fires, all three for the real-time
factor (simulated s per wall s of Simulator.AdvanceTo, the median). The scenario runs as it is
shipped: with `compiled: true` (the default) its prediction is drake_brake/kernel/'s compiled
loop where that covers the law (the last column says which path ran); --scenario-text "compiled:
false" measures the Python reference. At every --every-th tick of that stretch the tick of the
scenario's own diagram is timed, --repeats times: BrakingTrajectoryPredictor.predict (the
prediction, frozen as the diagram holds it) and BrakingTrigger.d_hat (d̂ over the predicted
path, as the trigger decides on it, holding the anchors tick k−1 left, distance/anchors.py; with
`overrun: hold` a tick with time left refines d̂ for the next to hold, after its decision and
outside its deadline: not timed here); their sum is what the 1 kHz tick must fit in the period.

The kernel of the same tick: once per state, the calls the tick makes in the Python reference
(compiled: false, the same algorithm: the compiled loop makes the same evaluations in its own
code) are recorded, K model evaluations (Dynamics.terms: positions and velocities set, mass
matrix, bias term, gravity) with the eigendecompositions of M it made (dynamics.decouple), and S
distance configurations (Clearance.distance: positions set, SceneGraph's query object, its
pairwise signed distances with the tick's max_distance, and the coal.distance calls the
configuration really made: the coal pairs its lower bounds did not cull);
those bare pydrake, LAPACK and coal calls are then replayed and timed in the same process.
overhead = tick / kernel, per state (median of its repeats each), so the figure is about the
code, not the machine's speed; and the prediction's alone, predict / its model evaluations'
kernel.

Overruns: timed ticks longer than the control period.

--clock thread times with this thread's CPU time instead of the wall clock: on a machine shared
with other work it leaves out the time the thread waited for a core (what an idle machine's wall
clock would show, roughly); the real-time factor is always wall clock.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
from pathlib import Path

import coal
import numpy as np
from numpy.linalg._umath_linalg import eigh_lo
from stamp import write  # benchmarks/stamp.py: the commit and machine

import drake_brake.dynamics as dynamics
from drake_brake.diagram import make_diagram
from drake_brake.distance import Clearance
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "latency.json"
DEFAULT_SCENARIOS = "sphere,sphere_constant,sphere_fast,sphere_real,plane"


class Recorder:
    """Records, while active, the kernel calls a tick makes: (plant, q, v) per model
    evaluation, M per eigendecomposition, (clearance, q, bound, coal calls) per distance
    configuration, its coal calls the arguments of each coal.distance it made (shapes,
    transforms, request: what the Clearance asked coal, after its culling)."""

    def __init__(self):
        self.models, self.eighs, self.distances = [], [], []

    def __enter__(self):
        terms, eigh, measure = dynamics.Dynamics.terms, dynamics._eigh, Clearance.distance
        self._saved = terms, eigh, measure, coal.distance
        distance = coal.distance

        def rec_coal(*args):
            if self.distances:  # the tick's calls all come within a configuration
                self.distances[-1][3].append(args[:5])
            return distance(*args)

        def rec_terms(dyn, q, v):
            self.models.append((dyn.plant, dyn._context, np.array(q), np.array(v)))
            return terms(dyn, q, v)

        def rec_eigh(M):
            self.eighs.append(np.array(M))
            return eigh(M)

        def rec_distance(clearance, q, *, time=0.0, offset=None, bound=math.inf):
            # Every configuration goes through Clearance.distance (fixed obstacles without
            # offsets): replayed as one all-pairs query with the bound grown by the largest one.
            grown = 0.0 if offset is None else float(np.max(offset, initial=0.0))
            self.distances.append((clearance, np.array(q), bound + grown, []))
            return measure(clearance, q, time=time, offset=offset, bound=bound)

        dynamics.Dynamics.terms, dynamics._eigh = rec_terms, rec_eigh
        Clearance.distance, coal.distance = rec_distance, rec_coal
        return self

    def __exit__(self, *exc):
        dynamics.Dynamics.terms, dynamics._eigh, Clearance.distance, coal.distance = self._saved


CLOCKS = {"wall": time.perf_counter, "thread": time.thread_time}


def kernel_time(rec: Recorder, clock=time.perf_counter) -> tuple[float, float]:
    """s: the recorded calls replayed as bare pydrake / LAPACK / coal calls: (the model
    evaluations with their eigendecompositions, the distance configurations)."""
    start = clock()
    for plant, context, q, v in rec.models:
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        plant.CalcMassMatrix(context)
        plant.CalcBiasTerm(context)
        plant.CalcGravityGeneralizedForces(context)
    for M in rec.eighs:
        eigh_lo(M, signature="d->dd")  # LAPACK's dsyevd through numpy, no Python wrapper
    middle = clock()
    for c, q, bound, coal_calls in rec.distances:
        c.plant.SetPositions(c._plant_context, c.robot_instance, q)
        query = c._query_port.Eval(c._sg_context)
        if any(shapes is None for shapes in c._coal):  # SceneGraph measures some pairs
            query.ComputeSignedDistancePairwiseClosestPoints(max_distance=bound)
        for args in coal_calls:  # exactly the calls the configuration made
            coal.distance(*args, coal.DistanceResult())
    return middle - start, clock() - middle


def time_tick(
    predictor, trigger, x, now: float, clock=time.perf_counter, anchors=None
) -> tuple[float, float, object]:
    """(predict s, d̂ s, result) of the tick at simulated time `now` (moving obstacles are where
    they are then), the trigger holding `anchors` (a state vector, or None; d_hat returns a new
    one and leaves it as it is)."""
    start = clock()
    result = predictor.predict(x)
    middle = clock()
    if result.prediction is not None:
        trigger.d_hat(result.prediction, now=now, anchors=anchors)
    return middle - start, clock() - middle, result


def state_at(result, k: int) -> np.ndarray:
    return np.concatenate([result.q[k], result.v[k]])


def anchors_at(predictor, trigger, result, k: int):
    """The anchors (a state vector) the run's trigger held at tick k, as far as tick k−1 alone
    leaves them (from an empty ring: the run's may hold more, so the tick timed costs no
    less); None where the trigger keeps none."""
    if trigger.exact or not trigger.bound.keeps_anchors:
        return None
    anchors = trigger.bound.empty_anchors()
    if k > 0:
        previous = predictor.predict(state_at(result, k - 1))
        if previous.prediction is not None:
            _, bound = trigger.d_hat(previous.prediction, now=result.t[k - 1], anchors=anchors)
            anchors = bound.anchors
    return anchors.copy()


def measure(
    name: str, every: int, repeats: int, clock=time.perf_counter, override: str = ""
) -> dict:
    scenario = load_scenario(name, override=override)
    runs = [run(scenario) for _ in range(3)]  # the real-time factor: the median of three
    result = runs[0]
    _, handles = make_diagram(scenario)
    predictor, trigger = handles.predictor, handles.trigger
    # K and S are counted on the Python reference (compiled: false), which makes the same
    # calls the compiled kernel makes in its own code (the same algorithm, tested equal).
    reference = copy.deepcopy(scenario)
    reference.compiled = False
    _, ref = make_diagram(reference)
    end = np.searchsorted(result.t, result.trigger_time) if result.trigger_time else len(result.t)
    ticks = range(0, end, every)
    predict, distance, ratio, kernels, K, S = [], [], [], [], [], []
    for k in ticks:
        x = state_at(result, k)
        anchors = anchors_at(predictor, trigger, result, k)
        with Recorder() as rec:
            time_tick(ref.predictor, ref.trigger, x, result.t[k], anchors=anchors)
        times = [
            time_tick(predictor, trigger, x, result.t[k], clock, anchors)[:2]
            for _ in range(repeats)
        ]
        kernel = np.median([kernel_time(rec, clock) for _ in range(repeats)], axis=0)
        predict += [p for p, _ in times]
        distance += [d for _, d in times]
        tick = np.median([p + d for p, d in times])
        ratio.append((tick / kernel.sum(), np.median([p for p, _ in times]) / kernel[0]))
        kernels.append(kernel)
        K.append(len(rec.models))
        S.append(len(rec.distances))
    ratio, kernels = np.array(ratio), 1e3 * np.array(kernels)
    predict, distance = 1e3 * np.array(predict), 1e3 * np.array(distance)
    tick = predict + distance
    stats = {}
    for key, x in (("predict", predict), ("distance", distance), ("tick", tick)):
        stats[f"{key}_ms_median"] = float(np.median(x))
        stats[f"{key}_ms_p99"] = float(np.percentile(x, 99))
        stats[f"{key}_ms_max"] = float(np.max(x))
    return {
        "scenario": name,
        "controller": scenario.braking.controller,
        "predictor": scenario.predictor.name,
        "states": len(ticks),
        "timed_ticks": int(tick.size),
        "model_evaluations_median": float(np.median(K)),
        "distance_configurations_median": float(np.median(S)),
        **stats,
        "overruns": int(np.count_nonzero(tick > 1e3 * scenario.control_period)),
        "kernel_model_ms_median": float(np.median(kernels[:, 0])),
        "kernel_distance_ms_median": float(np.median(kernels[:, 1])),
        "overhead_median": float(np.median(ratio[:, 0])),
        "overhead_p99": float(np.percentile(ratio[:, 0], 99)),
        # The prediction alone against its model evaluations.
        "predict_overhead_median": float(np.median(ratio[:, 1])),
        "real_time_factor": float(np.median([r.summary["real_time_factor"] for r in runs])),
        # Every tick of the three runs over the period (the runs' own count, summary's
        # tick_overruns), not only the timed ones.
        "run_overruns": [int(r.summary["tick_overruns"]) for r in runs],
        # Of those, the ticks over the period in the thread's CPU time too (the rest: stalls).
        "run_overruns_cpu": [int(r.summary["tick_overruns_cpu"]) for r in runs],
        "run_ticks": [int(r.summary["prediction_ticks"]) for r in runs],
        "kernels": result.summary.get("kernels", {}),
    }


def print_table(rows: list[dict], clock_name: str) -> None:
    print(
        f"{clock_name} clock per tick (predict + d̂), ms median / p99 / max; K model evaluations "
        "and S distance configurations per tick (median); kernel = their bare calls, model + "
        "distance (median); overhead = tick / kernel, predict = predict / model kernel (median); "
        "RTF = simulated s per wall s of Simulator.AdvanceTo (median of 3 runs); in runs = "
        "every tick of the 3 runs over the period (of all their ticks), and of those (in "
        "brackets) the ones over it in the thread's CPU time too"
    )
    head = (
        f"{'scenario':16s} {'predictor':16s} {'K':>4s} {'S':>4s} {'predict ms':>14s} "
        f"{'distance ms':>14s} {'tick ms (med/p99/max)':>23s} {'overruns':>10s} "
        f"{'kernel ms':>11s} {'overhead':>8s} {'predict':>7s} {'RTF':>5s} {'in runs (CPU)':>14s}  "
        "prediction"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['scenario']:16s} {r['predictor']:16s} {r['model_evaluations_median']:4.0f} "
            f"{r['distance_configurations_median']:4.0f} "
            f"{r['predict_ms_median']:6.3f}/{r['predict_ms_p99']:6.3f} "
            f"{r['distance_ms_median']:6.3f}/{r['distance_ms_p99']:6.3f} "
            f"{r['tick_ms_median']:6.3f}/{r['tick_ms_p99']:6.3f}/{r['tick_ms_max']:7.3f} "
            f"{r['overruns']:4d}/{r['timed_ticks']:<5d} {r['kernel_model_ms_median']:5.3f}+"
            f"{r['kernel_distance_ms_median']:5.3f} {r['overhead_median']:8.2f} "
            f"{r['predict_overhead_median']:7.2f} {r['real_time_factor']:5.2f} "
            f"{sum(r['run_overruns']):4d}/{sum(r['run_ticks']):<5d}"
            f"({sum(r['run_overruns_cpu']):2d})  "
            f"{r['kernels'].get('predictor', '')}"
        )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default=DEFAULT_SCENARIOS)
    p.add_argument("--every", type=int, default=10, help="time every N-th tick (default 10)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--clock", choices=sorted(CLOCKS), default="wall")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    p.add_argument("--scenario-text", default="", help="YAML merged on top of each scenario")
    args = p.parse_args(argv)
    try:
        if args.every < 1 or args.repeats < 1:
            raise DrakeBrakeError("--every and --repeats must be ≥ 1")
        names = [s for s in args.scenarios.split(",") if s]
        for name in names:
            load_scenario(name, override=args.scenario_text)  # validates before any run
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    clock, text = CLOCKS[args.clock], args.scenario_text
    rows = [measure(name, args.every, args.repeats, clock, text) for name in names]
    print_table(rows, args.clock)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, {"clock": args.clock, "rows": rows})
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
