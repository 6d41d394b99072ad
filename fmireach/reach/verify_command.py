"""``fmireach verify PROBLEM.toml``: reachability and falsification, the verdict, the JSON report.

Exit codes (DESIGN §4): 0 holds, 1 violated (a replayed witness), 3 unknown,
2 bad input, 4 internal error (among them the containment alarm: a falsification
simulation outside the computed tube). On a terminal a progress line shows cells done,
queued and verified; otherwise the command prints only its result.
"""

from __future__ import annotations

import sys
import traceback
from pathlib import Path

from fmireach.errors import FmireachError, InputError

EXIT = {"holds": 0, "violated": 1, "unknown": 3}
EXIT_INTERNAL = 4


def add_parser(subparsers) -> None:
    """Return nothing; add the ``verify`` sub-parser."""
    p = subparsers.add_parser("verify", help="prove or refute the problem's specifications (reachability + falsification)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("problem", type=Path, metavar="PROBLEM.toml")
    p.add_argument("--report", type=Path, metavar="R.json", help="write the JSON report (every segment of every cell)")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes (default: the number of cores; 1: in-process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the cells on this Dask distributed scheduler")
    p.add_argument("--max-cells", type=int, default=None, dest="max_cells",
                   help="budget of cells for automatic refinement of unknown cells (default: [analysis].max_cells)")
    p.add_argument("--no-falsify", action="store_false", dest="falsify",
                   help="prove only: no simulations (the verdict is then never 'violated')")
    from fmireach.record import add_rerun_argument

    add_rerun_argument(p)
    p.set_defaults(handler=run)


def run(args) -> int:
    """Return the exit code after printing the verdict (and writing the report when asked)."""
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: expected a positive number of worker processes")
    if args.max_cells is not None and args.max_cells < 1:
        raise InputError(f"--max-cells {args.max_cells}: expected a positive number of cells")
    try:
        return _verify(args)
    except (FmireachError, KeyboardInterrupt):
        raise
    except Exception as exc:  # exit code 4 with one line, not a traceback
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"fmireach: internal error: {type(exc).__name__}: {exc} "
              f"({Path(where.filename).name}:{where.lineno})", file=sys.stderr)
        return EXIT_INTERNAL


def _verify(args) -> int:
    from fmireach.reach import report
    from fmireach.reach.solution import ReachOptions, load_problem, reach

    problem = load_problem(args.problem)
    options = ReachOptions(jobs=args.jobs, scheduler=args.scheduler, max_cells=args.max_cells, falsify=args.falsify)
    progress = _progress if sys.stderr.isatty() else None
    solution = reach(problem, options, progress)
    if progress is not None:
        print(file=sys.stderr)
    if solution.simulations is not None and solution.cells:
        # every simulation must lie in the tube: a sample outside is a soundness bug (exit 4), not a verdict
        from fmireach.reach.containment import check_containment

        check_containment(report.to_json(solution), solution.simulations, solution.states)
    if args.report is not None:
        report.write(solution, args.report)
    if args.rerun is not None:
        from fmireach.record import write_recording

        write_recording(args.rerun, problem=problem, report=report.to_json(solution), trajectories=solution.simulations)
    print(f"{problem.name}: {solution.verdict} ({len(solution.cells)} cells, {solution.elapsed_s:.2f} s)")
    print(f"  {solution.reason}")
    return EXIT[solution.verdict]


def _progress(done: int, queued: int, verified: int) -> None:
    print(f"\rcells: {done} done / {queued} queued / {verified} verified", end="", file=sys.stderr, flush=True)
