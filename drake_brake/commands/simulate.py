"""`drake-brake simulate`: run a scenario, print its summary, write plots and a Meshcat recording.

    drake-brake simulate [SCENARIO] [--scenario-text OVERRIDE] [--json PATH] [--out DIR]
                         [--meshcat] [--sweep-threshold EPS,EPS,...] [--no-plots]
                         [--no-recording]

SCENARIO is a YAML file or the name of one in diagrams/ (default: sphere). Everything is validated
before anything is written; outputs are written to a temporary folder and moved into --out at the
end, so bad input leaves no files behind. While a run writes into --out, another run asking for
the same folder is refused.

Meshcat serves a run live only with --meshcat; without it, a Meshcat on localhost that says
nothing only renders the recording (none with --no-recording).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams

from drake_brake.checks import MAX_SCENE_LENGTH
from drake_brake.commands.common import (
    ArgumentError,
    Parser,
    add_package_path_flag,
    check_writable,
    guarded,
    output_lock,
    path_arg,
    use_package_paths,
)
from drake_brake.diagram import make_diagram
from drake_brake.runner import RunResult, format_summary, run
from drake_brake.scenario import load_scenario, scenario_to_yaml, validate_scenario
from drake_brake.trajectory import TRAJECTORY_FILE, write_trajectory

RECORDING_FILE = "recording.html"


def _parser() -> Parser:
    p = Parser(
        prog="drake-brake simulate",
        description="Run a scenario: summary, PNG plots and a Meshcat recording (HTML).",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="scenario YAML file, or a name in diagrams/ (default: sphere)",
    )
    p.add_argument("--scenario-text", default="", help="YAML merged on top of the scenario")
    p.add_argument("--json", default=None, help="write the summary as JSON here")
    p.add_argument("--out", default=None, help="output folder (default out/<name>)")
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="serve the run live in Meshcat, print the URL and wait for Enter",
    )
    p.add_argument(
        "--sweep-threshold",
        default=None,
        metavar="EPS,...",
        help="run once per threshold ε (m), e.g. 0.05,0.10,0.15 (Table 6.3)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--no-recording",
        action="store_true",
        help="no Meshcat recording (and no Meshcat at all without --meshcat)",
    )
    add_package_path_flag(p)
    return p


def _parse_sweep(text: str | None) -> list[float] | None:
    if text is None:
        return None
    entries = [x.strip() for x in text.split(",")]
    if "" in entries:
        raise ArgumentError(
            f"--sweep-threshold: entry {entries.index('') + 1} of '{text}' is empty; give "
            "comma-separated numbers ≥ 0 (m)"
        )
    try:
        values = [float(x) for x in entries]
    except ValueError:
        raise ArgumentError(
            f"--sweep-threshold: expected comma-separated numbers ≥ 0 (m), got '{text}'"
        ) from None
    if not all(math.isfinite(x) and 0.0 <= x <= MAX_SCENE_LENGTH for x in values):
        raise ArgumentError(
            f"--sweep-threshold: every threshold ε must be in [0, {MAX_SCENE_LENGTH:g}] m, "
            f"got '{text}'"
        )
    folders = [_sweep_folder(x) for x in values]
    if len(set(folders)) < len(folders):  # each run's outputs go to eps_<ε to the mm>/
        raise ArgumentError(
            f"--sweep-threshold: thresholds must differ by at least 1 mm, got '{text}'"
        )
    return values


def _sweep_folder(eps: float) -> str:
    return f"eps_{eps:.3f}"


# What a run writes into --out (plots.py's names): removed from --out before a new run's
# outputs are moved in, so that none of a previous run's is left beside them (--no-plots).
OUTPUT_FILES = (
    RECORDING_FILE,
    TRAJECTORY_FILE,
    "summary.json",
    "scenario.yaml",
    "distance.png",
    "ee_path.png",
    "joints.png",
    "sweep.png",
)


def _clear_previous(out: Path) -> None:
    """Removes a previous run's outputs from out (only the files this command writes)."""
    folders = [out, *sorted(out.glob("eps_*"))] if out.is_dir() else []
    for folder in folders:
        if folder.is_dir():
            for name in OUTPUT_FILES:
                (folder / name).unlink(missing_ok=True)
            if folder != out and not any(folder.iterdir()):
                folder.rmdir()


def _write_outputs(result: RunResult, folder: Path, *, plots: bool) -> dict:
    """Writes the recording, plots and summary of one run into folder (a fresh temp dir)."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    if result.recording_html is not None:
        (folder / RECORDING_FILE).write_text(result.recording_html)
        files["recording"] = RECORDING_FILE
    if plots:
        from drake_brake.plots import plot_run

        files["plots"] = [p.name for p in plot_run(result, folder)]
    (folder / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    files["trajectory"] = write_trajectory(result, folder / TRAJECTORY_FILE).name
    return files


def _move_into(tmp: Path, out: Path) -> None:
    """Moves every file of tmp into out (created if needed), replacing same-named files."""
    out.mkdir(parents=True, exist_ok=True)
    for src in sorted(tmp.rglob("*")):
        if src.is_file():
            dst = out / src.relative_to(tmp)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(src, dst)  # the temp folder may be on another file system


def _run_one(scenario, sub: str, args, tmp, out: Path) -> dict:
    """One run of the command: simulated (live in Meshcat with --meshcat), its files written
    under tmp()/sub, its summary printed and returned with the paths they will have under out.
    (tmp() makes the temp folder on its first call: only once a run is done, so that a run
    killed mid-way leaves none behind.)"""
    meshcat = _meshcat(live=args.meshcat) if args.meshcat or not args.no_recording else None
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}  (open it to watch the run)", flush=True)
        if sys.stdin.isatty():  # a person is there: let them open the page first
            _wait(f"Press Enter to start '{scenario.name}' {sub}".rstrip())
    result = run(
        scenario,
        meshcat=meshcat,
        realtime_rate=1.0 if args.meshcat else 0.0,
        progress=lambda t, wall: _show_progress(scenario, sub, t, wall),
    )
    files = _write_outputs(result, tmp() / sub if sub else tmp(), plots=not args.no_plots)
    where = out / sub if sub else out
    summary = dict(result.summary)
    if "recording" in files:
        summary["recording"] = str(where / files["recording"])
    summary["plots"] = [str(where / name) for name in files.get("plots", [])]
    summary["trajectory"] = str(where / files["trajectory"])
    print(format_summary(summary), flush=True)
    if args.meshcat:
        _wait_for_viewer(meshcat)
    return summary


class _NotListening(logging.Filter):
    """Drops Meshcat's "listening for connections" line: a Meshcat that only renders the
    recording has nothing to be connected to."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Meshcat listening")


def _meshcat(*, live: bool) -> Meshcat:
    """A Meshcat on localhost; announced (its URL) only when it serves the run live."""
    params = MeshcatParams(host="localhost")
    if live:
        return Meshcat(params)
    logger, quiet = logging.getLogger("drake"), _NotListening()
    logger.addFilter(quiet)
    try:
        return Meshcat(params)
    finally:
        logger.removeFilter(quiet)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `drake-brake simulate`."""
    parser = _parser()
    args = parser.parse_args(argv)
    args.out, args.json = path_arg(args.out, "--out"), path_arg(args.json, "--json")
    use_package_paths(args.package_path)
    # Validate everything before writing anything.
    scenario = load_scenario(args.scenario, override=args.scenario_text)
    sweep = _parse_sweep(args.sweep_threshold)
    out = args.out if args.out is not None else Path("out") / scenario.name
    check_writable(out, "--out", folder=True)
    if args.json is not None:
        check_writable(args.json, "--json", folder=False)
    if sweep is not None:
        scenarios = [
            (_sweep_folder(eps), validate_scenario(dataclasses.replace(scenario, threshold=eps)))
            for eps in sweep
        ]
    else:
        scenarios = [("", scenario)]
    # What needs the robot model (its joint limits, its bodies, one gain per joint) is checked
    # when a diagram is built: build one before Meshcat starts or anything is written.
    make_diagram(scenario)

    # Outputs go to a temp folder first; nothing appears under --out unless the runs succeed.
    made: list[Path] = []

    def tmp() -> Path:
        if not made:
            made.append(Path(tempfile.mkdtemp(prefix=f"drake_brake_{scenario.name}_")))
        return made[0]

    try:
        with output_lock(out, "--out"):
            document = _run_all(scenarios, sweep is not None, args, tmp, out)
            _clear_previous(out)
            _move_into(tmp(), out)
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(document, indent=2) + "\n")
        print(f"outputs in {out}/")
    finally:
        for folder in made:
            shutil.rmtree(folder, ignore_errors=True)
    return 0


def _run_all(scenarios, sweep: bool, args, tmp, out: Path) -> dict:
    """Runs every (sub, scenario) into tmp(); returns the summary document, also written there."""
    summaries = [_run_one(sc, sub, args, tmp, out) for sub, sc in scenarios]
    document = {"sweep": "threshold_m", "runs": summaries} if sweep else summaries[0]
    if sweep:
        print(format_sweep(summaries))
        if not args.no_plots:
            from drake_brake.plots import plot_sweep

            plot_sweep(summaries, tmp())
    (tmp() / "summary.json").write_text(json.dumps(document, indent=2) + "\n")
    return document


def _show_progress(scenario, sub: str, t: float, wall: float) -> None:
    """The progress line of a long run (every runner.PROGRESS_EVERY_S of wall time), on stderr."""
    rate = t / wall if wall > 0 else 0.0
    left = (scenario.duration - t) / rate if rate > 0 else math.inf
    print(
        f"  {scenario.name} {sub}".rstrip()
        + f": {t:.3f} of {scenario.duration:g} s simulated ({100 * t / scenario.duration:.1f} %)"
        f" in {wall:.0f} s; at most {left:.3g} s to go (a braked run ends sooner)",
        file=sys.stderr,
        flush=True,
    )


def format_sweep(summaries: list[dict]) -> str:
    lines = ["threshold ε [m]   final distance [m]   min distance [m]   braked   collided"]
    for s in summaries:
        lines.append(
            f"{s['threshold_m']:15.3f}   {s['final_distance_m']:18.4f}   "
            f"{s['min_distance_m']:16.4f}   {str(s['braked']):6s}   {s['collided']}"
        )
    return "\n".join(lines)


def _wait(prompt: str) -> None:
    """Waits for Enter (or Ctrl-C); returns at once when stdin is closed or not interactive."""
    print(prompt, flush=True)
    try:
        sys.stdin.readline()
    except KeyboardInterrupt:
        pass


def _wait_for_viewer(meshcat: Meshcat) -> None:
    _wait(f"The run is replayable at {meshcat.web_url()} (press Enter or Ctrl-C to go on)")


if __name__ == "__main__":
    sys.exit(guarded(main)(None))
