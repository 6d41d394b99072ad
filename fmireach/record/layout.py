"""What a recording draws, as plain data: views, drawable specification regions, segment groups, plot ranges.

Nothing here imports rerun, so the choices (which pairs get a phase plane,
which conditions can be drawn, how segments are batched) are testable alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from fmireach.expr import compile as compile_program

#: Colours (RGBA) of cell statuses; "none" when the report gives no status per cell.
STATUS_COLOURS = {"holds": (46, 160, 67, 200), "violated": (214, 39, 40, 220),
                  "unknown": (255, 127, 14, 200), "none": (31, 119, 180, 200)}
#: Colour of specification regions a trajectory must stay in or reach, and of forbidden ones (``never``).
SPEC_COLOUR, FORBIDDEN_COLOUR = (230, 180, 0, 255), (214, 39, 40, 255)
#: Colour of simulations and of the witness. Simulation lines are opaque, light blue (about blue at
#: 60 % opacity on the viewer's white background): under software rendering the web viewer takes
#: 20 s longer to draw a 12-state recording whose 80 simulations are translucent (docs/recordings.md).
SIMULATION_COLOUR, WITNESS_COLOUR = (150, 150, 230, 255), (214, 39, 40, 255)
#: Colour of the simulations' initial points in the cells view (a few points: darker, to be seen).
SIMULATION_POINT_COLOUR = (90, 90, 200, 255)
#: Groups of segments per horizon when there is no control period (open loop).
OPEN_LOOP_GROUPS = 100


@dataclass(frozen=True)
class Region:
    """A drawable part of a spec: the box ``bounds`` (name -> (lo, hi), infinite sides allowed) over ``window``."""

    spec: int
    kind: str
    window: tuple[float, float]
    bounds: dict[str, tuple[float, float]]

    @property
    def colour(self) -> tuple[int, int, int, int]:
        """Return the region's colour: forbidden (never) or required (always, eventually, at)."""
        return FORBIDDEN_COLOUR if self.kind == "never" else SPEC_COLOUR


def phase_pairs(states: Sequence[str], specs: Sequence) -> list[tuple[str, str]]:
    """Return the phase-plane pairs: consecutive spec variables (in state order), else consecutive states."""
    used = set().union(*(set(s.variables) for s in specs)) if specs else set()
    names = [s for s in states if s in used]
    if len(names) < 2:
        names = list(states)
    if len(names) < 2:
        return []
    pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)]
    if len(names) % 2:
        pairs.append((names[-2], names[-1]))
    return pairs


def _affine(expr, name: str) -> tuple[float, float] | None:
    """Return (a, b) with expr == a * name + b when it looks affine at a few points, else None."""
    program = compile_program([expr], [name])
    probe = np.array([0.0, 1.0, 2.0, -3.5, 10.0])
    with np.errstate(all="ignore"):
        g = np.broadcast_to(np.asarray(program.evaluate([probe])[0], dtype=np.float64), probe.shape)
    b, a = g[0], g[1] - g[0]
    if not (np.all(np.isfinite(g)) and a != 0):
        return None
    scale = 1e-9 * (abs(a) + abs(b) + 1.0)
    return (float(a), float(b)) if np.all(np.abs(g - (a * probe + b)) <= scale * (1 + np.abs(probe))) else None


def regions(specs: Sequence, states: Sequence[str]) -> tuple[list[Region], list[str]]:
    """Return the drawable regions of the specs and the conditions that cannot be drawn (as text).

    A conjunct is drawable when it depends on one state and is affine in it
    (``x <= 0.6``, ``2 * v - 1 >= 0``): it bounds that state. The region of a
    spec is the box of its drawable conjuncts; the others are listed.
    """
    out, undrawn = [], []
    for i, spec in enumerate(specs):
        bounds: dict[str, tuple[float, float]] = {}
        for q in spec.conditions:
            names = sorted(q.expr.variables())
            ab = _affine(q.expr, names[0]) if len(names) == 1 and names[0] in states else None
            if ab is None:
                undrawn.append(f"spec {i + 1}: {q.to_string()}")
                continue
            a, b = ab
            lo, hi = bounds.get(names[0], (-math.inf, math.inf))
            edge = -b / a
            bounds[names[0]] = (max(lo, edge), hi) if a > 0 else (lo, min(hi, edge))
        if bounds:
            out.append(Region(i, spec.kind, tuple(spec.window), bounds))
    return out, undrawn


def group_width(problem) -> float:
    """Return the time width of a segment group: the control period, or a hundredth of the horizon."""
    if problem.controller is not None:
        return float(problem.controller.period)
    return float(problem.horizon) / OPEN_LOOP_GROUPS


def groups(t: np.ndarray, width: float) -> np.ndarray:
    """Return the group index of each segment: the control period (or time slice) its start lies in."""
    return np.floor(t[:, 0] / width * (1 + 1e-12) + 1e-9).astype(np.int64)


def colour(status: str | None) -> tuple[int, int, int, int]:
    """Return the RGBA colour of a cell status (the "none" colour for a missing or unrecognised one)."""
    return STATUS_COLOURS.get(status or "none", STATUS_COLOURS["none"])


def cell_statuses(report: Mapping) -> dict[int, str]:
    """Return cell -> status from the report's ``cell_boxes`` (empty when the report has none)."""
    return {int(b["cell"]): str(b.get("status", "none")) for b in report.get("cell_boxes") or []}


def plot_range(values: Sequence[np.ndarray], tube: Sequence[np.ndarray] = ()) -> tuple[float, float]:
    """Return the (lo, hi) a plot axis spans: every finite value, the reach tube without its far outliers.

    Tube values more than ten times the 1 %-99 % quantile span beyond those
    quantiles (one exploding segment of an unknown cell) do not squash the
    view; such boxes still reach beyond the frame.
    """
    parts = [np.asarray(v, dtype=np.float64).ravel() for v in values]
    for v in tube:
        v = np.asarray(v, dtype=np.float64).ravel()
        v = v[np.isfinite(v)]
        if v.size:
            q0, q1 = np.quantile(v, [0.01, 0.99])
            span = 10 * (q1 - q0)
            parts.append(v[(v >= q0 - span) & (v <= q1 + span)])
    finite = np.concatenate([p[np.isfinite(p)] for p in parts]) if parts else np.zeros(0)
    if finite.size == 0:
        return (0.0, 1.0)
    lo, hi = float(np.min(finite)), float(np.max(finite))
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(lo) * 0.05, 0.5)
    return (lo - pad, hi + pad)


def ticks(lo: float, hi: float, count: int = 5) -> list[float]:
    """Return about ``count`` round tick values inside [lo, hi] (steps of 1, 2 or 5 times a power of ten)."""
    span = hi - lo
    if not (span > 0 and math.isfinite(span)):
        return [lo]
    raw = span / count
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    first = math.ceil(lo / step) * step
    return [round(first + i * step, 12) for i in range(int((hi - first) / step) + 1)]


def margin_bounds(spec, lo: np.ndarray, hi: np.ndarray, states: Sequence[str]) -> np.ndarray:
    """Return (G, 2) bounds of the spec's margin (min over conjuncts of g_i) over each segment's hull.

    Returns B such that {min_i g_i(x) : x in segment g} ⊆ [B_g0, B_g1] (interval
    evaluation on the hull, ``Spec.condition_values``, on all segments at
    once); an unbounded hull or a conjunct leaving its domain gives infinite ends.
    """
    from fmireach.arith import Interval

    cols = [states.index(v) for v in spec.variables]
    out = np.tile([-math.inf, math.inf], (lo.shape[0], 1))
    finite = np.all(np.isfinite(lo[:, cols]) & np.isfinite(hi[:, cols]), axis=1)
    if not np.any(finite):
        return out
    hull = {v: Interval(lo[finite, c], hi[finite, c]) for v, c in zip(spec.variables, cols)}
    values = spec.condition_values(hull)
    if all(isinstance(v, Interval) for v in values):
        n = int(np.sum(finite))
        out[finite, 0] = np.min([np.broadcast_to(v.lo, (n,)) for v in values], axis=0)
        out[finite, 1] = np.min([np.broadcast_to(v.hi, (n,)) for v in values], axis=0)
        return out
    for g in np.flatnonzero(finite):  # some conjunct leaves its domain somewhere: find where, segment by segment
        bounds = spec.condition_bounds({v: (float(lo[g, c]), float(hi[g, c])) for v, c in zip(spec.variables, cols)})
        out[g] = (min(b[0] for b in bounds), min(b[1] for b in bounds))
    return out


def margin_values(spec, values: Mapping[str, np.ndarray]) -> np.ndarray:
    """Return the spec's margin (min over conjuncts of g_i) at sampled values (name -> array, all one shape)."""
    g = spec.program.evaluate([np.asarray(values[v], dtype=np.float64) for v in spec.variables])
    shape = np.shape(values[spec.variables[0]])
    with np.errstate(invalid="ignore"):
        return np.min(np.stack([np.broadcast_to(np.asarray(v, dtype=np.float64), shape) for v in g]), axis=0)


def merge_intervals(keys: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (keys, lo, hi) of disjoint intervals whose union per key is that of the given ones (exact).

    Intervals of one key that overlap or touch become one; the result is
    sorted by key, then by lo. Ends must be finite.
    """
    keys, lo, hi = (np.asarray(a) for a in (keys, lo, hi))
    if keys.size == 0:
        return keys, lo, hi
    order = np.lexsort((lo, keys))
    k, a, b = keys[order], lo[order], hi[order]
    # ranks instead of values, so that a running maximum can restart at each key by an integer offset
    _, rank = np.unique(np.concatenate([a, b]), return_inverse=True)
    ra, rb = rank[: a.size], rank[a.size:]
    group = np.concatenate([[0], np.cumsum(k[1:] != k[:-1])])
    offset = group * (2 * a.size + 1)
    reach = np.maximum.accumulate(rb + offset)
    start = np.ones(a.size, dtype=bool)
    start[1:] = (group[1:] != group[:-1]) | (ra[1:] + offset[1:] > reach[:-1])
    first = np.flatnonzero(start)
    return k[first], a[first], np.maximum.reduceat(b, first)


def union_outline(mins: np.ndarray, maxs: np.ndarray, x_range: tuple[float, float], y_range: tuple[float, float],
                  cells: int) -> np.ndarray:
    """Return the outline of the union of boxes as segments (m, 2, 2), on a raster of cells x cells over the ranges.

    Returns an outline of U such that every box (clipped to the ranges) ⊆ U:
    each box is rounded outward to the raster, so the outline lies at most one
    raster cell outside the exact union. Collinear edges are joined.
    """
    (x0, x1), (y0, y1) = x_range, y_range
    dx, dy = (x1 - x0) / cells, (y1 - y0) / cells
    with np.errstate(invalid="ignore"):
        ix0 = np.clip(np.floor((mins[:, 0] - x0) / dx), 0, cells).astype(np.int64)
        ix1 = np.clip(np.ceil((maxs[:, 0] - x0) / dx), 0, cells).astype(np.int64)
        iy0 = np.clip(np.floor((mins[:, 1] - y0) / dy), 0, cells).astype(np.int64)
        iy1 = np.clip(np.ceil((maxs[:, 1] - y0) / dy), 0, cells).astype(np.int64)
    keep = (ix1 > ix0) & (iy1 > iy0)
    ix0, ix1, iy0, iy1 = ix0[keep], ix1[keep], iy0[keep], iy1[keep]
    count = np.zeros((cells + 1, cells + 1), dtype=np.int64)  # a difference array, summed along both axes
    np.add.at(count, (iy0, ix0), 1)
    np.add.at(count, (iy0, ix1), -1)
    np.add.at(count, (iy1, ix0), -1)
    np.add.at(count, (iy1, ix1), 1)
    filled = np.zeros((cells + 2, cells + 2), dtype=bool)
    filled[1:-1, 1:-1] = count.cumsum(axis=0).cumsum(axis=1)[:cells, :cells] > 0
    out = []
    horizontal = filled[1:, 1:-1] != filled[:-1, 1:-1]  # (cells + 1, cells): edge on row line r over column c
    for r, c0, c1 in _runs(horizontal):
        y = y0 + r * dy
        out.append(((x0 + c0 * dx, y), (x0 + c1 * dx, y)))
    vertical = (filled[1:-1, 1:] != filled[1:-1, :-1]).T  # (cells + 1, cells): edge on column line c over row r
    for c, r0, r1 in _runs(vertical):
        x = x0 + c * dx
        out.append(((x, y0 + r0 * dy), (x, y0 + r1 * dy)))
    return np.array(out, dtype=np.float64).reshape(-1, 2, 2)


def _runs(edges: np.ndarray) -> list[tuple[int, int, int]]:
    """Return (line, start, end) of every run of consecutive True values along the rows of ``edges``."""
    padded = np.zeros((edges.shape[0], edges.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = edges
    step = np.diff(padded, axis=1)
    rows, starts = np.nonzero(step == 1)
    _, ends = np.nonzero(step == -1)
    return list(zip(rows.tolist(), starts.tolist(), ends.tolist()))


#: The window the blueprint is laid out for (px), the height of the viewer's own bars and of a view's title.
NOMINAL_WINDOW, VIEWER_BARS, VIEW_TITLE = (1600.0, 1000.0), 60.0, 24.0
#: Column shares of the state views, the middle column (phase planes, margins, controls) and the right one;
#: row shares of the verdict and the cells view in the right column.
COLUMN_SHARES, RIGHT_ROWS = (3.0, 2.0, 1.6), (3.0, 2.0)
#: Screen pixels per view unit in the nominal window, and the room (px) a frame leaves for its ticks.
PX_PER_UNIT, TICK_ROOM = 1.5, (50.0, 30.0)


def state_columns(n_states: int) -> int:
    """Return the columns of the grid of state views."""
    return 2 if n_states > 3 else 1


def panel_frames(n_states: int, n_middle: int) -> dict[str, tuple[float, float]]:
    """Return the plotted frame (view units) of a state view, a middle-column view and the cells view.

    Each is the panel the blueprint gives the view in the nominal window, less
    the room for its ticks, at ``PX_PER_UNIT``: frames fill their panels, and
    text of a given size in view units has the same size on screen in every view.
    """
    width, height = NOMINAL_WINDOW[0], NOMINAL_WINDOW[1] - VIEWER_BARS
    shares = COLUMN_SHARES if n_middle else (COLUMN_SHARES[0], COLUMN_SHARES[2])
    column = [width * s / sum(shares) for s in shares]
    cols = state_columns(n_states)
    rows = math.ceil(max(n_states, 1) / cols)
    panels = {"state": (column[0] / cols, height / rows - VIEW_TITLE),
              "middle": (column[1] if n_middle else 0.0, height / max(n_middle, 1) - VIEW_TITLE),
              "cells": (column[-1], height * RIGHT_ROWS[1] / sum(RIGHT_ROWS) - VIEW_TITLE)}
    return {kind: (max(w - TICK_ROOM[0], 60.0) / PX_PER_UNIT, max(h - TICK_ROOM[1], 40.0) / PX_PER_UNIT)
            for kind, (w, h) in panels.items()}
