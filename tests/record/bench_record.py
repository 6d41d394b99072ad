"""Benchmark of recording size and writing time: the unicycle split into 21 cells (x = 3, psi = 7, as JuliaReach).

Run ``pytest -m bench -s tests/record/bench_record.py`` or ``python tests/record/bench_record.py [REPORT.json]``.
The report is the one given (e.g. ``fmireach verify --report``) or, without
one, built from the simulations (``record_reports``: per cell one segment per
control period). Times are medians of three writes.
"""

from __future__ import annotations

import dataclasses
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pytest
from record_reports import report_from_simulations

from fmireach.reach.falsify import FalsificationOptions, falsify
from fmireach.reach.problem import load_problem
from fmireach.record import write_recording

UNICYCLE = Path(__file__).parents[2] / "examples" / "unicycle" / "problem.toml"


def measure(report_path: Path | None = None, samples: int = 200) -> dict:
    """Return the recording's size and median write time for the unicycle, with ``samples`` simulations."""
    problem = load_problem(UNICYCLE)
    problem = dataclasses.replace(problem, analysis=dataclasses.replace(problem.analysis, split={"x": 3, "psi": 7}))
    trajectories = falsify(problem, FalsificationOptions(samples=samples, seed=0, budget=0)).trajectories
    if report_path is not None:
        report = json.loads(Path(report_path).read_text())
    else:
        report = report_from_simulations(problem, trajectories, points=trajectories.t.shape[1] - 1)
    times, size = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(3):
            start = time.perf_counter()
            size = write_recording(Path(tmp) / "unicycle.rrd", problem=problem, report=report, trajectories=trajectories)
            times.append(time.perf_counter() - start)
    return {"cells": report["cells"], "segments": len(report["segments"]), "control_sets": len(report["control_sets"]),
            "simulations": trajectories.count, "bytes": size, "write_s": statistics.median(times)}


@pytest.mark.bench
def test_unicycle_recording_size():
    m = measure()
    print(f"\nunicycle: {m['cells']} cells, {m['segments']} segments, {m['control_sets']} control sets, "
          f"{m['simulations']} simulations: {m['bytes'] / 1e6:.2f} MB, written in {m['write_s']:.2f} s (median)")
    assert m["cells"] == 21


if __name__ == "__main__":
    m = measure(Path(sys.argv[1]) if len(sys.argv) > 1 else None)
    print(json.dumps(m))
