"""VerticalCAS: a mode controller (a network per previous advisory, argmax, the pilot's rule) end to end.

Each example instance is decided as the benchmark says (examples/vertical_cas/README.md); the held ones
contain at least 200 closed-loop FMU simulations in their segments, each simulated mode sequence one the
report allows; a cell on which the first advisory is undecided follows two branches, and the exact
trajectories (the discrete update in rationals, the advisories from onnxruntime) lie in their segments
with zero slack.
"""

from __future__ import annotations

import json
import os
import tomllib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from fmireach.errors import ProblemFileError
from fmireach.expr import compile as compile_program, evaluate
from fmireach.reach.containment import check_modes
from fmireach.reach.problem import load_problem
from fmireach.reach.solution import ReachOptions, reach
from test_soundness import SIMULATIONS, fmu_simulations, starts, uncovered

FOLDER = Path(__file__).parents[2] / "examples" / "vertical_cas"
FILES = sorted(FOLDER.glob("problem*.toml"))
HELD = [p for p in FILES if 'expect = "holds"' in p.read_text()]
BENCHMARK = Path(os.environ.get("FMIREACH_BENCHMARKS", FOLDER.parents[2] / "shared" / "benchmarks")) / "vertical_cas"


def _id(path: Path) -> str:
    return path.name


def _variant(tmp_path: Path, h: tuple[float, float], steps: int, extra: str = "") -> Path:
    """Return a copy of the middle-19.5 instance with h(0) in ``h`` and ``steps`` periods, paths made absolute."""
    text = (FOLDER / "problem.toml").read_text()
    text = text.replace('"../../fmus/', f'"{FOLDER.parents[1] / "fmus"}/').replace('"controller_', f'"{FOLDER}/controller_')
    text = text.replace("h = [-133, -129]", f"h = [{h[0]}, {h[1]}]").replace("steps = 10", f"steps = {steps}")
    text = text.replace("at_steps = [1, 10]", f"at_steps = [1, {steps}]").replace("max_cells = 16", "max_cells = 1")
    path = tmp_path / "vcas.toml"
    path.write_text(text + extra)
    return path


def test_the_examples_are_the_eight_instances():
    names = {load_problem(p).name for p in FILES}
    assert names == {f"VerticalCAS {s}-{v}" for s in ("middle", "worst") for v in ("19.5", "22.5", "25.5", "28.5")}


def test_the_instances_are_the_benchmarks():
    if not (BENCHMARK / "spec.toml").is_file():
        pytest.skip(f"compares the examples with the benchmark definition at {BENCHMARK}, data outside the "
                    "repository (set FMIREACH_BENCHMARKS)")
    spec = tomllib.loads((BENCHMARK / "spec.toml").read_text())
    adv, g = spec["advisories"], spec["dynamics"]["parameters"]["g"]
    norm = spec["controller"]["normalisations"]["arch_spec"]
    for path in FILES:
        problem = load_problem(path)
        c, strategy = problem.controller, problem.name.split()[1].split("-")[0]
        assert [p.name for p in c.modes.networks] == spec["controller"]["networks"]
        assert c.modes.values == tuple(adv["names"]) and c.modes.values[c.modes.initial] == spec["initial_set"]["adv"]
        assert problem.initial["h"] == tuple(spec["initial_set"]["h"]) and problem.initial["tau"] == (25.0, 25.0)
        assert problem.initial["hdot0"][0] in spec["initial_set"]["hdot0_values"] and problem.steps == 10
        assert [s.window[0] for s in problem.specs] == [float(k) for k in range(1, 11)]
        x = np.array([[1234.5, -17.25, 31.0]])
        nn_in = compile_program(list(c.inputs), list(problem.states)).evaluate([x[:, 0], x[:, 1], x[:, 2]])
        assert np.allclose(np.ravel(nn_in), (x[0] - norm["mean"]) / norm["range"], rtol=1e-15, atol=0)
        for name, rule in zip(c.modes.values, c.modes.rules):
            options = [eval(e, {"g": g}) for e in adv["accelerations"][name]]
            wanted = options[len(options) // 2] if strategy == "middle" else options[0]
            assert evaluate(dict(rule.outputs)["a"], {}) == wanted
            if name in adv["compliance_ft_per_min"]:
                op, threshold = adv["compliance_ft_per_min"][name]
                (q,) = rule.unchanged_where
                # 60 hdot0 <= t is t - 60 hdot0 >= 0, >= t is 60 hdot0 - t >= 0; sampled on both sides
                for hd in (threshold / 60 - 1, threshold / 60, threshold / 60 + 1):
                    holds = evaluate(q.expr, {"hdot0": hd}) >= 0
                    assert holds == (60 * hd <= threshold if op == "<=" else 60 * hd >= threshold)
            else:
                assert rule.unchanged is None
    for net in spec["controller"]["networks"]:
        assert (FOLDER / net).read_bytes() == (BENCHMARK / net).read_bytes()


@pytest.mark.parametrize("path", FILES, ids=_id)
def test_each_instance_is_decided_as_expected(path):
    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1))
    assert solution.verdict == problem.expect, solution.reason
    if solution.verdict == "violated":
        w = solution.witness
        assert w.modes is not None and len(w.modes) == problem.steps
        # the FMU's flow over each period is the benchmark's discrete update with the held acceleration
        times = np.array(w.times)
        h, hd = np.array(w.states["h"]), np.array(w.states["hdot0"])
        for k, a in enumerate(w.controls["a"]):
            i, j = np.flatnonzero(times == k)[0], np.flatnonzero(times == k + 1)[0]
            assert h[j] == pytest.approx(h[i] - hd[i] - 0.5 * a, abs=1e-6)
            assert hd[j] == pytest.approx(hd[i] + a, abs=1e-6)
        assert w.time in range(1, 11) and w.states["h"][int(np.flatnonzero(times == w.time)[0])] ** 2 <= 10000


@pytest.mark.parametrize("path", HELD, ids=_id)
def test_simulations_of_held_instances_lie_in_segments_with_allowed_modes(path):
    problem = load_problem(path)
    solution = reach(problem, ReachOptions(jobs=1, falsify=False))
    assert solution.verdict == "holds", solution.reason
    x0, inputs = starts(problem, SIMULATIONS, seed=7)
    trajectories = fmu_simulations(problem, x0, inputs)
    assert trajectories.count >= SIMULATIONS and all(e is None for e in trajectories.errors)
    bad = uncovered(solution, trajectories, x0)
    assert not bad, f"{len(bad)} trajectories leave the flowpipe, first: {bad[0]}"
    assert check_modes(solution.cell_boxes, solution.mode_sequences, trajectories, solution.states,
                       problem.controller.modes.values) == trajectories.count
    # the exact trajectories (rational update, onnxruntime's advisories) too, with zero slack
    lo, hi = problem.initial["h"]
    points = np.column_stack([np.linspace(lo, hi, 41), np.full(41, problem.initial["hdot0"][0]), np.full(41, 25.0)])
    for (modes, samples), p in zip(_exact_runs(problem, points), points):
        (cell,) = [r for c, r in solution.cells if c.lo[0] <= p[0] <= c.hi[0]][:1]
        assert modes in cell.modes and not _enclosed(cell, samples)


def _exact_runs(problem, points: np.ndarray, per_period: int = 20):
    """Return per initial point the mode names and the exact samples (t, h, hdot0, tau) as Fractions.

    The advisories are onnxruntime's on the state's float value; the acceleration the rule's (a float,
    exact as a rational); the update within a period is the double integrator's closed form.
    """
    from fmireach.fmu.simulate import OnnxController
    from fmireach.nn.modes import CompiledRule

    switch = problem.controller.modes
    nets = [OnnxController(p) for p in switch.networks]
    rule = CompiledRule(switch, problem.states)
    runs = []
    for h0, hd0, tau0 in points:
        h, hd, tau, mode = Fraction(h0), Fraction(hd0), Fraction(tau0), switch.initial
        modes, samples = [], []
        for k in range(problem.steps):
            x = np.array([[float(h), float(hd), float(tau)]])
            scores = nets[mode].evaluate(np.array([[x[0, 0] / 16000, x[0, 1] / 5000, (x[0, 2] - 20) / 40]]))
            new, u = rule.choose(np.array([mode]), scores, x)
            mode, a = int(new[0]), Fraction(float(u[0, 0]))
            modes.append(switch.values[mode])
            for i in range(per_period + 1):
                s = Fraction(i, per_period)
                samples.append((k + s, h - hd * s - a * s * s / 2, hd + a * s, tau - s))
            h, hd, tau = h - hd - a / 2, hd + a, tau - 1
        runs.append((modes, samples))
    return runs


def _enclosed(cell, samples) -> list:
    """Return the samples (t, *x) no segment of ``cell`` covering t encloses, compared exactly (zero slack)."""
    out = []
    for t, *x in samples:
        covering = [(lo, hi) for t0, t1, lo, hi in cell.segments if Fraction(t0) <= t <= Fraction(t1)]
        assert covering, f"no segment covers t = {t}"
        if not any(all(Fraction(a) <= v <= Fraction(b) for a, v, b in zip(lo, x, hi)) for lo, hi in covering):
            out.append((float(t), [float(v) for v in x]))
    return out


@pytest.mark.parametrize("join", [False, True], ids=["apart", "joined"])
def test_an_undecided_advisory_is_followed_on_two_branches_that_hold_the_true_trajectories(tmp_path, join):
    # at h(0) = -650 ft (hdot0 = -19.5, tau = 25) the first advisory switches from COC to CL1500
    path = _variant(tmp_path, (-660.0, -640.0), 3, "join_branches = true\n" if join else "")
    problem = load_problem(path)
    from fmireach.reach.executor import plant

    cell = plant(problem).reach_cell([-660.0, -19.5, 25.0], [-640.0, -19.5, 25.0])
    assert cell.status == "holds", cell.reason
    firsts = {seq[0] for seq in cell.modes}
    assert {"COC", "CL1500"} <= firsts and cell.branches >= 2
    points = np.column_stack([np.linspace(-660.0, -640.0, 81), np.full(81, -19.5), np.full(81, 25.0)])
    runs = _exact_runs(problem, points)
    taken = {m[0] for m, _ in runs}
    assert taken == {"COC", "CL1500"}  # both branches have true trajectories
    for modes, samples in runs:
        assert any(seq == modes for seq in cell.modes) or join, modes
        assert not _enclosed(cell, samples)


def test_the_report_records_the_branches_and_mode_sequences(tmp_path):
    from fmireach.reach.report import to_json

    problem = load_problem(_variant(tmp_path, (-660.0, -640.0), 2))
    report = json.loads(json.dumps(to_json(reach(problem, ReachOptions(jobs=1)))))
    assert report["mode"] == "adv" and report["branches"] >= 2
    sequences = report["mode_sequences"][0]["modes"]
    assert all(len(s) == 2 for s in sequences) and {s[0] for s in sequences} == {"COC", "CL1500"}
    from fmireach.record.writer import _mode_lines

    text = "\n".join(_mode_lines(report))
    assert "## Branches of the mode adv" in text and "COC" in text and "CL1500" in text


@pytest.mark.parametrize("change, message", [
    (('initial = "COC"', 'initial = "XYZ"'), "controller.mode.initial: 'XYZ' is not one of controller.mode.values"),
    ((f', "{FOLDER}/controller_9_SCL2500.onnx"]', ']'), "controller.networks: 8 networks for 9 modes"),
    (('SCL2500 = {', 'SCL2501 = {'), "controller.rule.SCL2501: unknown key"),
    (('decision = "argmax"', 'decision = "softmax"'), "controller.decision: 'softmax' is not supported"),
    (('kind = "always"', 'kind = "never"'), "at_steps = [k0, k1] goes with kind = \"always\""),
    (('at_steps = [1, 10]', 'at_steps = [1, 11]'), "at_steps: 11 is out of range; expected an integer in [1, 10]"),
    (('outputs = { a = "0" } }', 'outputs = { b = "0" } }'), "'b' is not an input of the FMU"),
    (('where = "60 * hdot0 <= 0"', 'where = "60 * hdot0 <= y"'), "unchanged.where"),
    (('period = 1.0', 'period = 1.0\nonnx = "x.onnx"'), "controller.onnx: a controller with mode takes networks"),
])
def test_bad_mode_controller_keys_name_the_file_and_key(tmp_path, change, message):
    path = _variant(tmp_path, (-133, -129), 10)
    path.write_text(path.read_text().replace(*change, 1))
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    assert str(info.value).startswith(str(path)) and message in str(info.value)


def test_a_cell_with_too_many_mode_sequences_stops_unknown(tmp_path, monkeypatch):
    from fmireach.reach import engine
    from fmireach.reach.executor import plant

    problem = load_problem(_variant(tmp_path, (-660.0, -640.0), 3))
    monkeypatch.setattr(engine, "MAX_MODE_SEQUENCES", 1)
    cell = plant(problem).reach_cell([-660.0, -19.5, 25.0], [-640.0, -19.5, 25.0])
    assert cell.status == "unknown" and "mode sequences, more than 1" in cell.reason
    assert max(t1 for _, t1, _, _ in cell.segments) == 1.0 and len(cell.modes) == 2
