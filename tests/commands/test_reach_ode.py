"""The reach-ode command: output, JSON report and exit codes."""

import itertools
import json
from pathlib import Path

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmireach.cli import main
from fmireach.expr import FLOAT, compile, parse
from fmireach.ode.problem import load_problem


def _write(tmp_path, text):
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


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


def test_command_integrates_a_non_autonomous_ode(tmp_path, capsys):
    # x' = cos(time): x(t) = x0 + sin(t)
    p = _write(tmp_path, "name = 'forced'\n[equations]\nx = 'cos(time)'\n[initial]\nx = [0, 1]\n"
                         "[analysis]\nt_end = 2.0\n")
    report = tmp_path / "r.json"
    assert main(["reach-ode", str(p), "--report", str(report)]) == 0
    out = capsys.readouterr().out
    assert "forced: status ok" in out and "x(t = 2) in [" in out and "time" not in out
    data = json.loads(report.read_text())
    assert data["states"] == ["x"] and len(data["final"]["lo"]) == 1
    assert all(len(s["lo"]) == 1 for s in data["segments"])
    lo, hi = data["final"]["lo"][0], data["final"]["hi"][0]
    assert mpmath.mpf(lo) <= mpmath.sin(2) and mpmath.sin(2) + 1 <= mpmath.mpf(hi) and hi - lo < 1 + 1e-6


ODE_EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "ode").glob("*.toml"))


@pytest.mark.parametrize("path", ODE_EXAMPLES, ids=lambda p: p.name)
def test_every_ode_example_finishes_and_its_final_box_holds_accurate_solutions(path, tmp_path):
    """Each examples/ode file reaches its horizon (exit 0); DOP853 solutions from the box's corners and centre end
    inside the final box (their error, below 1e-9 at rtol 1e-12, is the only slack)."""
    report = tmp_path / "r.json"
    assert main(["reach-ode", str(path), "--report", str(report)]) == 0
    final = json.loads(report.read_text())["final"]
    spec = load_problem(path)
    states = list(spec["equations"])
    params = {k: (v if isinstance(v, (int, float)) else v[0]) for k, v in (spec["parameters"] or {}).items()}
    program = compile([parse(spec["equations"][s]).substitute(params) for s in states], states + ["time"])
    boxes = [spec["initial"][s] if isinstance(spec["initial"][s], list) else [spec["initial"][s]] * 2 for s in states]
    starts = [list(c) for c in itertools.product(*boxes)] + [[(lo + hi) / 2 for lo, hi in boxes]]
    for x0 in starts:
        sol = solve_ivp(lambda t, x: [float(v) for v in program.evaluate(list(x) + [t], FLOAT)],
                        (0.0, spec["t_end"]), x0, method="DOP853", rtol=1e-12, atol=1e-13)
        for i, v in enumerate(sol.y[:, -1]):
            assert final["lo"][i] - 1e-9 <= v <= final["hi"][i] + 1e-9, (path.name, x0, states[i], v)
