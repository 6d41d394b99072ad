"""A project's own CI test of its plant and controller: every problem file here must give its expected verdict.

Run with ``pytest examples/pipeline/test_plant_controller.py`` (add
``--junit-xml=junit.xml`` for the CI system's test report).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fmireach.reach.solution import ReachOptions, load_problem, reach

HERE = Path(__file__).parent
PROBLEMS = sorted(HERE.glob("problem*.toml"))


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_verdict_is_the_expected_one(path):
    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1))
    assert problem.expect is not None, f"{path.name}: say what the verdict must be (expect = ...)"
    assert solution.verdict == problem.expect, f"{problem.name}: {solution.reason}"
    if solution.verdict == "violated":
        assert solution.witness is not None  # a counterexample replayed on the FMU binary
    else:
        assert solution.segments, "a proof comes with its reach tube"
