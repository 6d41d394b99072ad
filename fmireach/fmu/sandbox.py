"""The C toolchain run on an FMU's sources, which are someone else's code, confined.

The preprocessor reads whatever file an ``#include`` names, and a compiled
library runs its constructors when loaded. Two things confine them:

- ``check_includes``, before gcc runs: the ``#include`` (``#include_next``,
  ``#import``) directives of the sources and of every header of the FMU they
  reach are resolved the way gcc resolves them, from the search folders of the
  command; a name that is an absolute path, that leaves the allowed folders
  (``..``, a symbolic link) or that is not a regular file (a device, a pipe) is
  refused naming file:line and the name. Trigraphs, digraphs, line splices and
  comments are undone first, so they hide no directive. ``check_markers`` (the
  line markers of ``gcc -E``) and ``check_dependencies`` (the rule of ``gcc
  -MD``) look afterwards at the files gcc says it read: they catch names that
  only a macro spells.
- ``run`` and ``run_all``: the tool runs in a session of its own with an
  environment of ``PATH`` and ``LANG`` only, limits on address space, CPU time
  and the size of every file it writes (its captured output included), and a
  wall-clock timeout after which its whole process group is killed.
"""

from __future__ import annotations

import bisect
import functools
import os
import re
import resource
import shutil
import signal
import stat
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from fmireach.errors import FMUError


@dataclass(frozen=True)
class Limits:
    """Resources one confined process may use; a process over a limit is stopped.

    ``cpu_seconds`` of CPU time, ``wall_seconds`` of elapsed time,
    ``memory_bytes`` of address space, ``file_bytes`` per file written
    (standard output and error are files too).
    """

    cpu_seconds: int = 300
    wall_seconds: float = 600.0
    memory_bytes: int = 2 * 2**30
    file_bytes: int = 256 * 2**20


#: The limits when a caller gives none.
LIMITS = Limits()
#: Bytes of a process's standard error kept for its message.
STDERR_BYTES = 2**20
#: Seconds between two looks at running processes.
_POLL = 0.01


_ERROR = re.compile(r"error|fatal|out of memory", re.I)


@dataclass(frozen=True)
class Finished:
    """A process that ran to its end within its limits: exit status and captured output."""

    returncode: int
    stdout: str
    stderr: str

    def first_error(self) -> str:
        """Return the first line of standard error saying error, fatal or out of memory, else all of it on one line."""
        lines = self.stderr.splitlines()
        first = next((line for line in lines if _ERROR.search(line)), None)
        return (first or " ".join(self.stderr.split()) or f"exit status {self.returncode}").strip()


class ToolFailed(FMUError):
    """A confined tool exited with an error; ``first_error`` is its first error line."""

    def __init__(self, message: str, first_error: str):
        super().__init__(message)
        self.first_error = first_error


def environment() -> dict[str, str]:
    """Return the environment a confined process gets: ``PATH`` and ``LANG=C`` only."""
    return {"PATH": os.environ.get("PATH") or os.defpath, "LANG": "C"}


def _limiter(limits: Limits):
    """Return the function that applies ``limits`` in the child between fork and exec."""
    wanted = {resource.RLIMIT_AS: limits.memory_bytes, resource.RLIMIT_CPU: limits.cpu_seconds,
              resource.RLIMIT_FSIZE: limits.file_bytes, resource.RLIMIT_CORE: 0}
    settings = []
    for which, value in wanted.items():
        _, hard = resource.getrlimit(which)
        soft = value if hard == resource.RLIM_INFINITY else min(value, hard)
        if which == resource.RLIMIT_CPU and hard == resource.RLIM_INFINITY:
            hard = soft + 1  # SIGXCPU at the soft limit names the cause; SIGKILL a second later if ignored
        settings.append((which, (soft, hard)))

    def apply() -> None:
        for which, pair in settings:
            resource.setrlimit(which, pair)
    return apply


def run(command: Sequence[str], what: str, *, cwd: Path | None = None, limits: Limits = LIMITS) -> str:
    """Return the standard output of ``command`` run confined; ToolFailed with its first error line on failure.

    ``what`` names the tool and its input in messages ("model.c: the preprocessor").
    """
    done = run_all([command], what, cwd=cwd, limits=limits)[0]
    if done.returncode != 0:
        first = done.first_error()
        raise ToolFailed(f"{what} failed: {first}", first)
    return done.stdout


def run_all(commands: Sequence[Sequence[str]], what: str, *, cwd: Path | None = None, limits: Limits = LIMITS,
            jobs: int | None = None) -> list[Finished]:
    """Return how each of ``commands`` ended, run confined, at most ``jobs`` at once (default: the usable CPUs).

    Raises FMUError when a process overran a limit or the tool is missing; an
    exit status other than 0 is not an error here (see ``Finished``).
    """
    jobs = max(1, jobs or _cpus())
    results: list[Finished | None] = [None] * len(commands)
    running: dict[int, tuple[subprocess.Popen, float, Path, Path]] = {}
    with tempfile.TemporaryDirectory(prefix="fmireach-run-") as tmp:
        pending = list(enumerate(commands))
        try:
            while pending or running:
                while pending and len(running) < jobs:
                    index, command = pending.pop(0)
                    running[index] = _start(command, what, cwd, limits, Path(tmp), index)
                time.sleep(_POLL)
                for index, (process, started, out, err) in list(running.items()):
                    if process.poll() is None:
                        if time.monotonic() - started > limits.wall_seconds:
                            _kill(process)
                            raise FMUError(f"{what} took longer than {limits.wall_seconds:g} s")
                        continue
                    del running[index]
                    results[index] = _finished(process.returncode, out, err, what, limits)
        finally:
            for process, *_ in running.values():
                _kill(process)
    return results


def _cpus() -> int:
    """Return the number of CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _start(command: Sequence[str], what: str, cwd: Path | None, limits: Limits, tmp: Path, index: int):
    out, err = tmp / f"{index}.out", tmp / f"{index}.err"
    with open(out, "wb") as stdout, open(err, "wb") as stderr:
        try:
            process = subprocess.Popen(list(command), cwd=cwd, env=environment(), stdin=subprocess.DEVNULL,
                                       stdout=stdout, stderr=stderr, start_new_session=True,
                                       preexec_fn=_limiter(limits))
        except OSError as exc:
            raise FMUError(f"{what}: cannot run {Path(command[0]).name} ({exc.strerror or exc})") from None
    return process, time.monotonic(), out, err


def _kill(process: subprocess.Popen) -> None:
    """Kill the process group of ``process`` (its own session), then reap it."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


def _finished(returncode: int, out: Path, err: Path, what: str, limits: Limits) -> Finished:
    if returncode < 0:
        cause = {signal.SIGXCPU: f"used more than {limits.cpu_seconds} s of CPU time",
                 signal.SIGXFSZ: f"wrote a file larger than {limits.file_bytes} bytes"}.get(
            -returncode, f"was killed by signal {signal.Signals(-returncode).name}")
        raise FMUError(f"{what} {cause}")
    with open(err, "rb") as fh:
        stderr = fh.read(STDERR_BYTES).decode("utf-8", "replace")
    stderr = re.sub(r"^(.*out of memory.*)$", rf"\1 (the limit is {limits.memory_bytes} bytes of address space)",
                    stderr, count=1, flags=re.M)
    return Finished(returncode, out.read_bytes().decode("utf-8", "replace"), stderr)


@functools.lru_cache(maxsize=8)
def system_include_dirs(compiler: str) -> tuple[Path, ...]:
    """Return the folders ``compiler`` searches for ``#include <...>`` by itself (its C library's headers)."""
    with tempfile.TemporaryDirectory(prefix="fmireach-cc-") as tmp:
        empty = Path(tmp) / "empty.c"
        empty.touch()
        done = run_all([[compiler, "-E", "-v", str(empty)]], f"{Path(compiler).name} -v",
                       limits=Limits(cpu_seconds=60, wall_seconds=60))[0]
    lines = done.stderr.splitlines()
    try:
        first = lines.index("#include <...> search starts here:") + 1
        last = lines.index("End of search list.", first)
    except ValueError:
        return ()
    return tuple(Path(line.strip()).resolve() for line in lines[first:last] if line.startswith(" "))


# ---- include directives -------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SearchPath:
    """Where gcc looks for included files: quoted names first in ``quote``, both kinds then in ``angle``."""

    quote: tuple[Path, ...]
    angle: tuple[Path, ...]


def search_path(command: Sequence[str], system: Sequence[Path] = ()) -> SearchPath:
    """Return the include search path of a gcc ``command``: ``-iquote -I -isystem``, ``system``, ``-idirafter``."""
    found: dict[str, list[Path]] = {"-iquote": [], "-I": [], "-isystem": [], "-idirafter": []}
    args = list(command)
    for i, arg in enumerate(args):
        for option, folders in found.items():
            if arg == option and i + 1 < len(args):
                folders.append(Path(args[i + 1]))
            elif arg.startswith(option) and len(arg) > len(option) and option == "-I":
                folders.append(Path(arg[2:]))
    angle = found["-I"] + found["-isystem"] + list(system) + found["-idirafter"]
    return SearchPath(tuple(found["-iquote"] + angle), tuple(angle))


_TRIGRAPH = re.compile(r"\?\?[=/]")
_SPLICE = re.compile(r"\\[ \t]*\r?\n")
_COMMENT_OR_LITERAL = re.compile(r'/\*.*?(?:\*/|\Z)|//[^\n]*|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'', re.S)
_DIRECTIVE = re.compile(r"^[ \t\f\v]*(?:#|%:)[ \t\f\v]*(include_next|include|import)\b[ \t\f\v]*", re.M)
_NAME = {'"': re.compile(r'"([^"\n]*)"'), "<": re.compile(r"<([^>\n]*)>")}


@dataclass(frozen=True)
class Include:
    """One include directive: the line it is on, its kind and the file name it gives."""

    line: int
    directive: str
    delimiter: str
    name: str

    def text(self) -> str:
        """Return the directive as written (``#include "name"``)."""
        close = '"' if self.delimiter == '"' else ">"
        return f"#{self.directive} {self.delimiter}{self.name}{close}"


@functools.lru_cache(maxsize=4096)
def _directives(path: Path, mtime_ns: int, size: int) -> tuple[Include, ...]:
    """Return the include directives of a file with a literal name, in order (computed names are skipped)."""
    with open(path, "rb") as fh:
        raw = fh.read().decode("latin-1")
    # trigraphs (??= is #, ??/ is a backslash) keep their length, so offsets still map to lines
    text = _TRIGRAPH.sub(lambda m: "#  " if m.group()[2] == "=" else "\\  ", raw)
    # where line splices were removed: spliced offset -> characters removed up to there
    keys: list[int] = []
    shifts: list[int] = []
    pieces, last, shift = [], 0, 0
    for m in _SPLICE.finditer(text):
        pieces.append(text[last:m.start()])
        keys.append(m.start() - shift)
        shift += m.end() - m.start()
        shifts.append(shift)
        last = m.end()
    pieces.append(text[last:])
    spliced = "".join(pieces)
    if "include" not in spliced and "import" not in spliced:
        return ()
    # comments become blanks of the same length (newlines kept), so names are read at the same offsets
    blank = _COMMENT_OR_LITERAL.sub(lambda m: m.group() if m.group()[0] in "\"'" else _blank(m.group()), spliced)
    starts = [m.start() for m in re.finditer(r"\n", raw)]
    found = []
    for m in _DIRECTIVE.finditer(blank):
        rest = m.end()
        delimiter = blank[rest:rest + 1]
        if delimiter not in _NAME:
            continue
        # a quoted name is a literal (kept as is); an <angle> name is read raw: // or /* inside it is no comment
        name = _NAME[delimiter].match(spliced if delimiter == "<" else blank, rest)
        if name is None:
            continue
        i = bisect.bisect_right(keys, m.start())
        offset = m.start() + (shifts[i - 1] if i else 0)
        found.append(Include(bisect.bisect_right(starts, offset - 1) + 1, m.group(1), delimiter, name.group(1)))
    return tuple(found)


def _blank(comment: str) -> str:
    """Return as many blanks as ``comment`` has characters, its newlines kept."""
    return "\n".join(" " * len(part) for part in comment.split("\n"))


def directives(path: Path) -> tuple[Include, ...]:
    """Return the include directives of the file at ``path`` that give a literal name, with their lines."""
    st = path.stat()
    return _directives(path, st.st_mtime_ns, st.st_size)


def inside(path: Path, roots: Iterable[Path]) -> bool:
    """Return True when ``path`` is one of ``roots`` or lies in one (no resolving: pass resolved paths)."""
    return any(path == root or root in path.parents for root in roots)


#: What a refusal tells the author of the FMU.
_ALLOWED = "an FMU's sources may include only the files they ship, the FMI headers and the C library's headers"


def check_includes(files: Iterable[Path], search: SearchPath, sources: Path, trusted: Sequence[Path] = (),
                   display: Path | None = None) -> None:
    """Return nothing when every file ``files`` include, directly or through headers of ``sources``, may be read.

    ``sources`` is the FMU's sources folder, whose files are followed;
    ``trusted`` folders (fmireach's headers, the FMI headers, the C library's)
    may be included but are not followed. FMUError naming file:line (relative
    to ``display``, default ``sources``) and the included name otherwise.
    """
    sources = sources.resolve()
    allowed = [sources, *(Path(t).resolve() for t in trusted)]
    display = (display or sources).resolve()
    todo = [Path(f).resolve() for f in files]
    seen = set(todo)
    while todo:
        current = todo.pop()
        for include in directives(current):
            for target in _resolve(current, include, search, allowed, display):
                if target not in seen and inside(target, [sources]):
                    seen.add(target)
                    todo.append(target)


def _resolve(current: Path, include: Include, search: SearchPath, allowed: Sequence[Path],
             display: Path) -> list[Path]:
    """Return the file(s) gcc may open for ``include`` of ``current``; FMUError when one is refused."""
    def refuse(reason: str):
        where = os.path.relpath(current, display)
        return FMUError(f"{where}:{include.line}: {include.text()} refused: the name {reason}; {_ALLOWED}")

    if not include.name or include.name.startswith("/"):
        raise refuse("is an absolute path" if include.name else "is empty")
    folders = [current.parent, *search.quote] if include.delimiter == '"' else list(search.angle)
    targets = []
    for folder in folders:
        try:
            mode = os.stat(os.path.join(folder, include.name)).st_mode
        except OSError:
            continue
        real = Path(os.path.realpath(os.path.join(folder, include.name)))
        if not inside(real, allowed):
            if ".." in Path(include.name).parts and \
                    not inside(Path(os.path.normpath(folder.resolve() / include.name)), allowed):
                raise refuse("leaves the FMU's sources ('..')")
            raise refuse("resolves out of the FMU's sources (a symbolic link, or an include folder outside them)")
        if not stat.S_ISREG(mode):
            raise refuse("is not a regular file (a device, a pipe or a folder)")
        targets.append(real)
        # gcc opens the first match; #include_next may open any later one, so all are checked
        if include.directive != "include_next":
            break
    return targets


_MARKER = re.compile(r'^# (\d+) "((?:\\.|[^"\\])*)"((?: \d)*)$', re.M)


def check_markers(preprocessed: str, allowed: Sequence[Path], display: Path) -> None:
    """Return nothing when every file the line markers of ``gcc -E`` output name is inside ``allowed``.

    Catches what ``check_includes`` cannot see, a name spelt by a macro;
    FMUError naming the including file:line and the file otherwise.
    """
    roots = [Path(a).resolve() for a in allowed]
    bad = [name for name in dict.fromkeys(_unescape(m.group(2)) for m in _MARKER.finditer(preprocessed))
           if not name.startswith("<") and not inside(Path(name).resolve(), roots)]
    if not bad:
        return
    where, line, previous = "?", 0, 0
    for m in _MARKER.finditer(preprocessed):
        name = _unescape(m.group(2))
        if name == bad[0] and "1" in m.group(3).split():
            # the including file's line: its last marker's number plus the lines since
            line += preprocessed.count("\n", previous, m.start())
            break
        where, line, previous = name, int(m.group(1)), m.end() + 1
    shown = os.path.relpath(where, display.resolve()) if where.startswith("/") else where
    raise FMUError(f"{shown}:{line}: an #include read {bad[0]}, a file outside the FMU's sources (its name comes "
                   f"from a macro); {_ALLOWED}")


def _unescape(name: str) -> str:
    return re.sub(r"\\(.)", r"\1", name)


def check_dependencies(text: str, allowed: Sequence[Path], source: str, cwd: Path) -> None:
    """Return nothing when every prerequisite of a ``gcc -MD`` rule is in ``allowed``; FMUError naming one if not."""
    roots = [Path(a).resolve() for a in allowed]
    _, _, deps = text.replace("\\\n", " ").partition(": ")
    for name in re.findall(r"(?:\\ |[^\s])+", deps):
        name = name.replace("\\ ", " ").replace("$$", "$")
        if not inside((cwd / name).resolve(), roots):
            raise FMUError(f"{source}: an #include read {name}, a file outside the FMU's sources (its name comes "
                           f"from a macro); {_ALLOWED}")


def which(tool: str, what: str) -> str:
    """Return the path of ``tool`` on PATH; FMUError saying ``what`` needs it otherwise."""
    found = shutil.which(tool)
    if found is None:
        raise FMUError(f"{what}, but {tool} is not on PATH")
    return found
