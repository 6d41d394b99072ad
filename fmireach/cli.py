"""The ``fmireach`` command: argument parsing and exit codes, nothing else.

Exit codes (docs/reference.md#outcomes-and-exit-codes): 0 holds / success, 1 violated, 2 bad input,
3 unknown, 4 internal error, 130 interrupted (Ctrl-C), 141 the reader of
standard output went away (``fmireach verify ... | head``: the files asked for
are written before anything is printed, the rest of the output is dropped).

Only the module of the command named on the line is imported
(``fmireach.commands``): the others get a sub-parser with their help line, so
``fmireach --help`` still lists them all.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from fmireach.commands import COMMANDS
from fmireach.errors import FmireachError
from fmireach.version import __version__

EXIT_INTERRUPTED = 130
#: 128 + SIGPIPE, as a shell reports a process that a closed pipe stopped.
EXIT_BROKEN_PIPE = 141


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the argument parser: every command listed, ``command``'s (all when None) with its arguments."""
    parser = argparse.ArgumentParser(
        prog="fmireach",
        description="Sound reachability of closed-loop systems: an FMU plant driven by an ONNX controller.",
    )
    parser.add_argument("--version", action="version", version=f"fmireach {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_line) in COMMANDS.items():
        sub = subparsers.add_parser(name, help=help_line, description=help_line)
        if command is None or name == command:
            importlib.import_module(module).add_arguments(sub)
    return parser


def _command(argv: list[str]) -> str | None:
    """Return the command that ``argv`` names (its first word that is no option), "" when it names none."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else ""


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command(argv))
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 2
    try:
        return int(handler(args))
    except FmireachError as exc:
        print(f"fmireach: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:  # a command that saved its partial work says so in the message
        print(f"fmireach: {exc or 'interrupted'}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # nothing more can reach the reader; point stdout at /dev/null so the interpreter's final flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
