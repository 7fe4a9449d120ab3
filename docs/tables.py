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
