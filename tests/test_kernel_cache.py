"""The keyed numba cache (drake_brake/kernel/__init__.py) holds every compiled function of the
package, those outside kernel/ too: none is cached beside its module (a read-only install)."""

import re
from pathlib import Path

import pytest

import drake_brake.kernel as kernel
from drake_brake.distance import anchors, segments, travel, walk
from drake_brake.kernel import cache_dir
from drake_brake.prediction import base

PACKAGE = Path(kernel.__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "dut",
    [
        anchors.bounds,
        segments.pair_lower_bounds,
        travel.path_travel,
        travel.motion_travel,
        walk.sparse_scan,
        walk.backward_bounds,
        base._valid,
        base._sums,
    ],
    ids=lambda f: f.py_func.__name__,
)
def test_kernels_outside_kernel_are_cached_in_the_keyed_folder(dut):
    path = Path(dut._cache._cache_path)
    module = Path(dut.py_func.__code__.co_filename)
    assert path == cache_dir() / module.parent.name / module.stem
    assert PACKAGE not in path.parents


def test_every_cached_numba_function_of_the_package_is_a_kernel_source():
    """A new module with njit(cache=True) outside kernel/ must join OTHER_KERNELS (or
    numba would write its cache beside it)."""
    cached = {
        path.resolve()
        for path in PACKAGE.rglob("*.py")
        if re.search(r"njit\([^)]*cache=True", path.read_text())
    }
    assert cached, "the search found no compiled function"
    assert cached <= set(kernel.kernel_sources())


def test_cache_dir_follows_the_kernels_outside_kernel(tmp_path, monkeypatch):
    """An edit to a distance kernel changes the key, as one to a kernel/ module does."""
    for name in kernel.OTHER_KERNELS:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_bytes((kernel._PACKAGE / name).read_bytes())
    monkeypatch.setattr(kernel, "_PACKAGE", tmp_path)
    before = cache_dir()
    walk_py = tmp_path / "distance" / "walk.py"
    walk_py.write_text(walk_py.read_text() + "\n# edited\n")
    assert cache_dir() != before
