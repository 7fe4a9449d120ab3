"""`drake-brake campaign`: random scenarios from a seed, run over a grid, on Dask.

    drake-brake campaign [--n 200] [--seed 1] [--template SCENARIO]
                         [--controllers LAW[/SMOOTHING],...] [--predictors NAME,...]
                         [--imperfections NAME,...] [--speed-fraction 0.9] [--out DIR]
                         [--workers K | --scheduler ADDRESS | --serial]

Everything is checked before anything is written (exit 2 naming the flag). Runs are appended to
DIR/runs.jsonl as they finish; a rerun with the same DIR skips them.
"""

from __future__ import annotations

import math
import shutil
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

from drake_brake.campaign.driver import CampaignSpec, run_campaign
from drake_brake.campaign.execute import DaskBackend, SerialBackend, dask_client
from drake_brake.campaign.files import (
    REPRODUCERS,
    TABLE_FILE,
    plot_final_distance,
    write_reproducers,
    write_scenarios,
    write_summary,
)
from drake_brake.campaign.generate import GeneratorParams
from drake_brake.campaign.grid import IMPERFECTIONS, make_grid, parse_controller
from drake_brake.campaign.progress import ProgressBar
from drake_brake.campaign.store import RunStore
from drake_brake.campaign.table import combination_rows, format_generation, format_table
from drake_brake.commands.common import (
    ArgumentError,
    Parser,
    Terminated,
    add_package_path_flag,
    check_writable,
    guarded,
    output_lock,
    path_arg,
    use_package_paths,
)
from drake_brake.diagram import make_diagram
from drake_brake.scenario import load_scenario, scenario_to_yaml

MAX_N = 100_000
MAX_WORKERS = 1024


def _parser() -> Parser:
    p = Parser(
        prog="drake-brake campaign",
        description="Random scenarios that collide unguarded, run guarded over a grid of "
        "controllers × predictors × imperfections, serially or on Dask.",
    )
    p.add_argument("--n", default="200", help=f"scenarios, in [1, {MAX_N}] (default 200)")
    p.add_argument("--seed", default="1", help="integer ≥ 0 (default 1)")
    p.add_argument("--template", default=None, help="scenario file or name (default: sphere)")
    p.add_argument("--controllers", default=None, help="LAW[/SMOOTHING],... (default: template's)")
    p.add_argument("--predictors", default=None, help="NAME,... (default: template's)")
    p.add_argument("--imperfections", default="perfect", help=f"of: {', '.join(IMPERFECTIONS)}")
    p.add_argument("--speed-fraction", default="0.9", help="of the velocity limits, in (0, 1]")
    p.add_argument("--out", default=None, help="output folder (default out/campaign)")
    p.add_argument("--workers", default=None, help="local Dask workers (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    p.add_argument("--serial", action="store_true", help="run here, without Dask")
    add_package_path_flag(p)
    return p


def _int(text: str, flag: str, lo: int, hi: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ArgumentError(f"{flag}: must be an integer in [{lo}, {hi}], got '{text}'") from None
    if not lo <= value <= hi:
        raise ArgumentError(f"{flag}: must be an integer in [{lo}, {hi}], got {value}")
    return value


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= 1):
        raise ArgumentError(f"--speed-fraction: must be a number in (0, 1], got '{text}'")
    return value


def _names(text: str, flag: str) -> list[str]:
    names = [x.strip() for x in text.split(",")]
    if "" in names:
        raise ArgumentError(f"{flag}: entry {names.index('') + 1} of '{text}' is empty")
    return names


def _grid(args, template):
    controllers = (
        [(template.braking.controller, template.braking.smoothing)]
        if args.controllers is None
        else [
            parse_controller(x, template.braking.smoothing)
            for x in _names(args.controllers, "--controllers")
        ]
    )
    predictors = (
        [template.predictor.name]
        if args.predictors is None
        else _names(args.predictors, "--predictors")
    )
    return make_grid(
        controllers=controllers,
        predictors=predictors,
        imperfections=_names(args.imperfections, "--imperfections"),
    )


def _check_backend(args) -> int | None:
    chosen = [f for f, on in (("--serial", args.serial), ("--scheduler", args.scheduler)) if on]
    if args.workers is not None:
        chosen.append("--workers")
    if len(chosen) > 1:
        raise ArgumentError(f"{' and '.join(chosen)}: give at most one of them")
    if args.scheduler is not None and not args.scheduler.strip():
        raise ArgumentError("--scheduler: must be an address (e.g. tcp://host:8786), got ''")
    return None if args.workers is None else _int(args.workers, "--workers", 1, MAX_WORKERS)


def _spec(args) -> tuple[CampaignSpec, list]:
    """The campaign, every flag checked: each combination loads on the template and builds."""
    n = _int(args.n, "--n", 1, MAX_N)
    params = GeneratorParams(
        seed=_int(args.seed, "--seed", 0, 2**32 - 1),
        speed_fraction=_fraction(args.speed_fraction),
    ).validate()
    # The workers are other processes: the scenario carries --package-path to them.
    given = use_package_paths(args.package_path)
    template = load_scenario(args.template)
    template.robot.package_paths = [*given, *template.robot.package_paths]
    text = scenario_to_yaml(template)
    combinations = _grid(args, template)
    for c in combinations:
        try:  # e.g. a predictor that cannot follow a law is refused here, naming both
            make_diagram(load_scenario(text=text, override=c.override()))
        except Exception as e:
            raise ArgumentError(f"combination {c.label}: {e}") from None
    spec = CampaignSpec(template_text=text, n=n, params=params, combinations=combinations)
    return spec, combinations


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `drake-brake campaign`."""
    args = _parser().parse_args(argv)
    out = path_arg(args.out, "--out") or Path("out") / "campaign"
    workers = _check_backend(args)
    check_writable(out, "--out", folder=True)
    spec, combinations = _spec(args)
    store = RunStore(out, campaign=spec.campaign_id())
    store.load()  # refuses another campaign's runs.jsonl before anything is written
    with output_lock(out, "--out"):
        print(
            f"campaign {spec.campaign_id()}: {spec.n} scenarios (seed {spec.params.seed}) × "
            f"(unguarded + {len(combinations)} combinations) → {out}/",
            flush=True,
        )
        try:
            result = _execute(args, spec, store, workers)
        except (Terminated, KeyboardInterrupt) as e:
            # Unlike a simulate run, a campaign keeps what it did: every finished run is a line.
            print(
                f"\ninterrupted: the finished runs are kept in {store.path}; run the same "
                "command again to resume",
                file=sys.stderr,
            )
            return 128 + (signal.Signals[str(e)].value if isinstance(e, Terminated) else 2)
        _check_kept(args, result)
        _write(out, spec, result)
    return 0


def _check_kept(args, result) -> None:
    """Refuses a campaign that kept no scenario (nothing to run, nothing written), saying why
    each candidate was dropped."""
    if any(g.text is not None for g in result.generated.values()):
        return
    drawn, dropped = result.drawn_dropped()
    reasons = "; ".join(f"{count}: {reason}" for reason, count in sorted(dropped.items()))
    raise ArgumentError(
        f"--template: no scenario could be drawn from '{args.template or 'sphere'}': all "
        f"{drawn} candidates were dropped ({reasons}); give another template (or --seed)"
    )


def _execute(args, spec: CampaignSpec, store: RunStore, workers: int | None):
    bar = ProgressBar()
    if args.serial:
        return run_campaign(spec, store, SerialBackend(), bar=bar)
    with dask_client(scheduler=args.scheduler, workers=workers) as client:
        backend = DaskBackend(client)
        print(f"on {backend.name}", flush=True)
        return run_campaign(spec, store, backend, bar=bar)


def _write(out: Path, spec: CampaignSpec, result) -> None:
    """Prints the generation counts and the table; writes table.md, the plot, the scenarios,
    the reproducers (replacing a previous run's) and summary.json."""
    drawn, dropped = result.drawn_dropped()
    texts = {i: g.text for i, g in result.generated.items() if g.text is not None}
    generation = format_generation(spec.n, drawn, dict(dropped), len(texts), len(result.confirmed))
    rows = combination_rows(result.records, spec.combinations, result.confirmed)
    table = format_table(rows)
    print(f"{generation}\n{table}")
    (out / TABLE_FILE).write_text(f"{generation}\n\n{table}\n")
    plot_final_distance(out, result.records, spec.combinations, result.confirmed)
    write_scenarios(out, texts)
    shutil.rmtree(out / REPRODUCERS, ignore_errors=True)
    reproducers = write_reproducers(out, result.records, texts, spec.combinations)
    write_summary(
        out,
        {
            "campaign": spec.campaign_id(),
            "n": spec.n,
            "generator": vars(spec.params),
            "combinations": [c.label for c in spec.combinations],
            "drawn": drawn,
            "dropped": dict(dropped),
            "kept": sorted(texts),
            "confirmed": result.confirmed,
            "resumed_runs": result.resumed,
            "rows": rows,
            "reproducers": [str(p.relative_to(out)) for p in reproducers],
        },
    )
    print(f"{len(reproducers)} reproducers; outputs in {out}/")


if __name__ == "__main__":
    sys.exit(guarded(main)(None))
