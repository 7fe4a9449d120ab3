"""The documentation's generated parts are up to date (docs/generate.py)."""

import importlib.util
import io
import re
import sys
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _generate():
    spec = importlib.util.spec_from_file_location("generate", ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generated_docs_are_up_to_date():
    assert _generate().stale() == [], "run: python docs/generate.py"


def test_the_check_fails_on_a_stale_page(tmp_path, monkeypatch):
    generate = _generate()
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "scenario.md").write_text("stale\n")
    (tmp_path / "README.md").write_text("no generated region\n")
    monkeypatch.setattr(generate, "ROOT", tmp_path)
    assert generate.stale() == ["docs/scenario.md"]


def test_a_scenario_field_and_its_comment_are_in_the_reference():
    text = _generate().scenario_reference()
    assert "| `threshold` | `0.05` | ε, m, ≥ 0: brake when the predicted minimum" in text
    assert "## `!Person`" in text


# --- README and the library say what is, not how it came to be --------------------------------

# The project's before-stop hook uses the same pattern (spelled in pieces here, so that this
# file does not match it itself).
HISTORY = re.compile("sit" + r"ting|issue [0-9]+|(this|last|previous) " + "session", re.I)
README_MAX_LINES = 200


def history_words(paths) -> list[str]:
    """'path:line: text' for every line of `paths` that tells history."""
    found = []
    for path in paths:
        for number, line in enumerate(Path(path).read_text().splitlines(), start=1):
            if HISTORY.search(line):
                found.append(f"{Path(path).relative_to(ROOT)}:{number}: {line.strip()}")
    return found


def test_readme_and_library_carry_no_history():
    paths = [ROOT / "README.md", *sorted((ROOT / "drake_brake").rglob("*.py"))]
    assert history_words(paths) == [], "history goes in CHANGELOG.md"


def test_the_history_check_finds_history(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    page = tmp_path / "page.md"
    told = "As of Issue " + "12, the last " + "session's sit" + "ting"
    page.write_text(f"fine\n{told}\nfine\n")
    assert history_words([page]) == [f"page.md:2: {told}"]


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines"


# --- links ------------------------------------------------------------------------------------

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def broken_links(page: Path) -> list[str]:
    """The relative links of a Markdown page (outside code) that name no file in the repository;
    anchors are not checked."""
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    text = re.sub(r"`[^`\n]*`", "", text)
    broken = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL (https:, mailto:) or an anchor on the same page
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists() or ROOT not in (path, *path.parents):
            broken.append(f"{page.relative_to(ROOT)}: {target}")
    return broken


def test_links_in_readme_and_docs_resolve():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    assert [b for page in pages for b in broken_links(page)] == []


def test_the_link_check_finds_a_broken_link(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "there.md").write_text("x\n")
    page = tmp_path / "page.md"
    page.write_text(
        "[ok](there.md#a) [web](https://drake.mit.edu) [gone](missing.md)\n"
        "`[code](nowhere.md)`\n```\n[block](nowhere.md)\n```\n[out](../../etc/passwd)\n"
    )
    assert broken_links(page) == ["page.md: missing.md", "page.md: ../../etc/passwd"]


# --- the library's comments give reasons, not one run's figures --------------------------------

# A run's figure in a comment or docstring of drake_brake/ (tokenize: blocks of # comments and
# triple-quoted strings; code and one-line messages are not read). Each pattern is one kind:
# - "measured", "took", "benchmarked" followed in its sentence (within 160 characters, across
#   lines) by a number with a unit of length, time, a percentage or a ratio ("measured over 50
#   states: 0.9 mm"); not "the (a) measured" (an adjective: "the measured state every 1 ms");
# - an approximate duration, "~3 µs", "~0.2 ms" (a timing is always one machine's);
# - a number times faster, slower, cheaper, tighter, less or more ("5× faster");
# - a run named by its scenario and a colon ("sphere_real: 1.05 ms") or by its seed ("seed 3";
#   "--seed 1" in a usage line is a flag, not a run).
# Physical data (a model's 1.16 kg·m², the LWR's 1 ms bus), limits and design figures
# ("60 % of its half-width") match none. Where a constant rests on a measurement, its comment
# cites the benchmark that reproduces it (benchmarks/*.py); the figures go in docs/ or
# CHANGELOG.md.
UNIT = r"\d(?:[.,]\d+)?\s?(?:mm|cm|ms|µs|us|ns|%|×)(?![A-Za-z])"
SENTENCE = r"(?:[^.;]|\.(?=\d)){0,160}?"  # to the figure, within the sentence
RUN_FIGURES = [
    re.compile(r"(?<!\bthe )(?<!\ba )\b(?:measured|took|benchmarked)\b" + SENTENCE + UNIT, re.I),
    re.compile(r"~\s?\d+(?:\.\d+)?\s?(?:s|ms|µs|us|ns)(?![A-Za-z])"),
    re.compile(r"\d(?:\.\d+)?\s?× (?:faster|slower|cheaper|tighter|less|more)\b"),
    re.compile(r"\bsphere\w*:|(?<![-\w])seed [0-9]+"),
]


def comment_blocks(path: Path):
    """(first line, text) of each block of consecutive # comments (the marks removed) and each
    triple-quoted string of `path`."""
    block, first, last = [], 0, -1
    for token in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
        if token.type == tokenize.COMMENT:
            line = token.start[0]
            if block and line != last + 1:
                yield first, "\n".join(block)
                block = []
            if not block:
                first = line
            block.append(token.string.lstrip("#").strip())
            last = line
        elif token.type == tokenize.STRING and token.string.lstrip("rbuRBU")[:3] in ('"""', "'''"):
            yield token.start[0], token.string
    if block:
        yield first, "\n".join(block)


def run_figures(paths) -> list[str]:
    """'path:line: text' for every comment or docstring line of `paths` where a run's figure
    starts (the line of "measured" for the first pattern)."""
    found = set()
    for path in map(Path, paths):
        for first, text in comment_blocks(path):
            lines = text.splitlines()
            for pattern in RUN_FIGURES:
                for match in pattern.finditer(text):
                    k = text.count("\n", 0, match.start())
                    found.add((str(path.relative_to(ROOT)), first + k, lines[k].strip()))
    return [f"{name}:{line}: {text}" for name, line, text in sorted(found)]


def test_library_comments_carry_no_run_figures():
    paths = sorted((ROOT / "drake_brake").rglob("*.py"))
    assert run_figures(paths) == [], "cite the benchmark; the figures go in docs/ or CHANGELOG.md"


def test_the_run_figure_check_finds_run_figures(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    module = tmp_path / "module.py"
    bad = [
        "# measured over the 50-state campaign: 0.9 mm against 4.0 mm",
        "# a pass took 1.05 ms in a tick",
        "# Measured 7–12 % of a run",
        "# one forward kinematics a row (~3 µs)",
        "# Scalar Python: for n = 7 it is 5× faster",
        "# sphere_real: 1.2 ms",
        "# the worst state (seed 3)",
    ]
    fine = [
        "# kg·m², M_ii ≥ 1.16: the rotors' reflected inertia",
        "# s, sensing + actuation (the LWR's bus: 1 + 1 ms)",
        "# empty: the middle of the joint range and 60 % of its half-width.",
        "# σ_q, rad, of the measured q; the measured state every 1 ms tick",
        "# drake-brake campaign [--n 200] [--seed 1]",
        "# what is measured. A later sentence: 3 mm",
    ]
    docstring = '"""A docstring.\n\nMeasured over 20 states,\nboth ends: 0.51 mm.\n"""'
    code = 'x = "measured 3 mm"  # a message, not a comment'
    text = "\n".join([*bad, "", *fine, "", docstring, code])
    module.write_text(text + "\n")
    assert run_figures([module]) == [
        *(f"module.py:{k}: {line[2:]}" for k, line in enumerate(bad, start=1)),
        f"module.py:{len(bad) + len(fine) + 5}: Measured over 20 states,",
    ]
