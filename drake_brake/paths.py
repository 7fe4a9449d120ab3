"""The files drake_brake ships, and what a path the user gives turns out to be.

The robot and scene models (models/) and the scenarios (diagrams/) are package data: the
repository keeps them at its top level, and drake_brake/models and drake_brake/diagrams are
links to them, so that a checkout, an editable install and a wheel (which holds copies) all
find them with importlib.resources under the package. A file added to either folder needs no
other change (pyproject.toml's package-data takes every file).
"""

from __future__ import annotations

import errno
import os
import stat
from importlib import resources
from pathlib import Path

from drake_brake.errors import DrakeBrakeError

NAME_MAX = 255  # bytes in one path component on Linux's file systems (and macOS's)


def shipped(folder: str) -> Path:
    """The package's own data folder `folder` ('models' or 'diagrams'), as a file-system path
    (Drake's parser needs one; pip installs packages unzipped)."""
    return Path(str(resources.files("drake_brake") / folder))


def what_is(path: Path) -> str | None:
    """None if `path` is a regular file (or a link to one); else what it is, for a message:
    'missing', 'a folder', 'a character device', 'a named pipe (FIFO)', 'a symlink loop'..."""
    try:
        mode = os.stat(path).st_mode
    except OSError as e:
        if e.errno == errno.ELOOP:
            return "a symlink loop"
        if e.errno == errno.ENAMETOOLONG:
            return f"a name too long for the file system ({_name_limit(path)})"
        if e.errno in (errno.ENOENT, errno.ENOTDIR):
            return f"a broken link (to '{os.readlink(path)}')" if path.is_symlink() else "missing"
        return f"unreadable ({e.strerror})"
    kinds = (
        (stat.S_ISREG, None),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a named pipe (FIFO)"),
        (stat.S_ISSOCK, "a socket"),
    )
    return next((kind for test, kind in kinds if test(mode)), "not a regular file")


def _name_limit(path: Path) -> str:
    longest = max((len(os.fsencode(p)) for p in Path(path).parts), default=0)
    return f"its longest name has {longest} bytes; at most {NAME_MAX} per name"


def read_limited(file: Path, *, limit: int, field: str, what: str) -> bytes:
    """The bytes of a regular file of at most `limit` bytes; refuses, naming `field`, a larger
    file (without reading it) and anything that is not a regular file (a FIFO would block)."""
    kind = what_is(file)
    if kind is not None:
        raise DrakeBrakeError(f"{field}: '{file}' is {kind}; give {what}")
    size = file.stat().st_size
    if size > limit:
        raise DrakeBrakeError(
            f"{field}: '{file}' has {size:,} bytes; at most {limit:,} allowed (give {what})"
        )
    try:
        with open(file, "rb") as f:
            data = f.read(limit + 1)  # a file that grew since its stat is still refused
    except OSError as e:
        raise DrakeBrakeError(f"{field}: cannot read '{file}': {e.strerror}") from e
    if len(data) > limit:
        raise DrakeBrakeError(f"{field}: '{file}' has more than {limit:,} bytes (the most allowed)")
    return data
