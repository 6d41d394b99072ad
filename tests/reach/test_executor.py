"""Executors: in-process, local worker processes and a Dask LocalCluster give identical cells and verdicts."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from fmireach.errors import InputError
from fmireach.reach import executor as ex
from fmireach.reach.cells import refine
from fmireach.reach.solution import ReachOptions, load_problem, reach

ROOT = Path(__file__).parents[2]
EXAMPLE = ROOT / "examples" / "tora_heterogeneous" / "problem.toml"


@pytest.fixture(scope="module")
def problem():
    p = load_problem(EXAMPLE)
    return dataclasses.replace(p, analysis=dataclasses.replace(p.analysis, split={"x1": 2, "x3": 2}))


@pytest.fixture(scope="module")
def in_process(problem):
    return reach(problem, ReachOptions(jobs=1, falsify=False))


def _same(a, b):
    assert a.verdict == b.verdict and a.reason == b.reason
    assert [c for c, _ in a.cells] == [c for c, _ in b.cells]
    for (_, ra), (_, rb) in zip(a.cells, b.cells):
        assert (ra.status, ra.time, ra.reason, ra.specs) == (rb.status, rb.time, rb.reason, rb.specs)
        assert ra.segments == rb.segments and ra.controls == rb.controls
    assert a.segments == b.segments and a.control_sets == b.control_sets


def test_in_process_run_proves_every_cell(in_process):
    assert in_process.verdict == "holds" and len(in_process.cells) == 4
    assert all(r.status == "holds" and r.segments for _, r in in_process.cells)


def test_two_local_processes_give_the_same_cells_and_segments(problem, in_process):
    _same(reach(problem, ReachOptions(jobs=2, falsify=False)), in_process)


def test_dask_local_cluster_gives_the_same_cells_and_segments(problem, in_process):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        _same(reach(problem, ReachOptions(scheduler=cluster.scheduler_address, falsify=False)), in_process)


def test_a_failing_cell_becomes_unknown_and_the_run_goes_on(problem):
    lo = tuple(problem.initial[s][0] for s in problem.states)
    hi = tuple(problem.initial[s][1] for s in problem.states)
    bad = ex.run_cell((problem, hi, lo))  # lo > hi: the box is refused inside the cell
    assert bad.status == "unknown" and "InputError" in bad.reason and "lower <= upper" in bad.reason
    assert bad.segments == []
    results = ex.InProcess().map([(problem, hi, lo), (problem, lo, hi)])
    assert [r.status for r in results] == ["unknown", "holds"]


def test_refinement_bisects_unknown_cells_within_the_budget(problem):
    calls = []

    def run(cells):
        calls.append(len(cells))
        return [dataclasses.replace(ex.run_cell((problem, c.lo, c.hi)), status="unknown") for c in cells]

    tight = dataclasses.replace(problem, analysis=dataclasses.replace(problem.analysis, split={}))
    seen = []
    done = refine(tight, run, max_cells=3, progress=lambda *a: seen.append(a))
    assert calls == [1, 2, 2] and len(done) == 3
    assert seen == [(1, 1, 0), (2, 2, 0), (3, 3, 0)]  # done / queued / verified after each batch
    # the cells cover the initial box: halves share their cut, every side stays inside
    for s_i, s in enumerate(tight.states):
        a, b = tight.initial[s]
        assert min(c.lo[s_i] for c, _ in done) == a and max(c.hi[s_i] for c, _ in done) == b
    assert sorted(c.id for c, _ in done) == [c.id for c, _ in done]


def test_bad_executor_settings_are_input_errors():
    with pytest.raises(InputError, match="--jobs 0"):
        ex.executor(jobs=0)
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="--scheduler tcp://127.0.0.1:9"):
        ex.Dask("tcp://127.0.0.1:9", timeout=2)


def test_a_single_cell_starts_no_worker_unless_jobs_are_asked_for(monkeypatch):
    import fmireach

    started = []
    real = ex._Worker

    def counted(context):
        started.append(context)
        return real(context)

    monkeypatch.setattr(ex, "_Worker", counted)
    problem = load_problem(ROOT / "examples" / "tora_heterogeneous" / "problem.toml")
    solution = fmireach.reach(problem, ReachOptions(jobs=None, max_cells=4, falsify=False))
    assert solution.verdict == "holds" and len(solution.cells) == 1 and started == []
    for asked, kind in ((False, ex.Adaptive), (True, ex.LocalProcesses)):
        runner = ex.executor(2, asked=asked)
        assert isinstance(runner, kind)
        runner.close()
