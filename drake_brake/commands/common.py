"""What every command shares: bad input ends in one line and exit code 2; output paths are
checked before a run."""

from __future__ import annotations

import signal
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from drake_brake.errors import DrakeBrakeError

EXIT_BAD_INPUT = 2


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
    SIGTERM or SIGHUP ends it cleanly (its temp folders removed) with 128 + the signal."""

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

    wrapper.__doc__ = main.__doc__
    wrapper.__wrapped__ = main
    return wrapper


def path_arg(text: str | None, flag: str) -> Path | None:
    """A path argument (None if not given), refusing '' (Path('') is the working folder)."""
    if text is None:
        return None
    if not text.strip():
        raise ArgumentError(f"{flag}: must be a path, got '{text}'")
    return Path(text)


def check_writable(path: Path, flag: str, *, folder: bool) -> None:
    """Raises DrakeBrakeError naming `flag` unless `path` (a file, or a folder) could be written:
    checked before a run, so a bad path costs no run and leaves no half-written output."""
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise DrakeBrakeError(f"{flag}: '{path}' exists and is not a folder")
    if not folder and path.is_dir():
        raise DrakeBrakeError(f"{flag}: '{path}' is a folder; give a file path")
    existing = path if folder and path.is_dir() else path.parent
    while not existing.exists():
        existing = existing.parent
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as e:
        raise DrakeBrakeError(f"{flag}: cannot write under '{existing}' ({e.strerror})") from e
