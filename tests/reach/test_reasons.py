"""Unknown verdicts that say what to do: the spec, the margin, a suggestion that, followed once, proves it.

The plant is a user's own: a Van der Pol oscillator written in the exporter's
Modelica subset and exported here, with a linear feedback ``u = -x - 2 y`` as a
float64 Gemm built with ``onnx.helper``. From ``x in [0.7, 1.3], y in [-0.3,
0.3]`` the loop keeps ``x >= -0.5`` over two seconds (simulations reach about
-0.21), but one cell's enclosure crosses the bound at t ~ 1.54: unknown.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from fmireach import cli
from fmireach.expr import parse_condition
from fmireach.reach.solution import ReachOptions, load_problem, reach
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, Spec

onnx = pytest.importorskip("onnx")

MODEL = """model VanDerPol "Van der Pol oscillator driven by a force"
  parameter Real mu = 1.0 "damping";
  input Real u(start = 0.0) "force (controller)";
  Real x(start = 1.0) "position";
  Real y(start = 0.0) "velocity";
equation
  der(x) = y;
  der(y) = mu*(1 - x^2)*y - x + u;
end VanDerPol;
"""

PROBLEM = """name = "Van der Pol, linear feedback"
[plant]
fmu = "VanDerPol.fmu"
[controller]
onnx = "feedback.onnx"
period = 0.1
inputs = ["x", "y"]
outputs = { u = "y[0]" }
[initial]
x = [0.7, 1.3]
y = [-0.3, 0.3]
[[spec]]
kind = "always"
during = [0, 2]
where = "x >= -0.5"
[analysis]
steps = 20
"""


@pytest.fixture(scope="module")
def plant(tmp_path_factory) -> Path:
    """Return a directory with the exported Van der Pol FMU and the feedback network."""
    from onnx import TensorProto, helper, numpy_helper

    d = tmp_path_factory.mktemp("vdp")
    (d / "VanDerPol.mo").write_text(MODEL)
    assert cli.main(["export", str(d / "VanDerPol.mo"), "-o", str(d / "VanDerPol.fmu")]) == 0
    graph = helper.make_graph(
        [helper.make_node("Gemm", ["x", "W", "b"], ["y"])], "feedback",
        [helper.make_tensor_value_info("x", TensorProto.DOUBLE, [1, 2])],
        [helper.make_tensor_value_info("y", TensorProto.DOUBLE, [1, 1])],
        [numpy_helper.from_array(np.array([[-1.0], [-2.0]]), "W"), numpy_helper.from_array(np.zeros(1), "b")])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    onnx.checker.check_model(model)
    onnx.save(model, str(d / "feedback.onnx"))
    return d


def _problem(directory: Path, name: str, text: str) -> Path:
    path = directory / name
    path.write_text(text)
    return path


def test_an_unknown_verdict_names_the_spec_the_margin_and_a_suggestion_that_proves_it(plant, capsys):
    path = _problem(plant, "problem.toml", PROBLEM)
    report = plant / "report.json"
    assert cli.main(["verify", str(path), "--jobs", "1", "--report", str(report)]) == 3
    out = capsys.readouterr().out.splitlines()
    reason, suggestion = out[1].strip(), out[2].strip()
    assert "for spec[0] (always during [0, 2]: x >= -0.5)" in reason
    m = re.search(r"undecided on \[([\d.]+), ([\d.]+)\] .*: the enclosure of x \+ 0\.5 there is "
                  r"\[(-[\d.e-]+), ([\d.e-]+)\] \(width ([\d.e-]+)\); it must be >= 0 and reaches ([\d.e-]+) "
                  r"across it \(([\d.]+)% of the width\)$", reason)
    assert m, reason
    t0, t1, lo, hi, width, crossing, percent = map(float, m.groups())
    assert 0 <= t0 < t1 <= 2 and lo < 0 < hi and width == pytest.approx(hi - lo, rel=1e-2)
    assert crossing == pytest.approx(-lo, rel=1e-3) and percent == pytest.approx(100 * crossing / width, abs=0.1)
    e = json.loads(report.read_text())["explanation"]
    assert e["spec"] == "spec[0]" and e["time"][0] == pytest.approx(t0, rel=1e-5) and e["time"][1] <= 2
    assert e["enclosure"][0] < 0 < e["enclosure"][1] and e["crossing"] == -e["enclosure"][0]
    assert e["width"] == e["enclosure"][1] - e["enclosure"][0] and e["relation"] == ">=" and e["bound"] == 0
    assert e["dominant"] in ("initial set", "integration remainder") and e["cells"]["unknown"] == 1
    assert sum(e["shares"][k] for k in ("initial set", "remainders")) == pytest.approx(1.0)
    first = e["suggestions"][0]
    assert first["knob"] == "split" and first["value"] == {"x": 2}
    assert suggestion == f"try: {first['text']}"
    # followed once, exactly as printed
    written = re.match(r"try: (split = \{ [^}]* \}) in \[analysis\]", suggestion).group(1)
    split = _problem(plant, "split.toml", PROBLEM.replace("steps = 20", f"steps = 20\n{written}"))
    assert cli.main(["verify", str(split), "--jobs", "1"]) == 0
    assert capsys.readouterr().out.startswith("Van der Pol, linear feedback: holds (2 cells")
    # the refinement it names instead proves it too
    more = next(s for s in e["suggestions"] if s["knob"] == "max_cells")
    assert more["text"].startswith(f"--max-cells {more['value']} ")
    assert cli.main(["verify", str(path), "--jobs", "1", "--max-cells", str(more["value"])]) == 0


def test_a_named_spec_is_named_and_refinement_that_runs_out_says_how_many_cells_and_where(plant):
    text = PROBLEM.replace('where = "x >= -0.5"', 'where = "x >= -0.25"\nname = "no undershoot"')
    p = load_problem(_problem(plant, "named.toml", text))
    s = reach(p, ReachOptions(jobs=1, max_cells=4))
    assert s.verdict == UNKNOWN and len(s.cells) == 4
    assert "for 'no undershoot': the enclosure of x + 0.25 there is" in s.reason
    e = s.explanation
    assert e["spec"] == "no undershoot" and e["cells"]["total"] == 4
    unknown = [c for c, r in s.cells if r.status != HOLDS]
    assert e["cells"]["unknown"] == len(unknown)
    assert e["cells"]["lo"] == np.min([c.lo for c in unknown], axis=0).tolist()
    first = e["suggestions"][0]
    assert first["knob"] == "max_cells" and first["value"] > 4
    assert f"refinement ran out of cells: {len(unknown)} of 4 ended unknown (x in [" in first["text"]


def _statuses(plant, kind: str, when: str, where: str, steps: str = "period = 0.1", horizon: str = "steps = 20"):
    text = PROBLEM.replace('kind = "always"\nduring = [0, 2]', f'kind = "{kind}"\n{when}')
    text = text.replace('"x >= -0.5"', f'"{where}"').replace("period = 0.1", steps).replace("steps = 20", horizon)
    s = reach(load_problem(_problem(plant, f"{kind}.toml", text)), ReachOptions(jobs=1, falsify=False))
    return [r.status for _, r in s.cells], s


@pytest.mark.parametrize("where, status", [("x >= 0.3", HOLDS), ("x >= 1.0", UNKNOWN), ("x >= 1.25", VIOLATED)])
@pytest.mark.parametrize("steps, horizon, t", [("period = 0.1", "steps = 20", 0.5),
                                               # 15 * 0.03 rounds below 0.45: the last period reaches it
                                               ("period = 0.03", "steps = 15", 0.45)])
def test_a_window_of_one_time_equals_at_that_time(plant, where, status, steps, horizon, t):
    at, _ = _statuses(plant, "at", f"time = {t}", where, steps, horizon)
    assert at == [status]  # the flowpipe proves, leaves undecided or refutes it (no simulations)
    for kind in ("always", "eventually", "never"):
        ours, s = _statuses(plant, kind, f"during = [{t}, {t}]", where, steps, horizon)
        expected = [{HOLDS: VIOLATED, VIOLATED: HOLDS}.get(a, a) for a in at] if kind == "never" else at
        assert ours == expected, (kind, s.reason)
        assert "does not cover" not in s.reason


def test_an_eventually_reason_points_inside_its_window(plant):
    _, s = _statuses(plant, "eventually", "during = [1, 2]", "x <= -0.3")
    assert s.verdict == UNKNOWN
    m = re.search(r"undecided on \[([\d.]+), ([\d.]+)\]", s.reason)
    assert m and 1 <= float(m.group(1)) < float(m.group(2)) <= 2 and 1 <= s.time <= 2
    e = s.explanation
    assert e["text"] == "eventually during [1, 2]: x <= -0.3" and 1 <= e["time"][0] < e["time"][1] <= 2


def test_a_flowpipe_that_stops_is_explained_with_smaller_cells_that_reach_further(plant):
    # a stiff oscillator (mu = 5) from a wide box: no step can be proved after about 0.07 s
    text = PROBLEM.replace('fmu = "VanDerPol.fmu"', 'fmu = "VanDerPol.fmu"\nparameters = { mu = 5 }')
    text = text.replace("[0.7, 1.3]", "[0.0, 3.0]").replace("[-0.3, 0.3]", "[-3, 3]")
    text = text.replace("during = [0, 2]", "during = [0, 0.1]").replace("steps = 20", "steps = 1\nmin_step = 0.001")
    s = reach(load_problem(_problem(plant, "stiff.toml", text)), ReachOptions(jobs=1, falsify=False))
    e = s.explanation
    assert s.verdict == UNKNOWN and "no step of at least min_step = 0.001 could be validated" in e["text"]
    assert e["spec"] is None and e["enclosure"] is None and e["time"] == [s.time, s.time]
    first = e["suggestions"][0]
    assert first["knob"] == "split" and list(first["value"].values()) == [2]
    written = ", ".join(f"{k} = {v}" for k, v in first["value"].items())
    halves = text.replace("steps = 1", f"steps = 1\nsplit = {{ {written} }}")
    later = reach(load_problem(_problem(plant, "stiff_split.toml", halves)), ReachOptions(jobs=1, falsify=False))
    assert later.verdict == UNKNOWN and later.time > s.time


def _network(directory: Path, name: str, relu: bool):
    """Return a 2-2-1 float64 network: Gemm, Relu when asked, Gemm."""
    from onnx import TensorProto, helper, numpy_helper

    from fmireach.nn import load

    nodes = [helper.make_node("Gemm", ["x", "W1", "b1"], ["h"])]
    nodes += [helper.make_node("Relu", ["h"], ["r"]), helper.make_node("Gemm", ["r", "W2", "b2"], ["y"])] if relu \
        else [helper.make_node("Gemm", ["h", "W2", "b2"], ["y"])]
    weights = {"W1": np.array([[1.0, -1.0], [0.5, 1.0]]), "b1": np.zeros(2), "W2": np.array([[1.0], [2.0]]),
               "b2": np.zeros(1)}
    graph = helper.make_graph(nodes, name, [helper.make_tensor_value_info("x", TensorProto.DOUBLE, [1, 2])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, [1, 1])],
                              [numpy_helper.from_array(v, k) for k, v in weights.items()])
    path = directory / f"{name}.onnx"
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]), str(path))
    return load(path)


def test_the_network_relaxation_is_told_from_the_input_generators(tmp_path):
    from fmireach.reach.reasons import relaxation_share
    from fmireach.sets import Zonotope

    z = Zonotope([0.3, 0.2], 0.1 * np.eye(2))
    # an affine network adds only the bound of its own rounding
    assert relaxation_share(_network(tmp_path, "affine", relu=False), z) < 1e-12
    # h = (x + y / 2, y - x): the second ReLU is undecided on [-0.3, 0.1]; its DeepZ relaxation (slope 1/4,
    # offset and new generator 3/80) reaches the output with weight 2: 0.075 of the output's 0.05 + 0.1 + 0.075
    relu = _network(tmp_path, "relu", relu=True)
    assert relaxation_share(relu, z) == pytest.approx(1 / 3, abs=1e-12)
    # where both neurons are active the ReLU is exact again
    assert relaxation_share(relu, Zonotope([10.0, 12.0], 0.1 * np.eye(2))) < 1e-12


def test_the_dominant_cause_orders_the_suggestions():
    from fmireach.reach.problem import AnalysisOptions
    from fmireach.reach.reasons import explain

    s = Spec("always", (0.0, 1.0), parse_condition("x >= 0").inequalities, "x >= 0")
    check = s.check_segment((0.0, 1.0), hull={"x": (-0.1, 1.9)})
    # centre 0.9, linear part 0.2 (slack 0.7), the rest 0.8: two pieces along x
    shares = {"initial set": 0.3, "linear": 0.2, "carried": 0.4, "remainder": 0.3, "centre": 0.9,
              "states": {"x": 0.25, "y": 0.05}}
    a = AnalysisOptions()
    e = explain(s, 0, check, shares, 0.9, a, 1, {"x": 0.0, "y": 0.0})
    assert e["dominant"] == "network relaxation" and e["shares"]["remainders"] == pytest.approx(0.7)
    assert [k["knob"] for k in e["suggestions"]] == ["network_pieces", "split", "max_cells", "space_order"]
    assert e["suggestions"][0]["value"] == 2 * a.network_pieces and e["suggestions"][1]["value"] == {"x": 2}
    e = explain(s, 0, check, shares, 0.1, a, 1, {"x": 0.0, "y": 0.3})
    assert e["dominant"] == "integration remainder"
    assert [k["knob"] for k in e["suggestions"]] == ["split", "max_cells", "space_order", "taylor_order",
                                                     "network_pieces"]
    assert e["suggestions"][0]["value"] == {"y": 2}  # the split scores name the side, as refinement bisects it
    # the linear part alone crosses: no split is offered
    e = explain(s, 0, check, dict(shares, centre=0.1), None, a)
    assert [k["knob"] for k in e["suggestions"]] == ["space_order", "taylor_order"]


def test_a_diverging_enclosure_says_which_state_grew_how_much_and_how_fast():
    from fmireach.reach.reasons import divergence

    # b's width doubles every 0.1 s from t = 1 (after narrowing to 1e-3), a's stays at 0.5
    segs = [(0.1 * i, 0.1 * (i + 1), [0.0, 0.0], [0.5, 0.01 * 2.0 ** max(i - 10, -3.3)]) for i in range(25)]
    text = divergence(("a", "b"), segs)
    assert text is not None and "the width of b grew from" in text
    ratio = segs[-1][3][1] / min(s[3][1] for s in segs[:-1])
    assert f"x{ratio:.3g}" in text and "at t = 0.7 " in text  # the growth starts after the last narrowest
    doubling = float(re.search(r"doubling every ([0-9.e+-]+) s", text).group(1))
    assert 0.09 <= doubling <= 0.11
    assert divergence(("a", "b"), [(0.1 * i, 0.1 * (i + 1), [0.0, 0.0], [0.5, 1.0 + i]) for i in range(25)]) is None


def test_max_steps_is_a_setting_and_its_limit_ends_the_cell_as_unknown(plant):
    text = PROBLEM.replace("steps = 20", "steps = 20\nmax_steps = 3")
    s = reach(load_problem(_problem(plant, "few_steps.toml", text)), ReachOptions(jobs=1, falsify=False))
    assert s.verdict == UNKNOWN and "the step limit max_steps = 3 was reached" in s.reason
    assert s.settings["max_steps"] == 3
    assert "max_steps" not in reach(load_problem(_problem(plant, "default_steps.toml", PROBLEM)),
                                    ReachOptions(jobs=1, falsify=False)).settings
