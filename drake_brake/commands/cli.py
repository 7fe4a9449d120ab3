"""`drake-brake COMMAND ...`: the project's command line.

Each command lives in its own module of this package, which provides ``main(argv) -> int``;
errors in the input (DrakeBrakeError) print one line naming the field and exit with code 2.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from drake_brake.commands.common import EXIT_BAD_INPUT, guarded

# name -> (module of this package, one line of help). A command's module (and pydrake with it) is
# imported only when that command runs: `--help` answers at once, and Ctrl-C during the imports
# ends as cleanly as during a run.
COMMANDS = {
    "simulate": ("simulate", "run a scenario: summary, plots, Meshcat recording"),
    "validate": ("validate", "prediction accuracy and compute time campaign"),
    "figures": ("figures", "draw the thesis' braking figures 3.1, 3.6, 3.7, 3.9"),
    "report": ("report", "stopping time/distance report vs the time-optimal stop"),
    "campaign": ("campaign", "random colliding scenarios over a grid, on Dask"),
    "guard": ("guard", "the safety layer between a controller and an iiwa driver (LCM)"),
}
DEFAULT_COMMAND = "simulate"


def _usage() -> str:
    lines = ["usage: drake-brake [COMMAND] [ARGS...]", "", "commands:"]
    lines += [f"  {name:10s} {text}" for name, (_, text) in COMMANDS.items()]
    lines += [
        "",
        f"Without a command, runs '{DEFAULT_COMMAND}' on the default scenario.",
        "drake-brake COMMAND --help shows a command's arguments.",
    ]
    return "\n".join(lines)


def command_main(name: str):
    """The main(argv) of command `name` (its module imported now)."""
    return importlib.import_module(f"drake_brake.commands.{COMMANDS[name][0]}").main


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
    return guarded(lambda args: command_main(command)(args))(argv)


if __name__ == "__main__":
    sys.exit(main())
