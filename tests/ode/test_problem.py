"""reach_ode's inputs, the problem file and the reach-ode command."""

import json
from pathlib import Path

import numpy as np
import pytest

from fmireach.cli import main
from fmireach.errors import ExpressionError, InputError, ProblemFileError
from fmireach.ode import IntegratorOptions, load_problem, reach_ode

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ode" / "van_der_pol.toml"


def test_reach_ode_exposes_states_status_and_segments():
    pipe = reach_ode({"x": "-x", "y": "x - y"}, {"x": (1, 2), "y": 0.5}, 0.5)
    assert pipe.states == ("x", "y") and pipe.status == "ok" and pipe.reason == ""
    seg = pipe.segments[-1]
    assert seg.t[1] == 0.5 and seg.lo.shape == (2,) and np.all(seg.lo <= seg.hi)
    # y starts as a point: the domain has one variable
    assert pipe.final.nvars == 1


@pytest.mark.parametrize("equations, initial, match", [
    ({"x": "-x"}, {}, "states without a box"),
    ({"x": "-x"}, {"x": (0, 1), "z": (0, 1)}, "unknown states"),
    ({"x": "-x"}, {"x": (2, 1)}, "lo <= hi"),
    ({"x": "-x"}, {"x": "wide"}, "expected a number or a pair"),
    ({}, {}, "no equations"),
])
def test_reach_ode_input_errors(equations, initial, match):
    with pytest.raises(InputError, match=match):
        reach_ode(equations, initial, 1.0)


def test_unknown_names_and_non_smooth_functions_are_refused():
    with pytest.raises(ExpressionError, match="unknown name"):
        reach_ode({"x": "-k*x"}, {"x": (0, 1)}, 1.0)
    with pytest.raises(ExpressionError, match="abs"):
        reach_ode({"x": "abs(x)"}, {"x": (0, 1)}, 1.0)


def test_options_are_checked():
    with pytest.raises(InputError, match="order_t"):
        IntegratorOptions(order_t=0)
    with pytest.raises(InputError, match="min_step"):
        IntegratorOptions(min_step=2.0, max_step=1.0)


def test_example_file_loads():
    spec = load_problem(EXAMPLE)
    assert spec["t_end"] > 0 and set(spec["equations"]) == {"x", "y"}
    assert isinstance(spec["options"], IntegratorOptions)


def _write(tmp_path, text):
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, match", [
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n", r"missing table \[analysis\]"),
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n[analysis]\n", "needs t_end"),
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n[analysis]\nt_end = 1\nstep = 2\n", "step.*unknown"),
    ("[equations]\nx = 3\n[initial]\nx = [0, 1]\n[analysis]\nt_end = 1\n", "expected an expression string"),
    ("[equations\n", "not valid TOML"),
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n[analysis]\nt_end = 1\norder_q = 0\n", "order_q"),
])
def test_problem_file_errors_name_the_file_and_key(tmp_path, text, match):
    with pytest.raises(ProblemFileError, match=match):
        load_problem(_write(tmp_path, text))


def test_command_prints_final_box_and_writes_report(tmp_path, capsys):
    p = _write(tmp_path, "name = 'decay'\n[equations]\nx = '-k*x'\n[parameters]\nk = [0.9, 1.1]\n"
                         "[initial]\nx = [1, 2]\n[analysis]\nt_end = 1.0\n")
    report = tmp_path / "r.json"
    assert main(["reach-ode", str(p), "--report", str(report)]) == 0
    out = capsys.readouterr().out
    assert "decay: status ok" in out and "x(t = 1) in [" in out
    data = json.loads(report.read_text())
    assert data["status"] == "ok" and data["states"] == ["x"]
    assert data["segments"][0]["t"][0] == 0.0 and data["segments"][-1]["t"][1] == 1.0
    lo, hi = data["final"]["lo"][0], data["final"]["hi"][0]
    assert lo <= np.exp(-1.1) and 2 * np.exp(-0.9) <= hi


def test_command_exit_codes_for_unknown_and_bad_input(tmp_path, capsys):
    blow = _write(tmp_path, "[equations]\nx = 'x**2'\n[initial]\nx = 1\n[analysis]\nt_end = 2\nmin_step = 1e-5\n")
    assert main(["reach-ode", str(blow)]) == 3
    assert "reason: at t = 0.9" in capsys.readouterr().out
    bad = _write(tmp_path, "[equations]\nx = 'x +'\n[initial]\nx = 1\n[analysis]\nt_end = 2\n")
    assert main(["reach-ode", str(bad)]) == 2
    assert str(bad) in capsys.readouterr().err


def test_taylor_model_round_trip_with_the_arithmetic_layer():
    from fmireach.ode import TMVector

    x = TMVector.from_box([1.0, -2.0, 0.5], [1.5, -1.0, 0.5], 3)
    models = x.to_taylor_models()
    back = TMVector.from_taylor_models(models)
    assert np.array_equal(back.coeffs, x.coeffs)
    assert np.array_equal(back.lo, x.lo) and np.array_equal(back.hi, x.hi)
    for m, l, h in zip(models, [1.0, -2.0, 0.5], [1.5, -1.0, 0.5]):
        b = m.bound()
        assert float(b.lo) <= l and h <= float(b.hi)
