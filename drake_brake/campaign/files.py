"""The campaign's files besides runs.jsonl: the plot of final distance − ε per combination,
the kept scenarios, a reproducer for every guarded collision and every error, summary.json."""

from __future__ import annotations

import json
import re
from pathlib import Path

from drake_brake.campaign.grid import Combination
from drake_brake.errors import DrakeBrakeError
from drake_brake.scenario import load_scenario, scenario_to_yaml

PLOT_FILE = "final_distance.png"
SUMMARY_FILE = "summary.json"
TABLE_FILE = "table.md"
REPRODUCERS = "reproducers"
SCENARIOS = "scenarios"


def reproducer_id(record: dict) -> str:
    """<index>_<combination>, as a file name."""
    slug = re.sub(r"[^A-Za-z0-9]+", "_", record["combination"]).strip("_")
    return f"{record['index']:04d}_{slug}"


def reproducer_text(record: dict, scenario_text: str, override: str) -> str:
    """A scenario file that `drake-brake simulate FILE` runs as is: the scenario with the
    combination merged in (as scenario_to_yaml writes it), headed by what the campaign saw."""
    what = f"error: {record['error']}" if record.get("error") else "collided"
    header = (
        f"# drake-brake campaign {record.get('campaign')}: scenario {record['index']}, "
        f"{record['combination']}\n# recorded: {what}, min distance {record.get('min_distance_m')}"
        f" m\n# run it: drake-brake simulate {reproducer_id(record)}.yaml\n"
    )
    try:
        return header + scenario_to_yaml(load_scenario(text=scenario_text, override=override))
    except DrakeBrakeError as e:  # the combination itself is refused: both texts, as they were
        return f"{header}# refused when loaded: {e}\n# override: {override!r}\n{scenario_text}"


def write_reproducers(folder: Path, records: list[dict], texts: dict[int, str], combos) -> list:
    """reproducers/<id>.yaml for every guarded run that collided and every run that raised."""
    overrides = {c.label: c.override() for c in combos} | {
        Combination(guarded=False).label: Combination(guarded=False).override()
    }
    written = []
    for r in records:
        if not (r.get("error") or (r.get("guarded") and r.get("collided"))):
            continue
        if r["index"] not in texts or r["combination"] not in overrides:
            continue  # a run of a combination or scenario outside this invocation's campaign
        path = folder / REPRODUCERS / f"{reproducer_id(r)}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(reproducer_text(r, texts[r["index"]], overrides[r["combination"]]))
        written.append(path)
    return written


def write_scenarios(folder: Path, texts: dict[int, str]) -> None:
    """scenarios/<index>.yaml: every kept scenario, as generated (its own motion and scene)."""
    (folder / SCENARIOS).mkdir(parents=True, exist_ok=True)
    for index, text in sorted(texts.items()):
        (folder / SCENARIOS / f"{index:04d}.yaml").write_text(text)


def plot_final_distance(
    folder: Path, records: list[dict], combos: list[Combination], confirmed
) -> Path:
    """final distance − ε (mm) per guarded combination, one dot per run over a box, a line at
    0 (below it: the arm ended inside ε)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    ok = set(confirmed)
    data = [
        [
            1e3 * r["final_minus_epsilon_m"]
            for r in records
            if r["combination"] == c.label
            and r["index"] in ok
            and r.get("final_minus_epsilon_m") is not None
        ]
        for c in combos
    ]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(combos) + 2), 5.0))
    ax.boxplot([d if d else [np.nan] for d in data], showfliers=False)
    rng = np.random.default_rng(0)  # jitter only, for legibility
    for k, d in enumerate(data, 1):
        ax.plot(k + rng.uniform(-0.15, 0.15, len(d)), d, ".", color="tab:blue", alpha=0.6)
    ax.axhline(0.0, color="tab:red", lw=1)
    ax.set_xticks(range(1, len(combos) + 1))
    ax.set_xticklabels([c.label.replace(" × ", "\n") for c in combos], fontsize=7)
    ax.set_ylabel("final distance − ε [mm]")
    ax.set_title("final distance − ε per combination (below 0: inside ε)")
    fig.tight_layout()
    path = folder / PLOT_FILE
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_summary(folder: Path, document: dict) -> Path:
    path = folder / SUMMARY_FILE
    path.write_text(json.dumps(document, indent=2) + "\n")
    return path
