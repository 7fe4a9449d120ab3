"""The documentation's generated parts are up to date (docs/generate.py)."""

import importlib.util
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
