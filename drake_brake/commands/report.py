"""`drake-brake report`: the stopping report — every braking law's stopping time and
distance over ISO 10218-1 Annex B's grid (33 / 66 / 100 % of speed, payload and extension), split
into reaction and braking, against the torque-limited time-optimal stop (TOPP-RA); a Markdown page
with PNG curves, JSON, CSV and a state file that reproduces one reported stop.

The full grid (3 × 3 × 3 states, both shoulder directions, 3 laws) takes a few minutes; --quick
runs 100 % payload and extension only, at every speed.
"""

from __future__ import annotations

import shlex
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from drake_brake.braking import law_names
from drake_brake.commands.common import (
    ArgumentError,
    Parser,
    add_package_path_flag,
    check_writable,
    output_lock,
    use_package_paths,
)
from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import what_is
from drake_brake.report import ReportParams, replay, replayed, report_rows, write_report
from drake_brake.report.grid import (
    DIRECTIONS,
    DRIVE_MODEL,
    extension_configuration,
    shoulder_tilt,
)
from drake_brake.robot import Robot

DEFAULT_OUT = "out/report"
# flag -> ReportParams field
LIST_FLAGS = {
    "--speeds": "speeds",
    "--payloads": "payloads",
    "--extensions": "extensions",
    "--directions": "directions",
    "--laws": "laws",
}
NUMBER_FLAGS = {
    "--rated-payload": "rated_payload",
    "--limit-scale": "limit_scale",
    "--latency": "latency",
}


def _list_help(flag: str) -> str:
    """What a list flag takes, and its default (ReportParams')."""
    if flag == "--directions":
        return f"comma-separated, of: {', '.join(DIRECTIONS)} (default: both)"
    if flag == "--laws":
        return f"comma-separated, of: {', '.join(law_names())} (default: all)"
    what = {
        "--speeds": "of every joint's velocity limit",
        "--payloads": "of --rated-payload",
        "--extensions": "of the arm's reach (the flange's distance from the base's axis)",
    }[flag]
    return f"comma-separated fractions {what}, each in (0, 1] (default 0.33,0.66,1)"


def _parser() -> Parser:
    p = Parser(prog="drake-brake report", description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--robot", default=DRIVE_MODEL, help="robot model (default: the drive-train LWR)"
    )
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--quick", action="store_true", help="100 %% payload and extension only")
    p.add_argument(
        "--replay",
        metavar="STATE_FILE",
        help="brake again from a report's stop.json and print what it gave then and now",
    )
    for flag in LIST_FLAGS:
        p.add_argument(flag, help=_list_help(flag))
    p.add_argument("--rated-payload", type=float, help="kg (default: the robot's defaults file's)")
    p.add_argument("--limit-scale", type=float, help="fraction of τ_max braking may use (0.5)")
    p.add_argument("--latency", type=float, help="s, sensing + actuation (default 0.002)")
    add_package_path_flag(p)
    return p


def _list(flag: str, text: str) -> list:
    items = [x.strip() for x in text.split(",") if x.strip()]
    if LIST_FLAGS[flag] in ("directions", "laws"):
        return items
    try:
        return [float(x) for x in items]
    except ValueError as e:
        raise ArgumentError(f"{flag}: numbers separated by commas needed, got '{text}'") from e


def params_from(args) -> ReportParams:
    """ReportParams from the flags; a bad value's error names its flag."""
    given = {"model": args.robot}
    if args.quick:
        given |= {"payloads": [1.0], "extensions": [1.0]}
    for flag, field in LIST_FLAGS.items():
        text = getattr(args, field)
        if text is not None:
            given[field] = _list(flag, text)
    for field in NUMBER_FLAGS.values():
        value = getattr(args, field)
        if value is not None:
            given[field] = value
    try:
        return ReportParams(**given)
    except DrakeBrakeError as e:
        message = str(e)
        for flag, field in [*LIST_FLAGS.items(), *NUMBER_FLAGS.items(), ("--robot", "model")]:
            message = message.replace(f"report.{field}", flag)
        raise ArgumentError(message) from e


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    use_package_paths(args.package_path)
    if args.replay is not None:
        return _replay(Path(args.replay))
    out = Path(args.out)
    check_writable(out, "--out", folder=True)
    params = params_from(args)
    try:
        robot = Robot.load(model=params.model)
    except DrakeBrakeError as e:
        raise ArgumentError(f"--robot: {e}") from e
    try:  # every extension's state, before any stop is simulated
        tilt = shoulder_tilt(robot)
        for extension in params.extensions:
            extension_configuration(robot, extension, tilt=tilt)
    except DrakeBrakeError as e:
        raise ArgumentError(str(e).replace("report.extensions", "--extensions")) from e

    def progress(row: dict) -> None:
        print(
            f"{row['law']:14s} speed {row['speed']:.0%} payload {row['payload']:.0%} "
            f"extension {row['extension']:.0%} {row['direction']:15s} "
            f"braking {row['braking_time']} s, ratio {row['ratio']}",
            file=sys.stderr,
        )

    command = shlex.join(["drake-brake", "report", *argv])
    with output_lock(out, "--out"):
        rows = report_rows(params, progress=progress)
        # Written into a scratch folder, then moved into place: no half-written report.
        with tempfile.TemporaryDirectory(dir=out, prefix=".report-") as scratch:
            written = write_report(Path(scratch), params, rows, command)
            for path in written.values():
                shutil.move(path, out / path.name)
                print(out / path.name)
    return 0


def _replay(path: Path) -> int:
    found = what_is(path)  # /dev/zero or a FIFO would never finish being read
    if found is not None:
        raise ArgumentError(f"--replay: '{path}' is {found}; give a report's stop.json")
    try:
        log, state = replay(path)
    except DrakeBrakeError as e:
        raise ArgumentError(f"--replay: {e}") from e
    now = replayed(log)
    for key, then in state["expected"].items():
        print(f"{key}: reported {then}, now {now[key]}")
    return 0
