"""The report's files: data (JSON, CSV), curves (PNG), the page (Markdown) and a state file that
reproduces one reported stop (`replay`)."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_brake.braking import BrakingParams  # noqa: E402
from drake_brake.braking_simulator import BrakingLog, BrakingSimulator  # noqa: E402
from drake_brake.errors import DrakeBrakeError  # noqa: E402
from drake_brake.report.grid import ReportParams, payload, payload_hook  # noqa: E402
from drake_brake.report.stops import path_length  # noqa: E402
from drake_brake.robot import load_defaults  # noqa: E402
from drake_brake.scenario import Payload  # noqa: E402

FILES = {"json": "stopping.json", "csv": "stopping.csv", "page": "README.md", "state": "stop.json"}
PAYLOAD_STYLES = ("-", "--", ":")
OPTIMUM_COLOUR = "black"


def write_json(path: Path, params: ReportParams, rows: list[dict]) -> None:
    path.write_text(json.dumps({"params": dataclasses.asdict(params), "rows": rows}, indent=1))


def write_csv(path: Path, rows: list[dict]) -> None:
    """One line per row; a per-joint list becomes one column per joint (name_j1 …)."""
    flat = []
    for row in rows:
        out = {}
        for key, value in row.items():
            if key in ("q0", "v0") or not isinstance(value, list):
                out[key] = json.dumps(value) if isinstance(value, list) else value
            else:
                out.update({f"{key}_j{i + 1}": x for i, x in enumerate(value)})
        flat.append(out)
    fields = list(dict.fromkeys(k for row in flat for k in row))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(flat)


def _select(rows, **match) -> list[dict]:
    return [r for r in rows if all(r[k] == v for k, v in match.items())]


def _value(row: dict, key: str) -> float:
    return np.nan if row[key] is None else row[key]


def _panel(ax, rows, params: ReportParams, extension: float, key: str, optimum_key: str):
    """One extension: a curve per law and payload, and the time-optimal stop's in black."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for p_index, load in enumerate(params.payloads):
        style = PAYLOAD_STYLES[p_index % len(PAYLOAD_STYLES)]
        for l_index, law in enumerate(params.laws):
            sel = _select(rows, law=law, payload=load, extension=extension)
            y = [_value(r, key) for r in sel]
            ax.plot(
                [r["speed"] for r in sel],
                y,
                style,
                marker="o",
                color=colours[l_index],
                label=f"{law}, {load:.0%} payload",
            )
        sel = _select(rows, law=params.laws[0], payload=load, extension=extension)
        ax.plot(
            [r["speed"] for r in sel],
            [optimum_key(r) for r in sel],
            style,
            color=OPTIMUM_COLOUR,
            label=f"time-optimal (TOPP-RA), {load:.0%} payload",
        )
    ax.set_title(f"extension {extension:.0%}")
    ax.set_xlabel("speed (fraction of q̇_max)")
    ax.grid(True, alpha=0.3)


def _optimum_time(row: dict) -> float:
    t = row["optimum_rest_time"]
    return np.nan if t is None else row["reaction_time"] + t


def _optimum_distance(row: dict) -> float:
    d = row["optimum_flange_path"]
    return np.nan if d is None else row["reaction_flange"] + d


def plot(path: Path, rows: list[dict], params: ReportParams, direction: str) -> None:
    """Stopping time and flange stopping distance (reaction + braking) vs speed."""
    rows = _select(rows, direction=direction)
    n = len(params.extensions)
    fig, axes = plt.subplots(2, n, figsize=(5 * n, 8), squeeze=False)
    for j, extension in enumerate(params.extensions):
        _panel(axes[0, j], rows, params, extension, "stopping_time", _optimum_time)
        _panel(axes[1, j], rows, params, extension, "stopping_flange", _optimum_distance)
    axes[0, 0].set_ylabel("stopping time (s)")
    axes[1, 0].set_ylabel("flange stopping distance, path (m)")
    axes[0, -1].legend(fontsize=7)
    fig.suptitle(f"Stopping time and distance, shoulder moving {direction.replace('_', ' ')}")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def state_file(row: dict, params: ReportParams, control_period: float) -> dict:
    """Everything BrakingSimulator needs to brake from the row's state again, and what it gave."""
    load = payload(params, row["payload"])
    return {
        "model": params.model,
        "braking": {
            "controller": row["law"],
            "smoothing": row["smoothing"],
            "limit_scale": params.limit_scale,
        },
        "payload": dataclasses.asdict(load),
        "control_period": control_period,
        "q0": row["q0"],
        "v0": row["v0"],
        "expected": {
            "braking_time": row["braking_time"],
            "braking_flange_path": row["braking_flange_path"],
            "braking_joint": row["braking_joint"],
        },
    }


def replay(path: Path) -> tuple[BrakingLog, dict]:
    """Brakes again from a state file's state: (the log, the file's contents)."""
    try:
        state = json.loads(Path(path).read_text())
        load = Payload(**state["payload"])
        hook = payload_hook(load_defaults(state["model"]).ee_frame, load)
        sim = BrakingSimulator(
            BrakingParams(**state["braking"]),
            model=state["model"],
            control_period=state["control_period"],
            before_finalize=hook,
        )
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise DrakeBrakeError(f"state file '{path}': not a stop file ({e})") from e
    return sim.run(state["q0"], state["v0"]), state


def replayed(log: BrakingLog) -> dict:
    """The replayed stop's measures, named as in the state file's `expected`."""
    k = log.stop_index
    return {
        "braking_time": log.stop_time,
        "braking_flange_path": path_length(log.ee[: k + 1]),
        "braking_joint": np.abs(log.q[k] - log.q[0]).tolist(),
    }


def _fmt(x, scale=1.0, digits=3) -> str:
    return "—" if x is None else f"{scale * x:.{digits}f}"


TABLE_HEAD = (
    "| law | speed | payload | extension | shoulder | stop time (s) | braking time (s) | "
    "TOPP-RA (s) | ratio | flange reaction (mm) | flange braking (mm) | flange total (mm) | "
    "braking q1, q2, q3 (deg) | all joints' braking (deg) |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def table_line(r: dict) -> str:
    joints = r["braking_joint"]
    deg = "—" if joints is None else ", ".join(f"{np.degrees(x):.1f}" for x in joints)
    first3 = "—" if joints is None else ", ".join(f"{np.degrees(x):.1f}" for x in joints[:3])
    law = r["law"] if r["stopped"] else f"{r['law']} (no stop{_why(r)})"
    if r["holds_at_rest"] is False:
        law += " (cannot hold the arm at rest)"
    return (
        f"| {law} | {r['speed']:.0%} | {r['payload']:.0%} ({r['payload_mass']:.2f} kg) | "
        f"{r['extension']:.0%} | {r['direction'].replace('_', ' ')} | "
        f"{_fmt(r['stopping_time'])} | {_fmt(r['braking_time'])} | "
        f"{_fmt(r['optimum_rest_time'])} | {_fmt(r['ratio'], digits=2)} | "
        f"{_fmt(r['reaction_flange'], 1e3, 1)} | {_fmt(r['braking_flange_path'], 1e3, 1)} | "
        f"{_fmt(r['stopping_flange'], 1e3, 1)} | {first3} | {deg} |"
    )


def _why(r: dict) -> str:
    if not r["at_rest"]:
        return ": not at rest within the time cap"
    return ": at rest only past a joint limit" if not r["within_limits"] else ""


def ratio_summary(rows: list[dict], laws: list[str]) -> list[str]:
    lines = ["| law | stops | no stop | ratio median | ratio max |", "|---|---|---|---|---|"]
    for law in laws:
        sel = _select(rows, law=law)
        ratios = [r["ratio"] for r in sel if r["ratio"] is not None]
        med = f"{np.median(ratios):.3f}" if ratios else "—"
        top = f"{np.max(ratios):.3f}" if ratios else "—"
        stops = sum(r["stopped"] for r in sel)
        lines.append(f"| {law} | {stops} | {len(sel) - stops} | {med} | {top} |")
    return lines
