"""The renderers of docs/generate.py's tables: one function per benchmark result file
(benchmarks/results/NAME.json), registered under NAME, returning Markdown."""

from __future__ import annotations

from collections.abc import Callable

TABLES: dict[str, Callable[[dict], str]] = {}


def table(name: str):
    """Registers the renderer of benchmarks/results/NAME.json."""

    def register(render):
        TABLES[name] = render
        return render

    return register


def stamp_line(doc: dict) -> str:
    """What measured a result, where and when (benchmarks/stamp.py)."""
    s = doc.get("stamp") or {}
    machine = s.get("machine", {})
    commit = s.get("commit", "?")[:10] + (" with uncommitted changes" if s.get("dirty") else "")
    return (
        f"*Measured by `{s.get('command', '?')}` at commit {commit}, {s.get('date', '?')}, on "
        f"{machine.get('cpu', '?')} ({machine.get('cores', '?')} cores, load "
        f"{machine.get('load_average', '?')}).*"
    )


def markdown(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _mm(x) -> str:
    return "—" if x is None else f"{1e3 * x:+.2f}"


@table("guarantee_campaign")
def guarantee_campaign(doc: dict) -> str:
    """benchmarks/guarantee_campaign.py: per pairing, whether it carries the ε guarantee, and
    what the campaign measured of it."""
    rows = []
    for r in doc["rows"]:
        p = r.get("pairing")
        carried = "—" if p is None else ("**carried**" if p["carried"] else "baseline")
        warned = (r.get("warnings") or {}).get("baseline_pairing", 0)
        rows.append(
            [
                r["combination"],
                carried,
                r["runs"],
                r["collisions"],
                r["braked"],
                _mm(r["worst_final_minus_epsilon_m"]),
                _mm(r["worst_min_minus_epsilon_m"]),
                _mm(r["worst_guarantee_margin_m"]),
                r["guarantee_kept"],
                warned,
            ]
        )
    header = [
        "combination",
        "pairing",
        "runs",
        "collisions",
        "braked",
        "worst final − ε [mm]",
        "worst min − ε [mm]",
        "worst guarantee margin [mm]",
        "kept",
        "warned baseline",
    ]
    intro = (
        f"{doc['n']} scenarios asked (campaign {doc['campaign']}), {doc['confirmed']} confirmed "
        "colliding unguarded; the guarded rows are over the confirmed ones."
    )
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"
