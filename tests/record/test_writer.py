"""Recordings read back with rerun's own reader: every view, the spec, the simulations, the verdict, the blueprint.

The report comes from closed-loop simulations of the ACC example split in two
cells along ``x_lead`` (``record_reports``).
"""

import dataclasses
import re
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from record_reports import report_from_simulations
from rerun.chunk import RrdReader

from fmireach.expr import parse_condition
from fmireach.reach.falsify import FalsificationOptions, falsify, load
from fmireach.reach.spec import Spec
from fmireach.record import add_rerun_argument, write_recording

REPO = Path(__file__).parents[2]
ACC = REPO / "examples" / "acc" / "problem.toml"


def _entities(path):
    """Return entity -> list of (static, timelines, record batch) of the recording store."""
    out = defaultdict(list)
    for chunk in RrdReader(path).stream().to_chunks():
        out[chunk.entity_path].append((chunk.is_static, tuple(chunk.timeline_names), chunk.to_record_batch()))
    return out


def _instances(chunks, column):
    """Return the number of instances (boxes, strips) of ``column`` over every row of the chunks."""
    return sum(len(v) for _, _, batch in chunks for v in batch.column(column).to_pylist() if v is not None)


@pytest.fixture(scope="module")
def acc():
    problem, _ = load(ACC)
    band = Spec("always", (0.0, 5.0), parse_condition("v_ego >= 20").inequalities, "v_ego >= 20")
    problem = dataclasses.replace(problem, specs=problem.specs + (band,),
                                  analysis=dataclasses.replace(problem.analysis, split={"x_lead": 2}))
    run = falsify(problem, FalsificationOptions(samples=6, seed=0, budget=0))
    return problem, run.trajectories


def test_recording_reads_back_with_every_view(acc, tmp_path):
    problem, trajectories = acc
    report = report_from_simulations(problem, trajectories, points=2)
    path = tmp_path / "acc.rrd"
    size = write_recording(path, problem=problem, report=report, trajectories=trajectories)
    assert size == path.stat().st_size > 0
    entities = _entities(path)
    periods = trajectories.t.shape[0]
    for s in problem.states:
        reach = entities[f"/state/{s}/plot/reach"]
        assert _instances(reach, "Boxes2D:half_sizes") == len(report["segments"])
        assert all(not static and "time" in timelines for static, timelines, _ in reach)
        sims = entities[f"/state/{s}/plot/simulations"]
        assert _instances(sims, "LineStrips2D:strips") == trajectories.count * periods
        assert entities[f"/state/{s}/plot"] and entities[f"/state/{s}/plot/ticks"]
    for a, b in [("x_lead", "x_ego"), ("x_ego", "v_ego")]:
        assert _instances(entities[f"/phase/{a}__{b}/plot/reach"], "Boxes2D:half_sizes") == len(report["segments"])
        strips = _instances(entities[f"/phase/{a}__{b}/plot/simulations"], "LineStrips2D:strips")
        assert strips == trajectories.count * periods
    assert _instances(entities["/control/a_ego/plot/reach"], "Boxes2D:half_sizes") == len(report["control_sets"])
    assert _instances(entities["/control/a_ego/plot/simulations"], "LineStrips2D:strips") == trajectories.count * periods
    assert _instances(entities["/spec/1/plot/reach"], "Boxes2D:half_sizes") == len(report["segments"])
    assert _instances(entities["/spec/1/plot/simulations"], "LineStrips2D:strips") == trajectories.count * periods
    assert "/spec/2/plot/reach" not in entities  # spec 2 is a band in v_ego's view
    (static, _, spec), = entities["/state/v_ego/plot/spec"]
    assert static and spec.column("Boxes2D:labels").to_pylist() == [["spec 2 (always)"]]
    (mins_y,) = [c[1] - h[1] for c, h in zip(spec.column("Boxes2D:centers").to_pylist()[0],
                                                 spec.column("Boxes2D:half_sizes").to_pylist()[0])]
    assert abs(mins_y - 20.0) <= 2.0 ** -21 * 32  # rerun stores positions in float32: centre and half size rounded
    (_, _, cells), = entities["/cells/plot/cells"]
    assert cells.column("Boxes2D:labels").to_pylist() == [["cell 0", "cell 1"]]
    (_, _, text), = entities["/verdict"]
    doc = text.column("TextDocument:text").to_pylist()[0][0]
    assert doc.startswith("# ACC relu: unknown") and report["reason"] in doc
    assert f"reach segments: {len(report['segments'])}, control sets: {len(report['control_sets'])}" in doc
    assert "1. always during [0, 5]: x_lead - x_ego - 1.4 * v_ego - 10 >= 0" in doc and "1 holds, 1 unknown" in doc
    timelines = {t for chunks in entities.values() for _, ts, _ in chunks for t in ts}
    assert timelines == {"time"}
    assert RrdReader(path).blueprints()


def _witness(problem, trajectories):
    """Return the first simulation as a report's witness, and its number of periods."""
    one = dataclasses.replace(trajectories, x=trajectories.x[:1], u=trajectories.u[:1], errors=trajectories.errors[:1])
    samples = one.samples()[0]
    witness = {"initial": {}, "times": one.times().tolist(),
               "states": {s: samples[:, i].tolist() for i, s in enumerate(one.states)},
               "controls": {"a_ego": one.u[0, :, 0].tolist()}, "inputs": {}, "robustness": -1.0, "time": 1.0,
               "spec": problem.specs[0].describe()}
    return witness, one.t.shape[0]


def test_witness_and_rerun_verify(acc, tmp_path):
    problem, trajectories = acc
    witness, periods = _witness(problem, trajectories)
    path = tmp_path / "witness.rrd"
    report = report_from_simulations(problem, trajectories, witness=witness)
    write_recording(path, problem=problem, report=report, trajectories=None)
    entities = _entities(path)
    assert "/state/x_lead/plot/simulations" not in entities
    assert _instances(entities["/state/x_lead/plot/witness"], "LineStrips2D:strips") == periods
    assert _instances(entities["/control/a_ego/plot/witness"], "LineStrips2D:strips") == periods
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if rerun is None:
        pytest.skip("the rerun command (shipped with rerun-sdk) is not installed")
    done = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_unwritable_path_is_an_input_error(acc, tmp_path):
    from fmireach.errors import InputError

    problem, trajectories = acc
    with pytest.raises(InputError, match="--rerun .*missing.*existing, writable directory"):
        write_recording(tmp_path / "missing" / "r.rrd", problem=problem,
                        report=report_from_simulations(problem, trajectories))


def test_add_rerun_argument():
    import argparse

    parser = argparse.ArgumentParser()
    add_rerun_argument(parser)
    assert parser.parse_args([]).rerun is None
    assert parser.parse_args(["--rerun", "r.rrd"]).rerun == Path("r.rrd")


def test_simulate_command_writes_a_recording(tmp_path):
    from fmireach.cli import main

    path = tmp_path / "sim.rrd"
    assert main(["simulate", str(ACC), "--samples", "2", "--rerun", str(path)]) == 0
    entities = _entities(path)
    (_, _, text), = entities["/verdict"]
    doc = text.column("TextDocument:text").to_pylist()[0][0]
    assert doc.startswith("# ACC relu: no violation found") and "18 simulations" in doc
    assert _instances(entities["/state/v_ego/plot/simulations"], "LineStrips2D:strips") == 18 * 50
    assert "/state/v_ego/plot/reach" not in entities


def test_the_entities_are_those_of_the_reference(acc, tmp_path):
    # docs/reference.md lists the entity paths: X, A__B, U, I stand for names, VIEW for the views it names
    problem, trajectories = acc
    path = tmp_path / "all.rrd"
    report = report_from_simulations(problem, trajectories, witness=_witness(problem, trajectories)[0])
    write_recording(path, problem=problem, report=report, trajectories=trajectories)
    recorded = {e for e in _entities(path) if not e.startswith("/__")}  # rerun's own properties
    text = (REPO / "docs" / "reference.md").read_text(encoding="utf-8").split("\n## Recording\n", 1)[1]
    rows = [line.split(" | ")[0] for line in text.splitlines() if line.startswith("| `")]
    views = re.findall(r"`([^`]+)`", text.split("`VIEW` is any of", 1)[1].split(".", 1)[0])

    def pattern(documented: str) -> re.Pattern:
        view = "(" + "|".join(re.sub(r"[A-Z]+(__[A-Z]+)?", "[^/]+", v) for v in views) + ")"
        return re.compile(re.sub(r"/[A-Z]+(__[A-Z]+)?(?=/|$)", "/[^/]+", documented).replace("VIEW", view))

    documented = [pattern(p) for row in rows for p in re.findall(r"`([^`]+)`", row)]
    assert all(any(p.fullmatch(e) for p in documented) for e in recorded), \
        sorted(e for e in recorded if not any(p.fullmatch(e) for p in documented))
    assert all(any(p.fullmatch(e) for e in recorded) for p in documented), \
        [p.pattern for p in documented if not any(p.fullmatch(e) for e in recorded)]
