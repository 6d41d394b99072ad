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


def test_unknown_names_and_piecewise_constant_functions_are_refused():
    with pytest.raises(ExpressionError, match="unknown name"):
        reach_ode({"x": "-k*x"}, {"x": (0, 1)}, 1.0)
    with pytest.raises(ExpressionError, match="floor"):
        reach_ode({"x": "floor(x)"}, {"x": (0, 1)}, 1.0)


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
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n[analysis]\nt_end = 1\norder_q = 0\n",
     r"p\.toml: analysis\.order_q = 0: expected an integer in 1\.\.20$"),
    ("[equations]\nx = '-x'\n[initial]\nx = [0, 1]\n[analysis]\nt_end = 1\nmin_step = 2\nmax_step = 1\n",
     r"p\.toml: analysis\.min_step = 2: expected a positive number not above max_step$"),
])
def test_problem_file_errors_name_the_file_and_key(tmp_path, text, match):
    with pytest.raises(ProblemFileError, match=match):
        load_problem(_write(tmp_path, text))


def test_a_non_autonomous_ode_reads_time_and_reports_only_its_states():
    import mpmath

    # x' = -k x + sin(time), k uncertain: x(t) = (x0 - c) e^-kt + (k sin t - cos t) / (1 + k^2), c = -1 / (1 + k^2)
    pipe = reach_ode({"x": "-k*x + sin(time)"}, {"x": (0.5, 1.5)}, 3.0, parameters={"k": (0.8, 1.2)})
    assert pipe.status == "ok", pipe.reason
    assert pipe.states == ("x",) and all(s.lo.shape == (1,) for s in pipe.segments)
    # domain variables: x and k; the time is a point
    assert pipe.final.nvars == 2
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 5):
            t = mpmath.mpf(t)
            for x0 in (0.5, 1.0, 1.5):
                for k in (0.8, 1.0, 1.2):
                    k = mpmath.mpf(k)
                    c = -1 / (1 + k**2)
                    exact = (x0 - c) * mpmath.exp(-k * t) + (k * mpmath.sin(t) - mpmath.cos(t)) / (1 + k**2)
                    assert mpmath.mpf(seg.lo[0]) <= exact <= mpmath.mpf(seg.hi[0])


@pytest.mark.parametrize("equations, initial, parameters", [
    ({"time": "1", "x": "time"}, {"time": 0, "x": 0}, None),
    ({"x": "-time*x"}, {"x": 1}, {"time": 2.0}),
])
def test_time_is_not_a_state_or_parameter_name(equations, initial, parameters):
    with pytest.raises(InputError, match="'time' is the independent variable"):
        reach_ode(equations, initial, 1.0, parameters=parameters)


def test_the_forced_example_encloses_reference_trajectories():
    from ode_reference import check_flowpipe, sample_box

    spec = load_problem(EXAMPLE.with_name("forced_duffing.toml"))
    spec.pop("name")
    pipe = reach_ode(**spec)
    assert pipe.status == "ok", pipe.reason
    assert pipe.segments[-1].t[1] == spec["t_end"]
    points = sample_box([v[0] for v in spec["initial"].values()], [v[1] for v in spec["initial"].values()], 30)
    assert check_flowpipe(pipe, spec["equations"], points, parameters=spec["parameters"]) > 0
