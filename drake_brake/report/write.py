"""Writes the whole report into a folder."""

from __future__ import annotations

import json
from pathlib import Path

from drake_brake.report.grid import ReportParams
from drake_brake.report.output import FILES, plot, state_file, write_csv, write_json
from drake_brake.report.page import page


def pick_state_row(rows: list[dict]) -> dict | None:
    """The stop the state file reproduces: the fastest, heaviest, most extended stopped one of
    simultaneous braking (else of any law)."""
    stopped = [r for r in rows if r["stopped"]]
    if not stopped:
        return None
    preferred = [r for r in stopped if r["law"] == "simultaneous"] or stopped
    return max(preferred, key=lambda r: (r["speed"], r["payload"], r["extension"]))


def write_report(out: Path, params: ReportParams, rows: list[dict], command: str) -> dict:
    """Every file of the report under `out`; returns {kind: path}."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    pngs = {}
    for direction in params.directions:
        name = f"stopping_{direction}.png"
        plot(out / name, rows, params, direction)
        pngs[direction] = name
        written[name] = out / name
    write_json(out / FILES["json"], params, rows)
    write_csv(out / FILES["csv"], rows)
    row = pick_state_row(rows)
    if row is not None:
        state = state_file(row, params, params.control_period)
        (out / FILES["state"]).write_text(json.dumps(state, indent=1))
        written["state"] = out / FILES["state"]
    (out / FILES["page"]).write_text(page(rows, params, pngs, command))
    written |= {k: out / FILES[k] for k in ("json", "csv", "page")}
    return written
