"""The documentation's generated parts are up to date (docs/generate.py)."""

import importlib.util
import re
import sys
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
