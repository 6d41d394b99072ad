"""The ``fmireach`` command: argument parsing and exit codes, nothing else.

Exit codes (docs/reference.md#outcomes-and-exit-codes): 0 holds / success, 1 violated, 2 bad input,
3 unknown, 4 internal error, 130 interrupted (Ctrl-C), 141 the reader of
standard output went away (``fmireach verify ... | head``: the files asked for
are written before anything is printed, the rest of the output is dropped).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

import fmireach
from fmireach.errors import FmireachError

EXIT_INTERRUPTED = 130
#: 128 + SIGPIPE, as a shell reports a process that a closed pipe stopped.
EXIT_BROKEN_PIPE = 141

#: Modules that each define ``add_parser(subparsers)``: the parser it adds sets
#: ``handler``, a function of the parsed arguments returning the exit code.
#: Each command lives beside the layer it drives; this table is the only wiring.
COMMANDS: tuple[str, ...] = ("fmireach.fmu.export", "fmireach.fmu.inspect", "fmireach.reach.simulate_command",
                             "fmireach.ode.command", "fmireach.reach.verify_command", "fmireach.reach.bench",
                             "fmireach.reach.compare")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with one sub-parser per command."""
    parser = argparse.ArgumentParser(
        prog="fmireach",
        description="Sound reachability of closed-loop systems: an FMU plant driven by an ONNX controller.",
    )
    parser.add_argument("--version", action="version", version=f"fmireach {fmireach.__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS:
        importlib.import_module(module).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit code."""
    parser = build_parser()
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
