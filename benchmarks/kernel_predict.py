"""Cost of one compiled varying-inertia prediction (drake_brake/kernel/varying_inertia.py
predict_path; a payload range's predict_range) on the shipped scenarios' states, this source's
kernels against a baseline revision's, timed in the same process, interleaved.

    python benchmarks/kernel_predict.py [--scenarios sphere,sphere_real,sphere_fast]
                                        [--baseline main] [--states 40] [--calls 200]
                                        [--repeats 9] [--clock thread|wall] [--json PATH]

Each scenario is run once (drake_brake.runner.run; sphere_real without its wall-clock deadline,
so the run does not depend on the machine's load) and --states states are taken evenly along it
before the trigger fires. The baseline's kernel modules (git show BASELINE:drake_brake/kernel/…)
are loaded as another package, so both kernels run on the same states and arguments in one
process. Rows: the median over --repeats loops, interleaved (a burst of other load falls on
both), of µs per call: in an njit loop over the states (--calls calls each), and from Python
(the predictor's own call, CompiledVaryingInertia / CompiledRange, the baseline's class with
the same attributes for old). The ratio is old / new; the largest difference of their rows is
printed too (0 where the two compute the same operations).
JSON (default benchmarks/results/kernel_predict.json): the same figures.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.diagram import make_diagram
from drake_brake.kernel import varying_inertia as new
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_JSON = ROOT / "benchmarks" / "results" / "kernel_predict.json"
OVERRIDES = {"sphere_real": "predictor: {deadline: false}"}
KERNEL = "drake_brake/kernel"


def baseline_kernels(rev: str):
    """The revision's kernel/varying_inertia.py as a module of another package (its imports of
    drake_brake.kernel.* redirected there); compiled code cached beside it, per revision."""
    sha = subprocess.check_output(["git", "rev-parse", rev], cwd=ROOT, text=True).strip()
    name = "kernel_baseline_" + hashlib.sha256(sha.encode()).hexdigest()[:10]
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    where = base / "drake_brake" / "kernel_baseline" / sha
    package = where / name
    package.mkdir(parents=True, exist_ok=True)
    files = subprocess.check_output(["git", "ls-tree", "--name-only", sha, KERNEL + "/"], cwd=ROOT)
    for path in files.decode().split():
        if path.endswith(".py") and not path.endswith("__init__.py"):
            text = subprocess.check_output(["git", "show", f"{sha}:{path}"], cwd=ROOT, text=True)
            target = package / Path(path).name
            text = text.replace("drake_brake.kernel.", name + ".")
            if not target.exists() or target.read_text() != text:
                target.write_text(text)
    (package / "__init__.py").write_text("")  # numba's own cache locator, not the package's
    sys.path.insert(0, str(where))
    return sha, importlib.import_module(name + ".varying_inertia")


def njit_loop(predict):
    """An njit loop of `predict` over the states (rows of Qs, Vs), `passes` times."""

    @numba.njit
    def loop(args, Qs, Vs, passes):
        total = 0.0
        for _ in range(passes):
            for i in range(Qs.shape[0]):
                total += predict(*args, Qs[i], Vs[i])[0].shape[0]
        return total

    return loop


def python_loop(kernel, Qs, Vs, passes):
    """The predictor's own call (what a tick makes): kernel(q, v)."""
    total = 0.0
    for _ in range(passes):
        for q, v in zip(Qs, Vs, strict=True):
            total += kernel(q, v)[0].shape[0]
    return total


def as_module_kernel(kernel, module):
    """The kernel object (CompiledVaryingInertia or CompiledRange) with the same attributes but
    the module's class: its call runs the module's loop."""
    other = object.__new__(getattr(module, type(kernel).__name__))
    other.__dict__.update(kernel.__dict__)
    return other


def scenario_case(name: str, count: int):
    """(the kernel object, its compiled function's name, that function's arguments before
    (q, v), the states (Qs, Vs)) of the scenario's predictor, the states taken evenly along its
    run before the trigger."""
    scenario = load_scenario(name, override=OVERRIDES.get(name, ""))
    result = run(scenario)
    _, handles = make_diagram(scenario)
    k = handles.predictor.predictor._kernel
    end = np.searchsorted(result.t, result.trigger_time) if result.trigger_time else len(result.t)
    ticks = np.linspace(0, end - 1, count).astype(int)
    Qs = np.ascontiguousarray(np.asarray(result.q)[ticks], dtype=float)
    Vs = np.ascontiguousarray(np.asarray(result.v)[ticks], dtype=float)
    if isinstance(k, new.CompiledRange):
        return k, "predict_range", (k._chain, k._worlds, k._opts, k._window, k._max_time), Qs, Vs
    return k, "predict_path", (k._chain, k._world, k._opts, k._window, k._max_time), Qs, Vs


def largest_difference(fn_a, fn_b, args, Qs, Vs) -> float:
    worst = 0.0
    for q, v in zip(Qs, Vs, strict=True):
        for x, y in zip(fn_a(*args, q, v), fn_b(*args, q, v), strict=True):
            x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
            if x.shape != y.shape:
                return float("inf")
            same = (x == y) | (np.isnan(x) & np.isnan(y))  # inf == inf included
            if not same.all():
                worst = max(worst, float(np.max(np.abs(x - y)[~same])))
    return worst


def time_case(fns: dict, kernels: dict, args, Qs, Vs, calls: int, repeats: int, clock) -> dict:
    """µs per call, {label: {"njit": median, "python": median}}, the loops interleaved: fns'
    compiled function in an njit loop, kernels' object from Python."""
    passes = max(1, calls // len(Qs))
    loops = {label: njit_loop(fn) for label, fn in fns.items()}
    for loop in loops.values():
        loop(args, Qs, Vs, 1)  # compiled outside the timing
    times = {label: {"njit": [], "python": []} for label in fns}
    for _ in range(repeats):
        for label in fns:
            start = clock()
            loops[label](args, Qs, Vs, passes)
            middle = clock()
            python_loop(kernels[label], Qs, Vs, passes)
            end = clock()
            per = 1e-3 / (passes * len(Qs))  # ns → µs per call
            times[label]["njit"].append((middle - start) * per)
            times[label]["python"].append((end - middle) * per)
    return {label: {k: float(np.median(t)) for k, t in row.items()} for label, row in times.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenarios", default="sphere,sphere_real,sphere_fast")
    p.add_argument("--baseline", default="main")
    p.add_argument("--states", type=int, default=40)
    p.add_argument("--calls", type=int, default=200)
    p.add_argument("--repeats", type=int, default=9)
    p.add_argument("--clock", choices=("thread", "wall"), default="thread")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args()
    clock = time.thread_time_ns if args.clock == "thread" else time.perf_counter_ns
    sha, old = baseline_kernels(args.baseline)
    rows = {}
    print(f"{args.clock} clock, µs per call (median of {args.repeats} interleaved loops)")
    print(f"old: {args.baseline} ({sha[:10]}), new: this source")
    print(f"{'scenario':12s} {'kernel':14s} {'loop':7s} {'old':>8s} {'new':>8s} {'old/new':>8s}")
    for name in args.scenarios.split(","):
        k, kernel, kargs, Qs, Vs = scenario_case(name, args.states)
        fns = {"old": getattr(old, kernel), "new": getattr(new, kernel)}
        kernels = {"old": as_module_kernel(k, old), "new": k}
        timed = time_case(fns, kernels, kargs, Qs, Vs, args.calls, args.repeats, clock)
        diff = largest_difference(fns["old"], fns["new"], kargs, Qs, Vs)
        rows[name] = {"kernel": kernel, "max_difference": diff, **timed}
        for loop in ("njit", "python"):
            a, b = timed["old"][loop], timed["new"][loop]
            print(f"{name:12s} {kernel:14s} {loop:7s} {a:8.2f} {b:8.2f} {a / b:8.2f}")
        print(f"{name:12s} largest difference old − new over the states' rows: {diff:.3g}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    result = {"baseline": sha, "clock": args.clock, "states": args.states, "rows": rows}
    write(args.json, result)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
