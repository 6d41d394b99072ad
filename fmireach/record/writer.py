"""Writing a recording: reach segments, control sets, simulations, spec regions, cells and verdict to a .rrd file.

Every plot is a ``Spatial2DView`` of boxes and line strips in data units,
placed by one ``Transform3D`` per view (scale and flip) so that axes of very
different spans (seconds against metres) fill a wide frame, value axis up.
Reach segments are batched as one ``Boxes2D`` per view and control period,
simulations as one ``LineStrips2D`` per view and period, each logged at the
period's start on the ``time`` timeline; the blueprint's views show everything
from the start up to the time cursor, so tubes and trajectories advance with
the timeline and the whole run shows at its end.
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
from fmireach.record import layout

TIMELINE = "time"
#: Plotted frame of time plots and of phase planes (view units).
TIME_FRAME, PHASE_FRAME = (200.0, 100.0), (100.0, 100.0)
_LINE, _BOX, _TICK = -1.2, -1.0, -2.0  # negative radii are screen points: lines keep their width when zooming


@dataclass(frozen=True)
class _Axes:
    """A plot: entity ``origin``, its axis names and data ranges, its plotted frame."""

    origin: str
    title: str
    x_name: str
    y_name: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    frame: tuple[float, float]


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
        segments = list(report.get("segments") or [])
        self.cells, self.t, self.lo, self.hi = layout.segment_arrays(segments, n)
        statuses = layout.cell_statuses(report)
        self.status = [statuses.get(int(c), "none") for c in self.cells]
        self.width = layout.group_width(problem)
        self.group = layout.groups(self.t, self.width)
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
        self._margins: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}  # filled by margin_axes
        self._cell_data: tuple = ()  # filled by cells_axes

    # -- views -------------------------------------------------------------
    def _values(self, name: str) -> list[np.ndarray]:
        out = [s.values(name) for s in (self.sim, self.witness) if s is not None and s.has(name)]
        return out + [np.array(r.bounds[name]) for r in self.regions if name in r.bounds]

    def state_axes(self, i: int) -> _Axes:
        name = self.states[i]
        y = layout.plot_range(self._values(name), [self.lo[:, i], self.hi[:, i]])
        return _Axes(f"/state/{_part(name)}", f"{name} over t", "t [s]", name, self.time_range, y, TIME_FRAME)

    def phase_axes(self, a: str, b: str) -> _Axes:
        ia, ib = self.states.index(a), self.states.index(b)
        x = layout.plot_range(self._values(a), [self.lo[:, ia], self.hi[:, ia]])
        y = layout.plot_range(self._values(b), [self.lo[:, ib], self.hi[:, ib]])
        return _Axes(f"/phase/{_part(a)}__{_part(b)}", f"{b} over {a}", a, b, x, y, PHASE_FRAME)

    def control_axes(self, j: int) -> _Axes:
        name = self.controls[j]
        values = [s.control(j) for s in (self.sim, self.witness) if s is not None and s.u is not None]
        tube = [np.array([c["lo"][j] for c in self.control_sets], dtype=float),
                np.array([c["hi"][j] for c in self.control_sets], dtype=float)] if self.control_sets else []
        return _Axes(f"/control/{_part(name)}", f"control {name} over t", "t [s]", name, self.time_range,
                     layout.plot_range(values, tube), TIME_FRAME)

    def margin_axes(self, i: int) -> _Axes:
        """Return the margin view of spec i, computing its bounds per segment and the simulations' margins."""
        spec = self.problem.specs[i]
        bounds = layout.margin_bounds(spec, self.lo, self.hi, self.states)
        values = None
        if self.sim is not None and all(self.sim.has(v) for v in spec.variables):
            values = layout.margin_values(spec, {v: self.sim.x[..., self.sim.names.index(v)] for v in spec.variables})
        self._margins[i] = (bounds, values)
        y = layout.plot_range([np.zeros(1)] + ([values] if values is not None else []), [bounds[:, 0], bounds[:, 1]])
        return _Axes(f"/spec/{i + 1}", f"spec {i + 1}: margin over t", "t [s]", "margin", self.time_range, y,
                     TIME_FRAME)

    def log_margin(self, rec, axes: _Axes, i: int) -> None:
        """Return nothing; log the margin's bounds per segment, its sign region over the window, the simulations' margins."""
        spec = self.problem.specs[i]
        bounds, values = self._margins[i]
        region = layout.Region(i, spec.kind, spec.window, {"margin": (0.0, math.inf)})
        _regions(rec, axes, [(region, _widen_at(spec.window, self.time_range), (0.0, math.inf))], time_axis=True)
        self._log_tube(rec, axes, self.t[:, 0], self.t[:, 1] - self.t[:, 0], bounds[:, 0], bounds[:, 1])
        if values is not None:
            for k in range(self.sim.t.shape[0]):
                strips = [np.c_[self.sim.t[k], values[m, k]] for m in range(self.sim.count)]
                rec.set_time(TIMELINE, duration=float(self.sim.t[k, 0]))
                rec.log(f"{axes.origin}/plot/simulations", rr.LineStrips2D(
                    [p for p in strips if np.all(np.isfinite(p))], radii=_LINE, colors=layout.SIMULATION_COLOUR,
                    draw_order=30))

    # -- writing -----------------------------------------------------------
    def save(self, target: str) -> None:
        """Return nothing; log every view and the blueprint into ``target``."""
        states = [self.state_axes(i) for i in range(len(self.states))]
        phases = [self.phase_axes(a, b) for a, b in self.pairs]
        controls = [self.control_axes(j) for j in range(len(self.controls))]
        margins = [self.margin_axes(i) for i in self.margin_specs]
        cells = self.cells_axes()
        rec = rr.RecordingStream("fmireach", recording_id=f"fmireach-{self.problem.name}",
                                 send_properties=True)
        rec.save(target, default_blueprint=self.blueprint(states, phases + margins, controls, cells))
        rec.set_log_tick_enabled(False)
        rec.set_log_time_enabled(False)
        with rec:
            rec.send_recording_name(self.problem.name)
            for axes in states + phases + controls + margins + [cells]:
                _frame(rec, axes)
            rec.log("/verdict", rr.TextDocument(self.text(), media_type="text/markdown"), static=True)
            self.log_cells(rec, cells)
            for i, axes in enumerate(states):
                self.log_state(rec, axes, i)
            for (a, b), axes in zip(self.pairs, phases):
                self.log_phase(rec, axes, self.states.index(a), self.states.index(b))
            for j, axes in enumerate(controls):
                self.log_control(rec, axes, j)
            for i, axes in zip(self.margin_specs, margins):
                self.log_margin(rec, axes, i)

    def log_state(self, rec, axes: _Axes, i: int) -> None:
        """Return nothing; log state i over time: spec bands, segment boxes, simulations."""
        name = self.states[i]
        boxes = [(r, _widen_at(r.window, self.time_range), r.bounds[name]) for r in self.regions if name in r.bounds]
        _regions(rec, axes, boxes, time_axis=True)
        self._log_tube(rec, axes, self.t[:, 0], self.t[:, 1] - self.t[:, 0], self.lo[:, i], self.hi[:, i])
        for sims, path, colour, radius, order in self._strips():
            if sims.has(name):
                for t0, strips in sims.strips_over_time(name):
                    rec.set_time(TIMELINE, duration=t0)
                    rec.log(f"{axes.origin}/plot/{path}", rr.LineStrips2D(strips, radii=radius, colors=colour, draw_order=order))

    def log_phase(self, rec, axes: _Axes, ia: int, ib: int) -> None:
        """Return nothing; log a phase plane: spec boxes, segment boxes, simulations."""
        a, b = self.states[ia], self.states[ib]
        boxes = []
        for r in self.regions:
            if a in r.bounds or b in r.bounds:
                boxes.append((r, r.bounds.get(a, (-math.inf, math.inf)), r.bounds.get(b, (-math.inf, math.inf))))
        _regions(rec, axes, boxes, time_axis=False)
        self._log_tube(rec, axes, self.lo[:, ia], self.hi[:, ia] - self.lo[:, ia], self.lo[:, ib], self.hi[:, ib])
        for sims, path, colour, radius, order in self._strips():
            if sims.has(a) and sims.has(b):
                for t0, strips in sims.strips_phase(a, b):
                    rec.set_time(TIMELINE, duration=t0)
                    rec.log(f"{axes.origin}/plot/{path}", rr.LineStrips2D(strips, radii=radius, colors=colour, draw_order=order))

    def log_control(self, rec, axes: _Axes, j: int) -> None:
        """Return nothing; log control j over time: control-set boxes per period, simulated controls."""
        if self.control_sets:
            k = np.array([int(c["k"]) for c in self.control_sets])
            cells = np.array([int(c.get("cell", 0)) for c in self.control_sets])
            lo = np.array([_num(c["lo"][j], -math.inf) for c in self.control_sets])
            hi = np.array([_num(c["hi"][j], math.inf) for c in self.control_sets])
            statuses = layout.cell_statuses(self.report)
            colours = np.array([layout.colour(statuses.get(int(c))) for c in cells], dtype=np.uint8)
            for step in np.unique(k):
                sel = (k == step) & np.isfinite(lo) & np.isfinite(hi)
                if np.any(sel):
                    rec.set_time(TIMELINE, duration=float(step) * self.width)
                    rec.log(f"{axes.origin}/plot/reach", rr.Boxes2D(
                        mins=np.c_[np.full(sel.sum(), step * self.width), lo[sel]],
                        sizes=np.c_[np.full(sel.sum(), self.width), hi[sel] - lo[sel]],
                        colors=colours[sel], radii=_BOX, draw_order=20))
        for sims, path, colour, radius, order in self._strips():
            if sims.u is not None:
                for t0, strips in sims.strips_control(j):
                    rec.set_time(TIMELINE, duration=t0)
                    rec.log(f"{axes.origin}/plot/{path}", rr.LineStrips2D(strips, radii=radius, colors=colour, draw_order=order))

    def _strips(self):
        """Return (simulations, entity name, colour, radius, draw order) of what is drawn as line strips."""
        out = []
        if self.sim is not None:
            out.append((self.sim, "simulations", layout.SIMULATION_COLOUR, _LINE, 30))
        if self.witness is not None:
            out.append((self.witness, "witness", layout.WITNESS_COLOUR, 2 * _LINE, 40))
        return out

    def _log_tube(self, rec, axes: _Axes, x, w, lo, hi) -> None:
        """Return nothing; log the boxes (x, lo) + (w, hi - lo) one batch per segment group."""
        finite = np.isfinite(x) & np.isfinite(w) & np.isfinite(lo) & np.isfinite(hi)
        if np.any(~finite) and not any("unbounded" in s for s in self.warnings):
            self.warnings.append(f"{int(np.sum(~finite))} segment boxes are unbounded and not drawn")
        colours = np.array([layout.colour(s) for s in self.status], dtype=np.uint8).reshape(-1, 4)
        for g in np.unique(self.group):
            sel = (self.group == g) & finite
            if np.any(sel):
                rec.set_time(TIMELINE, duration=float(g) * self.width)
                rec.log(f"{axes.origin}/plot/reach", rr.Boxes2D(
                    mins=np.c_[x[sel], lo[sel]], sizes=np.c_[w[sel], hi[sel] - lo[sel]],
                    colors=colours[sel], radii=_BOX, draw_order=20))

    # -- cells -------------------------------------------------------------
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
        return _Axes("/cells", f"initial cells over ({self.states[a]}, {self.states[b]})",
                     self.states[a], self.states[b], x, y, PHASE_FRAME)

    def log_cells(self, rec, axes: _Axes) -> None:
        """Return nothing; log the initial cells coloured by status and the simulations' initial points."""
        a, b, lo, hi = self._cell_data
        boxes = self.report.get("cell_boxes") or []
        statuses = [str(c.get("status", "none")) for c in boxes] or ["none"]
        labels = [f"cell {int(c['cell'])}" for c in boxes] or ["X0"]
        rec.log(f"{axes.origin}/plot/cells", rr.Boxes2D(
            mins=np.c_[lo[:, a], lo[:, b]], sizes=np.c_[hi[:, a] - lo[:, a], hi[:, b] - lo[:, b]],
            colors=[layout.colour(s) for s in statuses],
            labels=labels, show_labels=len(labels) <= 32, radii=_BOX), static=True)
        if self.sim is not None and self.sim.has(self.states[a]) and self.sim.has(self.states[b]):
            p = np.c_[self.sim.values(self.states[a])[:, 0], self.sim.values(self.states[b])[:, 0]]
            rec.log(f"{axes.origin}/plot/simulations", rr.Points2D(
                p[np.all(np.isfinite(p), axis=1)], radii=-2.0, colors=layout.SIMULATION_COLOUR), static=True)

    # -- text and layout ---------------------------------------------------
    def text(self) -> str:
        """Return the verdict document (markdown): verdict, reason, cells, specs, settings, warnings, legend."""
        r = self.report
        lines = [f"# {self.problem.name}: {r.get('verdict', '?')}", "", str(r.get("reason", "")), ""]
        statuses = layout.cell_statuses(r)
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
            lines.append(f"- witness (red): violates {w.get('spec', '?')} at t = {w.get('time', '?')}")
        if r.get("elapsed_s") is not None:
            lines.append(f"- elapsed: {float(r['elapsed_s']):.3g} s")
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
                  "(green holds, orange unknown, red violated, blue: no status). "
                  "Yellow boxes: regions a spec requires; red: regions it forbids. "
                  "Lines: simulations of the FMU binary in closed loop (red: the witness). "
                  "Views show everything up to the time cursor."]
        return "\n".join(lines)

    def blueprint(self, states, phases, controls, cells) -> rrb.Blueprint:
        """Return the layout: state plots left, phase planes and controls middle, verdict and cells right."""
        upto = rr.VisibleTimeRange(TIMELINE, start=rr.TimeRangeBoundary.infinite(),
                                   end=rr.TimeRangeBoundary.cursor_relative(seconds=0.0))

        def view(axes: _Axes) -> rrb.Spatial2DView:
            w, h = axes.frame
            return rrb.Spatial2DView(origin=axes.origin, name=axes.title, time_ranges=upto,
                                     visual_bounds=rrb.VisualBounds2D(x_range=[-0.16 * w, 1.12 * w],
                                                                      y_range=[-0.14 * h, 1.14 * h]))

        left = rrb.Grid(*[view(a) for a in states], grid_columns=2 if len(states) > 3 else 1, name="states over time")
        middle = [view(a) for a in phases + controls]
        right = rrb.Vertical(rrb.TextDocumentView(origin="/verdict", name="verdict"), view(cells), row_shares=[3, 2])
        columns = [left] + ([rrb.Vertical(*middle)] if middle else []) + [right]
        shares = [3.0] + ([2.0] if middle else []) + [1.6]
        return rrb.Blueprint(rrb.Horizontal(*columns, column_shares=shares), rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
                             collapse_panels=True)


class _Simulations:
    """Trajectories per period: ``t`` (K, P + 1), ``x`` (m, K, P + 1, n) over ``names``, ``u`` (m, K, controls)."""

    def __init__(self, t, x, names, u):
        self.t, self.x, self.names, self.u = t, x, tuple(names), u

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
        return cls(times[index], values[index][None], names, u)

    def has(self, name: str) -> bool:
        return name in self.names

    def values(self, name: str) -> np.ndarray:
        """Return the samples of one state: shape (m, K (P + 1))."""
        return self.x[..., self.names.index(name)].reshape(self.count, -1)

    def control(self, j: int) -> np.ndarray:
        return self.u[..., j]

    def strips_over_time(self, name: str):
        """Yield per period its start time and the (t, name) strips of every trajectory that is finite there."""
        i = self.names.index(name)
        for k in range(self.t.shape[0]):
            strips = [np.c_[self.t[k], self.x[m, k, :, i]] for m in range(self.count)]
            yield float(self.t[k, 0]), [s for s in strips if np.all(np.isfinite(s))]

    def strips_phase(self, a: str, b: str):
        """Yield per period its start time and the (a, b) strips of every trajectory that is finite there."""
        ia, ib = self.names.index(a), self.names.index(b)
        for k in range(self.t.shape[0]):
            strips = [np.c_[self.x[m, k, :, ia], self.x[m, k, :, ib]] for m in range(self.count)]
            yield float(self.t[k, 0]), [s for s in strips if np.all(np.isfinite(s))]

    def strips_control(self, j: int):
        """Yield per period its start time and each trajectory's control j as a horizontal step."""
        for k in range(self.t.shape[0]):
            t0, t1 = float(self.t[k, 0]), float(self.t[k, -1])
            strips = [np.array([[t0, self.u[m, k, j]], [t1, self.u[m, k, j]]]) for m in range(self.count)]
            yield t0, [s for s in strips if np.all(np.isfinite(s))]


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def _num(v, missing: float) -> float:
    return missing if v is None else float(v)


def _widen_at(window: tuple[float, float], time_range: tuple[float, float]) -> tuple[float, float]:
    """Return an ``at`` spec's instant as a thin slab of 1 % of the time axis (a zero-width box is invisible)."""
    if window[1] > window[0]:
        return window
    half = 0.005 * (time_range[1] - time_range[0])
    return (window[0] - half, window[0] + half)


def _clip(v: float, lo: float, hi: float) -> float:
    return min(max(v, lo), hi)


def _regions(rec, axes: _Axes, boxes, time_axis: bool) -> None:
    """Return nothing; log spec regions (x interval, y interval) clipped to the plot, static."""
    if not boxes:
        return
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    mins, sizes, colours, labels = [], [], [], []
    for r, (a, b), (c, d) in boxes:
        a, b, c, d = _clip(a, x0, x1), _clip(b, x0, x1), _clip(c, y0, y1), _clip(d, y0, y1)
        if b < a or d < c:
            continue
        mins.append((a, c))
        sizes.append((b - a, d - c))
        colours.append(r.colour)
        when = "" if not time_axis else (f" at t = {r.window[0]:g}" if r.kind == "at" else "")
        labels.append(f"spec {r.spec + 1} ({r.kind}{when})")
    if mins:
        rec.log(f"{axes.origin}/plot/spec", rr.Boxes2D(mins=mins, sizes=sizes, colors=colours, labels=labels,
                                                       show_labels=False, radii=2 * _BOX, draw_order=10), static=True)
        # the viewer places box labels before this view's flip; a point at each box's upper left carries them instead
        corners = [(x, y + h) for (x, y), (_, h) in zip(mins, sizes)]
        rec.log(f"{axes.origin}/plot/spec_labels", rr.Points2D(corners, radii=-1.0, colors=colours, labels=labels,
                                                               show_labels=True, draw_order=11), static=True)


def _frame(rec, axes: _Axes) -> None:
    """Return nothing; log the view's transform (data units to the plotted frame), its frame and tick labels."""
    (x0, x1), (y0, y1) = axes.x_range, axes.y_range
    w, h = axes.frame
    sx, sy = w / (x1 - x0), h / (y1 - y0)
    rec.log(f"{axes.origin}/plot", rr.Transform3D(translation=[-x0 * sx, y1 * sy, 0.0], scale=[sx, -sy, 1.0]),
            static=True)
    rec.log(f"{axes.origin}/plot/frame", rr.LineStrips2D([[(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]],
                                                         radii=-0.75, colors=(160, 160, 160, 255), draw_order=0),
            static=True)
    xt, yt = layout.ticks(x0, x1), layout.ticks(y0, y1)
    points = [(t, y0) for t in xt] + [(x0, v) for v in yt] + [(x1 + 0.04 * (x1 - x0), y0), (x0, y1 + 0.06 * (y1 - y0))]
    labels = [f"{t:g}" for t in xt] + [f"{v:g}" for v in yt] + [axes.x_name, axes.y_name]
    rec.log(f"{axes.origin}/plot/ticks", rr.Points2D(points, radii=_TICK, labels=labels, show_labels=True,
                                                     colors=(160, 160, 160, 255), draw_order=1), static=True)
