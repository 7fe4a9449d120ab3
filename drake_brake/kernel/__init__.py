"""Compiled (numba) kernels of the safety path's hot loops, equivalent to the Python reference.

The Python implementations (dynamics.py, braking/, prediction/) stay the reference and the
fallback: every kernel here is tested against them, and a model or law a kernel does not cover
runs in Python. numba is imported only when a kernel is used (importing this package).

Compiled code is cached on disk (`cache=True`) under $XDG_CACHE_HOME/drake_brake/numba/<key>,
<key> a hash of every kernel module's source and numba's version: numba's own cache checks only
the file that defines a function, not the kernels it inlines from other files, so an edit to
chain.py would otherwise leave bang_bang.py's cached code stale. The package's other compiled
functions (OTHER_KERNELS, whose modules import this package first) share it: numba's default
writes beside the module, which a read-only install does not allow.
"""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

import numba
from numba.core import caching

_HERE = Path(__file__).resolve().parent
_PACKAGE = _HERE.parent
# The modules outside kernel/ with numba functions (cache=True), relative to the package.
OTHER_KERNELS = (
    "distance/anchors.py",
    "distance/segments.py",
    "distance/travel.py",
    "distance/walk.py",
    "prediction/base.py",
)


def kernel_sources() -> list[Path]:
    """Every module whose compiled functions this cache holds (its key's sources)."""
    return [*sorted(_HERE.glob("*.py")), *(_PACKAGE / name for name in OTHER_KERNELS)]


def cache_dir() -> Path:
    """Where this source's compiled kernels are cached."""
    digest = hashlib.sha256(numba.__version__.encode())
    for path in kernel_sources():
        digest.update(f"{path.parent.name}/{path.name}".encode() + path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "drake_brake" / "numba" / digest.hexdigest()[:16]


class _KernelCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """numba's cache locator for the kernel sources' functions only: cache_dir()."""

    _path = None

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        source = Path(py_file).resolve()
        self._cache_path = str(self._path / source.parent.name / source.stem)

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        source = Path(py_file).resolve()
        if source.parent != _HERE and source not in {_PACKAGE / n for n in OTHER_KERNELS}:
            return None
        if cls._path is None:
            cls._path = cache_dir()
            if not cls._path.exists():  # a first run of this source: say why it waits
                logging.getLogger("drake_brake").warning(
                    "drake_brake: compiling the safety layer's kernels into %s (once per "
                    "version; about a minute)",
                    cls._path,
                )
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None  # not writable: numba's own locators (or no cache)
        return self


if _KernelCacheLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, _KernelCacheLocator)
