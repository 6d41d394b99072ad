"""``fmireach verify``: verdicts and exit codes (0 / 1 / 3 / 2 / 4), the JSON report of docs/reference.md, atomic writes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from fmireach import cli
from fmireach.reach import report
from fmireach.reach.cells import Cell
from fmireach.reach.engine import CellResult
from fmireach.reach.solution import Solution, load_problem
from fmireach.sets import Tube

ROOT = Path(__file__).parents[2]
TORA_H = ROOT / "examples" / "tora_heterogeneous" / "problem.toml"
PENDULUM_VIOLATED = ROOT / "examples" / "single_pendulum" / "problem_2021-2023.toml"
KEYS = {"fmireach_version", "problem", "verdict", "reason", "elapsed_s", "states", "controls", "cells",
        "segments", "control_sets", "witness", "settings"}


def _variant(tmp_path: Path, source: Path, old: str, new: str) -> Path:
    """Return a copy of an example problem file with absolute paths and one text replaced."""
    text = source.read_text()
    assert old in text
    text = text.replace(old, new)
    text = text.replace('fmu = "../../fmus/', f'fmu = "{(ROOT / "fmus").as_posix()}/')
    text = text.replace('onnx = "', f'onnx = "{source.parent.as_posix()}/')
    path = tmp_path / source.name
    path.write_text(text)
    return path


def test_holds_exit_0_and_the_report_has_every_segment(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert cli.main(["verify", str(TORA_H), "--jobs", "1", "--report", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "holds (1 cell, " in printed and "of 1 cell:" in printed
    r = json.loads(out.read_text())
    assert KEYS <= set(r) and r["verdict"] == "holds" and r["witness"] is None
    assert r["states"] == ["x1", "x2", "x3", "x4"] and r["controls"] == ["u"] and r["cells"] == 1
    t = [s["t"] for s in r["segments"]]
    assert t[0][0] == 0.0 and t[-1][1] == 5.0
    assert all(a[1] == b[0] and a[0] < a[1] for a, b in zip(t, t[1:]))  # contiguous, in time order
    assert all(len(s["lo"]) == 4 and all(lo <= hi for lo, hi in zip(s["lo"], s["hi"])) for s in r["segments"])
    assert [c["k"] for c in r["control_sets"]] == list(range(10))
    assert r["settings"]["taylor_order"] == 8
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]  # no temporary file left behind


def test_violated_exit_1_with_a_replayed_witness(tmp_path):
    out = tmp_path / "r.json"
    assert cli.main(["verify", str(PENDULUM_VIOLATED), "--jobs", "1", "--report", str(out)]) == 1
    r = json.loads(out.read_text())
    w = r["witness"]
    assert r["verdict"] == "violated" and w["robustness"] < 0
    assert set(w["states"]) == {"theta", "omega"} and len(w["times"]) == len(w["states"]["theta"])
    theta = dict(zip(w["times"], w["states"]["theta"]))
    assert any(t >= 0.5 and not (0.0 <= v <= 1.0) for t, v in theta.items())


def test_unknown_exit_3_when_a_refutation_has_no_witness(tmp_path, capsys):
    # every reachable state misses the target, but without simulations there is no witness: never "violated"
    path = _variant(tmp_path, TORA_H, 'where = "-0.1 <= x1', 'where = "10 <= x1 and -0.1 <= x1')
    path.write_text(path.read_text().replace('expect = "holds"', ""))
    assert cli.main(["verify", str(path), "--jobs", "1", "--no-falsify"]) == 3
    out = capsys.readouterr().out
    assert "unknown" in out and "no simulation replayed" in out


def test_a_verdict_contradicting_expect_exits_5(tmp_path, capsys):
    path = _variant(tmp_path, TORA_H, 'where = "-0.1 <= x1', 'where = "10 <= x1 and -0.1 <= x1')
    assert 'expect = "holds"' in path.read_text()
    assert cli.main(["verify", str(path), "--jobs", "1", "--no-falsify"]) == 5
    assert "expected holds" in capsys.readouterr().out


def test_batch_of_problems_writes_junit_and_summary(tmp_path, capsys):
    import xml.etree.ElementTree as ET

    junit, summary = tmp_path / "j.xml", tmp_path / "s.json"
    code = cli.main(["verify", str(TORA_H), str(PENDULUM_VIOLATED), "--jobs", "1",
                     "--junit", str(junit), "--summary", str(summary)])
    assert code == 0  # both verdicts equal their expectations
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite.get("tests") == "2" and suite.get("failures") == "0"
    assert [c.get("name") for c in suite.findall("testcase")] == ["TORA heterogeneous reach-tanh", "SinglePendulum 2021-2023"]
    data = json.loads(summary.read_text())
    assert data["exit_code"] == 0 and len(data["problems"]) == 2
    assert "2 problems: 2 expected" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["verify", "missing.toml"], "missing.toml"),
    (["verify", str(TORA_H), "--jobs", "0"], "--jobs 0"),
    (["verify", str(TORA_H), "--max-cells", "0"], "--max-cells 0"),
])
def test_bad_input_exit_2_with_one_line(args, message, capsys):
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_bad_problem_key_is_named(tmp_path, capsys):
    path = _variant(tmp_path, TORA_H, "steps = 10", "steps = 10\ntaylor_ordr = 8")
    assert cli.main(["verify", str(path)]) == 2
    assert "analysis.taylor_ordr" in capsys.readouterr().err


def test_internal_error_exit_4_with_one_line(monkeypatch, capsys):
    from fmireach.reach import solution

    def broken(*args, **kwargs):
        raise RuntimeError("engine broke")

    monkeypatch.setattr(solution, "reach", broken)
    assert cli.main(["verify", str(TORA_H), "--jobs", "1"]) == 4
    err = capsys.readouterr().err.strip()
    assert "internal error" in err and "engine broke" in err and len(err.splitlines()) == 1


def test_report_is_written_atomically_and_without_non_finite_numbers(tmp_path):
    problem = load_problem(TORA_H)
    cell = Cell((0,), (0.0,) * 4, (1.0,) * 4)
    result = CellResult(cell.lo, cell.hi, "unknown", math.inf, "r", [(0.0, 0.5, [0.0] * 4, [math.inf] * 4)])
    sol = Solution(problem, "unknown", "r", math.nan, problem.states, ("u",), [(cell, result)])
    out = tmp_path / "r.json"
    out.write_text("old")
    report.write(sol, out)
    r = json.loads(out.read_text())
    assert r["time"] is None and r["segments"] == [{"cell": 0, "t": [0.0, 0.5], "lo": [0.0] * 4, "hi": [None] * 4}]
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
    with pytest.raises(Exception, match="cannot be written"):
        report.write(sol, tmp_path / "no" / "such" / "dir" / "r.json")


def test_python_api_load_problem_and_reach():
    import subprocess
    import sys

    import fmireach

    solution = fmireach.reach(fmireach.load_problem(TORA_H), fmireach.reach.ReachOptions(jobs=1, falsify=False))
    assert isinstance(solution, fmireach.reach.Solution)
    assert solution.verdict == "holds" and len(solution.segments) > 0 and len(solution.control_sets) == 10
    light = subprocess.run([sys.executable, "-c", "import fmireach, sys; print(sorted(m for m in sys.modules "
                            "if m.split('.')[0] in ('numpy', 'onnx', 'fmpy', 'scipy')))"],
                           capture_output=True, text=True, check=True)
    assert light.stdout.strip() == "[]"


def test_rerun_recording_of_verify_holds_the_tube_and_verifies(tmp_path):
    import subprocess
    import sys

    rrd, out = tmp_path / "run.rrd", tmp_path / "r.json"
    assert cli.main(["verify", str(TORA_H), "--jobs", "1", "--rerun", str(rrd), "--report", str(out)]) == 0
    assert rrd.stat().st_size > 0
    rerun = Path(sys.executable).with_name("rerun")
    if rerun.exists():
        done = subprocess.run([str(rerun), "rrd", "verify", str(rrd)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr


def _shrink_the_tube(monkeypatch):
    """Return nothing; make every solution's tube a test double shrunk to its lower ends.

    The falsifier's FMU simulations cannot lie in such a tube, so the analysis must raise the alarm.
    """
    real = Solution.tube.fget

    def shrunk(self):
        tube = real(self)
        return Tube(tube.cell, tube.t, tube.lo, tube.lo)

    monkeypatch.setattr(Solution, "tube", property(shrunk))


def test_a_simulation_outside_the_tube_stops_verify_with_exit_4(monkeypatch, capsys):
    _shrink_the_tube(monkeypatch)
    assert cli.main(["verify", str(TORA_H), "--jobs", "1"]) == 4
    err = capsys.readouterr().err
    assert "outside" in err and len(err.strip().splitlines()) == 1


def test_a_python_caller_of_reach_gets_the_containment_alarm(monkeypatch):
    import fmireach
    from fmireach.errors import SoundnessAlarm

    problem = fmireach.load_problem(TORA_H)
    solution = fmireach.reach(problem, fmireach.reach.ReachOptions(jobs=1))
    # every corner and quick sample of the falsifier was held against the tube, and lay in it
    assert solution.verdict == "holds" and solution.contained_samples > 0
    assert solution.contained_samples == solution.simulations.count * len(solution.simulations.times())
    _shrink_the_tube(monkeypatch)
    with pytest.raises(SoundnessAlarm, match="outside every reach segment"):
        fmireach.reach(problem, fmireach.reach.ReachOptions(jobs=1))


def test_baseline_of_an_identical_run_is_within_tolerance(tmp_path, capsys):
    old = tmp_path / "old.json"
    assert cli.main(["verify", str(TORA_H), "--jobs", "1", "--report", str(old)]) == 0
    assert cli.main(["verify", str(TORA_H), "--jobs", "1", "--baseline", str(old), "--tolerance", "0"]) == 0
    assert "ratio" in capsys.readouterr().out.lower()
