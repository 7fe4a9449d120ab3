"""The package's own data folders, and what a path turns out to be (drake_brake/paths.py)."""

import os
from importlib import resources
from pathlib import Path

import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import read_limited, shipped, what_is

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("folder", ["models", "diagrams"])
def test_the_shipped_folders_are_the_repositorys_through_the_package(folder):
    """The package reaches models/ and diagrams/ under itself (as a wheel holds them), and in a
    checkout that is the top-level folder: a file added there needs no other change."""
    dut = shipped(folder)
    assert dut == Path(str(resources.files("drake_brake"))) / folder
    assert dut.is_dir() and dut.resolve() == (ROOT / folder).resolve()
    files = {p.relative_to(ROOT / folder) for p in (ROOT / folder).rglob("*") if p.is_file()}
    assert files and files == {p.relative_to(dut) for p in dut.rglob("*") if p.is_file()}


def test_the_shipped_files_are_where_the_loaders_look():
    from drake_brake.robot import DEFAULT_MODEL, MODELS_DIR, resolve_model_path
    from drake_brake.scenario import DIAGRAMS_DIR, resolve_scenario_path

    assert resolve_model_path(DEFAULT_MODEL) == MODELS_DIR / "lwr4plus.urdf"
    assert resolve_scenario_path("plane") == DIAGRAMS_DIR / "plane.yaml"
    assert resolve_scenario_path(None) == DIAGRAMS_DIR / "sphere.yaml"


def test_what_is_says_what_a_path_is(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "folder").mkdir()
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "loop").symlink_to("loop")
    (tmp_path / "dangling").symlink_to("nowhere")
    (tmp_path / "link").symlink_to("file")
    assert what_is(tmp_path / "file") is None
    assert what_is(tmp_path / "link") is None  # a link to a file is that file
    assert what_is(tmp_path / "folder") == "a folder"
    assert what_is(tmp_path / "fifo") == "a named pipe (FIFO)"
    assert what_is(Path("/dev/zero")) == "a character device"
    assert what_is(tmp_path / "loop") == "a symlink loop"
    assert what_is(tmp_path / "dangling") == "a broken link (to 'nowhere')"
    assert what_is(tmp_path / "missing") == "missing"
    assert what_is(tmp_path / "file" / "below") == "missing"
    assert what_is(tmp_path / ("x" * 300)) == (
        "a name too long for the file system (its longest name has 300 bytes; at most 255 per name)"
    )


def test_read_limited_refuses_a_large_file_without_reading_it(tmp_path):
    file = tmp_path / "big.yaml"
    file.write_bytes(b"#" * 101)
    with pytest.raises(
        DrakeBrakeError, match=r"^f: '.*big\.yaml' has 101 bytes; at most 100 allowed \(give w\)$"
    ):
        read_limited(file, limit=100, field="f", what="w")
    file.write_bytes(b"#" * 100)
    assert read_limited(file, limit=100, field="f", what="w") == b"#" * 100


def test_read_limited_refuses_what_is_not_a_file_and_does_not_block_on_a_fifo(tmp_path):
    os.mkfifo(tmp_path / "fifo")  # opening it to read would wait for a writer for ever
    with pytest.raises(DrakeBrakeError, match=r"f: '.*fifo' is a named pipe \(FIFO\); give w$"):
        read_limited(tmp_path / "fifo", limit=100, field="f", what="w")
    with pytest.raises(DrakeBrakeError, match=r"f: '/dev/zero' is a character device; give w$"):
        read_limited(Path("/dev/zero"), limit=100, field="f", what="w")
