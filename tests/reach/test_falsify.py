"""Falsification: sampling, optimisation and witnesses replayed on the FMU binary; the simulate command."""

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmireach.cli import main
from fmireach.expr import evaluate
from fmireach.fmu.simulate import Simulator
from fmireach.reach.falsify import FalsificationOptions, check, closed_loop, falsify, initial_points, replay
from fmireach.reach.solution import load_problem

REPO = Path(__file__).parents[2]
EXAMPLES = REPO / "examples"


def assert_replays(problem, witness):
    """Run the witness's initial state and inputs afresh and check it violates, sample for sample."""
    x0 = np.array([witness.initial[s] for s in problem.initial])
    with Simulator(closed_loop(problem)) as sim:
        fresh = sim.run(x0, {u: np.array([v]) for u, v in witness.inputs.items()})
    ok, rho, when, _ = check(problem, fresh)
    assert not ok[0] and rho[0] < 0 and rho[0] == witness.robustness and when[0] == witness.time
    np.testing.assert_array_equal(fresh.times(), witness.times)
    for i, s in enumerate(fresh.states):
        np.testing.assert_array_equal(fresh.samples()[0, :, i], witness.states[s])
    # the witness's states at its reported time leave the failing spec's region
    spec = next(q for q in problem.specs if q.describe() == witness.spec)
    i = int(np.argmin(np.abs(np.array(witness.times) - witness.time)))
    assert witness.times[i] == witness.time
    g = [evaluate(c.expr, {n: witness.states[n][i] for n in c.expr.variables()}) for c in spec.conditions]
    assert any(v < 0 or (c.strict and v == 0) for c, v in zip(spec.conditions, g))


@pytest.mark.parametrize("name", ["single_pendulum/problem_2021-2023.toml", "double_pendulum/problem_more-robust.toml",
                                  "airplane/problem.toml"])
def test_known_violations_are_found_and_replay(name):
    problem = load_problem(EXAMPLES / name)
    assert problem.expect == "violated"
    result = falsify(problem, FalsificationOptions(samples=5, budget=0))
    assert result.witness is not None
    assert_replays(problem, result.witness)


@pytest.mark.parametrize("name", ["airplane/problem.toml", "airplane/problem_discrete.toml",
                                  "double_pendulum/problem_more-robust-2020-2023.toml"])
def test_runs_stop_at_a_violation_that_the_full_run_shows_too(name):
    problem = load_problem(EXAMPLES / name)
    result = falsify(problem, FalsificationOptions(samples=5, budget=0))
    periods = result.trajectories.t.shape[0]
    assert periods < problem.steps and result.witness is not None and result.witness.time <= result.trajectories.t[-1, -1]
    x0, inputs = initial_points(problem, 5, 0, problem.steps)
    with Simulator(closed_loop(problem)) as sim:
        full = sim.run(x0[:result.trajectories.count], {u: v[:result.trajectories.count] for u, v in inputs.items()})
    np.testing.assert_array_equal(result.trajectories.x, full.x[:, :periods])
    ok, _, _, _ = check(problem, full)
    early = ~result.satisfied
    assert early.any() and not ok[early].any()  # every violation seen early is one of the full run
    assert_replays(problem, result.witness)


def test_optimisation_finds_what_sampling_missed():
    problem = load_problem(EXAMPLES / "single_pendulum/problem_2021-2023.toml")
    sampled = falsify(problem, FalsificationOptions(samples=4, max_corners=0, budget=0, seed=1))
    assert sampled.witness is None and np.all(sampled.robustness > 0)
    result = falsify(problem, FalsificationOptions(samples=4, max_corners=0, budget=400, seed=1))
    assert result.witness is not None and result.evaluations > 4
    assert_replays(problem, result.witness)


def test_holding_example_has_no_witness():
    problem = load_problem(EXAMPLES / "tora_heterogeneous/problem.toml")
    result = falsify(problem, FalsificationOptions(samples=10, budget=20))
    assert result.witness is None and np.all(result.satisfied) and np.all(result.robustness > 0)
    assert result.evaluations >= 16 + 10


def test_initial_points_corners_then_random_inside():
    problem = load_problem(EXAMPLES / "unicycle/problem.toml")
    x0, inputs = initial_points(problem, 7, seed=5, steps=problem.steps)
    lo = np.array([b[0] for b in problem.initial.values()])
    hi = np.array([b[1] for b in problem.initial.values()])
    assert x0.shape == (2 ** 5 + 7, 4) and inputs["w"].shape == (39, problem.steps)
    corners = {tuple(np.where(c, hi, lo)) + (w,) for c in np.ndindex(2, 2, 2, 2) for w in problem.inputs["w"]}
    assert {tuple(x) + (w[0],) for x, w in zip(x0[:32], inputs["w"][:32])} == corners
    assert np.all(inputs["w"][:32] == inputs["w"][:32, :1])
    assert np.all((lo <= x0) & (x0 <= hi)) and np.all(np.abs(inputs["w"]) <= 1e-4)
    again = initial_points(problem, 7, seed=5, steps=problem.steps)
    np.testing.assert_array_equal(again[0], x0)
    assert len(np.unique(inputs["w"][32:])) > problem.steps


def test_replay_of_a_satisfying_point_is_no_witness():
    problem = load_problem(EXAMPLES / "single_pendulum/problem_2021-2023.toml")
    assert replay(problem, np.array([1.0, 0.0]), {}) is None


def test_simulate_command_exit_codes_and_json(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["simulate", str(EXAMPLES / "single_pendulum/problem_2021-2023.toml"), "--samples", "3",
                 "--out", str(out)]) == 1
    doc = json.loads(out.read_text())
    assert len(doc["trajectories"]) == 4 + 3 and doc["witness"]["initial"] == {"theta": 1.2, "omega": 0.2}
    first = doc["trajectories"][0]
    assert set(first) >= {"initial", "times", "states", "controls", "robustness"}
    assert len(first["times"]) == 20 * 20 + 1 and len(first["controls"]["T"]) == 20
    assert [t["satisfied"] for t in doc["trajectories"]].count(False) >= 1
    assert main(["simulate", str(EXAMPLES / "tora_heterogeneous/problem.toml"), "--samples", "2", "--seed", "3"]) == 0
    assert "0 violating" in capsys.readouterr().out
    assert main(["simulate", str(tmp_path / "missing.toml")]) == 2
    assert main(["simulate", str(EXAMPLES / "tora/problem.toml"), "--samples", "-1"]) == 2


def test_simulate_command_on_a_binary_only_fmu(tmp_path):
    folder = tmp_path / "example"
    folder.mkdir()
    shutil.copy(EXAMPLES / "double_pendulum/controller_more_robust.onnx", folder)
    with zipfile.ZipFile(REPO / "fmus/DoublePendulum.fmu") as zin, zipfile.ZipFile(folder / "plant.fmu", "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith("sources/"):
                zout.writestr(info, zin.read(info))
    text = (EXAMPLES / "double_pendulum/problem_more-robust.toml").read_text()
    (folder / "problem.toml").write_text(text.replace("../../fmus/DoublePendulum.fmu", "plant.fmu"))
    assert not any(n.startswith("sources/") for n in zipfile.ZipFile(folder / "plant.fmu").namelist())
    out = tmp_path / "s.json"
    assert main(["simulate", str(folder / "problem.toml"), "--samples", "0", "--out", str(out)]) == 1
    doc = json.loads(out.read_text())
    assert doc["mode"] == "model exchange" and doc["witness"] is not None


def test_eventually_never_met_fails_at_the_window_end(tmp_path):
    text = (EXAMPLES / "tora_heterogeneous/problem.toml").read_text()
    start = text.index("[[spec]]")
    end = text.index("[analysis]")
    spec = '[[spec]]\nkind = "eventually"\nduring = [1.0, 4.0]\nwhere = "x1 >= 5"\n\n'
    text = text[:start] + spec + text[end:]
    (tmp_path / "problem.toml").write_text(text.replace("../../fmus/TORA.fmu", str(REPO / "fmus/TORA.fmu")))
    shutil.copy(EXAMPLES / "tora_heterogeneous/controller_relu_tanh.onnx", tmp_path)
    problem = load_problem(tmp_path / "problem.toml")
    result = falsify(problem, FalsificationOptions(samples=0, budget=0))
    assert result.witness is not None and result.witness.time == 4.0 and result.witness.robustness < 0
    json.dumps(result.witness.to_json(), allow_nan=False)


@pytest.mark.bench
def test_bench_falsification_time():
    import time

    for name in ("single_pendulum/problem_2021-2023.toml", "double_pendulum/problem_more-robust.toml",
                 "double_pendulum/problem_less-robust-2020-2023.toml", "airplane/problem.toml"):
        problem = load_problem(EXAMPLES / name)
        times = []
        for _ in range(3):
            start = time.perf_counter()
            result = falsify(problem, FalsificationOptions(samples=problem.analysis.samples))
            times.append(time.perf_counter() - start)
            assert result.witness is not None
        print(f"{name}: witness after {result.evaluations} simulations + replay, median {np.median(times):.2f} s")


def test_the_searches_of_one_run_share_one_simulator(monkeypatch):
    # a cell stopped at once leaves the proof open, so the run searches twice: corners and quick samples, then all
    import dataclasses

    import fmireach
    from fmireach.fmu import simulate

    opened = []

    class Counted(simulate.Simulator):
        def __init__(self, *args, **kwargs):
            opened.append(args[0])
            super().__init__(*args, **kwargs)

    from fmireach.reach import falsify as falsify_module

    monkeypatch.setattr(simulate, "Simulator", Counted)
    monkeypatch.setattr(falsify_module, "Simulator", Counted)
    problem = load_problem(EXAMPLES / "tora_heterogeneous/problem.toml")
    problem = dataclasses.replace(problem, analysis=dataclasses.replace(problem.analysis, samples=2))
    solution = fmireach.reach(problem, fmireach.reach.ReachOptions(jobs=1, budget=0, cell_timeout=1e-6))
    assert solution.verdict == "unknown" and solution.witness is None
    assert len(opened) == 1 and solution.simulations.count == 18  # 16 corners and 2 samples, the second search's
    with Counted(closed_loop(problem), 20) as simulator, pytest.raises(ValueError, match="another loop"):
        falsify(problem, FalsificationOptions(points_per_period=10), simulator)


def test_the_search_evaluates_the_loaded_network_as_onnxruntime_does_and_a_proved_run_never_starts_it():
    import subprocess
    import sys

    from fmireach.reach.falsify import open_simulator

    problem = load_problem(EXAMPLES / "tora_heterogeneous" / "problem.toml")
    x0, inputs = initial_points(problem, 20, 3, problem.steps)
    with open_simulator(problem, search=True) as ours, Simulator(closed_loop(problem)) as theirs:
        assert ours.loop == theirs.loop and ours.loop.network is problem.network and theirs.loop.network is None
        a, b = ours.run(x0, inputs), theirs.run(x0, inputs)
    # the same controls up to the evaluators' rounding, so the same trajectories up to the integrator's tolerance
    np.testing.assert_allclose(a.u, b.u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-8, atol=1e-10)
    code = ("import sys; from fmireach.cli import main; "
            f"main(['verify', {str(EXAMPLES / 'tora_heterogeneous' / 'problem.toml')!r}]); "
            "print('onnxruntime' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "False"
