"""Prediction benchmark: the validation campaign's table, with compute time per prediction.

    python benchmarks/prediction.py [--states 50] [--seed 0] [--step 0.01] [--repeats 5]
                                    [--json PATH]

Every controller × predictor over the campaign's states (drake_brake.accuracy: positions along a
nominal joint-space motion, every joint at its maximum velocity), compared with the braking
simulation. The varying-inertia predictor runs with both schemes: the thesis' (evaluated at each
step's start) and the midpoint one (the default for simultaneous braking), both evaluating M, C q̇,
g and the law every Δ = --step.
Compute time is per prediction, forward kinematics of every sample included: wall clock (median,
p99) and this thread's CPU time (median; less sensitive to other processes on the machine). The
issue's figures (simultaneous braking) are printed next to the simultaneous rows.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.accuracy import check_run_args, run
from drake_brake.commands.validate import check_output_paths
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.varying_inertia import SCHEMES
from drake_brake.robot import DEFAULT_MODEL, MODELS_PACKAGE, resolve_model_path

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "prediction.json"
DRIVE_MODEL = f"package://{MODELS_PACKAGE}/lwr4plus_drive.urdf"  # the arm with its drive train
DEFAULT_ROBOTS = (DEFAULT_MODEL, DRIVE_MODEL)
# Targets, simultaneous braking: (max final EE error m, median compute ms or None).
TARGETS = {
    "constant_inertia": (0.05, 0.2),
    "varying_inertia": (0.002, 0.8),
    "exact": (0.0005, None),
}


def print_table(rows) -> list[dict]:
    """Prints one row per controller × predictor (with the targets); returns the summaries."""
    head = (
        f"{'controller':14s} {'predictor':27s} {'max final m':>11s} {'med final m':>11s} "
        f"{'max path m':>10s} {'med ms':>7s} {'p99 ms':>7s} {'cpu ms':>7s} {'rows':>5s} "
        f"{'no rest':>8s}  target (max m / med ms)"
    )
    print(head)
    print("-" * len(head))
    out = []
    for label, r in rows:
        s = r.summary()
        s["label"] = label
        target = ""
        if r.controller == "simultaneous":
            err, ms = TARGETS[r.predictor]
            ok_err = s["max_final_error_m"] is not None and s["max_final_error_m"] <= err
            target = f"≤ {err} {'ok' if ok_err else 'MISSED'}"
            if ms is not None:
                ok_ms = s["median_compute_ms"] <= ms
                target += f" / ≤ {ms} {'ok' if ok_ms else 'MISSED'}"
            s["target_max_final_error_m"], s["target_median_compute_ms"] = err, ms

        def f(x, fmt):
            return format(x, fmt) if x is not None else "n/a"

        print(
            f"{r.controller:14s} {label:27s} {f(s['max_final_error_m'], '11.5f')} "
            f"{f(s['median_final_error_m'], '11.5f')} {f(s['max_path_error_m'], '10.5f')} "
            f"{s['median_compute_ms']:7.3f} {s['p99_compute_ms']:7.3f} "
            f"{s['median_cpu_ms']:7.3f} {s['median_samples']:5.0f} "
            f"{s['n_truth_not_at_rest']:3d}/{s['n_prediction_not_at_rest']:<4d}  "
            f"{target}"
        )
        out.append(s)
    return out


def campaign(model: str, common: dict) -> list:
    """Every controller × predictor (both varying-inertia schemes) on one robot, sorted."""
    rows = []
    for r in run(**common, model=model, predictors=["constant_inertia", "exact"], progress=True):
        rows.append((r.predictor, r))
    for scheme in SCHEMES:
        varying = run(
            **common, model=model, predictors=["varying_inertia"], scheme=scheme, progress=True
        )
        rows += [(f"varying_inertia ({scheme})", r) for r in varying]
    order = {c: i for i, c in enumerate(("joint_damping", "hypercube", "simultaneous"))}
    return sorted(rows, key=lambda lr: (order[lr[1].controller], lr[0]))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--states", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--step", type=float, default=0.01, help="varying-inertia Δ, s")
    p.add_argument("--repeats", type=int, default=5, help="timed calls per state")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    robots = p.add_mutually_exclusive_group()
    robots.add_argument(
        "--robots",
        default=",".join(DEFAULT_ROBOTS),
        help="robot models, one table each (default: the data-sheet LWR 4+, then the drive arm)",
    )
    robots.add_argument("--robot", help="one robot model only (same as --robots MODEL)")
    args = p.parse_args(argv)
    models = [args.robot] if args.robot else [m for m in args.robots.split(",") if m]
    try:
        check_run_args(args.states, args.step, args.repeats)
        check_output_paths(args.json, None)
        if not models:
            raise DrakeBrakeError("--robots: no robot model given")
        for model in models:
            resolve_model_path(model)
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    common = dict(states=args.states, seed=args.seed, step=args.step, repeats=args.repeats)
    arms = {}
    for model in models:
        rows = campaign(model, common)
        print(
            f"\n{model}: {args.states} states, seed {args.seed}, Δ = {args.step} s, "
            f"{args.repeats} timed calls"
        )
        arms[model] = print_table(rows)
    doc = {
        "robot": models[0],
        "states": args.states,
        "seed": args.seed,
        "step_s": args.step,
        "repeats": args.repeats,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average": os.getloadavg(),
        "results": arms[models[0]],  # the first arm, as before
        "robots": arms,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, doc)
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
