"""`drake-brake COMMAND ...`: the project's command line.

Each command lives in its own module, which provides ``main(argv) -> int``; errors in the input
(DrakeBrakeError) print one line naming the field and exit with code 2.
"""

from __future__ import annotations

import importlib
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from drake_brake.errors import DrakeBrakeError

COMMANDS = {
    "simulate": ("drake_brake.simulate", "run a scenario: summary, plots, Meshcat recording"),
    "validate": ("drake_brake.validation", "prediction accuracy and compute time campaign"),
    "figures": ("drake_brake.figures", "draw the thesis' braking figures 3.1, 3.6, 3.7, 3.9"),
}
DEFAULT_COMMAND = "simulate"
EXIT_BAD_INPUT = 2


def guarded(main: Callable[[Sequence[str] | None], int]) -> Callable[[Sequence[str] | None], int]:
    """Wraps a command's main so that bad input ends in one clear line and exit code 2."""

    def wrapper(argv: Sequence[str] | None = None) -> int:
        try:
            return main(argv)
        except DrakeBrakeError as e:
            print(f"error: {e}", file=sys.stderr)
            return EXIT_BAD_INPUT

    wrapper.__doc__ = main.__doc__
    wrapper.__wrapped__ = main
    return wrapper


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


def _usage() -> str:
    lines = ["usage: drake-brake [COMMAND] [ARGS...]", "", "commands:"]
    lines += [f"  {name:10s} {text}" for name, (_, text) in COMMANDS.items()]
    lines += [
        "",
        f"Without a command, runs '{DEFAULT_COMMAND}' on the default scenario.",
        "drake-brake COMMAND --help shows a command's arguments.",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if argv and argv[0] in COMMANDS:
        command, argv = argv[0], argv[1:]
    elif argv and not argv[0].startswith("-") and not argv[0].endswith((".yaml", ".yml")):
        print(f"error: unknown command '{argv[0]}'\n\n{_usage()}", file=sys.stderr)
        return EXIT_BAD_INPUT
    else:
        command = DEFAULT_COMMAND
    module = importlib.import_module(COMMANDS[command][0])
    return guarded(module.main)(argv)


if __name__ == "__main__":
    sys.exit(main())
