"""Writing a recording: reach segments, control sets, simulations, spec regions, cells and verdict to a .rrd file.

Every plot is a ``Spatial2DView`` of boxes and line strips in data units,
placed by one ``Transform3D`` per view (scale and flip) so that axes of very
different spans (seconds against metres) fill a frame the size of the view's
panel in the blueprint (``layout.panel_frames``), value axis up.

The web viewer ingests a bounded amount of data per frame it draws, and a
frame takes long where it renders in software: what decides how long a
recording takes to show is the number of chunks it holds and how many
translucent lines it blends (simulations are opaque). So each plot has
one static entity (transform, frame, ticks, spec regions, labels) and one
entity per kind of timed data (reach boxes, simulations, witness), each sent
as a single chunk with one row per control period on the ``time`` timeline;
the blueprint's views show everything from the start up to the time cursor.
Boxes of one status that overlap in a time view are merged into their union
(exact); a phase plane with more than ``OUTLINE_ABOVE`` boxes of one status
in a period draws the outline of their union instead.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from fmireach.errors import InputError
from fmireach.record import glyphs, layout
from fmireach.sets.tube import Tube

TIMELINE = "time"
#: Height of tick numbers and the gaps around them (view units).
TICK_HEIGHT, TICK_LENGTH, TICK_GAP = 7.0, 2.0, 3.5
#: Draw order, bottom to top: frame, simulations, reach boxes, spec regions and their labels, witness.
ORDER = {"frame": 0.0, "simulations": 30.0, "reach": 40.0, "spec": 45.0, "labels": 46.0, "witness": 50.0}
#: Line widths (negative radii are screen points: lines keep their width when zooming).
_FRAME, _SIMULATION, _BOX, _SPEC, _WITNESS = -0.6, -0.5, -0.8, -1.6, -1.6
_FRAME_COLOUR = (150, 150, 150, 255)
#: Above this many boxes of one status in one period, a phase plane draws the outline of their union.
OUTLINE_ABOVE = 256
#: Raster (cells per side of the plotted range) of those outlines.
OUTLINE_RASTER = 400
#: Sampling intervals drawn of a simulation over the whole horizon at most (at least 2 per period; the
#: samples are 20 per period, more than a plot resolves).
DRAWN_INTERVALS = 100
#: Cells labelled in the cells view at most.
LABELLED_CELLS = 32


@dataclass(frozen=True)
class _Axes:
    """A plot: entity ``origin``, its title, its data ranges, its plotted frame."""

    origin: str
    title: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    frame: tuple[float, float]
    right_margin: float = 4.0

    @property
    def scale(self) -> tuple[float, float]:
        """Return view units per data unit along x and y."""
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        return self.frame[0] / (x1 - x0), self.frame[1] / (y1 - y0)

    def data(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return data points of frame points (u right, v up, in view units from the frame's lower left)."""
        sx, sy = self.scale
        return np.c_[self.x_range[0] + np.asarray(u) / sx, self.y_range[0] + np.asarray(v) / sy]


def write(path, *, problem, report: Mapping, trajectories=None, pairs: Sequence[tuple[str, str]] | None = None,
          warnings: Sequence[str] = ()) -> int:
    """Return the size in bytes of the recording written to ``path`` (through a temporary file and a rename)."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir() or not os.access(directory, os.W_OK):
        raise InputError(f"--rerun {path}: cannot be written; expected a path in an existing, writable directory")
    tmp = str(directory / f".{path.name}.{os.getpid()}.tmp")
    try:
        _Recording(problem, report, trajectories, pairs, list(warnings)).save(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path.stat().st_size


class _Recording:
    """One recording being assembled: the data of every view, then ``save``."""

    def __init__(self, problem, report: Mapping, trajectories, pairs, warnings: list[str]):
        self.problem, self.report, self.warnings = problem, report, warnings
        self.states = tuple(report.get("states") or problem.states)
        self.controls = tuple(report.get("controls") or ())
        n = len(self.states)
        tube = Tube.of(report.get("segments") or [], n)
        self.cells, self.t, self.lo, self.hi = tube.cell, tube.t, tube.lo, tube.hi
        self.statuses = layout.cell_statuses(report)
        self.status = np.array([self.statuses.get(int(c), "none") for c in self.cells], dtype=object)
        self.width = layout.group_width(problem)
        self.group = layout.groups(self.t, self.width)
        finite = np.all(np.isfinite(self.lo) & np.isfinite(self.hi), axis=1)
        if not np.all(finite):
            self.warnings.append(f"{int(np.sum(~finite))} segments are unbounded in some state; "
                                 "their boxes are not drawn where they are")
        self.regions, self.undrawn = layout.regions(problem.specs, self.states)
        self.margin_specs = [i for i, spec in enumerate(problem.specs)
                             if set(spec.variables) <= set(self.states)
                             and any(u.startswith(f"spec {i + 1}: ") for u in self.undrawn)]
        self.pairs = list(pairs) if pairs is not None else layout.phase_pairs(self.states, problem.specs)
        self.sim = _Simulations.of(trajectories, self.states, self.controls)
        self.witness = _Simulations.of_witness(report.get("witness"), self.states, self.controls, self.width)
        self.control_sets = list(report.get("control_sets") or [])
        end = max([float(problem.horizon)] + ([float(self.t[:, 1].max())] if len(self.t) else []))
        self.time_range = (-0.02 * end, 1.02 * end)
        middle = len(self.pairs) + len(self.margin_specs) + len(self.controls)
        self.frames = layout.panel_frames(len(self.states), middle)
        self._margins: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}  # filled by margin_axes
        self._cell_data: tuple = ()  # filled by cells_axes

    # -- views -------------------------------------------------------------
    def _values(self, name: str) -> list[np.ndarray]:
        out = [s.values(name) for s in (self.sim, self.witness) if s is not None and s.has(name)]
        return out + [np.array(r.bounds[name]) for r in self.regions if name in r.bounds]

    def state_axes(self, i: int) -> _Axes:
        name = self.states[i]
        y = layout.plot_range(self._values(name), [self.lo[:, i], self.hi[:, i]])
        return _Axes(f"/state/{_part(name)}", f"{name} over t [s]", self.time_range, y, self.frames["state"])

    def phase_axes(self, a: str, b: str) -> _Axes:
        ia, ib = self.states.index(a), self.states.index(b)
        x = layout.plot_range(self._values(a), [self.lo[:, ia], self.hi[:, ia]])
        y = layout.plot_range(self._values(b), [self.lo[:, ib], self.hi[:, ib]])
        return _Axes(f"/phase/{_part(a)}__{_part(b)}", f"{b} over {a}", x, y, self.frames["middle"])

    def control_axes(self, j: int) -> _Axes:
        name = self.controls[j]
        values = [s.control(j) for s in (self.sim, self.witness) if s is not None and s.u is not None]
        tube = [np.array([_num(c["lo"][j], -math.inf) for c in self.control_sets]),
                np.array([_num(c["hi"][j], math.inf) for c in self.control_sets])] if self.control_sets else []
        return _Axes(f"/control/{_part(name)}", f"control {name} over t [s]", self.time_range,
                     layout.plot_range(values, tube), self.frames["middle"])

    def margin_axes(self, i: int) -> _Axes:
        """Return the margin view of spec i, computing its bounds per segment and the simulations' margins."""
        spec = self.problem.specs[i]
        bounds = layout.margin_bounds(spec, self.lo, self.hi, self.states)
        values = None
        if self.sim is not None and all(self.sim.has(v) for v in spec.variables):
            values = layout.margin_values(spec, {v: self.sim.x[..., self.sim.names.index(v)] for v in spec.variables})
        self._margins[i] = (bounds, values)
        y = layout.plot_range([np.zeros(1)] + ([values] if values is not None else []), [bounds[:, 0], bounds[:, 1]])
        return _Axes(f"/spec/{i + 1}", f"spec {i + 1}: margin over t [s]", self.time_range, y,
                     self.frames["middle"])

    def cells_axes(self) -> _Axes:
        """Return the cells view over the two states split into most pieces."""
        boxes = self.report.get("cell_boxes") or []
        lo = np.array([b["lo"] for b in boxes], dtype=float).reshape(-1, len(self.states))
        hi = np.array([b["hi"] for b in boxes], dtype=float).reshape(-1, len(self.states))
        if not boxes:
            lo = np.array([[self.problem.initial[s][0] for s in self.states]])
            hi = np.array([[self.problem.initial[s][1] for s in self.states]])
        distinct = [len(np.unique(lo[:, d])) + (hi[0, d] > lo[0, d]) for d in range(len(self.states))]
        order = sorted(range(len(self.states)), key=lambda d: (-distinct[d], d))
        a, b = order[:2] if len(order) >= 2 else (order[0], order[0])
        self._cell_data = (a, b, lo, hi)
        x = layout.plot_range([lo[:, a], hi[:, a]])
        y = layout.plot_range([lo[:, b], hi[:, b]])
        # room on the right for the witness's label, often at a corner of the initial set
        return _Axes("/cells", f"initial cells: {self.states[b]} over {self.states[a]}", x, y,
                     self.frames["cells"], 20.0)

    # -- writing -----------------------------------------------------------
    def save(self, target: str) -> None:
        """Return nothing; log every view and the blueprint into ``target``."""
        states = [self.state_axes(i) for i in range(len(self.states))]
        phases = [self.phase_axes(a, b) for a, b in self.pairs]
        controls = [self.control_axes(j) for j in range(len(self.controls))]
        margins = [self.margin_axes(i) for i in self.margin_specs]
        cells = self.cells_axes()
        rec = rr.RecordingStream("fmireach", recording_id=f"fmireach-{self.problem.name}", send_properties=True)
        rec.save(target, default_blueprint=self.blueprint(states, phases + margins, controls, cells))
        rec.set_log_tick_enabled(False)
        rec.set_log_time_enabled(False)
        with rec:
            rec.send_recording_name(self.problem.name)
            for i, axes in enumerate(states):
                self.log_state(rec, axes, i)
            for (a, b), axes in zip(self.pairs, phases):
                self.log_phase(rec, axes, self.states.index(a), self.states.index(b))
            for j, axes in enumerate(controls):
                self.log_control(rec, axes, j)
            for i, axes in zip(self.margin_specs, margins):
                self.log_margin(rec, axes, i)
            self.log_cells(rec, cells)
            rec.log("/verdict", rr.TextDocument(self.text(), media_type="text/markdown"), static=True)

    def log_state(self, rec, axes: _Axes, i: int) -> None:
        """Return nothing; log state i over time: spec bands, segment boxes, simulations, witness."""
        name = self.states[i]
        regions = [(r, _widen_at(r.window, self.time_range), r.bounds[name]) for r in self.regions if name in r.bounds]
        _static(rec, axes, *_spec_boxes(axes, regions))
        _send_boxes(rec, f"{axes.origin}/plot/reach", self._time_boxes(self.t[:, 0], self.t[:, 1],
                                                                        self.lo[:, i], self.hi[:, i]))
        for sims, entity in self._strips():
            if sims.has(name):
                _send_strips(rec, f"{axes.origin}/plot/{entity}", sims.strips_over_time(name), *_style(entity))

    def log_phase(self, rec, axes: _Axes, ia: int, ib: int) -> None:
        """Return nothing; log a phase plane: spec regions (an ``at`` spec at its time), segment boxes, simulations."""
        a, b = self.states[ia], self.states[ib]
        regions, slices = [], []
        for r in self.regions:
            if a not in r.bounds and b not in r.bounds:
                continue
            box = [r.bounds.get(a, (-math.inf, math.inf)), r.bounds.get(b, (-math.inf, math.inf))]
            if r.kind == "at":
                extent, slice_boxes = self._at_time(r.window[0], ia, ib)
                for d in (0, 1):  # a side the spec leaves free spans what is there at its time, not the whole axis
                    if not math.isfinite(box[d][0]) and not math.isfinite(box[d][1]) and extent is not None:
                        box[d] = extent[d]
                slices.append(slice_boxes)
            regions.append((r, box[0], box[1]))
        spec = _spec_boxes(axes, regions)
        if slices:
            mins = np.concatenate([s[0] for s in slices])
            maxs = np.concatenate([s[1] for s in slices])
            spec = _add_boxes(spec, mins, maxs, layout.SPEC_COLOUR, _BOX)
        _static(rec, axes, *spec)
        ok = np.all(np.isfinite(self.lo[:, [ia, ib]]) & np.isfinite(self.hi[:, [ia, ib]]), axis=1)
        rows: dict[float, list] = {}
        for g in np.unique(self.group[ok]):
            for status in np.unique(self.status[ok & (self.group == g)]):
                sel = ok & (self.group == g) & (self.status == status)
                mins, maxs = np.unique(np.c_[self.lo[sel][:, [ia, ib]], self.hi[sel][:, [ia, ib]]], axis=0).reshape(
                    -1, 2, 2).transpose(1, 0, 2)
                rows.setdefault(float(g) * self.width, []).append((mins, maxs, layout.colour(status)))
        _send_boxes(rec, f"{axes.origin}/plot/reach", rows, axes)
        for sims, entity in self._strips():
            if sims.has(a) and sims.has(b):
                _send_strips(rec, f"{axes.origin}/plot/{entity}", sims.strips_phase(a, b), *_style(entity))
                if entity == "witness":
                    start = np.c_[sims.values(a)[:, 0], sims.values(b)[:, 0]]
                    rec.log(f"{axes.origin}/plot/witness", rr.Points2D(start, radii=-4.0, colors=layout.WITNESS_COLOUR,
                                                                       draw_order=ORDER["witness"]), static=True)

    def _at_time(self, t: float, ia: int, ib: int) -> tuple[list[tuple[float, float]] | None, tuple]:
        """Return the extent in (a, b) of what is there at time t (segments covering t, simulations at t), and
        those segments' boxes (mins, maxs; none beyond ``OUTLINE_ABOVE``)."""
        cover = (self.t[:, 0] <= t) & (t <= self.t[:, 1])
        cover &= np.all(np.isfinite(self.lo[:, [ia, ib]]) & np.isfinite(self.hi[:, [ia, ib]]), axis=1)
        lo, hi = self.lo[cover][:, [ia, ib]], self.hi[cover][:, [ia, ib]]
        parts_lo, parts_hi = [lo], [hi]
        if self.sim is not None and self.sim.has(self.states[ia]) and self.sim.has(self.states[ib]):
            p = np.c_[self.sim.at(self.states[ia], t), self.sim.at(self.states[ib], t)]
            p = p[np.all(np.isfinite(p), axis=1)]
            parts_lo.append(p)
            parts_hi.append(p)
        lo_all, hi_all = np.concatenate(parts_lo), np.concatenate(parts_hi)
        boxes = (lo, hi) if 0 < len(lo) <= OUTLINE_ABOVE else (np.zeros((0, 2)), np.zeros((0, 2)))
        if lo_all.size == 0:
            return None, boxes
        a, b = lo_all.min(axis=0), hi_all.max(axis=0)
        pad = 0.1 * np.maximum(b - a, 1e-9 + 1e-9 * np.abs(a))
        return [(float(a[d] - pad[d]), float(b[d] + pad[d])) for d in (0, 1)], boxes

    def log_control(self, rec, axes: _Axes, j: int) -> None:
        """Return nothing; log control j over time: control-set boxes per period, simulated controls."""
        _static(rec, axes)
        if self.control_sets:
            k = np.array([int(c["k"]) for c in self.control_sets])
            cells = np.array([int(c.get("cell", 0)) for c in self.control_sets])
            lo = np.array([_num(c["lo"][j], -math.inf) for c in self.control_sets])
            hi = np.array([_num(c["hi"][j], math.inf) for c in self.control_sets])
            status = np.array([self.statuses.get(int(c), "none") for c in cells], dtype=object)
            start = k * self.width
            _send_boxes(rec, f"{axes.origin}/plot/reach", self._time_boxes(start, start + self.width, lo, hi, status,
                                                                            groups=k))
        for sims, entity in self._strips():
            if sims.u is not None:
                _send_strips(rec, f"{axes.origin}/plot/{entity}", sims.strips_control(j), *_style(entity))

    def log_margin(self, rec, axes: _Axes, i: int) -> None:
        """Return nothing; log the margin's bounds per segment, its sign region over the window, the simulations' margins."""
        spec = self.problem.specs[i]
        bounds, values = self._margins[i]
        region = layout.Region(i, spec.kind, spec.window, {"margin": (0.0, math.inf)})
        _static(rec, axes, *_spec_boxes(axes, [(region, _widen_at(spec.window, self.time_range), (0.0, math.inf))]))
        _send_boxes(rec, f"{axes.origin}/plot/reach", self._time_boxes(self.t[:, 0], self.t[:, 1],
                                                                        bounds[:, 0], bounds[:, 1]))
        if values is not None:
            def strips():
                for k in range(self.sim.t.shape[0]):
                    drawn = self.sim.drawn
                    found = [np.c_[self.sim.t[k, drawn], values[m, k, drawn]] for m in range(self.sim.count)]
                    yield float(self.sim.t[k, 0]), [p for p in found if np.all(np.isfinite(p))]

            _send_strips(rec, f"{axes.origin}/plot/simulations", strips(), *_style("simulations"))

    def _time_boxes(self, t0, t1, lo, hi, status=None, groups=None) -> dict[float, list]:
        """Return a time plot's boxes per period start: per time interval and status, the union of the intervals
        [lo, hi] as disjoint boxes (exact); boxes with an infinite side are left out."""
        status = self.status if status is None else status
        groups = self.group if groups is None else groups
        ok = np.isfinite(t0) & np.isfinite(t1) & np.isfinite(lo) & np.isfinite(hi)
        rows: dict[float, list] = {}
        if not np.any(ok):
            return rows
        t0, t1, lo, hi, status, groups = t0[ok], t1[ok], lo[ok], hi[ok], status[ok], groups[ok]
        names = sorted(set(status.tolist()))
        intervals, index = np.unique(np.c_[t0, t1], axis=0, return_inverse=True)
        index = index.ravel()
        code = np.array([names.index(s) for s in status])
        keys, mlo, mhi = layout.merge_intervals(index * len(names) + code, lo, hi)
        interval, which = keys // len(names), keys % len(names)
        group_of = np.empty(len(intervals), dtype=np.int64)
        group_of[index] = groups
        entry_group = group_of[interval]
        for g in np.unique(entry_group):
            for c in np.unique(which[entry_group == g]):
                part = (entry_group == g) & (which == c)
                iv = intervals[interval[part]]
                rows.setdefault(float(g) * self.width, []).append(
                    (np.c_[iv[:, 0], mlo[part]], np.c_[iv[:, 1], mhi[part]], layout.colour(names[c])))
        return rows

    def log_cells(self, rec, axes: _Axes) -> None:
        """Return nothing; log the initial cells coloured by status, the simulations' initial points, the witness's."""
        a, b, lo, hi = self._cell_data
        boxes = self.report.get("cell_boxes") or []
        statuses = [str(c.get("status", "none")) for c in boxes] or ["none"]
        labels = [f"cell {int(c['cell'])}" for c in boxes] or ["X0"]
        mins, maxs = np.c_[lo[:, a], lo[:, b]], np.c_[hi[:, a], hi[:, b]]
        colours = np.array([layout.colour(s) for s in statuses], dtype=np.uint8)
        if len(labels) > LABELLED_CELLS:  # many cells share a projection: one box per projection and status
            _, first = np.unique(np.c_[mins, maxs, colours], axis=0, return_index=True)
            mins, maxs, colours, labels = mins[first], maxs[first], colours[first], None
        extra = [rr.Boxes2D(mins=mins, sizes=maxs - mins, colors=colours, radii=_BOX, draw_order=ORDER["reach"])]
        if labels:  # at the middle of each cell's top edge: the viewer hangs a label below its anchor
            extra.append(rr.Points2D(np.c_[(mins[:, 0] + maxs[:, 0]) / 2, maxs[:, 1]], radii=-1.0, colors=colours,
                                     labels=labels, show_labels=True, draw_order=ORDER["labels"]))
        _static(rec, axes, extra=extra)
        if self.sim is not None and self.sim.has(self.states[a]) and self.sim.has(self.states[b]):
            p = np.c_[self.sim.values(self.states[a])[:, 0], self.sim.values(self.states[b])[:, 0]]
            rec.log(f"{axes.origin}/plot/simulations", rr.Points2D(
                p[np.all(np.isfinite(p), axis=1)], radii=-2.0, colors=layout.SIMULATION_POINT_COLOUR,
                draw_order=ORDER["simulations"]), static=True)
        w = self.witness
        if w is not None and w.has(self.states[a]) and w.has(self.states[b]):
            start = np.c_[w.values(self.states[a])[:, 0], w.values(self.states[b])[:, 0]]
            rec.log(f"{axes.origin}/plot/witness", rr.Points2D(start, radii=-5.0, colors=layout.WITNESS_COLOUR,
                                                               labels=["witness"], show_labels=True,
                                                               draw_order=ORDER["witness"]), static=True)

    def _strips(self):
        """Return (simulations, entity name) of what is drawn as line strips: the simulations, then the witness."""
        return [(s, e) for s, e in ((self.sim, "simulations"), (self.witness, "witness")) if s is not None]

    # -- text and layout ---------------------------------------------------
    def text(self) -> str:
        """Return the verdict document (markdown): verdict, reason, cells, specs, settings, warnings, legend."""
        r = self.report
        lines = [f"# {self.problem.name}: {r.get('verdict', '?')}", "", str(r.get("reason", "")), ""]
        statuses = self.statuses
        counts = {s: list(statuses.values()).count(s) for s in ("holds", "unknown", "violated") if s in statuses.values()}
        if r.get("cells") or statuses:
            lines.append(f"- cells: {r.get('cells', len(statuses))}"
                         + (" (" + ", ".join(f"{v} {k}" for k, v in counts.items()) + ")" if counts else ""))
        if len(self.t) or self.control_sets:
            lines.append(f"- reach segments: {len(self.t)}, control sets: {len(self.control_sets)}")
        if self.sim is not None:
            lines.append(f"- simulations: {self.sim.count}")
        if r.get("witness"):
            w = r["witness"]
            start = ", ".join(f"{k} = {v:.6g}" for k, v in (w.get("initial") or {}).items())
            lines.append(f"- witness (thick red line; its start is the red point): from {start or '?'}, "
                         f"violates {w.get('spec', '?')} at t = {w.get('time', '?')}")
        if r.get("elapsed_s") is not None:
            lines.append(f"- elapsed: {float(r['elapsed_s']):.3g} s")
        if r.get("mode_sequences") is not None:
            lines += _mode_lines(r)
        lines += ["", "## Specifications", ""]
        lines += [f"{i + 1}. {s.describe()}" for i, s in enumerate(self.problem.specs)] or ["none"]
        if self.undrawn:
            lines += ["", "Not drawable in the state views (more than one state, or not affine); "
                      "see the spec's margin view (min over its conditions g >= 0):", ""]
            lines += [f"- {u}" for u in self.undrawn]
        settings = r.get("settings") or {}
        if settings:
            lines += ["", "## Settings", "", "| setting | value |", "|---|---|"]
            lines += [f"| {k} | {v} |" for k, v in settings.items()]
        warnings = list(r.get("warnings") or []) + self.warnings
        lines += ["", "## Warnings", ""] + ([f"- {w}" for w in warnings] or ["none"])
        lines += ["", "## Legend", "",
                  "Boxes: reach segments and control sets, coloured by their cell's status "
                  "(green holds, orange unknown, red violated, blue: no status), drawn above the simulations. "
                  "Yellow: regions a spec requires (an `at` spec at its time, with the reach boxes of that time "
                  "in yellow in the phase planes); red: regions it forbids. "
                  "Thin lines: simulations of the FMU binary in closed loop; thick red: the witness. "
                  "Views show everything up to the time cursor."]
        return "\n".join(lines)

    def blueprint(self, states, phases, controls, cells) -> rrb.Blueprint:
        """Return the layout: state plots left, phase planes and controls middle, verdict and cells right."""
        upto = rr.VisibleTimeRange(TIMELINE, start=rr.TimeRangeBoundary.infinite(),
                                   end=rr.TimeRangeBoundary.cursor_relative(seconds=0.0))

        def view(axes: _Axes) -> rrb.Spatial2DView:
            (left, right), (top, bottom) = _bounds(axes)
            return rrb.Spatial2DView(origin=axes.origin, name=axes.title, time_ranges=upto,
                                     visual_bounds=rrb.VisualBounds2D(x_range=[left, right], y_range=[top, bottom]))

        left = rrb.Grid(*[view(a) for a in states], grid_columns=layout.state_columns(len(states)),
                        name="states over time")
        middle = [view(a) for a in phases + controls]
        right = rrb.Vertical(rrb.TextDocumentView(origin="/verdict", name="verdict"), view(cells),
                             row_shares=list(layout.RIGHT_ROWS))
        columns = [left] + ([rrb.Vertical(*middle)] if middle else []) + [right]
        first, centre, last = layout.COLUMN_SHARES
        shares = [first] + ([centre] if middle else []) + [last]
        return rrb.Blueprint(rrb.Horizontal(*columns, column_shares=shares), rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
                             collapse_panels=True)


class _Simulations:
    """Trajectories per period: ``t`` (K, P + 1), ``x`` (m, K, P + 1, n) over ``names``, ``u`` (m, K, controls).

    ``drawn`` are the sample indices within a period that line strips go
    through: both ends and evenly spaced ones between, at most
    ``DRAWN_INTERVALS`` over the horizon (every sample when ``thin`` is False).
    """

    def __init__(self, t, x, names, u, thin: bool = True):
        self.t, self.x, self.names, self.u = t, x, tuple(names), u
        periods, points = t.shape
        step = max(1, min(math.ceil(periods * (points - 1) / DRAWN_INTERVALS), (points - 1) // 2)) if thin else 1
        self.drawn = np.unique(np.r_[np.arange(0, points, step), points - 1])

    @property
    def count(self) -> int:
        return self.x.shape[0]

    @classmethod
    def of(cls, trajectories, states, controls):
        if trajectories is None or trajectories.count == 0:
            return None
        names = [s for s in states if s in trajectories.states]
        x = trajectories.x[..., [trajectories.states.index(s) for s in names]]
        u = None
        if controls and all(c in trajectories.inputs for c in controls):
            u = trajectories.u[..., [trajectories.inputs.index(c) for c in controls]]
        return cls(np.asarray(trajectories.t), np.asarray(x, dtype=float), names, u)

    @classmethod
    def of_witness(cls, witness, states, controls, width):
        """Return the witness (report JSON) cut into its control periods, or None."""
        if not witness:
            return None
        times = np.asarray(witness["times"], dtype=float)
        names = [s for s in states if s in witness["states"]]
        values = np.array([[np.nan if v is None else v for v in witness["states"][s]] for s in names], dtype=float).T
        wc = witness.get("controls") or {}
        periods = len(next(iter(wc.values()))) if wc else round((times[-1] - times[0]) / width)
        if periods < 1 or (times.size - 1) % periods:
            periods = 1
        per = (times.size - 1) // periods
        index = np.arange(periods)[:, None] * per + np.arange(per + 1)[None, :]
        u = None
        if controls and all(c in wc for c in controls):
            u = np.array([[wc[c][k] for c in controls] for k in range(periods)], dtype=float)[None]
        return cls(times[index], values[index][None], names, u, thin=False)

    def has(self, name: str) -> bool:
        return name in self.names

    def values(self, name: str) -> np.ndarray:
        """Return the samples of one state: shape (m, K (P + 1))."""
        return self.x[..., self.names.index(name)].reshape(self.count, -1)

    def at(self, name: str, t: float) -> np.ndarray:
        """Return each trajectory's state ``name`` at time t (linear between samples): shape (m,)."""
        times = self.t.ravel()
        return np.array([np.interp(t, times, v) for v in self.values(name)])

    def control(self, j: int) -> np.ndarray:
        return self.u[..., j]

    def strips_over_time(self, name: str):
        """Yield per period its start time and the (t, name) strips of every trajectory that is finite there."""
        i = self.names.index(name)
        for k in range(self.t.shape[0]):
            strips = [np.c_[self.t[k, self.drawn], self.x[m, k, self.drawn, i]] for m in range(self.count)]
            yield float(self.t[k, 0]), [s for s in strips if np.all(np.isfinite(s))]

    def strips_phase(self, a: str, b: str):
        """Yield per period its start time and the (a, b) strips of every trajectory that is finite there."""
        ia, ib = self.names.index(a), self.names.index(b)
        for k in range(self.t.shape[0]):
            strips = [np.c_[self.x[m, k, self.drawn, ia], self.x[m, k, self.drawn, ib]] for m in range(self.count)]
            yield float(self.t[k, 0]), [s for s in strips if np.all(np.isfinite(s))]

    def strips_control(self, j: int):
        """Yield per period its start time and each trajectory's control j as a horizontal step."""
        for k in range(self.t.shape[0]):
            t0, t1 = float(self.t[k, 0]), float(self.t[k, -1])
            strips = [np.array([[t0, self.u[m, k, j]], [t1, self.u[m, k, j]]]) for m in range(self.count)]
            yield t0, [s for s in strips if np.all(np.isfinite(s))]


#: Mode sequences listed per cell in the verdict document; the report has them all.
_SEQUENCES_SHOWN = 5


def _mode_lines(report: Mapping) -> list[str]:
    """Return the verdict document's section on a mode controller's branches: per cell its mode sequences."""
    lines = ["", f"## Branches of the mode {report.get('mode', '?')}", "",
             f"Most branches followed in one period, summed over cells: {report.get('branches', '?')}", ""]
    for row in report["mode_sequences"]:
        seqs = row.get("modes") or []
        shown = [" ".join(m) for m in seqs[:_SEQUENCES_SHOWN]]
        more = f" (and {len(seqs) - _SEQUENCES_SHOWN} more)" if len(seqs) > _SEQUENCES_SHOWN else ""
        lines.append(f"- cell {row.get('cell')}: {row.get('branches')} branches; "
                     + ("; ".join(shown) or "no period run") + more)
    return lines


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def _num(v, missing: float) -> float:
    return missing if v is None else float(v)


def _style(entity: str) -> tuple[float, tuple[int, int, int, int], float]:
    """Return (radius, colour, draw order) of the line strips of ``simulations`` or ``witness``."""
    if entity == "witness":
        return _WITNESS, layout.WITNESS_COLOUR, ORDER["witness"]
    return _SIMULATION, layout.SIMULATION_COLOUR, ORDER["simulations"]


def _widen_at(window: tuple[float, float], time_range: tuple[float, float]) -> tuple[float, float]:
    """Return an ``at`` spec's instant as a thin slab of 1 % of the time axis (a zero-width box is invisible)."""
    if window[1] > window[0]:
        return window
    half = 0.005 * (time_range[1] - time_range[0])
    return (window[0] - half, window[0] + half)


def _clip(v: float, lo: float, hi: float) -> float:
    return min(max(v, lo), hi)


def _spec_boxes(axes: _Axes, boxes) -> tuple[list, list, list, list, list]:
    """Return mins, maxs, colours, radii and labels of spec regions (x interval, y interval), clipped to the plot."""
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    mins, maxs, colours, radii, labels = [], [], [], [], []
    for r, (a, b), (c, d) in boxes:
        a, b, c, d = _clip(a, x0, x1), _clip(b, x0, x1), _clip(c, y0, y1), _clip(d, y0, y1)
        if b < a or d < c:
            continue
        mins.append((a, c))
        maxs.append((b, d))
        colours.append(r.colour)
        radii.append(_SPEC)
        labels.append(f"spec {r.spec + 1} (" + (f"at t = {r.window[0]:g})" if r.kind == "at" else f"{r.kind})"))
    return mins, maxs, colours, radii, labels


def _add_boxes(spec, mins, maxs, colour, radius):
    """Return ``spec`` (as ``_spec_boxes`` returns it) with unlabelled boxes added after the labelled ones."""
    m, M, c, r, labels = spec
    return (m + [tuple(p) for p in mins], M + [tuple(p) for p in maxs], c + [colour] * len(mins),
            r + [radius] * len(mins), labels)


def _bounds(axes: _Axes) -> tuple[tuple[float, float], tuple[float, float]]:
    """Return the view's visual bounds (view units, y down): the frame, its tick numbers and a margin."""
    w, h = axes.frame
    widest = max([glyphs.width(label, TICK_HEIGHT) for _, label in _ticks(axes)[1]] or [0.0])
    left = TICK_GAP + widest + 3.0
    return (-left, w + axes.right_margin), (-5.0, h + TICK_GAP + TICK_HEIGHT + 3.0)


def _ticks(axes: _Axes) -> tuple[list[tuple[float, str]], list[tuple[float, str]]]:
    """Return the x and y ticks as (value, label) pairs, fewer where neighbouring numbers would touch."""
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    sx, sy = axes.scale
    for count in (5, 4, 3, 2, 1):
        xt = [(t, f"{t:g}") for t in layout.ticks(x0, x1, count)]
        widest = max(glyphs.width(label, TICK_HEIGHT) for _, label in xt)
        if len(xt) < 2 or (xt[1][0] - xt[0][0]) * sx >= widest + 2 * TICK_HEIGHT:
            break
    for count in (5, 4, 3, 2, 1):
        yt = [(v, f"{v:g}") for v in layout.ticks(y0, y1, count)]
        if len(yt) < 2 or (yt[1][0] - yt[0][0]) * sy >= 2 * TICK_HEIGHT:
            break
    return xt, yt


def _decorations(axes: _Axes) -> list[np.ndarray]:
    """Return the frame, the tick marks and the tick numbers as strips in data units."""
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    w, h = axes.frame
    sx, sy = axes.scale
    frame = axes.data([0, w, w, 0, 0], [0, 0, h, h, 0])
    strips = [frame]
    xt, yt = _ticks(axes)
    for t, label in xt:
        u = (t - x0) * sx
        strips.append(axes.data([u, u], [0, -TICK_LENGTH]))
        strips += [axes.data(p[:, 0], p[:, 1]) for p in glyphs.strokes(label, u, -TICK_GAP, TICK_HEIGHT, "top")]
    for v, label in yt:
        q = (v - y0) * sy
        strips.append(axes.data([0, -TICK_LENGTH], [q, q]))
        strips += [axes.data(p[:, 0], p[:, 1]) for p in glyphs.strokes(label, -TICK_GAP, q, TICK_HEIGHT, "right")]
    return strips


def _static(rec, axes: _Axes, mins=(), maxs=(), colours=(), radii=(), labels=(), extra=()) -> None:
    """Return nothing; log the view's static entity in one row: its transform (data units to the plotted frame),
    frame, ticks and tick numbers, spec regions with their labels (at each region's upper left), and ``extra``."""
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    sx, sy = axes.scale
    parts = [rr.Transform3D(translation=[-x0 * sx, y1 * sy, 0.0], scale=[sx, -sy, 1.0]),
             rr.LineStrips2D(_decorations(axes), radii=_FRAME, colors=_FRAME_COLOUR, draw_order=ORDER["frame"])]
    if mins:
        mins, maxs = np.asarray(mins, dtype=float), np.asarray(maxs, dtype=float)
        parts.append(rr.Boxes2D(mins=mins, sizes=maxs - mins, colors=colours, radii=radii, draw_order=ORDER["spec"]))
        if labels:
            # the viewer hangs labels below their anchor: at the middle of a region's top edge, inside the region
            corners = np.c_[(mins[: len(labels), 0] + maxs[: len(labels), 0]) / 2, maxs[: len(labels), 1]]
            parts.append(rr.Points2D(corners, radii=-1.0, colors=colours[: len(labels)], labels=labels,
                                     show_labels=True, draw_order=ORDER["labels"]))
    parts += list(extra)
    rec.log(f"{axes.origin}/plot", *parts, static=True)


def _send_boxes(rec, entity: str, rows: Mapping[float, list], axes: _Axes | None = None) -> None:
    """Return nothing; send the boxes of every period as one chunk, one row per period.

    ``rows`` maps a period's start time to a list of (mins, maxs, colour)
    groups; with ``axes`` (a phase plane), a group of more than
    ``OUTLINE_ABOVE`` boxes is drawn as the outline of its union.
    """
    times, centers, halves, colours, box_counts = [], [], [], [], []
    outlines, outline_colours, outline_counts = [], [], []
    for t in sorted(rows):
        n_boxes = n_outlines = 0
        for mins, maxs, colour in rows[t]:
            if axes is not None and len(mins) > OUTLINE_ABOVE:
                segments = layout.union_outline(mins, maxs, axes.x_range, axes.y_range, OUTLINE_RASTER)
                outlines += list(segments)
                outline_colours += [colour] * len(segments)
                n_outlines += len(segments)
            else:
                centers.append((mins + maxs) / 2)
                halves.append((maxs - mins) / 2)
                colours += [colour] * len(mins)
                n_boxes += len(mins)
        times.append(t)
        box_counts.append(n_boxes)
        outline_counts.append(n_outlines)
    if not times:
        return
    index = [rr.TimeColumn(TIMELINE, duration=times)]
    columns = []
    if sum(box_counts):
        columns += rr.Boxes2D.columns(centers=np.concatenate(centers), half_sizes=np.concatenate(halves),
                                      colors=np.array(colours, dtype=np.uint8)).partition(box_counts)
        columns += rr.Boxes2D.columns(radii=np.full(len(times), _BOX), draw_order=np.full(len(times), ORDER["reach"]))
    if sum(outline_counts):
        columns += rr.LineStrips2D.columns(strips=outlines, colors=np.array(outline_colours, dtype=np.uint8)).partition(
            outline_counts)
        columns += rr.LineStrips2D.columns(radii=np.full(len(times), _BOX),
                                           draw_order=np.full(len(times), ORDER["reach"]))
    if columns:
        rec.send_columns(entity, indexes=index, columns=columns)


def _send_strips(rec, entity: str, periods, radius: float, colour, order: float) -> None:
    """Return nothing; send line strips given per period as (start time, strips) in one chunk, one row per period."""
    times, strips, counts = [], [], []
    for t0, found in periods:
        if found:
            times.append(t0)
            strips += found
            counts.append(len(found))
    if not times:
        return
    rows = len(times)
    rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=times)],
                     columns=[*rr.LineStrips2D.columns(strips=strips).partition(counts),
                              *rr.LineStrips2D.columns(radii=np.full(rows, radius),
                                                       colors=np.tile(np.array(colour, dtype=np.uint8), (rows, 1)),
                                                       draw_order=np.full(rows, order))])
