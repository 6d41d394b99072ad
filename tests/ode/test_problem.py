"""reach_ode's inputs and the problem file."""

from pathlib import Path

import numpy as np
import pytest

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
