"""Faults and limits of a run: timeouts, Ctrl-C, killed workers, blow-up; the same inputs give the same report.

Each fault ends cells as unknown with its reason and never ends the run: the
finished cells are kept exactly as an undisturbed run computes them.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import numpy_helper

from fmireach import cli
from fmireach.reach import executor as ex
from fmireach.reach.cells import grid
from fmireach.reach.solution import ReachOptions, load_problem, reach

ROOT = Path(__file__).parents[2]
ACC = ROOT / "examples" / "acc" / "problem_tanh.toml"
TORA_H = ROOT / "examples" / "tora_heterogeneous" / "problem.toml"
PENDULUM = ROOT / "examples" / "single_pendulum" / "problem_2021-2023.toml"
#: The keys of every report (docs/reference.md#json-report), partial or not.
KEYS = {"fmireach_version", "problem", "verdict", "reason", "time", "elapsed_s", "states", "controls", "cells",
        "cell_boxes", "segments", "control_sets", "witness", "explanation", "settings"}


def _copy(tmp_path: Path, source: Path, *replacements: tuple[str, str]) -> Path:
    """Return a copy of an example problem file with absolute paths, no ``expect`` and the texts replaced."""
    text = source.read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    text = text.replace('fmu = "../../fmus/', f'fmu = "{(ROOT / "fmus").as_posix()}/')
    text = text.replace('onnx = "', f'onnx = "{source.parent.as_posix()}/')
    text = "\n".join(line for line in text.splitlines() if not line.startswith("expect"))
    path = tmp_path / source.name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def acc():
    """Return ACC tanh in four cells along x_lead (each about a second, unknown) with its plant loaded here."""
    p = load_problem(ACC)
    p = dataclasses.replace(p, analysis=dataclasses.replace(p.analysis, split={"x_lead": 4}))
    ex.plant(p)
    return p


@pytest.fixture(scope="module")
def short(acc):
    """Return ACC tanh over one control period (a cell of a few hundredths of a second) with its plant loaded here."""
    p = dataclasses.replace(acc, steps=1, horizon=acc.controller.period)
    ex.plant(p)
    return p


def _tasks(problem, count=None):
    return [(problem, c.lo, c.hi) for c in grid(problem)[:count]]


# -- timeouts -------------------------------------------------------------

def test_a_cell_over_its_budget_is_unknown_and_never_bisected(acc):
    s = reach(acc, ReachOptions(jobs=1, falsify=False, cell_timeout=0.05, max_cells=16))
    assert len(s.cells) == 4  # the budget of 16 cells would have bisected unknown cells
    assert s.verdict == "unknown" and "cell timeout: not finished within 0.05 s" in s.reason
    for _, r in s.cells:
        assert r.stopped and r.status == "unknown" and r.segments == [] and r.controls == []
        assert r.reason == "cell timeout: not finished within 0.05 s" and r.elapsed_s >= 0.05


def test_the_run_timeout_keeps_the_finished_cells_and_stops_the_rest(acc, short):
    first = _tasks(short, 1)[0]
    undisturbed = ex.run_cell(first)
    runner = ex.InProcess(ex.Limits(run=0.5))
    results = runner.map([first] + _tasks(acc, 2))  # an ACC cell of 50 periods takes about a second
    assert not results[0].stopped and results[0].segments == undisturbed.segments
    assert results[0].reason == undisturbed.reason and results[0].controls == undisturbed.controls
    assert [r.reason for r in results[1:]] == ["run timeout: not finished within 0.5 s"] * 2
    assert runner.halted == "run timeout: not finished within 0.5 s"
    # a halted executor runs nothing more
    start = time.monotonic()
    assert [r.reason for r in runner.map([first])] == ["run timeout: not finished within 0.5 s"]
    assert time.monotonic() - start < 0.1


def test_verify_timeout_writes_a_partial_report_and_exits_3(tmp_path, capsys):
    path = _copy(tmp_path, ACC, ("steps = 50", "steps = 50\nsplit = { x_lead = 4 }"))
    out = tmp_path / "r.json"
    start = time.monotonic()
    # with falsification: its simulations from the stopped cells must not be held to the finished ones
    code = cli.main(["verify", str(path), "--jobs", "1", "--timeout", "2", "--report", str(out)])
    assert code == 3 and time.monotonic() - start < 2 + 5  # the run stops at its budget, not after 4 cells
    r = json.loads(out.read_text())
    assert set(r) == KEYS and r["verdict"] == "unknown" and r["cells"] == 4 == len(r["cell_boxes"])
    assert r["reason"].startswith("run timeout: not finished within 2 s;")
    reasons = [c["reason"] for c in r["cell_boxes"]]
    assert "run timeout: not finished within 2 s" in reasons
    finished = {c["cell"] for c in r["cell_boxes"] if not c["reason"].startswith("run timeout")}
    assert {s["cell"] for s in r["segments"]} == finished  # segments of the finished cells only
    assert r["settings"]["timeout"] == 2
    assert "run timeout" in capsys.readouterr().out


@pytest.mark.parametrize("option", ["--cell-timeout", "--timeout"])
@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_bad_timeouts_are_input_errors(option, value, capsys):
    assert cli.main(["verify", str(TORA_H), option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fmireach: {option} ") and "expected a positive, finite number of seconds" in err
    assert "Traceback" not in err


# -- Ctrl-C ---------------------------------------------------------------

@pytest.fixture(autouse=True)
def _ctrl_c_reaches_the_run():
    """Return nothing; give this process Python's Ctrl-C handler while a test runs.

    A test run started in the background of a non-interactive shell (``pytest &``,
    as scripts and some CI runners do) inherits SIGINT ignored, and so would
    every command it starts: the Ctrl-C these tests send would never arrive.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _sigint_default() -> None:
    """Return nothing; in a child process before it runs, SIGINT back to its default (see the fixture above)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_in_process_keeps_the_finished_cells(acc, short, monkeypatch):
    first = _tasks(short, 1)[0]
    undisturbed = ex.run_cell(first)
    plant = ex.plant

    def sigint_soon(problem):
        # a real SIGINT, 0.2 s into the long cell: Python raises KeyboardInterrupt wherever the cell is
        if problem is acc:
            threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
        return plant(problem)

    monkeypatch.setattr(ex, "plant", sigint_soon)
    runner = ex.InProcess()
    try:
        results = runner.map([first] + _tasks(acc, 2))
    except KeyboardInterrupt:
        pytest.fail("the interrupt escaped the executor")
    assert results[0].segments == undisturbed.segments and not results[0].stopped
    assert [(r.reason, r.stopped) for r in results[1:]] == [("interrupted", True)] * 2
    assert runner.halted == "interrupted"


def test_ctrl_c_stops_a_batch_with_exit_130(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    first = _copy(tmp_path / "a", ACC, ("steps = 50", "steps = 50\nsplit = { x_lead = 4 }"))
    second = _copy(tmp_path, TORA_H)
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))  # lands in the first problem's cells
    timer.start()
    try:
        code = cli.main(["verify", str(first), str(second), "--jobs", "1", "--no-falsify",
                         "--summary", str(tmp_path / "s.json")])
    finally:
        timer.cancel()
    captured = capsys.readouterr()
    assert code == 130 and captured.err.strip().splitlines()[-1] == "fmireach: interrupted"
    assert "TORA" not in captured.out and not (tmp_path / "s.json").exists()  # the batch stopped there


def _children(pid: int) -> set[int]:
    try:
        return {int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()}
    except OSError:
        return set()


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to find the worker processes")
def test_ctrl_c_during_verify_writes_a_partial_report_and_exits_130(tmp_path):
    path = _copy(tmp_path, ACC, ("steps = 50", "steps = 50\nsplit = { x_lead = 4 }"))
    out = tmp_path / "r.json"
    proc = subprocess.Popen([sys.executable, "-m", "fmireach.cli", "verify", str(path), "--jobs", "2",
                             "--no-falsify", "--report", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)
    try:
        deadline = time.monotonic() + 60
        # the resource tracker and the first worker: the cells have been handed out
        while len(_children(proc.pid)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1] == f"fmireach: interrupted; partial report written to {out}"
    assert "Traceback" not in stderr and "ACC tanh: unknown (4 cells" in stdout
    r = json.loads(out.read_text())
    assert set(r) == KEYS and r["verdict"] == "unknown" and r["reason"].startswith("interrupted; ")
    assert r["cells"] == 4 and "interrupted" in [c["reason"] for c in r["cell_boxes"]]
    assert all(c["status"] == "unknown" for c in r["cell_boxes"])
    assert [p.name for p in tmp_path.iterdir() if p.suffix != ".toml"] == ["r.json"]
    assert not any(Path(f"/proc/{w}").exists() and "fmireach" in _cmdline(w) for w in workers)


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return ""


# -- killed workers -------------------------------------------------------

def test_a_killed_worker_costs_a_retry_and_a_second_death_makes_its_cell_unknown(acc):
    fast = dataclasses.replace(acc, steps=10, horizon=10 * acc.controller.period)
    tasks = _tasks(fast, 2)
    undisturbed = ex.InProcess().map(tasks)
    runner = ex.LocalProcesses(2)
    out = {}
    thread = threading.Thread(target=lambda: out.setdefault("results", runner.map(tasks)))
    thread.start()
    # task 0's worker is killed once in the middle of the cell; task 1's worker, and the one of its retry,
    # as soon as they hold it (before loading the plant: their starts cost the test nothing)
    plan = [(0, True), (1, False), (1, False)]
    killed: list[int] = []
    try:
        while thread.is_alive() and plan:
            for pid, (i, analysing) in runner.running.items():
                step = next((k for k in plan if k[0] == i), None)
                if pid not in killed and step is not None and (analysing or not step[1]):
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    plan.remove(step)
            time.sleep(0.002)
        thread.join(timeout=120)
    finally:
        runner.close()
    results = out["results"]
    assert plan == [] and len(killed) == 3
    a, b = results[0], undisturbed[0]
    assert not a.stopped and (a.status, a.reason, a.segments, a.controls) == (b.status, b.reason, b.segments,
                                                                             b.controls)
    assert results[1].stopped and results[1].status == "unknown" and results[1].segments == []
    assert results[1].reason == "worker process died (signal 9) twice"
    assert runner.halted is None


# -- blow-up --------------------------------------------------------------

def test_a_flowpipe_that_blows_up_ends_its_cell_unknown_with_the_reason(tmp_path, capsys):
    path = _copy(tmp_path, PENDULUM, ("omega = [0.0, 0.2]", "omega = [-1e3, 1e3]"),
                 ("steps = 20", "steps = 20\nmin_step = 1e-3"))
    out = tmp_path / "r.json"
    assert cli.main(["verify", str(path), "--jobs", "1", "--no-falsify", "--report", str(out)]) == 3
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    r = json.loads(out.read_text())
    [cell] = r["cell_boxes"]
    assert cell["status"] == "unknown" and "no step of at least min_step = 0.001 could be validated" in cell["reason"]
    assert "overflowed" in cell["reason"] and r["time"] < 0.05


# -- determinism ----------------------------------------------------------

#: Keys that hold wall times: the only ones two runs of the same inputs may differ in.
TIMING = ("elapsed_s", "cell_boxes[].elapsed_s")


def _without_timings(report: dict) -> dict:
    r = dict(report)
    del r["elapsed_s"]
    r["cell_boxes"] = [{k: v for k, v in c.items() if k != "elapsed_s"} for c in r["cell_boxes"]]
    return r


def test_two_runs_of_the_same_problem_give_the_same_report_timings_aside(tmp_path, monkeypatch):
    path = _copy(tmp_path, TORA_H)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli.main(["verify", str(path), "--jobs", "1", "--report", str(a)]) == 0
    # the second run from nothing: no plant kept from the first, no extraction cache
    monkeypatch.setattr(ex, "_PLANTS", {})
    monkeypatch.delenv("FMIREACH_NO_CACHE", raising=False)  # --no-cache sets it for the workers: undone after the test
    assert cli.main(["verify", str(path), "--jobs", "1", "--no-cache", "--report", str(b)]) == 0
    ra, rb = json.loads(a.read_text()), json.loads(b.read_text())
    assert ra["cells"] == 1 and ra["segments"] and ra["control_sets"]
    assert _without_timings(ra) == _without_timings(rb)
    assert ra["elapsed_s"] > 0 and all(c["elapsed_s"] > 0 for c in ra["cell_boxes"])


@pytest.mark.slow
def test_a_run_in_two_fresh_worker_processes_gives_the_same_report(tmp_path):
    path = _copy(tmp_path, TORA_H, ("steps = 10", "steps = 10\nsplit = { x1 = 2 }"))
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli.main(["verify", str(path), "--jobs", "1", "--report", str(a)]) == 0
    assert cli.main(["verify", str(path), "--jobs", "2", "--report", str(b)]) == 0
    ra, rb = (_without_timings(json.loads(p.read_text())) for p in (a, b))
    assert (ra["settings"].pop("jobs"), rb["settings"].pop("jobs")) == (1, 2)  # an input, not a result
    assert ra == rb


# -- limits in worker processes and on Dask (slow: they start processes) ---

@pytest.mark.slow
def test_local_workers_stop_cells_at_both_budgets(acc):
    tasks = _tasks(acc, 2)
    runner = ex.LocalProcesses(2, ex.Limits(cell=0.2))
    try:
        first = runner.map(tasks)
        pids = {w.process.pid for w in runner.idle}
        assert [r.reason for r in first] == ["cell timeout: not finished within 0.2 s"] * 2
        assert len(pids) == 2  # the workers stopped the cells themselves and serve on
    finally:
        runner.close()
    runner = ex.LocalProcesses(2, ex.Limits(run=3.0))
    try:
        results = runner.map(_tasks(acc) * 3)  # twelve cells of about a second each on two workers
        assert runner.halted == "run timeout: not finished within 3 s"
        assert "run timeout: not finished within 3 s" in [r.reason for r in results]
        assert runner.busy == []  # the busy workers were killed
    finally:
        runner.close()


@pytest.mark.slow
def test_a_worker_that_does_not_stop_its_cell_is_killed_after_the_grace_period(acc, monkeypatch):
    # the worker gets no budget (as a cell stuck between two checks would behave): the parent must kill it
    monkeypatch.setattr(ex.Limits, "for_cell", lambda self, with_run: ())
    runner = ex.LocalProcesses(1, ex.Limits(cell=0.2))
    slower = dataclasses.replace(acc, analysis=dataclasses.replace(acc.analysis, abs_tol=1e-15))  # cells of 2 s
    try:
        results = runner.map(_tasks(slower, 2))
        assert [r.reason for r in results] == ["cell timeout: not finished within 0.2 s"] * 2
        assert runner.idle == [] and runner.busy == []  # both workers were killed
    finally:
        runner.close()


@pytest.mark.slow
def test_dask_stops_cells_at_both_budgets(acc):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        runner = ex.Dask(cluster.scheduler_address, limits=ex.Limits(cell=0.2))
        try:
            assert [r.reason for r in runner.map(_tasks(acc, 2))] == ["cell timeout: not finished within 0.2 s"] * 2
        finally:
            runner.close()
        runner = ex.Dask(cluster.scheduler_address, limits=ex.Limits(run=2.0))
        try:
            results = runner.map(_tasks(acc) * 2)
            assert runner.halted == "run timeout: not finished within 2 s"
            assert "run timeout: not finished within 2 s" in [r.reason for r in results]
        finally:
            runner.close()


# -- the network checked by simulate as by verify -------------------------

def test_simulate_refuses_a_network_with_a_nan_weight_naming_the_node(tmp_path, capsys):
    model = onnx.load(str(TORA_H.parent / "controller_relu_tanh.onnx"))
    init = model.graph.initializer[0]
    w = numpy_helper.to_array(init).copy()
    w.flat[0] = np.nan
    init.CopyFrom(numpy_helper.from_array(w, init.name))
    (tmp_path / "net").mkdir()
    onnx.save(model, str(tmp_path / "net" / "controller_relu_tanh.onnx"))
    path = _copy(tmp_path, TORA_H)
    path.write_text(path.read_text().replace(str(TORA_H.parent.as_posix()), (tmp_path / "net").as_posix()))
    assert cli.main(["simulate", str(path), "--samples", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fmireach: ") and "node '" in err and "expected finite weights" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
