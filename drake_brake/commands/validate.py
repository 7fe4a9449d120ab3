"""`drake-brake validate`: the prediction accuracy campaign of thesis §4.4 (see accuracy.py)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from drake_brake.accuracy import (
    CONTROLLER_NAMES,
    DEFAULT_REPEATS,
    DEFAULT_SEED,
    DEFAULT_STATES,
    DEFAULT_STEP,
    check_choice,
    check_run_args,
    format_table,
    format_warnings,
    plot,
    run,
    write_json,
)
from drake_brake.commands.common import (
    Parser,
    add_package_path_flag,
    check_writable,
    guarded,
    use_package_paths,
)
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import PREDICTORS
from drake_brake.prediction.varying_inertia import SCHEMES
from drake_brake.robot import DEFAULT_MODEL, resolve_model_path


def _parser() -> Parser:
    p = Parser(
        prog="drake-brake validate",
        description="Prediction accuracy and compute time campaign (thesis §4.4).",
    )
    p.add_argument("--states", type=int, default=DEFAULT_STATES, help="number of states (50)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the velocity signs")
    p.add_argument(
        "--controller", default="all", help=f"one of {', '.join(CONTROLLER_NAMES)}, or all"
    )
    p.add_argument("--predictor", default="all", help=f"one of {', '.join(PREDICTORS)}, or all")
    p.add_argument("--step", type=float, default=DEFAULT_STEP, help="varying-inertia Δ, s (0.01)")
    p.add_argument(
        "--scheme",
        help=f"varying-inertia scheme: {', '.join(SCHEMES)} (default: midpoint for simultaneous, "
        "start for the others)",
    )
    p.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="timed calls per state")
    p.add_argument("--json", type=Path, help="write the per controller × predictor summary here")
    p.add_argument("--plots", type=Path, help="write the error and compute-time PNGs here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument(
        "--robot",
        default=DEFAULT_MODEL,
        help="robot model (URDF/SDFormat path or package:// URL, frames from its .robot.yaml); "
        "default: the LWR 4+",
    )
    add_package_path_flag(p)
    return p


def check_output_paths(json_path: Path | None, plots: Path | None) -> None:
    if json_path is not None:
        check_writable(json_path, "--json", folder=False)
        if not json_path.parent.is_dir():
            raise DrakeBrakeError(f"--json: directory '{json_path.parent}' does not exist")
    if plots is not None:
        check_writable(plots, "--plots", folder=True)


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    controllers = check_choice("--controller", args.controller, CONTROLLER_NAMES)
    predictors = check_choice("--predictor", args.predictor, PREDICTORS)
    check_run_args(args.states, args.step, args.repeats)
    if args.scheme is not None:
        check_choice("--scheme", args.scheme, SCHEMES, all_allowed=False)
    check_output_paths(args.json, args.plots)
    use_package_paths(args.package_path)
    resolve_model_path(args.robot)
    results = run(
        model=args.robot,
        states=args.states,
        seed=args.seed,
        controllers=controllers,
        predictors=predictors,
        step=args.step,
        repeats=args.repeats,
        progress=not args.no_progress,
        scheme=args.scheme,
    )
    print(format_table(results))
    for line in format_warnings(results):
        print(line)
    if args.json is not None:
        write_json(
            results,
            args.json,
            seed=args.seed,
            step_s=args.step,
            scheme=args.scheme or "default (per controller)",
            repeats=args.repeats,
        )
        print(f"wrote {args.json}")
    if args.plots is not None:
        for path in plot(results, args.plots):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main)(None))
