"""``fmireach compare OLD.json NEW.json [--tolerance 0.05]``: regression check of two reports of one problem.

The comparison itself is ``fmireach.reach.compare``. Exit codes: 0 within
tolerance, 1 a regression (verdict worse, a width ratio new/old above
1 + tolerance, or a tube that stops earlier), 2 bad input (unreadable report,
different problems or states).
"""

from __future__ import annotations

from pathlib import Path


def add_arguments(p) -> None:
    """Return nothing; add the arguments of ``compare`` to its sub-parser ``p``."""
    p.description = __doc__.split("\n\n")[0] + " Exit 0 within tolerance, 1 on a regression, 2 bad input."
    p.add_argument("old", type=Path, metavar="OLD.json", help="baseline report (fmireach verify --report)")
    p.add_argument("new", type=Path, metavar="NEW.json", help="report to check against the baseline")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="allowed relative growth of a tube width (default 0.05: 5 %%)")
    p.set_defaults(handler=run)


def run(args) -> int:
    """Return the exit code after printing the comparison table."""
    from fmireach.reach.compare import compare_reports

    comparison = compare_reports(args.old, args.new, args.tolerance)
    print(comparison.table())
    return comparison.exit_code
