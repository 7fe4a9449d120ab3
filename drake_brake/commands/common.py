"""What every command shares: bad input ends in one line and exit code 2; a signal ends a run in
one line; output paths are checked before a run and locked while it writes."""

from __future__ import annotations

import argparse
import contextlib
import errno
import fcntl
import os
import re
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from drake_brake.errors import DrakeBrakeError
from drake_brake.paths import NAME_MAX, what_is

EXIT_BAD_INPUT = 2
PATH_MAX = 4096  # bytes of a whole path on Linux


class ArgumentError(DrakeBrakeError):
    """A bad command-line argument (the message names the flag)."""


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: unwinds the command like Ctrl-C, so that its `finally`
    clauses remove its temp folders. Not an Exception (nor SystemExit): no fail-safe of the
    safety path swallows it as a failed prediction."""


def _terminate(signum, frame) -> None:
    raise Terminated(signal.Signals(signum).name)


def _on_termination() -> None:
    """SIGTERM and SIGHUP raise Terminated (only in the main thread, where Python runs them)."""
    for signum in (signal.SIGTERM, signal.SIGHUP):
        try:
            signal.signal(signum, _terminate)
        except ValueError:  # not the main thread (an embedding program's worker)
            return


def guarded(main: Callable[[Sequence[str] | None], int]) -> Callable[[Sequence[str] | None], int]:
    """Wraps a command's main so that bad input ends in one clear line and exit code 2, and a
    SIGTERM, SIGHUP or SIGINT (Ctrl-C) ends it cleanly (its temp folders removed) in one line
    with 128 + the signal."""

    def wrapper(argv: Sequence[str] | None = None) -> int:
        _on_termination()
        try:
            return main(argv)
        except DrakeBrakeError as e:
            print(f"error: {e}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except Terminated as e:
            print(f"terminated ({e}): nothing written", file=sys.stderr)
            return 128 + signal.Signals[str(e)].value
        except KeyboardInterrupt:
            # After the terminal's "^C", on a line of its own.
            start = "\n" if sys.stderr.isatty() else ""
            print(f"{start}interrupted (SIGINT): nothing written", file=sys.stderr)
            return 128 + signal.SIGINT

    wrapper.__doc__ = main.__doc__
    wrapper.__wrapped__ = main
    return wrapper


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are ArgumentError (one line, exit 2, via `guarded`)
    instead of argparse's usage text. A value that starts with '-' (a negative number list,
    `--sweep-threshold -0.1,0.05`) reads as a flag to argparse: the message says how to pass
    it (`--flag=VALUE`)."""

    def parse_args(self, args=None, namespace=None):
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_args(self._argv, namespace)

    def error(self, message):
        expected = re.match(r"argument (--[\w-]+)(?:/-\w)?: expected one argument", message)
        if expected:
            flag = expected.group(1)
            argv = getattr(self, "_argv", [])
            after = argv[argv.index(flag) + 1] if flag in argv[:-1] else None
            if after is not None and after.startswith("-"):
                raise ArgumentError(
                    f"{flag}: needs a value; '{after}' reads as an option (write "
                    f"{flag}={after} for a value that starts with '-')"
                )
            raise ArgumentError(f"{flag}: needs a value ({self._help_of(flag)})")
        raise ArgumentError(f"{self.prog}: {message} (see {self.prog} --help)")

    def _help_of(self, flag: str) -> str:
        for action in self._actions:
            if flag in action.option_strings and action.help:
                return action.help.replace("%%", "%")
        return "see --help"


def add_package_path_flag(parser: argparse.ArgumentParser) -> None:
    """--package-path DIR or NAME=DIR, repeatable: where package://NAME/... in a model points."""
    parser.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="DIR|NAME=DIR",
        help="where package://NAME/... in the robot model points (repeatable): a package's "
        "folder (named by its package.xml and its own name), or NAME=DIR; package.xml files "
        "beside the model and above it are found without it",
    )


def use_package_paths(specs: Sequence[str]) -> list[str]:
    """Makes this process's parsers know --package-path's packages (and only those: a command
    run twice in one process starts afresh); returns them absolute (for a scenario handed to
    other processes)."""
    from drake_brake.packages import absolute_spec, add_package_paths, clear_package_paths

    clear_package_paths()
    add_package_paths(specs, field="--package-path")
    return [absolute_spec(s) for s in specs]


def path_arg(text: str | None, flag: str) -> Path | None:
    """A path argument (None if not given), refusing '' (Path('') is the working folder)."""
    if text is None:
        return None
    if not text.strip():
        raise ArgumentError(f"{flag}: must be a path, got '{text}'")
    return Path(text)


def shown(path: Path | str) -> str:
    """A path for a message, each very long name in it shortened (with its length)."""
    names = str(path).split("/")
    return "/".join(n if len(n) <= 40 else f"{n[:20]}…({len(n)} characters)" for n in names)


def check_writable(path: Path, flag: str, *, folder: bool) -> None:
    """Raises DrakeBrakeError naming `flag` unless `path` (a file, or a folder) could be written:
    checked before a run, so a bad path costs no run and leaves no half-written output. A path
    that does not exist yet is made for real in a scratch folder beside it, and removed: the
    file system itself says whether its names are too long or its folder is read-only."""
    path = Path(path)
    found = what_is(path)
    want = "a folder path" if folder else "a file path"
    if found == "a folder":
        if not folder:
            raise ArgumentError(f"{flag}: '{shown(path)}' is a folder; give a file path")
        _try_writing(path, (), flag, folder=False)
        return
    if found is None or (not folder and found in ("a character device", "a named pipe (FIFO)")):
        if folder:
            raise ArgumentError(f"{flag}: '{shown(path)}' exists and is not a folder")
        if not os.access(path, os.W_OK):
            raise ArgumentError(f"{flag}: '{shown(path)}' exists and is read-only")
        return
    if found != "missing":
        raise ArgumentError(f"{flag}: '{shown(path)}' is {found}; give {want}")
    if len(os.fsencode(path.absolute())) > PATH_MAX:
        raise ArgumentError(f"{flag}: '{shown(path)}' is longer than {PATH_MAX} bytes")
    existing, rest = path.parent, [path.name]
    while what_is(existing) == "missing" and existing.parent != existing:
        existing, rest = existing.parent, [existing.name, *rest]
    kind = what_is(existing)
    if kind != "a folder":
        raise ArgumentError(
            f"{flag}: cannot make '{shown(path)}': '{shown(existing)}' is {kind or 'a file'}, "
            "not a folder"
        )
    _try_writing(existing, rest, flag, folder=folder)


def _try_writing(existing: Path, rest, flag: str, *, folder: bool) -> None:
    """Makes `rest` (names below the existing folder `existing`; the last one a folder, or a
    file) inside a scratch folder there, then removes the scratch folder."""
    rest = [name for name in rest if name not in ("", ".", "..")]
    try:
        scratch = Path(tempfile.mkdtemp(dir=existing, prefix=".drake_brake-check-"))
    except OSError as e:
        raise ArgumentError(f"{flag}: cannot write under '{shown(existing)}' ({e.strerror})") from e
    try:
        if rest:
            target = scratch.joinpath(*rest)
            target.parent.mkdir(parents=True, exist_ok=True)
            if folder:
                target.mkdir()
            else:
                target.touch()
    except OSError as e:
        if e.errno == errno.ENAMETOOLONG:
            longest = max(rest, key=lambda name: len(os.fsencode(name)))
            raise ArgumentError(
                f"{flag}: the name '{shown(longest)}' is too long for the file system (at most "
                f"{NAME_MAX} bytes per name)"
            ) from None
        raise ArgumentError(
            f"{flag}: cannot make '{shown(existing.joinpath(*rest))}' ({e.strerror})"
        ) from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


@contextlib.contextmanager
def output_lock(out: Path, flag: str) -> Iterator[None]:
    """Holds --out for one run: another run that asks for the same folder meanwhile is refused
    (its outputs would replace this one's without a word). The folder is made here if needed,
    and removed again at the end if it is still empty (a run that wrote nothing)."""
    out = Path(out)
    made = [p for p in (out, *out.parents) if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as e:
        raise ArgumentError(f"{flag}: cannot make '{shown(out)}' ({e.strerror})") from e
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ArgumentError(
                f"{flag}: another run is writing into '{shown(out)}'; wait for it to end or "
                f"give another {flag}"
            ) from None
        except OSError:  # a file system without locks (some network ones): run unlocked
            pass
        try:
            yield
        finally:
            for folder in made:  # deepest first
                with contextlib.suppress(OSError):
                    folder.rmdir()  # only if empty
    finally:
        os.close(fd)
