"""Every example problem loads against its FMU and network, and translates a benchmark instance faithfully."""

import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fmireach.expr import compile, parse
from fmireach.fmu.simulate import OnnxController
from fmireach.reach.problem import load_problem

REPO = Path(__file__).parents[2]
EXAMPLES = REPO / "examples"
BENCHMARKS = Path(os.environ.get("FMIREACH_BENCHMARKS", REPO.parent / "shared" / "benchmarks"))
# the benchmark instances; examples/ode (an ODE), examples/pipeline (a CI how-to), examples/vertical_cas (a mode
# controller: networks per mode, tests/reach/test_vertical_cas.py) and the piecewise plants' examples friction_cart
# and tank_valve (tests/examples/test_piecewise_examples.py), and the 2024 benchmarks nav and cartpole
# (tests/examples/test_nav_cartpole.py: instances whose verdicts are not all known) are tested on their own
FILES = sorted(p for p in EXAMPLES.glob("*/problem*.toml")
               if p.parent.name not in ("ode", "pipeline", "vertical_cas", "friction_cart", "tank_valve", "nav",
                                        "cartpole"))
FOLDERS = sorted({p.parent.name for p in FILES})


def benchmark(folder: str) -> dict:
    path = BENCHMARKS / folder / "spec.toml"
    if not path.is_file():
        pytest.skip(f"compares the examples with the ARCH-COMP benchmark definitions at {BENCHMARKS}, "
                    "data outside the repository (set FMIREACH_BENCHMARKS)")
    return tomllib.loads(path.read_text())


def test_there_are_examples():
    assert len(FOLDERS) == 9 and len(FILES) == 23


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_example_loads_with_model_description_and_network(path):
    problem = load_problem(path)
    info = problem.model_info
    OnnxController(problem.controller.onnx)  # the network loads in onnxruntime too, which simulates it
    assert problem.expect in ("holds", "violated")
    assert problem.fmu.parent == (REPO / "fmus").resolve()
    assert problem.controller.onnx.parent == path.parent.resolve()
    assert set(problem.initial) == set(info.states)
    driven = set(problem.controller.outputs)
    assert driven | set(problem.inputs) == set(info.inputs) and not driven & set(problem.inputs)
    assert problem.specs and problem.steps * problem.controller.period == pytest.approx(problem.horizon)
    assert path.name in (path.parent / "README.md").read_text()
    assert f"{path.parent.name}/{path.name}" in (EXAMPLES / "README.md").read_text()


def _instances(spec: dict) -> list[dict]:
    base = spec["controller"]
    out = []
    for inst in spec["instance"]:
        out.append({"network": inst["network"], "period": inst.get("period", base["period"]),
                    "steps": inst.get("steps", spec["horizon"]["steps"]),
                    "box": inst.get("initial_box", spec["initial_set"]["box"]),
                    "specification": inst.get("specification", spec["specification"]),
                    "output": inst.get("output", base["output"]), "name": inst["name"]})
    return out


@pytest.mark.parametrize("folder", FOLDERS)
def test_every_instance_has_exactly_one_example(folder):
    spec = benchmark(folder)
    instances = _instances(spec)
    matched = []
    for path in sorted((EXAMPLES / folder).glob("problem*.toml")):
        problem = load_problem(path)
        info = problem.model_info
        box = {f"x{i + 1}": problem.initial[s] for i, s in enumerate(info.states)}
        hits = [inst["name"] for inst in instances
                if inst["network"] == problem.controller.onnx.name
                and inst["period"] == problem.controller.period and inst["steps"] == problem.steps
                and all(tuple(map(float, inst["box"][k])) == box[k] for k in box)
                and _same_specification(problem, info, spec, inst)]
        assert len(hits) >= 1, f"{path.name} matches no instance of {folder}/spec.toml"
        matched.append(hits)
    names = {inst["name"] for inst in instances}
    assert len(matched) == len(names)
    assert set().union(*map(set, matched)) == names
    for inst in instances:
        copy = EXAMPLES / folder / inst["network"]
        assert copy.read_bytes() == (BENCHMARKS / folder / inst["network"]).read_bytes()


def _same_specification(problem, info, spec, inst) -> bool:
    """Return whether the problem's specs are the instance's: same kinds and windows, same verdict at sampled points."""
    rng = np.random.default_rng(0)
    names = [f"x{i + 1}" for i in range(len(info.states))]
    params = {k: float(v) for k, v in spec["dynamics"]["parameters"].items()}
    wanted = []
    for s in inst["specification"]:
        if "box" in s:
            inside = (lambda p, b=s["box"]: np.all([(b[k][0] <= p[k]) & (p[k] <= b[k][1]) for k in b], axis=0))
        else:
            lhs, rhs = s["constraint"].split(">=")
            prog = compile([parse(f"({lhs}) - ({rhs})", set(names) | set(params)).substitute(params)], names)
            inside = (lambda p, prog=prog: prog.evaluate([p[k] for k in names])[0] >= 0)
        if s["type"] == "at_steps":
            t0, t1 = s["window"]
            count = round((t1 - t0) / inst["period"])
            wanted += [("at", (t0 + k * inst["period"],) * 2, s, inside) for k in range(count + 1)]
        else:
            kind = {"always": "always", "at_time": "at", "never": "never"}[s["type"]]
            wanted.append((kind, (s["time"],) * 2 if kind == "at" else tuple(s["window"]), s, inside))
    if len(wanted) != len(problem.specs):
        return False
    for kind, window, s, inside in wanted:
        mine = [q for q in problem.specs if q.kind == kind and np.allclose(q.window, window, rtol=0, atol=1e-12)]
        if len(mine) != 1:
            return False
        points = {}
        for k, st in zip(names, info.states):
            lo, hi = s["box"][k] if k in s.get("box", {}) else problem.initial[st]
            pad = 0.3 * (hi - lo) if k in s.get("box", {}) else 2 * (hi - lo + 1)
            points[k] = rng.uniform(lo - pad, hi + pad, 4000)
        # a trajectory resting at the point for the whole window
        values = {st: np.vstack([points[k], points[k]]) for k, st in zip(names, info.states)}
        got = mine[0].check_trajectory(list(mine[0].window), {n: values[n] for n in mine[0].variables}).satisfied
        expected = inside(points)
        assert 0 < expected.sum() < expected.size, f"{s}: sampled points do not straddle the boundary"
        if not np.array_equal(got, expected):
            return False
    return True
