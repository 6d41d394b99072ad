"""``fmireach bench [NAMES...] [--against PEERS.toml] [--out TABLE.md]``: run the examples, compare with peers' times.

Each example problem file (``examples/<benchmark>/problem*.toml``) is verified
in this process (or with ``--jobs``); the table lists instance, expected and
obtained verdict, analysis time (the whole of ``reach``: equation extraction
and cross-check, falsification, every cell), cells, and POLAR's time with our
time's ratio to it. An "unknown" is a miss and is listed as one. Exit code 0
when every verdict is the expected one, 1 otherwise.

``--against PEERS.toml`` compares whole processes instead: each instance of
the peer table (``read_peers``; ``examples/peers.toml`` holds POLAR's
side-by-side figures) is verified ``--runs`` times, each run a fresh
``fmireach verify`` process after one warm-up run that is not counted, with
the bytecode cached as in an installed package (when
``PYTHONDONTWRITEBYTECODE`` is set, the runs get it unset and a
``PYTHONPYCACHEPREFIX`` in fmireach's cache directory instead). The table
gives the median whole-process wall time, the median analysis time (the
report's ``elapsed_s``), the peer's figure and the ratio of the two whole
processes. Pin the call to a core (``taskset -c 0 fmireach bench ...``) to
compare with figures measured that way: the runs inherit the pinning.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmireach.errors import FmireachError, InputError

#: POLAR (ARCH-COMP 2022 configurations) whole-process wall times, seconds, measured on a 2-core, 24 GiB
#: Debian machine on 2026-12-12 (the project's anchor table). POLAR starts falsified instances from one
#: known falsifying point; ACC's safe set and the docking constraint are not the benchmark's.
POLAR_S = {
    "single_pendulum/problem_2021-2023.toml": 0.26,
    "double_pendulum/problem_less-robust-2020-2023.toml": 0.50,
    "double_pendulum/problem_more-robust-2020-2023.toml": 0.24,
    "airplane/problem.toml": 0.10,
    "tora_heterogeneous/problem.toml": 0.28,
    "tora_heterogeneous/problem_reach-sigmoid-0.5-22.toml": 0.41,
    "unicycle/problem.toml": 9.2,
    "acc/problem.toml": 0.72,
    "tora/problem.toml": 13.5 * 60,
    "quadrotor/problem.toml": 9.6 * 60,
    "spacecraft_docking/problem_small-box.toml": 42.0,
}


def default_examples() -> Path:
    """Return the examples folder of the source tree."""
    return Path(__file__).resolve().parents[2] / "examples"


def add_arguments(p) -> None:
    """Return nothing; add the arguments of ``bench`` to its sub-parser ``p``."""
    p.description = __doc__.split("\n\n")[0]
    p.add_argument("names", nargs="*", metavar="NAME",
                   help="benchmark folders (acc) or instances (acc/problem_tanh.toml); default: all")
    p.add_argument("--out", type=Path, metavar="TABLE.md", help="also write the table as Markdown")
    p.add_argument("--jobs", type=int, default=1, help="worker processes per instance (default 1)")
    p.add_argument("--examples", type=Path, default=None, help="the examples folder (default: the source tree's)")
    p.add_argument("--against", type=Path, metavar="PEERS.toml",
                   help="time whole processes against this table of peer times (examples/peers.toml: POLAR's)")
    p.add_argument("--runs", type=int, default=5, help="with --against: timed runs per instance (default 5)")
    p.set_defaults(handler=run)


def instances(root: Path, names: list[str]) -> list[Path]:
    """Return the problem files named (folder or folder/file), all when ``names`` is empty."""
    files = sorted(root.glob("*/problem*.toml"))
    if not files:
        raise InputError(f"--examples {root}: no examples/<benchmark>/problem*.toml found")
    if not names:
        return files
    chosen = []
    for name in names:
        hit = [f for f in files if f.parent.name == name or f"{f.parent.name}/{f.name}" == name]
        if not hit:
            known = sorted({f.parent.name for f in files})
            raise InputError(f"bench: {name!r} is no example; expected one of {', '.join(known)} "
                             "or FOLDER/problem*.toml")
        chosen.extend(h for h in hit if h not in chosen)
    return chosen


def run(args) -> int:
    """Return 0 when every instance got its expected verdict, else 1, after printing the table."""
    if args.against is not None:
        return run_against(args)
    from fmireach.reach.problem import load_problem
    from fmireach.reach.solution import ReachOptions, reach

    root = args.examples or default_examples()
    rows, misses = [], 0
    header = "| instance | expected | got | time (s) | cells | POLAR (s) | ratio | tube/sims end | tube/sims worst |"
    print(header, flush=True)
    for path in instances(root, args.names):
        key = f"{path.parent.name}/{path.name}"
        start = time.perf_counter()
        try:
            problem = load_problem(path)
            solution = reach(problem, ReachOptions(jobs=args.jobs))
            got, cells, expected = solution.verdict, len(solution.cells), problem.expect or "-"
            factors = tube_factors(solution)
        except FmireachError as exc:
            got, cells, expected, factors = f"error: {exc}", 0, "-", None
        elapsed = time.perf_counter() - start
        polar = POLAR_S.get(key)
        ratio = f"{elapsed / polar:.2f}" if polar else "-"
        miss = expected != "-" and got != expected  # a problem without `expect` is measured, not judged
        misses += miss
        shown = ("-", "-") if factors is None else (f"{factors[0]:.3g}", f"{factors[1]:.3g}")
        row = (f"| {key} | {expected} | {got}{' (miss)' if miss else ''} | {elapsed:.2f} | {cells} | "
               f"{polar if polar is not None else '-'} | {ratio} | {shown[0]} | {shown[1]} |")
        rows.append(row)
        print(row, flush=True)
    print(f"{len(rows) - misses} of {len(rows)} as expected", file=sys.stderr)
    if args.out is not None:
        _write_table(args.out, [header, "|---|---|---|---|---|---|---|---|---|", *rows])
    return 0 if misses == 0 else 1


#: A state's simulations spread when their hull is wider than this, relative to the state's magnitude (1 + |x|).
SPREAD = 1e-6


def tube_factors(solution) -> tuple[float, float] | None:
    """Return how many times wider the tube is than the simulations, at the last period end the tube covers and
    the worst over the period ends before it; None without simulations or segments.

    At each period end ``t``: the hull over every cell of the segment that ends at ``t``, against the hull of
    the falsifier's simulations over the same window (the segment's time interval, their samples in it); per
    state the ratio of the widths, the largest over the states whose simulations spread (``SPREAD``).
    """
    sims, tube = solution.simulations, solution.tube
    if sims is None or tube is None or not len(tube):
        return None
    times, samples = sims.times(), sims.samples()
    ratios, cells = [], np.unique(tube.cell)
    for t in sims.t[:, -1]:
        rows = np.flatnonzero(tube.t[:, 1] == t)
        if np.unique(tube.cell[rows]).size < cells.size:
            break  # a cell's flowpipe stopped: the tube is not whole from here
        t0 = float(np.min(tube.t[rows, 0]))
        inside = (times >= t0) & (times <= t)
        x = samples[:, inside, :].reshape(-1, samples.shape[2])
        x = x[np.all(np.isfinite(x), axis=1)]
        if x.size == 0:
            continue
        spread = np.max(x, axis=0) - np.min(x, axis=0)
        width = np.max(tube.hi[rows], axis=0) - np.min(tube.lo[rows], axis=0)
        keep = spread > SPREAD * (1.0 + np.max(np.abs(x), axis=0))  # not the simulations' own rounding
        if keep.any():
            ratios.append(float(np.max(width[keep] / spread[keep])))
    return (ratios[-1], max(ratios)) if ratios else None


def _write_table(path: Path, lines: list[str]) -> None:
    """Return nothing; write the Markdown ``lines`` to ``path`` (InputError naming --out when it cannot be written)."""
    try:
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {path}: cannot be written ({exc.strerror or exc})") from None


@dataclass(frozen=True)
class PeerInstance:
    """One row of a peer table: a problem file, its label, the peer's whole-process wall time and verdict."""

    problem: Path
    label: str
    seconds: float
    verdict: str | None = None


@dataclass(frozen=True)
class PeerTable:
    """Return value of ``read_peers``: the peer's name, where, when and how its figures were measured, its instances."""

    peer: str
    source: str
    date: str
    instances: tuple[PeerInstance, ...]
    how: str | None = None


_PEER_KEYS = {"name": True, "source": True, "date": True, "how": False}
_INSTANCE_KEYS = {"problem": True, "label": True, "seconds": True, "verdict": False}


def _text(file: Path, where: str, key: str, value) -> str:
    """Return ``value``, the string at ``where.key``; InputError naming file and key when it is none or empty."""
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{file}: {where}.{key}: expected a non-empty string, got {value!r}")
    return value


def _keys(file: Path, where: str, table, allowed: dict[str, bool]) -> None:
    """Return nothing; InputError naming file and key for an unknown or missing key (``allowed``: key -> required)."""
    if not isinstance(table, dict):
        raise InputError(f"{file}: {where}: expected a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise InputError(f"{file}: {where}.{key}: unknown key; expected one of {', '.join(allowed)}")
    for key, required in allowed.items():
        if required and key not in table:
            raise InputError(f"{file}: {where}.{key}: missing")


def read_peers(path) -> PeerTable:
    """Return the peer table of the TOML file ``path``; InputError naming the file and the key at fault.

    The format (docs/reference.md#fmireach-bench)::

        [peer]
        name = "POLAR"                     # the peer tool
        source = "where the figures come from"
        date = "2026-12-18"                # when they were measured
        how = "pinning, runs, median"      # optional

        [[instance]]
        problem = "acc/problem.toml"       # relative to this file's folder
        label = "ACC relu"
        seconds = 1.04                     # the peer's whole-process wall time
        verdict = "safe"                   # optional: the peer's verdict
    """
    import tomllib

    file = Path(path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{file}: cannot be read ({exc.strerror or exc}); expected a peer table (TOML)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{file}: not valid TOML ({exc})") from None
    _keys(file, "(top level)", data, {"peer": True, "instance": True})
    peer = data["peer"]
    _keys(file, "peer", peer, _PEER_KEYS)
    rows = data["instance"]
    if not isinstance(rows, list) or not rows:
        raise InputError(f"{file}: instance: expected one or more [[instance]] tables")
    instances = []
    for i, row in enumerate(rows):
        where = f"instance[{i}]"
        _keys(file, where, row, _INSTANCE_KEYS)
        problem = file.parent / _text(file, where, "problem", row["problem"])
        if not problem.is_file():
            raise InputError(f"{file}: {where}.problem: {problem} is no file; give a problem file relative to "
                             f"{file.parent}")
        seconds = row["seconds"]
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not 0 < seconds < float("inf"):
            raise InputError(f"{file}: {where}.seconds: expected a positive number of seconds, got {seconds!r}")
        verdict = row.get("verdict")
        instances.append(PeerInstance(problem, _text(file, where, "label", row["label"]), float(seconds),
                                      None if verdict is None else _text(file, where, "verdict", verdict)))
    how = peer.get("how")
    return PeerTable(_text(file, "peer", "name", peer["name"]), _text(file, "peer", "source", peer["source"]),
                     _text(file, "peer", "date", peer["date"]), tuple(instances),
                     None if how is None else _text(file, "peer", "how", how))


@dataclass(frozen=True)
class Timing:
    """Return value of ``time_instance``: the verdict, the median whole-process wall, analysis and fixed times (s).

    ``fixed_s`` is the median over the runs of wall minus analysis: start-up,
    imports, reading the problem, writing the result.
    """

    verdict: str
    wall_s: float
    analysis_s: float
    fixed_s: float
    runs: int
    as_expected: bool


def child_environment(environ=None) -> dict[str, str]:
    """Return the environment of the timed runs: ``environ`` with bytecode caching on, as in an installed package.

    ``PYTHONDONTWRITEBYTECODE`` is removed; when it was set (the sources'
    ``__pycache__`` is then not to be written), ``PYTHONPYCACHEPREFIX`` points
    into fmireach's cache directory unless it is set already.
    """
    from fmireach.cache import default_cache_dir

    env = dict(os.environ if environ is None else environ)
    if env.pop("PYTHONDONTWRITEBYTECODE", None) is not None and not env.get("PYTHONPYCACHEPREFIX"):
        env["PYTHONPYCACHEPREFIX"] = str(default_cache_dir() / "pycache")
    return env


def _verify_once(problem: Path, jobs: int, env: dict[str, str], summary: Path) -> tuple[float, dict]:
    """Return the wall time of one ``fmireach verify`` process on ``problem`` and its summary's result."""
    command = [sys.executable, "-m", "fmireach.cli", "verify", str(problem), "--jobs", str(jobs),
               "--summary", str(summary)]
    start = time.perf_counter()
    done = subprocess.run(command, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE)
    wall = time.perf_counter() - start
    try:
        result = json.loads(summary.read_text(encoding="utf-8"))["problems"][0]
    except (OSError, ValueError, KeyError, IndexError):
        last = (done.stderr.decode(errors="replace").strip().splitlines() or ["no output"])[-1]
        raise InputError(f"bench: fmireach verify {problem} wrote no summary "
                         f"(exit {done.returncode}: {last})") from None
    finally:
        summary.unlink(missing_ok=True)
    return wall, result


def time_instance(problem: Path, runs: int, jobs: int = 1, env: dict[str, str] | None = None) -> Timing:
    """Return the medians of ``runs`` fresh ``fmireach verify`` processes on ``problem``, after one warm-up run."""
    env = child_environment() if env is None else env
    walls, analyses, verdicts, outcomes = [], [], [], set()
    with tempfile.TemporaryDirectory(prefix="fmireach-bench-") as tmp:
        summary = Path(tmp) / "summary.json"
        for i in range(runs + 1):
            wall, result = _verify_once(problem, jobs, env, summary)
            if i == 0:
                continue  # the warm-up fills the bytecode and extraction caches
            walls.append(wall)
            analyses.append(float(result["elapsed_s"]))
            verdicts.append(result["verdict"] or f"error: {result['reason']}")
            outcomes.add(result["outcome"])
    verdict = verdicts[0] if len(set(verdicts)) == 1 else " / ".join(sorted(set(verdicts)))
    fixed = statistics.median(w - a for w, a in zip(walls, analyses))
    return Timing(verdict, statistics.median(walls), statistics.median(analyses), fixed, runs,
                  outcomes <= {"expected", "holds"})


#: The columns of ``bench --against``, in order.
AGAINST_COLUMNS = ("instance", "problem", "verdict", "fmireach wall (s)", "analysis (s)", "fixed (s)", "peer verdict",
                   "peer wall (s)", "ratio")


def against_row(instance: PeerInstance, timing: Timing, root: Path) -> str:
    """Return the Markdown row of one instance: its timing beside the peer's figure, ratio = our wall / theirs."""
    try:
        problem = instance.problem.resolve().relative_to(root.resolve())
    except ValueError:
        problem = instance.problem
    cells = (instance.label, str(problem), timing.verdict, f"{timing.wall_s:.2f}", f"{timing.analysis_s:.2f}",
             f"{timing.fixed_s:.2f}", instance.verdict or "-", f"{instance.seconds:.2f}",
             f"{timing.wall_s / instance.seconds:.2f}")
    return "| " + " | ".join(cells) + " |"


def run_against(args) -> int:
    """Return 0 when every verdict was the expected one, else 1, after printing the table against the peer's times."""
    if args.runs < 1:
        raise InputError(f"--runs {args.runs}: expected a positive number of runs")
    table = read_peers(args.against)
    chosen = [i for i in table.instances
              if not args.names or any(n in (i.problem.parent.name, f"{i.problem.parent.name}/{i.problem.name}")
                                       for n in args.names)]
    if not chosen:
        raise InputError(f"bench: {', '.join(args.names)}: no instance of {args.against} is named so")
    root = args.against.parent
    header = "| " + " | ".join(c.replace("peer", table.peer) for c in AGAINST_COLUMNS) + " |"
    lines = [header, "|" + "---|" * len(AGAINST_COLUMNS)]
    print(header, flush=True)
    env, misses = child_environment(), 0
    for instance in chosen:
        timing = time_instance(instance.problem, args.runs, args.jobs, env)
        misses += not timing.as_expected
        lines.append(against_row(instance, timing, root))
        print(lines[-1], flush=True)
    how = f" ({table.how})" if table.how else ""
    note = (f"fmireach: median of {args.runs} whole processes each (bytecode cached, one warm-up); "
            f"{table.peer}: {table.source}, {table.date}{how}")
    print(note, file=sys.stderr)
    if args.out is not None:
        _write_table(args.out, [*lines, "", note])
    return 0 if misses == 0 else 1
