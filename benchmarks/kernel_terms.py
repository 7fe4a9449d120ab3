"""Cost of one evaluation of the rigid-body terms (M, C q̇ + D q̇, g), three ways.

    python benchmarks/kernel_terms.py [--model MODEL] [--calls 20000] [--repeats 20] [--json PATH]

For the drive-train LWR (default) at --calls random states (q within the joint limits, v in
±2 rad/s, cycled through 100 drawn once): Drake's terms from Python (Dynamics.terms: the
pydrake calls and their glue), the compiled kernel from Python (ChainDynamics.terms: the
argument checks, three new arrays and the dispatch into numba), and the kernel called from an
njit loop (what a compiled prediction loop pays). The Python rows time each call and report the
median; the njit row times whole loops of --calls calls, --repeats times, and reports the
median loop's time per call (and the fastest loop's, the least disturbed by other work on the
machine). Times are wall clock, machine dependent; the JSON (default
benchmarks/results/kernel_terms.json) holds the same figures.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.dynamics import Dynamics
from drake_brake.kernel.chain import ChainDynamics, chain_terms
from drake_brake.robot import Robot

DEFAULT_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "kernel_terms.json"
STATES = 100


@numba.njit(cache=True)
def _loop(parent, X_PF, axis, X_MC, mass, com, I_, reflected, damping, gravity, qs, vs, calls):
    """chain_terms `calls` times into one set of outputs; returns a sum so none is skipped."""
    n = qs.shape[1]
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    total = 0.0
    for i in range(calls):
        k = i % qs.shape[0]
        chain_terms(
            parent, X_PF, axis, X_MC, mass, com, I_, reflected, damping, gravity, qs[k], vs[k],
            M, Cv, g,
        )  # fmt: skip
        total += M[0, 0] + Cv[0] + g[1]
    return total


def per_call_us(terms, qs, vs, calls: int) -> float:
    """µs: the median of `calls` single calls of terms(q, v), each timed."""
    times = np.empty(calls)
    clock = time.perf_counter_ns
    for i in range(calls):
        q, v = qs[i % len(qs)], vs[i % len(vs)]
        start = clock()
        terms(q, v)
        times[i] = clock() - start
    return float(np.median(times)) / 1e3


def njit_loop_us(arrays, qs, vs, calls: int, repeats: int) -> tuple[float, float]:
    """µs per call: (median, fastest) of `repeats` loops of `calls` calls inside njit code."""
    _loop(*arrays, qs, vs, 10)  # compile (or load the cache) outside the timing
    times = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        _loop(*arrays, qs, vs, calls)
        times.append(time.perf_counter_ns() - start)
    return float(np.median(times)) / calls / 1e3, float(np.min(times)) / calls / 1e3


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--model", default=DEFAULT_MODEL)
    p.add_argument("--calls", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--json", type=Path, default=DEFAULT_JSON, help=f"default {DEFAULT_JSON}")
    args = p.parse_args()
    plant = Robot.load(model=args.model).plant
    drake, chain = Dynamics(plant), ChainDynamics(plant)
    rng = np.random.default_rng(0)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    qs = rng.uniform(lower, upper, (STATES, chain.n))
    vs = rng.uniform(-2.0, 2.0, (STATES, chain.n))
    for q, v in zip(qs, vs, strict=True):  # the same terms, or the timing compares nothing
        for ours, drakes in zip(chain.terms(q, v), drake.terms(q, v), strict=True):
            np.testing.assert_allclose(ours, drakes, rtol=1e-10, atol=1e-10)
    chain.terms(qs[0], vs[0])
    loop_median, loop_best = njit_loop_us(chain.chain.arrays, qs, vs, args.calls, args.repeats)
    rows = {
        "Dynamics.terms (pydrake, from Python)": per_call_us(drake.terms, qs, vs, args.calls),
        "ChainDynamics.terms (numba, from Python)": per_call_us(chain.terms, qs, vs, args.calls),
        "chain_terms in an njit loop": loop_median,
    }
    print(f"{args.model}: {chain.n} dof, median µs per call over {args.calls} calls")
    for name, us in rows.items():
        print(f"  {name:<42} {us:8.3f} µs")
    print(f"  {'(the fastest njit loop of ' + str(args.repeats) + ')':<42} {loop_best:8.3f} µs")
    result = {
        "model": args.model,
        "n": chain.n,
        "calls": args.calls,
        "repeats": args.repeats,
        "us_per_call": rows,
        "njit_loop_fastest_us_per_call": loop_best,
        "versions": {"numba": numba.__version__, "drake": importlib.metadata.version("drake")},
        "machine": {"platform": platform.platform(), "load_average": os.getloadavg()},
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, result)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
