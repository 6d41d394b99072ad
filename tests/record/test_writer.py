"""Recordings read back with rerun's own reader: every view, the spec, the simulations, the verdict, the blueprint.

The report comes from closed-loop simulations of the ACC example split in two
cells along ``x_lead`` (``record_reports``).
"""

import dataclasses
import math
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
from fmireach.reach.falsify import FalsificationOptions, falsify
from fmireach.reach.problem import load_problem
from fmireach.reach.spec import Spec
from fmireach.record import add_rerun_argument, glyphs, layout, write_recording, writer

REPO = Path(__file__).parents[2]
ACC = REPO / "examples" / "acc" / "problem.toml"
# rerun stores positions in float32: a value read back is within this relative distance of the one written
F32 = 2.0 ** -22


def _entities(path):
    """Return entity -> list of (static, timelines, record batch) of the recording store."""
    out = defaultdict(list)
    for chunk in RrdReader(path).stream().to_chunks():
        out[chunk.entity_path].append((chunk.is_static, tuple(chunk.timeline_names), chunk.to_record_batch()))
    return out


def _instances(chunks, column):
    """Return the number of instances (boxes, strips) of ``column`` over every row of the chunks."""
    return sum(len(v) for _, _, batch in chunks if column in batch.schema.names
               for v in batch.column(column).to_pylist() if v is not None)


def _static(chunks):
    """Return the one static row of an entity as column -> value."""
    (batch,) = [b for static, _, b in chunks if static]
    assert batch.num_rows == 1
    return {name: batch.column(name).to_pylist()[0] for name in batch.schema.names}


def _boxes(chunks):
    """Return (row time in s, lo corner, hi corner, colour) of every box of the timed rows of an entity."""
    out = []
    for static, _, batch in chunks:
        if static or "Boxes2D:centers" not in batch.schema.names:
            continue
        times = [t.total_seconds() for t in batch.column("time").to_pylist()]
        for t, centers, halves, colours in zip(times, *(batch.column(f"Boxes2D:{c}").to_pylist()
                                                         for c in ("centers", "half_sizes", "colors"))):
            for c, h, colour in zip(centers, halves, colours):
                out.append((t, (c[0] - h[0], c[1] - h[1]), (c[0] + h[0], c[1] + h[1]), colour))
    return out


def _packed(rgba) -> int:
    """Return an (r, g, b, a) colour as rerun stores it (one 32-bit integer)."""
    r, g, b, a = rgba
    return (r << 24) | (g << 16) | (b << 8) | a


def _measure(intervals):
    """Return the length of the union of (lo, hi) intervals."""
    total, end = 0.0, -math.inf
    for lo, hi in sorted(intervals):
        if hi > end:
            total += hi - max(lo, end)
            end = hi
    return total


@pytest.fixture(scope="module")
def acc():
    problem = load_problem(ACC)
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
        assert _boxes(reach) and all(not static and "time" in timelines for static, timelines, _ in reach)
        sims = entities[f"/state/{s}/plot/simulations"]
        assert _instances(sims, "LineStrips2D:strips") == trajectories.count * periods
        plot = _static(entities[f"/state/{s}/plot"])
        assert plot["Transform3D:scale"] and plot["LineStrips2D:strips"]
    for a, b in [("x_lead", "x_ego"), ("x_ego", "v_ego")]:
        assert _boxes(entities[f"/phase/{a}__{b}/plot/reach"])
        strips = _instances(entities[f"/phase/{a}__{b}/plot/simulations"], "LineStrips2D:strips")
        assert strips == trajectories.count * periods
    assert _boxes(entities["/control/a_ego/plot/reach"])
    assert _instances(entities["/control/a_ego/plot/simulations"], "LineStrips2D:strips") == trajectories.count * periods
    assert _boxes(entities["/spec/1/plot/reach"])
    assert _instances(entities["/spec/1/plot/simulations"], "LineStrips2D:strips") == trajectories.count * periods
    assert "/spec/2/plot/reach" not in entities  # spec 2 is a band in v_ego's view
    spec = _static(entities["/state/v_ego/plot"])
    assert spec["Points2D:labels"] == ["spec 2 (always)"]
    (mins_y,) = [c[1] - h[1] for c, h in zip(spec["Boxes2D:centers"], spec["Boxes2D:half_sizes"])]
    assert abs(mins_y - 20.0) <= F32 * 64  # centre and half size are rounded to float32
    cells = _static(entities["/cells/plot"])
    assert cells["Points2D:labels"] == ["cell 0", "cell 1"] and len(cells["Boxes2D:centers"]) == 2
    assert len(_static(entities["/cells/plot/simulations"])["Points2D:positions"]) == trajectories.count
    (_, _, text), = entities["/verdict"]
    doc = text.column("TextDocument:text").to_pylist()[0][0]
    assert doc.startswith("# ACC relu: unknown") and report["reason"] in doc
    assert f"reach segments: {len(report['segments'])}, control sets: {len(report['control_sets'])}" in doc
    assert "1. always during [0, 5]: x_lead - x_ego - 1.4 * v_ego - 10 >= 0" in doc and "1 holds, 1 unknown" in doc
    timelines = {t for chunks in entities.values() for _, ts, _ in chunks for t in ts}
    assert timelines == {"time"}
    assert RrdReader(path).blueprints()


def test_every_entity_is_one_chunk(acc, tmp_path):
    # the web viewer ingests a bounded amount per frame it draws: the count of chunks sets the time a recording takes
    problem, trajectories = acc
    path = tmp_path / "acc.rrd"
    write_recording(path, problem=problem, report=report_from_simulations(problem, trajectories, points=2),
                    trajectories=trajectories)
    for entity, chunks in _entities(path).items():
        if not entity.startswith("/__"):  # rerun's own recording properties
            assert len(chunks) == 1, entity


def test_time_views_draw_the_union_of_the_segments_per_period_and_status(acc, tmp_path):
    problem, trajectories = acc
    report = report_from_simulations(problem, trajectories, points=2)
    path = tmp_path / "acc.rrd"
    write_recording(path, problem=problem, report=report, trajectories=trajectories)
    entities = _entities(path)
    statuses = {b["cell"]: _packed(layout.colour(b["status"])) for b in report["cell_boxes"]}
    period = problem.controller.period
    for i, s in enumerate(problem.states):
        drawn, wanted = defaultdict(list), defaultdict(list)
        for t, lo, hi, colour in _boxes(entities[f"/state/{s}/plot/reach"]):
            drawn[(round(lo[0], 4), round(hi[0], 4), colour)].append((lo[1], hi[1]))
            assert t == pytest.approx(math.floor(lo[0] / period + 1e-3) * period, abs=1e-9)  # at its period's start
        for seg in report["segments"]:
            wanted[(round(seg["t"][0], 4), round(seg["t"][1], 4), statuses[seg["cell"]])].append(
                (seg["lo"][i], seg["hi"][i]))
        assert set(drawn) == set(wanted), s
        for key, intervals in drawn.items():
            ordered = sorted(intervals)
            assert all(a[1] < b[0] for a, b in zip(ordered, ordered[1:])), (s, key)  # disjoint: overlaps merged
            exact = _measure(wanted[key])
            assert _measure(intervals) == pytest.approx(exact, rel=1e-6, abs=F32 * 1e3 * (1 + abs(ordered[0][0])))


def test_the_tube_is_drawn_above_the_simulations_and_the_witness_above_all(acc, tmp_path):
    problem, trajectories = acc
    witness, _ = _witness(problem, trajectories)
    path = tmp_path / "acc.rrd"
    write_recording(path, problem=problem, report=report_from_simulations(problem, trajectories, witness=witness),
                    trajectories=trajectories)
    entities = _entities(path)

    def order(entity, archetype):
        values = [v for _, _, b in entities[entity] if f"{archetype}:draw_order" in b.schema.names
                  for v in b.column(f"{archetype}:draw_order").to_pylist()]
        return max(x for v in values for x in (v if isinstance(v, list) else [v]))

    for view in ("/state/v_ego", "/phase/x_ego__v_ego", "/control/a_ego", "/spec/1"):
        sims = order(f"{view}/plot/simulations", "LineStrips2D")
        reach = order(f"{view}/plot/reach", "Boxes2D")
        assert sims < reach, view
        if view != "/spec/1":
            assert reach < order(f"{view}/plot/witness", "LineStrips2D"), view
    alpha = [c & 0xFF for c in _static_or_timed(entities["/state/v_ego/plot/simulations"], "LineStrips2D:colors")]
    assert min(alpha) == 255  # opaque: blending many translucent lines slows a software-rendered viewer


def _static_or_timed(chunks, column):
    return [c for _, _, b in chunks if column in b.schema.names for v in b.column(column).to_pylist() for c in v]


def test_tick_numbers_sit_at_their_ticks(acc, tmp_path):
    problem, trajectories = acc
    path = tmp_path / "acc.rrd"
    write_recording(path, problem=problem, report=report_from_simulations(problem, trajectories),
                    trajectories=trajectories)
    plot = _static(_entities(path)["/state/v_ego/plot"])
    (tx, ty, _), (sx, sy, _) = plot["Transform3D:translation"][0], plot["Transform3D:scale"][0]
    strips = [np.array(s) for s in plot["LineStrips2D:strips"]]
    frame = strips[0]
    x0, y0 = frame[:, 0].min(), frame[:, 1].min()
    tick_marks = [s for s in strips[1:] if len(s) == 2 and (s[0, 1] == s[1, 1] and s[0, 0] == x0)]
    assert len(tick_marks) >= 2
    numbers = [s for s in strips[1:] if not (len(s) == 2 and (s[0, 0] == x0 or s[0, 1] == y0))]
    for mark in tick_marks:  # the y-tick numbers left of a tick mark are centred on it vertically, in view units
        y = mark[0, 1]
        near = [p for s in numbers for p in s if p[0] < x0 and abs((p[1] - y) * sy) <= writer.TICK_HEIGHT]
        v = np.array([p[1] for p in near]) * sy
        assert near and (v.min() + v.max()) / 2 == pytest.approx(y * sy, abs=1e-3)
    assert sx > 0 and sy < 0 and tx is not None and ty is not None  # data units, flipped into the view


def test_glyphs_are_placed_at_their_anchor():
    for text in ("0", "-1.25", "1e+06", "30"):
        points = np.concatenate(glyphs.strokes(text, 10.0, 5.0, 6.0, "right"))
        assert points[:, 0].max() == pytest.approx(10.0) and (points[:, 1].min() + points[:, 1].max()) / 2 == \
            pytest.approx(5.0)
        points = np.concatenate(glyphs.strokes(text, 10.0, 5.0, 6.0, "top"))
        assert points[:, 1].max() == pytest.approx(5.0) and points[:, 1].min() == pytest.approx(-1.0)
        assert (points[:, 0].min() + points[:, 0].max()) / 2 == pytest.approx(10.0, abs=0.6)
        assert glyphs.width(text, 6.0) >= points[:, 0].max() - points[:, 0].min()
    with pytest.raises(ValueError, match="no glyph"):
        glyphs.strokes("x", 0, 0, 1, "top")


def test_an_at_spec_is_drawn_at_its_time_in_the_phase_plane(acc, tmp_path):
    problem, trajectories = acc
    at = Spec("at", (2.0, 2.0), parse_condition("v_ego >= 20").inequalities, "v_ego >= 20")
    problem = dataclasses.replace(problem, specs=(problem.specs[0], at))
    report = report_from_simulations(problem, trajectories, points=2)
    path = tmp_path / "at.rrd"
    write_recording(path, problem=problem, report=report, trajectories=trajectories)
    entities = _entities(path)
    plot = _static(entities["/phase/x_ego__v_ego/plot"])
    assert plot["Points2D:labels"] == ["spec 2 (at t = 2)"]
    (region, *slices) = [(c[0] - h[0], c[0] + h[0], c[1] - h[1]) for c, h in
                         zip(plot["Boxes2D:centers"], plot["Boxes2D:half_sizes"])]
    # x_ego is free in the spec: the region spans what is there at t = 2 (segments covering 2 s), not the whole axis
    covering = [seg for seg in report["segments"] if seg["t"][0] <= 2.0 <= seg["t"][1]]
    i = problem.states.index("x_ego")
    lo, hi = min(s["lo"][i] for s in covering), max(s["hi"][i] for s in covering)
    assert region[0] <= lo and hi <= region[1] and region[1] - region[0] <= 1.5 * (hi - lo)
    assert abs(region[2] - 20.0) <= F32 * 64 or region[2] > 20.0
    assert len(slices) == len({(s["lo"][i], s["hi"][i]) for s in covering}) or len(slices) == len(covering)
    state = _static(entities["/state/v_ego/plot"])
    assert state["Points2D:labels"] == ["spec 2 (at t = 2)"]
    (c, h), = zip(state["Boxes2D:centers"], state["Boxes2D:half_sizes"])
    assert c[0] == pytest.approx(2.0, abs=1e-6) and 0 < h[0] < 0.1  # a thin slab at t = 2


def _witness(problem, trajectories):
    """Return the first simulation as a report's witness, and its number of periods."""
    one = dataclasses.replace(trajectories, x=trajectories.x[:1], u=trajectories.u[:1], errors=trajectories.errors[:1])
    samples = one.samples()[0]
    witness = {"initial": {s: float(samples[0, i]) for i, s in enumerate(one.states)}, "times": one.times().tolist(),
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
    start = _static(entities["/cells/plot/witness"])  # the cells view is over x_lead (split) and v_lead
    assert start["Points2D:labels"] == ["witness"]
    (p,) = start["Points2D:positions"]
    assert p == pytest.approx([witness["initial"]["x_lead"], witness["initial"]["v_lead"]], rel=F32)
    phase = _static(entities["/phase/x_ego__v_ego/plot/witness"])
    assert phase["Points2D:positions"][0] == pytest.approx([witness["initial"]["x_ego"], witness["initial"]["v_ego"]],
                                                           rel=F32)
    (_, _, text), = entities["/verdict"]
    assert "witness (thick red line; its start is the red point): from x_lead = " in \
        text.column("TextDocument:text").to_pylist()[0][0]
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if rerun is None:
        pytest.skip("the rerun command (shipped with rerun-sdk) is not installed")
    done = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_many_cells_draw_union_outlines_in_phase_planes_and_one_box_per_projection(acc, tmp_path):
    problem, trajectories = acc
    many = dataclasses.replace(problem, analysis=dataclasses.replace(problem.analysis,
                                                                     split={"x_lead": 20, "v_lead": 5, "x_ego": 4}))
    report = report_from_simulations(many, trajectories, points=1)
    assert len(report["cell_boxes"]) == 400
    first = [seg for seg in report["segments"] if seg["cell"] == report["segments"][0]["cell"]]
    report["segments"] = [dict(seg, cell=c, lo=[v + 1e-3 * c for v in seg["lo"]], hi=[v + 1e-3 * c for v in seg["hi"]])
                          for c in range(400) for seg in first]  # every cell a tube of its own
    path = tmp_path / "many.rrd"
    write_recording(path, problem=many, report=report, trajectories=trajectories)
    entities = _entities(path)
    reach = entities["/phase/x_lead__x_ego/plot/reach"]
    assert _instances(reach, "LineStrips2D:strips") > 0  # outlines of more than OUTLINE_ABOVE boxes per period
    assert _instances(reach, "Boxes2D:centers") == 0
    cells = _static(entities["/cells/plot"])
    i, j = many.states.index("x_lead"), many.states.index("v_lead")
    projections = {(b["lo"][i], b["lo"][j], b["status"]) for b in report["cell_boxes"]}
    assert "Points2D:labels" not in cells and len(cells["Boxes2D:centers"]) == len(projections) < 400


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
    text = text.split("\n## ", 1)[0]  # the section alone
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
