"""The reach-ode command: output, JSON report and exit codes."""

import json

import mpmath
import numpy as np

from fmireach.cli import main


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
