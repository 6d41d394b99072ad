"""The containment alarm: every simulated state must lie in the reach tube at its sample time.

The report promises (docs/reference.md#json-report) that any true closed-loop trajectory from X0
lies, at each time t, in some segment whose time interval contains t. A
simulation of the FMU binary is such a trajectory up to its integration error,
so a sample outside every segment covering its time is a soundness bug of the
reachability (or of the equation extraction), never a plotting matter: the
check raises ``SoundnessAlarm`` naming the time, the state variable, the value
and the nearest segment.

Only the times a flowpipe promises are checked: a cell whose flowpipe stopped
early (unknown) promises nothing after its last segment. With the report's
``cell_boxes`` a trajectory is held to the cells its initial state lies in;
without them, to the time every cell covers.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from fmireach.errors import SoundnessAlarm
from fmireach.sets.tube import Tube

#: Slack for the simulations' own error, relative to the value (CVode runs at 1e-10; its global drift stays far below).
RTOL = 1e-6
#: Absolute part of that slack.
ATOL = 1e-9
#: Sample-segment comparisons held in memory at once (a block of sample times is this many values).
_PAIRS = 4_000_000


def check_containment(report_or_segments: Mapping | Tube | Sequence[Mapping], trajectories, states: Sequence[str],
                      *, rtol: float = RTOL, atol: float = ATOL) -> int:
    """Return the number of samples checked; raise ``SoundnessAlarm`` at the first one outside every covering segment.

    ``report_or_segments`` is the report dict (its ``segments``, and
    ``cell_boxes`` when present) or its segments: a ``fmireach.sets.Tube`` or
    the report's rows ``{"cell", "t", "lo", "hi"}`` with ``lo``/``hi`` in the
    order of ``states`` (None for an unbounded end); ``trajectories`` a ``fmireach.fmu.simulate.Trajectories``
    (or any object with ``states``, ``times()``, ``samples()``). A sample counts
    as inside when it lies in one segment's box, every state at once, widened by
    ``atol + rtol * |value|``. Samples of trajectories that stopped early (NaN)
    are skipped.
    """
    report = report_or_segments if isinstance(report_or_segments, Mapping) else {"segments": report_or_segments}
    try:
        tube = Tube.of(report["segments"], len(states))
    except ValueError as exc:
        raise ValueError(f"check_containment: {exc}") from None
    if not len(tube):
        return 0
    cells, lo, hi = tube.cell, tube.lo, tube.hi
    t0, t1 = tube.t[:, 0], tube.t[:, 1]
    missing = [s for s in states if s not in trajectories.states]
    if missing:
        raise ValueError(f"check_containment: states {missing} are not simulated (simulated: {list(trajectories.states)})")
    columns = [trajectories.states.index(s) for s in states]
    times = np.asarray(trajectories.times(), dtype=np.float64)
    x = np.asarray(trajectories.samples(), dtype=np.float64)[:, :, columns]  # (m, S, n)
    start, end = _promised(report, cells, t0, t1, x[:, 0, :])
    covering = (t0[None, :] <= times[:, None]) & (times[:, None] <= t1[None, :])  # (S, G)
    # every (sample time, covering segment) pair at once, in blocks of sample times that bound the memory
    m, n = x.shape[0], x.shape[2]
    pairs = np.cumsum(covering.sum(axis=1))
    checked, first = 0, 0
    while first < times.size:
        done = pairs[first - 1] if first else 0
        last = max(first + 1, int(np.searchsorted(pairs, done + _PAIRS // max(1, m * n), side="right")))
        block = slice(first, min(last, times.size))
        t = times[block]
        active = (start[:, None] <= t) & (t <= end[:, None]) & np.all(np.isfinite(x[:, block]), axis=2)  # (m, b)
        rows, segs = np.nonzero(covering[block])
        points = x[:, block][:, rows]  # (m, P, n)
        slack = atol + rtol * np.abs(points)
        inside = np.all((points >= lo[segs] - slack) & (points <= hi[segs] + slack), axis=2)  # (m, P)
        ok = np.zeros((t.size, m), dtype=bool)
        np.logical_or.at(ok, rows, inside.T)
        bad = active & ~ok.T
        checked += int(active.sum())
        if bad.any():
            s = first + int(np.flatnonzero(bad.any(axis=0))[0])  # the first time, then the first simulation
            j = int(np.flatnonzero(bad[:, s - first])[0])
            idx = np.flatnonzero(covering[s])
            raise SoundnessAlarm(_message(j, float(times[s]), x[j, s], states, idx, cells, t0, t1, lo, hi))
        first = block.stop
    return checked


def check_modes(cell_boxes: Sequence[Mapping], sequences: Sequence[Mapping], trajectories, states: Sequence[str],
                modes: Sequence[str]) -> int:
    """Return the number of simulations checked; raise ``SoundnessAlarm`` at the first whose mode sequence no cell
    holding its initial state allows.

    ``cell_boxes`` and ``sequences`` are the report's rows (``{"cell", "lo", "hi"}`` over ``states`` and
    ``{"cell", "modes"}``),
    ``trajectories`` simulations with ``modes`` (indices into ``modes``, -1 where not run). A cell that
    stopped early allows the first periods of its sequences; a cell without sequences (stopped before its
    first period) promises nothing.
    """
    allowed = {int(r["cell"]): [list(m) for m in r["modes"]] for r in sequences}
    columns = [trajectories.states.index(s) for s in states]
    x0 = np.asarray(trajectories.samples(), dtype=np.float64)[:, 0, columns]
    checked = 0
    for j in range(trajectories.count):
        run = [modes[i] for i in trajectories.modes[j] if i >= 0]
        promised = False
        for b in cell_boxes:
            if not (np.all(np.array(b["lo"], dtype=np.float64) <= x0[j])
                    and np.all(x0[j] <= np.array(b["hi"], dtype=np.float64))):
                continue
            cell = allowed.get(int(b["cell"]), [])
            promised |= bool(cell)
            if any(seq[:len(run)] == run[:len(seq)] for seq in cell):
                break
        else:
            if promised:
                raise SoundnessAlarm(f"soundness alarm: simulation {j} takes the modes {run}, which no cell holding "
                                     f"its initial state {x0[j].tolist()} allows; the branching is unsound: report "
                                     "this problem with its files")
            continue
        checked += 1
    return checked


def _promised(report: Mapping, cells: np.ndarray, t0: np.ndarray, t1: np.ndarray,
              x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return per trajectory the time interval over which the report promises to contain it."""
    ids = set(cells.tolist())  # np.unique imports numpy.ma (its masked-array check), which no other step of a run needs
    first = {c: float(np.min(t0[cells == c])) for c in ids}
    last = {c: float(np.max(t1[cells == c])) for c in ids}
    m = x0.shape[0]
    start = np.full(m, max(first.values()))
    end = np.full(m, min(last.values()))
    boxes = report.get("cell_boxes") or []
    for j in range(m):
        inside = [int(b["cell"]) for b in boxes if np.all(np.array(b["lo"], dtype=np.float64) <= x0[j])
                  and np.all(x0[j] <= np.array(b["hi"], dtype=np.float64))]
        mine = [c for c in inside if c in last]
        if mine:
            start[j] = min(first[c] for c in mine)
            end[j] = max(last[c] for c in mine)
        elif inside:  # only cells stopped before their first segment (a timeout, Ctrl-C): nothing promised
            start[j], end[j] = np.inf, -np.inf
    return start, end


def _message(j: int, t: float, point: np.ndarray, states, idx, cells, t0, t1, lo, hi) -> str:
    """Return the alarm's text: time, state, value, and the nearest segment covering the time."""
    if idx.size == 0:
        return (f"soundness alarm: simulation {j} at t = {t!r} is covered by no reach segment, "
                f"though the flowpipe promises this time; state {dict(zip(states, point.tolist()))}")
    excess = np.maximum(np.maximum(lo[idx] - point, point - hi[idx]), 0.0)  # (C, n)
    g = int(np.argmin(np.max(excess, axis=1)))
    i = int(np.argmax(excess[g]))
    seg = int(idx[g])
    value, a, b = float(point[i]), float(lo[seg, i]), float(hi[seg, i])
    return (f"soundness alarm: simulation {j} at t = {t!r}: {states[i]} = {value!r} lies outside every reach "
            f"segment covering that time; nearest: cell {int(cells[seg])}, t = [{float(t0[seg])!r}, {float(t1[seg])!r}], "
            f"{states[i]} in [{a!r}, {b!r}] (missed by {excess[g, i]:.3g}); "
            "the reach tube is unsound: report this problem with its files")
