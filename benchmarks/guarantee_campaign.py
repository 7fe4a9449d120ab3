"""Does every pairing the project does not flag as a baseline keep the ε guarantee?

    python benchmarks/guarantee_campaign.py [--n 200] [--seed 23] [--workers 2]
        [--controllers simultaneous,hypercube,joint_damping,joint_damping/none]
        [--predictors constant_inertia,varying_inertia] [--json PATH]

Runs `drake-brake campaign` (the default template: the drive-train arm, perfect world) into a
temporary folder and keeps its per-combination rows (drake_brake/campaign/table.py), each with
the pairing's entry in drake_brake.guarantee's table: whether it carries the guarantee, and
the runs that warned `baseline_pairing`. The JSON (default
benchmarks/results/guarantee_campaign.json) is what docs/guarantee.md's table is generated from.
The seed must not be one the pairing table's entries were decided on.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from stamp import write

from drake_brake.commands.cli import main as cli
from drake_brake.guarantee import pairing

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "guarantee_campaign.json"
CONTROLLERS = "simultaneous,hypercube,joint_damping,joint_damping/none"
PREDICTORS = "constant_inertia,varying_inertia"


def _pairing(label: str) -> dict | None:
    """The table's entry for a combination label 'law/smoothing × predictor × world'."""
    try:
        law_part, predictor, _ = (x.strip() for x in label.split("×"))
        law, smoothing = law_part.split("/")
    except ValueError:
        return None  # the unguarded row
    return {
        "law": law,
        "smoothing": smoothing,
        "predictor": predictor,
        **pairing(law, predictor, smoothing).as_dict(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", default="200")
    parser.add_argument("--seed", default="23")
    parser.add_argument("--workers", default="2")
    parser.add_argument("--controllers", default=CONTROLLERS)
    parser.add_argument("--predictors", default=PREDICTORS)
    parser.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "campaign"
        flags = [
            "--n",
            args.n,
            "--seed",
            args.seed,
            "--controllers",
            args.controllers,
            "--predictors",
            args.predictors,
            "--workers",
            args.workers,
            "--out",
            str(out),
        ]
        code = cli(["campaign", *flags])
        if code != 0:
            return code
        summary = json.loads((out / "summary.json").read_text())
    rows = [{**row, "pairing": _pairing(row["combination"])} for row in summary["rows"]]
    write(
        args.json,
        {
            "campaign": summary["campaign"],
            "n": summary["n"],
            "confirmed": len(summary["confirmed"]),
            "generator": summary["generator"],
            "rows": rows,
        },
    )
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
