"""Benchmark (marked bench): every example's verdict and analysis time against POLAR's, medians of repeats.

Run with ``pytest -m bench tests/reach/bench_examples.py -s``. Instances that
take more than ``LONG_S`` seconds run once; the others ``REPEATS`` times. A
verdict may be "unknown" (a miss, printed as one) but never the opposite of
the expected one.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import pytest

from fmireach.commands.bench import POLAR_S
from fmireach.reach.solution import ReachOptions, load_problem, reach

ROOT = Path(__file__).parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*/problem*.toml"))
REPEATS = 3
LONG_S = 30.0


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


@pytest.mark.bench
@pytest.mark.parametrize("path", EXAMPLES, ids=_id)
def test_example_time_against_polar(path):
    times, verdict, cells = [], None, 0
    for _ in range(REPEATS):
        start = time.perf_counter()
        problem = load_problem(path)
        solution = reach(problem, ReachOptions(jobs=1))
        times.append(time.perf_counter() - start)
        verdict, cells = solution.verdict, len(solution.cells)
        if times[-1] > LONG_S:
            break
    median = statistics.median(times)
    polar = POLAR_S.get(_id(path))
    ratio = f"{median / polar:.2f}" if polar else "-"
    miss = "" if verdict == problem.expect else " (miss)"
    print(f"\n{_id(path)}: expected {problem.expect}, got {verdict}{miss}; median {median:.2f} s over "
          f"{len(times)} run(s), {cells} cells; POLAR {polar if polar else '-'} s, ratio {ratio}")
    assert {verdict, problem.expect} != {"holds", "violated"}
