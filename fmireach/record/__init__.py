"""Rerun recordings (docs/reference.md#recording): reach tubes, control sets, simulations, spec regions, cells and the verdict.

``add_rerun_argument`` adds ``--rerun R.rrd`` to a command; ``write_recording``
writes the file. Rerun itself is imported only when a recording is written.
Open a recording with ``rerun R.rrd``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence


def add_rerun_argument(parser) -> None:
    """Return nothing; add ``--rerun R.rrd`` (default None) to an argparse parser."""
    parser.add_argument("--rerun", type=Path, default=None, metavar="R.rrd",
                        help="write a Rerun recording of the run (open it with: rerun R.rrd)")


def write_recording(path, *, problem, report: Mapping, trajectories=None,
                    pairs: Sequence[tuple[str, str]] | None = None, warnings: Sequence[str] = ()) -> int:
    """Return the size in bytes of the recording of ``report`` (and ``trajectories``) written to ``path``.

    ``problem`` is the ``fmireach.reach.Problem``; ``report`` the report dict of
    docs/reference.md#json-report (``segments``, as there or as the run's
    ``fmireach.sets.Tube``; ``control_sets``, ``verdict``, ``reason``, ``settings``; ``cell_boxes`` with a status per cell and ``witness`` when
    present; empty segments for simulations alone); ``trajectories`` a
    ``fmireach.fmu.simulate.Trajectories``; ``pairs`` the phase planes
    (default: consecutive variables of the specs, else consecutive states);
    ``warnings`` lines added to the verdict text.
    """
    from fmireach.record.writer import write

    return write(path, problem=problem, report=report, trajectories=trajectories, pairs=pairs, warnings=warnings)
