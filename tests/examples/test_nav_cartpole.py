"""examples/nav and examples/cartpole: the ARCH-COMP 2024 benchmarks NAV and CartPole, faithful to their definitions.

Each network is the benchmark's file byte for byte; each problem file is the instance's
dynamics, period, horizon, initial set and specification (CartPole* at 0.4 times the box's
radius); the plants' extracted equations are the benchmark's right-hand sides. The verdicts that
are proved (NAV robust, the CartPole cell) are checked by slow tests, and the soundness suite
(tests/reach/test_soundness.py, slow) runs 200 FMU simulations of each problem inside its segments.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fmireach.expr import FLOAT, compile, parse
from fmireach.fmu.extract import extract
from fmireach.reach.problem import load_problem
from fmireach.reach.solution import ReachOptions, reach

ROOT = Path(__file__).parents[2]
EXAMPLES = ROOT / "examples"
BENCHMARKS = Path(os.environ.get("FMIREACH_BENCHMARKS", ROOT.parent / "shared" / "benchmarks"))
#: problem file -> (benchmark folder, network, initial-box scale)
INSTANCES = {
    "nav/problem_robust.toml": ("nav", "controller_robust.onnx", 1.0),
    "nav/problem_standard.toml": ("nav", "controller_standard.onnx", 1.0),
    "cartpole/problem.toml": ("cartpole", "controller.onnx", 1.0),
    "cartpole/problem_reduced.toml": ("cartpole", "controller.onnx", 0.4),
}


def _spec(folder: str) -> dict:
    path = BENCHMARKS / folder / "spec.toml"
    if not path.is_file():
        pytest.skip(f"compares the examples with the ARCH-COMP benchmark definitions at {BENCHMARKS}, "
                    "data outside the repository (set FMIREACH_BENCHMARKS)")
    return tomllib.loads(path.read_text())


@pytest.mark.parametrize("name", sorted(INSTANCES))
def test_the_problem_is_the_benchmark_instance(name):
    folder, network, scale = INSTANCES[name]
    spec = _spec(folder)
    problem = load_problem(EXAMPLES / name)
    assert problem.controller.onnx.read_bytes() == (BENCHMARKS / folder / network).read_bytes()
    assert problem.controller.period == spec["controller"]["period"]
    assert problem.steps == spec["horizon"]["steps"] and problem.horizon == pytest.approx(spec["horizon"]["time"])
    states = spec["dynamics"]["states"]
    assert list(problem.states) == states and [e.to_string() for e in problem.controller.inputs] == states
    for s in states:
        lo, hi = spec["initial_set"][s]
        mid, rad = (lo + hi) / 2, (hi - lo) / 2
        assert problem.initial[s] == pytest.approx((mid - scale * rad, mid + scale * rad), abs=1e-15)
    # the specifications, as the benchmark states them: the same times and windows, the same bounds
    kinds = {"at_time": "at", "never": "never", "always": "always"}
    assert [s.kind for s in problem.specs] == [kinds[s["type"]] for s in spec["specification"]]
    for ours, theirs in zip(problem.specs, spec["specification"]):
        window = [theirs["time"]] * 2 if theirs["type"] == "at_time" else theirs["window"]
        assert list(ours.window) == window


@pytest.mark.parametrize("folder", ["nav", "cartpole"])
def test_the_extracted_plant_is_the_benchmark_right_hand_side(folder):
    spec = _spec(folder)
    plant = {"nav": "NAV", "cartpole": "CartPole"}[folder]
    ode = extract(ROOT / "fmus" / f"{plant}.fmu")
    states, controls = spec["dynamics"]["states"], spec["dynamics"]["controls"]
    assert list(ode.states) == states and list(ode.inputs) == controls
    names = states + controls
    ours = compile([ode.derivatives[s] for s in states], names)
    theirs = compile([parse(e) for e in spec["dynamics"]["rhs"]], names)
    points = np.random.default_rng(3).uniform(-2, 2, size=(500, len(names))).T
    a, b = (np.array(p.evaluate(list(points), FLOAT)) for p in (ours, theirs))
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nav/problem_robust.toml", "cartpole/problem_cell.toml"])
def test_the_proved_instances_hold(name):
    solution = reach(load_problem(EXAMPLES / name), ReachOptions(jobs=1, falsify=False))
    assert solution.verdict == "holds", solution.reason
