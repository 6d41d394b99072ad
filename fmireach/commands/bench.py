"""``fmireach bench [NAMES...] [--out TABLE.md]``: run the examples, compare verdicts and times with POLAR's.

Each example problem file (``examples/<benchmark>/problem*.toml``) is verified
in this process (or with ``--jobs``); the table lists instance, expected and
obtained verdict, analysis time (the whole of ``reach``: equation extraction
and cross-check, falsification, every cell), cells, and POLAR's time with our
time's ratio to it. An "unknown" is a miss and is listed as one. Exit code 0
when every verdict is the expected one, 1 otherwise.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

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
    from fmireach.reach.problem import load_problem
    from fmireach.reach.solution import ReachOptions, reach

    root = args.examples or default_examples()
    rows, misses = [], 0
    header = "| instance | expected | got | time (s) | cells | POLAR (s) | ratio |"
    print(header, flush=True)
    for path in instances(root, args.names):
        key = f"{path.parent.name}/{path.name}"
        start = time.perf_counter()
        try:
            problem = load_problem(path)
            solution = reach(problem, ReachOptions(jobs=args.jobs))
            got, cells, expected = solution.verdict, len(solution.cells), problem.expect or "-"
        except FmireachError as exc:
            got, cells, expected = f"error: {exc}", 0, "-"
        elapsed = time.perf_counter() - start
        polar = POLAR_S.get(key)
        ratio = f"{elapsed / polar:.2f}" if polar else "-"
        miss = got != expected
        misses += miss
        row = (f"| {key} | {expected} | {got}{' (miss)' if miss else ''} | {elapsed:.2f} | {cells} | "
               f"{polar if polar is not None else '-'} | {ratio} |")
        rows.append(row)
        print(row, flush=True)
    print(f"{len(rows) - misses} of {len(rows)} as expected", file=sys.stderr)
    if args.out is not None:
        text = "\n".join([header, "|---|---|---|---|---|---|---|", *rows]) + "\n"
        try:
            args.out.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise InputError(f"--out {args.out}: cannot be written ({exc.strerror or exc})") from None
    return 0 if misses == 0 else 1
