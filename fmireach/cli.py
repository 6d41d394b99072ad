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
import atexit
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
    """Return the exit code of the command line ``argv``; with ``argv`` None, run ``sys.argv`` and end the process.

    Ending the process is ``end_process``: the program ``fmireach`` (and
    ``python -m fmireach.cli``) stops as soon as its command is done.
    """
    if argv is None:
        end_process(_run(sys.argv[1:]))
    return _run(list(argv))


def _run(argv: list[str]) -> int:
    """Return the exit code of the command line ``argv``."""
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
        # nothing more can reach the reader; point stdout at /dev/null so the final flush is quiet
        _quiet_stdout()
        return EXIT_BROKEN_PIPE


def _quiet_stdout() -> None:
    """Return nothing; point stdout at /dev/null, so that nothing more is written to a reader that went away."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def end_process(code: int) -> None:
    """Never return: end the process with exit status ``code``, without the interpreter's teardown of modules.

    Every file a command writes is closed, and renamed into place, before its
    handler returns; what the interpreter's finalisation would still do is
    free the modules' objects and run the C++ destructors of onnxruntime and
    the FMU libraries, about a fifth of a short run (0.05-0.1 s of Airplane's
    0.4 s). What reaches outside the process still runs, in the interpreter's
    order: the wait for non-daemon threads, the atexit handlers (worker pools,
    temporary directories, a recording), the flush of Python's and of C's
    standard streams. A reader that closed stdout meanwhile gives 141, as in
    ``main``.
    """
    if "threading" in sys.modules:
        sys.modules["threading"]._shutdown()
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _quiet_stdout()
        code = EXIT_BROKEN_PIPE
    sys.stderr.flush()
    if "ctypes" in sys.modules:  # a library loaded through ctypes may have printed through C's buffers
        import ctypes

        ctypes.CDLL(None).fflush(None)
    os._exit(code)


if __name__ == "__main__":
    sys.exit(main())
