"""examples/friction_cart and examples/tank_valve: plants with branches, saturation and tables, closed by an ONNX net.

Each controller is what its make_controller.py writes (byte for byte) and computes the law it
documents; each problem gives its expected verdict (proved, or violated with a witness that
violates on a fresh replay on the FMU binary); the plant's equations extracted from the FMU
are the piecewise ones its .mo states. The soundness suite (tests/reach/test_soundness.py, marked
slow) runs 200 FMU simulations of each problem inside its segments.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import onnxruntime
import pytest

from fmireach.expr import postorder
from fmireach.fmu.cache import ENV_CACHE_DIR
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu.simulate import OnnxController
from fmireach.reach.falsify import replay
from fmireach.reach.problem import load_problem
from fmireach.reach.solution import ReachOptions, reach

ROOT = Path(__file__).parents[2]
EXAMPLES = ROOT / "examples"
FOLDERS = ("friction_cart", "tank_valve")
PROBLEMS = [EXAMPLES / folder / name for folder in FOLDERS for name in ("problem.toml", "problem_violated.toml")]


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


def _generator(folder: str):
    spec = importlib.util.spec_from_file_location(f"make_controller_{folder}", EXAMPLES / folder / "make_controller.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("folder", FOLDERS)
def test_the_controller_is_what_its_script_writes(folder):
    assert _generator(folder).model().SerializeToString() == (EXAMPLES / folder / "controller.onnx").read_bytes()


def _network(folder: str, points: np.ndarray) -> np.ndarray:
    session = onnxruntime.InferenceSession(str(EXAMPLES / folder / "controller.onnx"))
    return session.run(None, {"x": points})[0][:, 0]


def test_the_cart_controller_is_the_saturated_pd_law():
    points = np.random.default_rng(3).uniform(-2.0, 2.0, (2000, 2))
    law = _generator("friction_cart").law(points[:, 0], points[:, 1])
    assert np.max(np.abs(_network("friction_cart", points) - law)) <= 1e-12
    assert law.min() == -3.0 and law.max() == 3.0  # both saturations are exercised


def test_the_tank_controller_fits_its_law():
    generator = _generator("tank_valve")
    points = generator.grid()
    error = np.abs(_network("tank_valve", points) - generator.law(points[:, 0], points[:, 1]))
    assert error.max() <= 0.025  # the README's figure: 0.0224 at most on the fitting grid


@pytest.mark.parametrize("path", PROBLEMS, ids=_id)
def test_the_problem_loads_against_its_fmu_and_network(path):
    problem = load_problem(path)
    OnnxController(problem.controller.onnx)
    assert problem.fmu.parent == (ROOT / "fmus").resolve()
    assert set(problem.initial) == set(problem.model_info.states)
    assert set(problem.controller.outputs) == set(problem.model_info.inputs)
    assert problem.steps * problem.controller.period == pytest.approx(problem.horizon)
    assert path.name in (path.parent / "README.md").read_text()
    assert _id(path) in (EXAMPLES / "README.md").read_text()


@pytest.mark.parametrize(("plant", "kind"), [("FrictionCart", "ite"), ("TankValve", "table")])
def test_the_extracted_equations_are_piecewise_and_match_the_binary(plant, kind):
    # the saturation's min and max, and sign(v) as ite nodes or the valves' breakpoint searches as tables
    fmu = ROOT / "fmus" / f"{plant}.fmu"
    ode = extract(fmu)
    assert {"min", "max", kind} <= {node.kind for node in postorder(ode.derivatives.values())}
    result = cross_check(fmu, ode)
    assert result.passed and result.max_rel_err == 0.0


@pytest.mark.parametrize("path", PROBLEMS, ids=_id)
def test_the_problem_gives_its_expected_verdict(path, tmp_path, monkeypatch):
    # a cache of its own: an extraction cached by an earlier fmireach of the same version would not be this one's
    monkeypatch.setenv(ENV_CACHE_DIR, str(tmp_path))
    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1))
    assert solution.verdict == problem.expect, solution.reason
    if problem.expect == "holds":
        assert all(r.segments[-1][1] == problem.horizon for _, r in solution.cells)
        return
    # the witness violates again when replayed from scratch on the FMU binary
    witness = solution.witness
    x0 = np.array([witness.initial[s] for s in problem.model_info.states])
    again = replay(problem, x0, {u: np.array(v) for u, v in witness.inputs.items()})
    assert again is not None and again.robustness < 0
