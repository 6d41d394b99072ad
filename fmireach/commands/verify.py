"""``fmireach verify PROBLEM.toml``: reachability and falsification, the verdict, the JSON report.

Exit codes (docs/reference.md#outcomes-and-exit-codes): 0 holds, 1 violated (a replayed witness), 3 unknown,
2 bad input, 4 internal error (among them the containment alarm: a falsification
simulation outside the computed tube); 5 when the verdict differs from the
problem file's ``expect``, 6 when the tube is worse than ``--baseline``; 130
when interrupted (Ctrl-C, below). Several
problem files (or directories of them) run as a batch: one summary table, the
exit code of the most severe outcome (``fmireach.reach.batch``), where a
verdict equal to its ``expect`` counts as passed. On a terminal a progress line shows cells done,
queued and verified; otherwise the command prints only its result.

Limits and faults: ``--cell-timeout S`` stops a cell after S seconds (unknown,
"cell timeout: ..."); ``--timeout S`` stops the run of each problem after S
seconds (the cells not finished unknown, "run timeout: ...", the verdict unknown,
exit 3); a worker process that dies costs its cell a retry, and a second death
makes it unknown. Ctrl-C stops the workers, writes the report of what is
finished (the other cells unknown, "interrupted"), says so on one line and
exits 130; in a batch it stops the batch. Reports are written atomically.
"""

from __future__ import annotations

import math
import sys
import traceback
from pathlib import Path

from fmireach.commands.arguments import add_cache_arguments, add_rerun_argument, apply_cache_arguments
from fmireach.errors import FmireachError, InputError

EXIT = {"holds": 0, "violated": 1, "unknown": 3}
EXIT_INTERNAL = 4


def add_arguments(p) -> None:
    """Return nothing; add the arguments of ``verify`` to its sub-parser ``p``."""
    p.description = __doc__.split("\n\n")[0]
    p.epilog = ("exit codes: 0 holds, 1 violated, 3 unknown (also after --timeout), 2 bad input, "
                "4 internal error, 5 verdict differs from expect, 6 worse than --baseline, "
                "130 interrupted (Ctrl-C; the partial report is written)")
    p.add_argument("problems", type=Path, nargs="+", metavar="PROBLEM.toml",
                   help="problem files, or directories: every *.toml problem file below them")
    p.add_argument("--report", type=Path, metavar="R.json", help="write the JSON report (every segment of every cell)")
    p.add_argument("--junit", type=Path, metavar="J.xml", help="write a JUnit XML file, one test case per problem")
    p.add_argument("--summary", type=Path, metavar="S.json", help="write the results of all problems as JSON")
    p.add_argument("--baseline", type=Path, metavar="OLD.json",
                   help="compare with this earlier report of the same problem (fmireach compare)")
    p.add_argument("--tolerance", type=float, default=0.05, help="relative tube growth allowed against --baseline")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes (default: the number of cores; 1: in-process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the cells on this Dask distributed scheduler")
    p.add_argument("--max-cells", type=int, default=None, dest="max_cells",
                   help="budget of cells for automatic refinement of unknown cells (default: [analysis].max_cells)")
    p.add_argument("--no-falsify", action="store_false", dest="falsify",
                   help="prove only: no simulations (the verdict is then never 'violated')")
    p.add_argument("--cell-timeout", type=float, default=None, dest="cell_timeout", metavar="S",
                   help="a cell running longer than S seconds of wall time ends unknown")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="wall-time budget of each problem's run: cells not finished then end unknown "
                   "(the report keeps the finished ones)")
    add_rerun_argument(p)
    add_cache_arguments(p)
    p.set_defaults(handler=run)


def run(args) -> int:
    """Return the exit code after printing the verdict (and writing the report when asked)."""
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: expected a positive number of worker processes")
    if args.max_cells is not None and args.max_cells < 1:
        raise InputError(f"--max-cells {args.max_cells}: expected a positive number of cells")
    for option, value in (("--cell-timeout", args.cell_timeout), ("--timeout", args.timeout)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"{option} {value}: expected a positive, finite number of seconds")
    try:
        return _verify(args)
    except (FmireachError, KeyboardInterrupt, BrokenPipeError):
        raise
    except Exception as exc:  # exit code 4 with one line, not a traceback
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"fmireach: internal error: {type(exc).__name__}: {exc} "
              f"({Path(where.filename).name}:{where.lineno})", file=sys.stderr)
        return EXIT_INTERNAL


def _verify(args) -> int:
    from fmireach.reach import batch

    apply_cache_arguments(args)
    paths = batch.collect_problems(args.problems)
    single = len(paths) == 1
    for option in ("report", "baseline", "rerun"):
        if not single and getattr(args, option) is not None:
            raise InputError(f"--{option}: given with {len(paths)} problems; it belongs to a single problem file")
    if single and args.junit is None and args.summary is None:
        return _verify_one(args, paths[0]).exit_code
    results = batch.run_all(paths, lambda path: _verify_one(args, path, batch_mode=True))
    print(batch.summary_table(results))
    if args.junit is not None:
        batch.write_junit(results, args.junit)
    if args.summary is not None:
        batch.write_summary(results, args.summary)
    return batch.outcome_exit_code(results)


def _verify_one(args, path: Path, batch_mode: bool = False):
    """Return the batch result of one problem after printing its verdict and writing its outputs."""
    from fmireach.reach import batch, report
    from fmireach.reach.problem import load_problem
    from fmireach.reach.solution import ReachOptions, reach

    problem = load_problem(path)
    options = ReachOptions(jobs=args.jobs, scheduler=args.scheduler, max_cells=args.max_cells, falsify=args.falsify,
                           cell_timeout=args.cell_timeout, timeout=args.timeout)
    progress = _progress if sys.stderr.isatty() else None
    try:
        solution = reach(problem, options, progress)
    finally:
        if progress is not None:
            print(file=sys.stderr)
    data = report.to_json(solution)
    if args.report is not None:
        report.write_data(data, args.report)
    if args.rerun is not None:
        from fmireach.record import write_recording

        # the tube's arrays as the run made them, not read back from the report's lists
        write_recording(args.rerun, problem=problem, report={**data, "segments": solution.tube},
                        trajectories=solution.simulations)
    cells = len(solution.cells)
    print(f"{problem.name}: {solution.verdict} ({cells} cell{'s' if cells != 1 else ''}, {solution.elapsed_s:.2f} s)")
    print(f"  {solution.reason}")
    if solution.explanation is not None and solution.explanation["suggestions"]:
        print(f"  try: {solution.explanation['suggestions'][0]['text']}")
    if solution.interrupted:
        written = f"; partial report written to {args.report}" if args.report is not None else ""
        raise KeyboardInterrupt(f"interrupted{written}")
    # a single problem keeps its verdict's exit code when it meets its expectation
    # (docs/reference.md#outcomes-and-exit-codes); in a batch, and whenever the verdict contradicts it, the expectation decides
    expect = problem.expect if batch_mode or problem.expect != solution.verdict else None
    result = batch.result_of(path, problem.name, solution.verdict, solution.reason, expect, solution.elapsed_s)
    if result.outcome == "unexpected":
        print(f"  expected {problem.expect}")
    if args.baseline is not None:
        from fmireach.reach.compare import compare_reports, load_report

        comparison = compare_reports(load_report(args.baseline), data, args.tolerance)
        print(comparison.table())
        result = batch.with_baseline(result, comparison)
    return result


def _progress(done: int, queued: int, verified: int) -> None:
    print(f"\rcells: {done} done / {queued} queued / {verified} verified", end="", file=sys.stderr, flush=True)
