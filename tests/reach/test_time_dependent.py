"""Plants whose right-hand side reads ``time``: the exporter's ``time``, and verification with the time as an
internal state.

The plant is ``der(x) = -x + sin(time) (+ u)``, exported by ``fmireach export``. Open loop, the report's
segments enclose the closed form ``x(t) = x0 e^-t + (sin t - cos t + e^-t) / 2`` at sampled times with zero
slack (mpmath at 50 digits, compared exactly with the segments' floats); closed by a linear network, the
closed form of the sampled-data loop, period by period, with zero slack; closed by a tanh network, 200
simulations of the FMU binary and 200 of the extracted equations (``test_soundness._run``). The time appears
nowhere in what the run reports.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import mpmath
import numpy as np
import pytest

from fmireach import cli
from fmireach.errors import FMUError, InputError
from fmireach.fmu import export, modelica
from fmireach.reach.solution import ReachOptions, load_problem, reach
from test_corpus_verify import write_network
from test_soundness import _run

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))

FORCED = """\
model Forced "a first-order lag driven by sin(time)"
  Real x(start = 1.0);
equation
  der(x) = -x + sin(time);
end Forced;
"""

LOOP = """\
model ForcedLoop "a first-order lag driven by sin(time) and a control u"
  input Real u;
  Real x(start = 1.0);
equation
  der(x) = -x + sin(time) + u;
end ForcedLoop;
"""

OPEN = """\
name = "forced lag"
expect = "holds"
[plant]
fmu = "Forced.fmu"
[initial]
x = [0.9, 1.1]
[[spec]]
kind = "always"
during = [0, 5]
where = "x >= -0.7 and x <= 1.2"
[analysis]
horizon = 5.0
split = { x = 2 }
"""

CLOSED = """\
name = "forced lag, {network}"
expect = "holds"
[plant]
fmu = "ForcedLoop.fmu"
[controller]
onnx = "{network}.onnx"
period = 0.1
inputs = ["x"]
outputs = {{ u = "y[0]" }}
[initial]
x = [0.9, 1.1]
[[spec]]
kind = "always"
during = [0, 3]
where = "x >= -1 and x <= 1.5"
[analysis]
steps = 30
"""

#: y = W x + b, the linear network of the closed form.
LINEAR_W, LINEAR_B = -0.5, 0.2
#: y = W2 tanh(W1 x + b1) + b2
TANH = ([[1.5], [-0.7]], [0.2, 0.1], [[-0.4, 0.3]], [0.05])

mpmath.mp.dps = 50  # as every test module that sets it: one precision for the whole run


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Return a folder with the two plants exported, the networks and the problem files."""
    d = tmp_path_factory.mktemp("time")
    for name, text in (("Forced", FORCED), ("ForcedLoop", LOOP)):
        export.export(modelica.parse(text, f"{name}.mo"), d / f"{name}.fmu")
    _write_gemm(d / "linear.onnx", LINEAR_W, LINEAR_B)
    write_network(d / "tanh.onnx", *TANH)
    (d / "open.toml").write_text(OPEN)
    for network in ("linear", "tanh"):
        (d / f"{network}.toml").write_text(CLOSED.format(network=network))
    return d


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))


def _write_gemm(path: Path, w: float, b: float) -> None:
    """Write the float64 one-Gemm network ``y = w x + b`` as ONNX."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    inits = [numpy_helper.from_array(np.array([[w]]), "W"), numpy_helper.from_array(np.array([b]), "b")]
    graph = helper.make_graph([helper.make_node("Gemm", ["x", "W", "b"], ["y"], transB=1)], "controller",
                              [helper.make_tensor_value_info("x", TensorProto.DOUBLE, [1, 1])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, [1, 1])], inits)
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), path)


# -- the exporter's time ---------------------------------------------------------------------------


def test_the_modelica_subset_reads_time_and_the_c_uses_the_instance_time():
    model = modelica.parse(FORCED)
    assert modelica.names(model.derivatives["x"]) == {"x", "time"}
    assert model.rhs({"x": 0.5}, {}, time=2.0) == {"x": -0.5 + np.sin(2.0)}
    assert "M(der_x) = ((-M(x)) + sin(comp->time));" in export.generate_sources(model)["model.c"]


@pytest.mark.parametrize("text, match", [
    ("model M Real x; Real time; equation der(x) = x; time = 1; end M;", "'time' is reserved"),
    ("model M Real x; equation der(x) = x; time = 1; end M;", "'time' is the independent variable"),
    ("model M Real x; equation der(x) = x; der(time) = 1; end M;", "'time' is the independent variable"),
    ("model M Real x; equation der(x) = timer; end M;", "unknown variable 'timer'"),
])
def test_time_is_read_only(text, match):
    with pytest.raises(InputError, match=match):
        modelica.parse(text)


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_binary_and_the_extracted_equation_read_the_time(tmp_path, version):
    from fmpy import extract as unzip

    from fmireach.fmu import read_model_description
    from fmireach.fmu.extract import extract
    from fmireach.fmu.extract.crosscheck import _Binary

    path = export.export(modelica.parse(FORCED), tmp_path / "Forced.fmu", version)
    info = read_model_description(path)
    ode = extract(path)
    assert info.states == ("x",) and ode.derivatives["x"].variables() == {"x", "time"}
    binary = _Binary(Path(unzip(str(path), str(tmp_path / "unzipped"))), info, {})
    for t in (0.0, 0.75, 2.5, 40.0):
        assert binary.derivatives(t, np.array([0.25]), {})[0] == -0.25 + np.sin(t)


# -- open loop against the closed form -------------------------------------------------------------


def _open_closed_form(x0, t):
    t = mpmath.mpf(t)
    return mpmath.mpf(x0) * mpmath.exp(-t) + (mpmath.sin(t) - mpmath.cos(t) + mpmath.exp(-t)) / 2


def _unforced(x0, t):
    return mpmath.mpf(x0) * mpmath.exp(-mpmath.mpf(t))


def _enclosed(segments, boxes, x0, solution, times_per_segment=9):
    """Return the (time, value, segment) where the closed form ``solution(x0, t)`` leaves a segment of x0's cell."""
    cells = {b["cell"] for b in boxes if b["lo"][0] <= x0 <= b["hi"][0]}
    assert cells
    out = []
    for s in segments:
        if s["cell"] not in cells:
            continue
        t0, t1 = s["t"]
        for t in np.linspace(t0, t1, times_per_segment):
            v = solution(x0, float(t))
            if not (s["lo"][0] <= v <= s["hi"][0]):
                out.append((float(t), v, s))
    return out


def test_open_loop_segments_enclose_the_closed_form_and_show_no_time(folder, tmp_path):
    report = tmp_path / "open.json"
    assert cli.main(["verify", str(folder / "open.toml"), "--jobs", "1", "--report", str(report)]) == 0
    r = json.loads(report.read_text())
    assert r["verdict"] == "holds" and r["states"] == ["x"] and r["cells"] == 2
    assert all(len(b["lo"]) == len(b["hi"]) == 1 for b in r["cell_boxes"])
    assert all(len(s["lo"]) == len(s["hi"]) == 1 for s in r["segments"])
    for cell in (0, 1):
        ends = [s["t"] for s in r["segments"] if s["cell"] == cell]
        assert ends[0][0] == 0.0 and ends[-1][1] == 5.0
    starts = np.linspace(0.9, 1.1, 9)
    for x0 in starts:
        assert not _enclosed(r["segments"], r["cell_boxes"], float(x0), _open_closed_form)
    # the forcing matters: the unforced solution leaves the segments, so the check above can fail
    assert _enclosed(r["segments"], r["cell_boxes"], 1.0, _unforced)
    # and the tube is tight: at t = 5 the hull is within 0.02 of the closed form's range
    last = [s for s in r["segments"] if s["t"][1] == 5.0]
    lo, hi = min(s["lo"][0] for s in last), max(s["hi"][0] for s in last)
    assert float(_open_closed_form(0.9, 5.0)) - lo < 0.02 and hi - float(_open_closed_form(1.1, 5.0)) < 0.02


def test_open_loop_cells_split_and_sensitivities_are_over_the_states(folder):
    solution = reach(load_problem(folder / "open.toml"), ReachOptions(jobs=1, falsify=False))
    assert solution.states == ("x",) and solution.verdict == "holds"
    for cell, result in solution.cells:
        assert len(cell.lo) == 1 and len(result.sensitivity) == 1
        assert all(len(lo) == 1 for _, _, lo, _ in result.segments)


# -- closed loops ----------------------------------------------------------------------------------


def _loop_closed_form(x0, t, period=0.1):
    """Return x(t) of x' = -x + sin t + u_k, u_k = W x(t_k) + b held over [t_k, t_k+1), t_k = k * period (floats)."""
    t = mpmath.mpf(t)
    x, k = mpmath.mpf(x0), 0
    while True:
        tk = mpmath.mpf(k * period)
        u = LINEAR_W * x + LINEAR_B
        a = x - u - (mpmath.sin(tk) - mpmath.cos(tk)) / 2

        def at(s):
            return a * mpmath.exp(-(s - tk)) + u + (mpmath.sin(s) - mpmath.cos(s)) / 2
        end = mpmath.mpf((k + 1) * period)
        if t <= end:
            return at(t)
        x, k = at(end), k + 1


def test_closed_loop_segments_enclose_the_sampled_data_closed_form(folder):
    solution = reach(load_problem(folder / "linear.toml"), ReachOptions(jobs=1, falsify=False))
    assert solution.verdict == "holds" and solution.states == ("x",)
    segments = solution.segments
    assert segments[-1]["t"][1] == 3.0
    boxes = [{"cell": i, "lo": c.lo, "hi": c.hi} for i, (c, _) in enumerate(solution.cells)]
    for x0 in np.linspace(0.9, 1.1, 5):
        assert not _enclosed(segments, boxes, float(x0), _loop_closed_form, times_per_segment=5)
    # the controls the report keeps are those of the closed form: u_0 = W x0 + b over the initial box
    lo, hi = solution.control_sets[0]["lo"][0], solution.control_sets[0]["hi"][0]
    assert lo <= LINEAR_W * 1.1 + LINEAR_B and LINEAR_W * 0.9 + LINEAR_B <= hi


def test_closed_loop_encloses_the_fmu_binary(folder):
    solution = _run(folder / "tanh.toml")
    assert solution.verdict == "holds" and solution.states == ("x",)
    assert all(r.segments[-1][1] == 3.0 for _, r in solution.cells)


# -- what stays refused ----------------------------------------------------------------------------


def test_time_in_conditions_and_controller_inputs_is_refused(folder, tmp_path):
    from fmireach.errors import ProblemFileError

    where = tmp_path / "where.toml"
    where.write_text(OPEN.replace('fmu = "Forced.fmu"', f'fmu = "{folder / "Forced.fmu"}"')
                     .replace('where = "x >= -0.7 and x <= 1.2"', 'where = "x <= 1.2 + time"'))
    with pytest.raises(ProblemFileError, match="'time' is the independent variable"):
        load_problem(where)
    inputs = tmp_path / "inputs.toml"
    inputs.write_text(CLOSED.format(network=folder / "tanh").replace('"ForcedLoop.fmu"',
                                                                     f'"{folder / "ForcedLoop.fmu"}"')
                      .replace('inputs = ["x"]', 'inputs = ["time"]'))
    with pytest.raises(ProblemFileError, match="controller.inputs.*'time' is the independent variable"):
        load_problem(inputs)


@pytest.mark.skipif(not (CORPUS / "OpenModelica1.13.0-dev-514_Lin2DimODE.fmu").is_file(),
                    reason=f"the corpus of real FMUs is not at {CORPUS}")
def test_time_is_refused_by_its_role_where_the_fmu_does_not_list_it(tmp_path):
    from fmireach.errors import ProblemFileError
    from fmireach.fmu import read_model_description

    fmu = CORPUS / "OpenModelica1.13.0-dev-514_Lin2DimODE.fmu"
    assert "time" not in {v.name for v in read_model_description(fmu).variables}
    path = tmp_path / "lin.toml"
    path.write_text(f'[plant]\nfmu = "{fmu}"\n[[spec]]\nkind = "always"\nduring = [0, 1]\n'
                    'where = "x1 <= 1 + time"\n[analysis]\nhorizon = 1.0\n')
    with pytest.raises(ProblemFileError, match="'time' is the independent variable of the FMU"):
        load_problem(path)


@pytest.mark.skipif(not (CORPUS / "OpenModelica1.13.0-dev.867_Mass.fmu").is_file(),
                    reason=f"the corpus of real FMUs is not at {CORPUS}")
def test_time_read_through_a_relation_stays_refused_across_its_event(tmp_path):
    """Mass reads time only in ``fstep = if time < tstep ...``: a time event at tstep = 0.1, inside the horizon."""
    from fmireach.reach.engine import Plant

    path = tmp_path / "mass.toml"
    path.write_text(f'[plant]\nfmu = "{CORPUS / "OpenModelica1.13.0-dev.867_Mass.fmu"}"\n'
                    "parameters = { tstep = 0.1 }\n"
                    "[inputs]\nf = 0.0\n[initial]\nx = 0.0\nv = 0.0\n[analysis]\nhorizon = 1.0\n")
    with pytest.raises(FMUError, match="relation 0 as decided at the last event|time event"):
        Plant(load_problem(path))
