"""Verify every problem file below the given paths, as one CI step: table, JUnit XML, JSON summary, baselines.

    python examples/pipeline/verify_all.py examples/pipeline --junit junit.xml --summary summary.json \\
        --reports reports/ [--baseline last-reports/ --tolerance 0.05]

Each problem runs through the Python API (``load_problem``, ``reach``); a
problem whose verdict differs from its ``expect`` fails, and with
``--baseline`` so does one whose reach tube grew beyond the tolerance against
the report of the same file in the baseline directory (``fmireach compare``).
The exit code is that of the most severe outcome (``fmireach.reach.batch``):
0 all as expected, 3 unknown, 1 violated, 6 regressed, 5 unexpected verdict,
2 bad input, 4 internal error.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fmireach.errors import FmireachError
from fmireach.reach import batch, report
from fmireach.reach.compare import compare_reports
from fmireach.reach.solution import ReachOptions, load_problem, reach


def report_name(path: Path) -> str:
    """Return the report file name of a problem file: its path without suffix, one component per underscore."""
    return "_".join(path.with_suffix("").parts).lstrip("_.") + ".json"


def verify_one(path: Path, args) -> batch.ProblemResult:
    """Return the batch result of one problem file, after writing its report and comparing it with its baseline."""
    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=args.jobs))
    result = batch.result_of(path, problem.name, solution.verdict, solution.reason, problem.expect,
                             solution.elapsed_s)
    if args.reports is not None:
        report.write(solution, args.reports / report_name(path))
    baseline = args.baseline / report_name(path) if args.baseline is not None else None
    if baseline is not None and baseline.is_file():
        comparison = compare_reports(baseline, report.to_json(solution), args.tolerance)
        print(comparison.table())
        result = batch.with_baseline(result, comparison)
    return result


def main(argv: list[str] | None = None) -> int:
    """Return the batch exit code after printing the table and writing the requested files."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="+", type=Path, help="problem files or directories holding them")
    parser.add_argument("--junit", type=Path, help="write JUnit XML (one test case per problem)")
    parser.add_argument("--summary", type=Path, help="write every result as JSON")
    parser.add_argument("--reports", type=Path, help="directory for each problem's JSON report")
    parser.add_argument("--baseline", type=Path, help="directory of earlier reports to compare with")
    parser.add_argument("--tolerance", type=float, default=0.05, help="allowed relative growth of tube widths")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes per problem")
    args = parser.parse_args(argv)
    try:
        problems = batch.collect_problems(args.paths)
        if args.reports is not None:
            args.reports.mkdir(parents=True, exist_ok=True)
        results = batch.run_all(problems, lambda path: verify_one(path, args))
        print(batch.summary_table(results))
        if args.junit is not None:
            batch.write_junit(results, args.junit)
        if args.summary is not None:
            batch.write_summary(results, args.summary)
    except FmireachError as exc:
        print(f"verify_all: {exc}", file=sys.stderr)
        return exc.exit_code
    return batch.outcome_exit_code(results)


if __name__ == "__main__":
    sys.exit(main())
