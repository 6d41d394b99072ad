"""``fmireach compare``: tubes at every time, the worst width ratio and where, verdict changes, refusals."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fmireach import cli
from fmireach.errors import InputError
from fmireach.reach.compare import compare_reports, tube

ROOT = Path(__file__).parents[2]
PENDULUM_MO = ROOT / "fmus" / "SinglePendulum.mo"


def _report(segments, verdict="holds", states=("x", "y"), problem="p") -> dict:
    return {"problem": problem, "verdict": verdict, "states": list(states),
            "segments": [{"cell": c, "t": [t0, t1], "lo": list(lo), "hi": list(hi)} for c, t0, t1, lo, hi in segments]}


def _brute_tube(report: dict, t: float):
    """Return the hull at time t of the segments containing t, by scanning them all (None if none does)."""
    hits = [s for s in report["segments"] if s["t"][0] <= t <= s["t"][1]]
    if not hits:
        return None
    lo = [min(-np.inf if s["lo"][j] is None else s["lo"][j] for s in hits) for j in range(len(report["states"]))]
    hi = [max(np.inf if s["hi"][j] is None else s["hi"][j] for s in hits) for j in range(len(report["states"]))]
    return np.array(lo), np.array(hi)


OLD = _report([(0, 0.0, 1.0, (0, 0), (1, 2)), (0, 1.0, 2.0, (0, 0), (2, 2)),
               (1, 0.0, 2.0, (-1, 0), (0, 1))])
NEW = _report([(0, 0.0, 0.5, (0, 0), (1, 2)), (0, 0.5, 2.0, (0, 0), (1, 6))])


def test_tube_is_the_hull_of_the_segments_containing_each_time():
    t = tube(OLD, [0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    assert t.lo[:5].tolist() == [[-1, 0]] * 5
    assert t.hi[:5].tolist() == [[1, 2], [1, 2], [2, 2], [2, 2], [2, 2]]
    assert np.isnan(t.lo[5]).all() and np.isnan(t.width()[5]).all()


def test_largest_ratio_time_and_state_in_a_closed_form_case():
    c = compare_reports(OLD, NEW, tolerance=0.05)
    # new widths: x 1 everywhere, y 2 on [0, 0.5), 6 from 0.5; old: x 2 on [0, 1), 3 from 1, y 2 everywhere
    assert c.max_state == "y" and c.max_ratio == 3.0 and c.max_time == 0.5
    assert c.regression and c.exit_code == 1 and "tube of y 3 times as wide at t = 0.5" in c.reasons[0]
    i = list(c.times).index(0.25)
    assert c.ratio[i].tolist() == [0.5, 1.0]
    assert compare_reports(OLD, NEW, tolerance=2.0).exit_code == 0
    back = compare_reports(NEW, OLD)
    assert (back.max_state, back.max_ratio, back.max_time) == ("x", 3.0, 1.0)


segment = st.tuples(st.integers(0, 2), st.integers(0, 8), st.integers(1, 4), st.floats(-4, 4), st.floats(0, 3),
                    st.floats(-4, 4), st.floats(0, 3))


def _segments(raw, horizon=8):
    """Return report segments from drawn pieces, plus one cell covering [0, horizon] so every time is covered."""
    out = [(0, 0.0, float(horizon), (-5.0, -5.0), (5.0, 5.0))]
    for cell, start, length, x, dx, y, dy in raw:
        t0 = start / 2
        out.append((cell, t0, t0 + length / 2, (x, y), (x + dx, y + dy)))
    return out


@settings(max_examples=60, deadline=None)
@given(st.lists(segment, max_size=10), st.lists(segment, max_size=10), st.lists(st.floats(0, 8), max_size=20))
def test_no_time_has_a_larger_ratio_than_the_maximum_found(old_raw, new_raw, probes):
    old, new = _report(_segments(old_raw)), _report(_segments(new_raw))
    c = compare_reports(old, new)
    for t in probes + [float(s["t"][k]) for r in (old, new) for s in r["segments"] for k in (0, 1)]:
        (olo, ohi), (nlo, nhi) = _brute_tube(old, t), _brute_tube(new, t)
        ratio = (nhi - nlo) / (ohi - olo)
        assert (ratio <= c.max_ratio).all(), (t, ratio, c.max_ratio)
    (olo, ohi), (nlo, nhi) = _brute_tube(old, c.max_time), _brute_tube(new, c.max_time)
    j = ("x", "y").index(c.max_state)
    assert (nhi[j] - nlo[j]) / (ohi[j] - olo[j]) == c.max_ratio


def test_unbounded_and_degenerate_widths():
    old = _report([(0, 0.0, 1.0, (None, 1.0), (None, 1.0))])
    same = _report([(0, 0.0, 1.0, (None, 1.0), (None, 1.0))])
    wider = _report([(0, 0.0, 1.0, (0.0, 1.0), (1.0, 1.5))])
    assert compare_reports(old, same, tolerance=0).max_ratio == 1.0
    c = compare_reports(old, wider)
    assert c.ratio[0].tolist() == [0.0, np.inf] and c.max_state == "y" and c.regression


@pytest.mark.parametrize("old_v, new_v, worse", [("holds", "unknown", True), ("unknown", "violated", True),
                                                 ("holds", "violated", True), ("unknown", "holds", False),
                                                 ("violated", "violated", False)])
def test_verdict_changes(old_v, new_v, worse):
    segs = [(0, 0.0, 1.0, (0, 0), (1, 1))]
    c = compare_reports(_report(segs, old_v), _report(segs, new_v), tolerance=0)
    assert c.regression == worse
    assert (f"verdict {old_v} -> {new_v}" in c.reasons) == worse


def test_a_tube_that_stops_earlier_is_a_regression():
    old = _report([(0, 0.0, 1.0, (0, 0), (1, 1)), (0, 1.0, 2.0, (0, 0), (1, 1))])
    new = _report([(0, 0.0, 1.0, (0, 0), (1, 1))], verdict="unknown")
    c = compare_reports(old, new)
    assert c.reasons[1] == "the new tube ends at t = 1, the old one at t = 2"
    assert c.times.max() == 1.0


def test_refusals_name_what_differs(tmp_path):
    segs = [(0, 0.0, 1.0, (0, 0), (1, 1))]
    with pytest.raises(InputError, match="different problems .'p' and 'q'."):
        compare_reports(_report(segs), _report(segs, problem="q"))
    with pytest.raises(InputError, match="different states .x, y and x, z."):
        compare_reports(_report(segs), _report(segs, states=("x", "z")))
    bad = _report(segs)
    bad["segments"][0]["lo"] = [0]
    with pytest.raises(InputError, match=r"new report: segments\[0\]"):
        compare_reports(_report(segs), bad)
    with pytest.raises(InputError, match="tolerance"):
        compare_reports(_report(segs), _report(segs), tolerance=-1)
    (tmp_path / "x.json").write_text("{")
    (tmp_path / "ok.json").write_text(json.dumps(_report(segs)))
    (tmp_path / "q.json").write_text(json.dumps(_report(segs, problem="q")))
    (tmp_path / "v.json").write_text(json.dumps({**_report(segs), "verdict": "maybe"}))
    assert cli.main(["compare", str(tmp_path / "ok.json"), str(tmp_path / "x.json")]) == 2
    assert cli.main(["compare", str(tmp_path / "ok.json"), str(tmp_path / "q.json")]) == 2
    assert cli.main(["compare", str(tmp_path / "v.json"), str(tmp_path / "ok.json")]) == 2
    with pytest.raises(InputError, match="missing.json: cannot be read"):
        compare_reports(tmp_path / "missing.json", tmp_path / "ok.json")


PROBLEM = """name = "pendulum, open loop"
[plant]
fmu = "SinglePendulum.fmu"
[inputs]
T = 0.0
[initial]
theta = [0.1, 0.12]
omega = [0.0, 0.01]
[[spec]]
kind = "always"
during = [0, 1]
where = "theta <= 5"
[analysis]
horizon = 1.0
"""


@pytest.fixture(scope="module")
def reexported(tmp_path_factory):
    """Return the report paths of the plant as exported, re-run, and re-exported with gravity tripled."""
    if not PENDULUM_MO.is_file():
        pytest.skip("fmus/SinglePendulum.mo is not in the tree")
    source = PENDULUM_MO.read_text()
    assert "parameter Real g = 1.0" in source
    reports = {}
    for name, text in (("old", source), ("new", source.replace("parameter Real g = 1.0", "parameter Real g = 3.0"))):
        d = tmp_path_factory.mktemp(name)
        (d / "SinglePendulum.mo").write_text(text)
        assert cli.main(["export", str(d / "SinglePendulum.mo"), "-o", str(d / "SinglePendulum.fmu")]) == 0
        (d / "problem.toml").write_text(PROBLEM)
        runs = ("r.json", "again.json") if name == "old" else ("r.json",)
        for run in runs:
            assert cli.main(["verify", str(d / "problem.toml"), "--jobs", "1", "--report", str(d / run)]) == 0
            reports[name if run == "r.json" else "again"] = d / run
    return reports


def test_a_re_exported_plant_with_a_wider_tube_is_flagged_at_its_largest_growth(reexported, capsys):
    assert cli.main(["compare", str(reexported["old"]), str(reexported["new"])]) == 1
    out = capsys.readouterr().out
    c = compare_reports(reexported["old"], reexported["new"])
    old, new = (json.loads(reexported[k].read_text()) for k in ("old", "new"))
    # The largest growth, recomputed by scanning every segment at every grid time, is where compare says.
    best = max(((((b[1] - b[0]) / (a[1] - a[0]))[j], t, j) for t in c.times
                for a, b in [(_brute_tube(old, t), _brute_tube(new, t))] for j in range(2)), key=lambda x: x[0])
    assert (c.max_ratio, c.max_time, c.max_state) == (best[0], best[1], ("theta", "omega")[best[2]])
    # Tripled gravity feeds der(omega) = g/L sin(theta) directly and theta only through omega,
    # and the upright pendulum's spread grows with time: the worst growth is omega's, late.
    assert c.max_state == "omega" and c.max_time > 0.5 and c.max_ratio > 1.05
    assert f"largest growth: x{c.max_ratio:.4g} in omega at t = {c.max_time:g}" in out
    assert "REGRESSION" in out


def test_an_identical_re_run_is_within_tolerance(reexported, capsys):
    assert cli.main(["compare", str(reexported["old"]), str(reexported["again"]), "--tolerance", "0"]) == 0
    c = compare_reports(reexported["old"], reexported["again"], tolerance=0)
    assert c.max_ratio == 1.0 and not c.reasons
    assert "within tolerance" in capsys.readouterr().out


def test_a_copy_of_the_fmu_elsewhere_compares_equal(reexported, tmp_path):
    d = tmp_path / "copy"
    d.mkdir()
    shutil.copy(reexported["old"].parent / "SinglePendulum.fmu", d)
    (d / "problem.toml").write_text(PROBLEM)
    assert cli.main(["verify", str(d / "problem.toml"), "--jobs", "1", "--report", str(d / "r.json")]) == 0
    assert compare_reports(reexported["old"], d / "r.json", tolerance=0).max_ratio == 1.0
