"""Cost of one symmetric eigendecomposition and one SPD solve of the arm's mass matrix, in njit
loops: the kernels' own (drake_brake/kernel/eigen.py eigh, solve_spd) against numba's LAPACK
bindings (np.linalg.eigh, np.linalg.solve).

    python benchmarks/kernel_eigen.py [--model MODEL] [--calls 50000] [--repeats 15]
                                      [--clock thread|wall] [--json PATH]

M at 100 random configurations of the drive-train LWR (default), cycled through; each row
times --repeats loops of --calls calls and reports the median loop's time per call and the
fastest loop's (the least disturbed by other work on a shared machine). JSON (default
benchmarks/results/kernel_eigen.json): the same figures.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numba
import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.kernel.chain import ChainDynamics
from drake_brake.kernel.eigen import eigh, solve_spd
from drake_brake.robot import Robot

DEFAULT_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "kernel_eigen.json"
STATES = 100


@numba.njit
def _lapack_eigh(Ms, b, calls):
    total = 0.0
    for i in range(calls):
        w, V = np.linalg.eigh(Ms[i % Ms.shape[0]])
        total += w[0] + V[0, 0]
    return total


@numba.njit
def _kernel_eigh(Ms, b, calls):
    total = 0.0
    for i in range(calls):
        w, V = eigh(Ms[i % Ms.shape[0]])
        total += w[0] + V[0, 0]
    return total


@numba.njit
def _lapack_solve(Ms, b, calls):
    total = 0.0
    for i in range(calls):
        total += np.linalg.solve(Ms[i % Ms.shape[0]], b)[0]
    return total


@numba.njit
def _kernel_solve(Ms, b, calls):
    total = 0.0
    for i in range(calls):
        total += solve_spd(Ms[i % Ms.shape[0]], b)[0]
    return total


ROWS = {
    "eigh numba LAPACK": _lapack_eigh,
    "eigh kernel": _kernel_eigh,
    "solve numba LAPACK": _lapack_solve,
    "solve_spd kernel": _kernel_solve,
}


def mass_matrices(model: str, count: int) -> np.ndarray:
    robot = Robot.load(model=model)
    chain = ChainDynamics(robot.plant)
    rng = np.random.default_rng(0)
    lim = robot.limits
    qs = rng.uniform(lim.position_lower, lim.position_upper, (count, robot.n))
    return np.array([chain.terms(q, np.zeros(robot.n))[0] for q in qs])


def time_rows(Ms, calls: int, repeats: int, clock) -> dict:
    """µs per call of each row: {name: (median loop, fastest loop)}, the rows interleaved so a
    burst of other load falls on all of them."""
    b = np.linspace(-1.0, 1.0, Ms.shape[1])
    times = {name: [] for name in ROWS}
    for loop in ROWS.values():
        loop(Ms, b, 10)  # compiled outside the timing
    for _ in range(repeats):
        for name, loop in ROWS.items():
            start = clock()
            loop(Ms, b, calls)
            times[name].append((clock() - start) / calls / 1e3)
    return {name: (float(np.median(t)), float(np.min(t))) for name, t in times.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--model", default=DEFAULT_MODEL)
    p.add_argument("--calls", type=int, default=50000)
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--clock", choices=("thread", "wall"), default="thread")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args()
    clock = time.thread_time_ns if args.clock == "thread" else time.perf_counter_ns
    rows = time_rows(mass_matrices(args.model, STATES), args.calls, args.repeats, clock)
    print(f"{args.clock} clock, µs per call (median loop / fastest loop), n = 7 mass matrices")
    for name, (median, fastest) in rows.items():
        print(f"{name:20s} {median:7.3f} / {fastest:7.3f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    result = {"model": args.model, "clock": args.clock, "calls": args.calls, "rows": rows}
    write(args.json, result)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
