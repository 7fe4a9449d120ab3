"""The campaign's summary table: one row per combination, over the confirmed scenarios."""

from __future__ import annotations

import math
import statistics
from collections import Counter

from drake_brake.campaign.grid import UNGUARDED, Combination

# m: coal reports some deep penetrations (a link far into a box) as −DBL_MAX; below this the
# table says "< −1000" rather than a number no one measured.
DEEP = -1.0


def _mm(x) -> str:
    if x is None or math.isnan(x):
        return "—"
    return "< −1000" if x < DEEP else f"{1e3 * x:+.1f}"


def _s(x) -> str:
    return "—" if x is None else f"{x:.3f}"


def combination_rows(
    records: list[dict], combinations: list[Combination], confirmed: list[int]
) -> list[dict]:
    """Per combination (the unguarded confirmation first, over every kept scenario; then the
    grid, over the confirmed ones): runs, collisions, errors, braked, the worst (smallest) and
    median final distance − ε, the worst min distance − ε (m), the median braking time (s), the
    worst guarantee margin (m, drake_brake.guarantee: < 0, further inside ε than one tick's
    approach) and the runs that kept it, and how many runs carried each warning code (the
    rows' `warnings`)."""
    ok = set(confirmed)
    rows = []
    for label in [UNGUARDED, *(c.label for c in combinations)]:
        mine = [
            r
            for r in records
            if r["combination"] == label and (label == UNGUARDED or r["index"] in ok)
        ]
        finals = [
            r["final_minus_epsilon_m"] for r in mine if r.get("final_minus_epsilon_m") is not None
        ]
        mins = [r["min_minus_epsilon_m"] for r in mine if r.get("min_minus_epsilon_m") is not None]
        stops = [r["braking_duration_s"] for r in mine if r.get("braking_duration_s") is not None]
        margins = [r["guarantee_margin_m"] for r in mine if r.get("guarantee_margin_m") is not None]
        rows.append(
            {
                "combination": label,
                "runs": len(mine),
                "collisions": sum(bool(r.get("collided")) for r in mine),
                "errors": sum(bool(r.get("error")) for r in mine),
                "braked": sum(bool(r.get("braked")) for r in mine),
                "worst_final_minus_epsilon_m": min(finals) if finals else None,
                "median_final_minus_epsilon_m": statistics.median(finals) if finals else None,
                "worst_min_minus_epsilon_m": min(mins) if mins else None,
                "median_braking_time_s": statistics.median(stops) if stops else None,
                "worst_guarantee_margin_m": min(margins) if margins else None,
                "guarantee_kept": sum(m >= 0.0 for m in margins),
                "warnings": _warning_counts(mine),
            }
        )
    return rows


def _warning_counts(records: list[dict]) -> dict[str, int]:
    """{code: runs with that warning}, codes in alphabetical order."""
    counts = Counter()
    for r in records:
        counts.update({w["code"] for w in r.get("warnings") or []})
    return dict(sorted(counts.items()))


def _codes(counts: dict[str, int]) -> str:
    return ", ".join(f"{code} ({n})" for code, n in counts.items()) or "—"


def format_table(rows: list[dict]) -> str:
    """The rows as a Markdown table (distances in mm, negative: inside ε)."""
    lines = [
        "| combination | runs | collisions | errors | braked | worst final − ε [mm] | "
        "median final − ε [mm] | worst min − ε [mm] | median braking time [s] | "
        "worst guarantee margin [mm] | kept | warnings (runs) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['combination']} | {r['runs']} | {r['collisions']} | {r['errors']} | "
            f"{r['braked']} | {_mm(r['worst_final_minus_epsilon_m'])} | "
            f"{_mm(r['median_final_minus_epsilon_m'])} | {_mm(r['worst_min_minus_epsilon_m'])} | "
            f"{_s(r['median_braking_time_s'])} | {_mm(r['worst_guarantee_margin_m'])} | "
            f"{r['guarantee_kept']} | {_codes(r.get('warnings') or {})} |"
        )
    return "\n".join(lines)


def format_generation(n: int, drawn: int, dropped: dict, kept: int, confirmed: int) -> str:
    """What was generated: candidates drawn, dropped by reason, scenarios kept and confirmed."""
    lines = [
        f"scenarios: {n} asked, {kept} kept from {drawn} candidates drawn, "
        f"{confirmed} confirmed colliding unguarded"
    ]
    lines += [f"  dropped {count}: {reason}" for reason, count in sorted(dropped.items())]
    return "\n".join(lines)
