"""A reach tube as arrays: time-stamped boxes, one row per integration step of every cell.

Row ``g`` stands for the box ``[lo[g], hi[g]]`` holding every state of cell
``cell[g]`` at every time of ``[t[g, 0], t[g, 1]]`` (an unbounded end is
``-inf`` / ``inf``). The engine's cells give the rows once
(``Tube.from_cells``); the containment check, the recording and the report
read the same arrays, and only the report turns them into JSON
(``to_json``, the ``segments`` of docs/reference.md#json-report), which
``Tube.of`` reads back exactly for a report loaded from a file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np


@dataclass(frozen=True, eq=False)
class Tube:
    """Rows of cell (G,), times (G, 2), lo (G, n) and hi (G, n); see the module docstring."""

    cell: np.ndarray
    t: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def __len__(self) -> int:
        return int(self.cell.size)

    @classmethod
    def from_cells(cls, segments_per_cell: Iterable[Sequence[tuple]], n: int) -> Tube:
        """Return the tube of the cells' segments ``(t0, t1, lo, hi)``, cell ``i`` being the ``i``-th sequence."""
        cell, t, lo, hi = [], [], [], []
        for i, segments in enumerate(segments_per_cell):
            for t0, t1, l, h in segments:
                cell.append(i)
                t.append((t0, t1))
                lo.append(l)
                hi.append(h)
        return cls._checked(np.array(cell, dtype=np.int64), np.array(t, dtype=np.float64).reshape(-1, 2),
                            np.array(lo, dtype=np.float64).reshape(-1, n),
                            np.array(hi, dtype=np.float64).reshape(-1, n))

    @classmethod
    def of(cls, segments: Tube | Sequence[Mapping], n: int) -> Tube:
        """Return ``segments`` as a tube: a Tube as it is, or the report's ``{"cell", "t", "lo", "hi"}`` rows.

        In report rows a missing ``cell`` is 0 and ``None`` is an unbounded end
        (JSON has no infinity). ValueError when a row does not have ``n`` states.
        """
        if isinstance(segments, Tube):
            if segments.lo.shape[1] != n:
                raise ValueError(f"the tube has {segments.lo.shape[1]} states, expected {n}")
            return segments
        rows = list(segments)
        cell = np.array([int(s.get("cell", 0)) for s in rows], dtype=np.int64)
        t = np.array([[float(s["t"][0]), float(s["t"][1])] for s in rows], dtype=np.float64).reshape(-1, 2)
        sides = []
        for key, missing in (("lo", -math.inf), ("hi", math.inf)):
            values = [[missing if v is None else float(v) for v in s[key]] for s in rows]
            bad = next((k for k, v in enumerate(values) if len(v) != n), None)
            if bad is not None:
                raise ValueError(f"segment {bad}: {key} has {len(values[bad])} entries for {n} states")
            sides.append(np.array(values, dtype=np.float64).reshape(-1, n))
        return cls._checked(cell, t, *sides)

    @classmethod
    def _checked(cls, cell, t, lo, hi) -> Tube:
        for a in (cell, t, lo, hi):
            a.flags.writeable = False
        return cls(cell, t, lo, hi)

    def to_json(self) -> list[dict]:
        """Return the rows as the report's ``segments``: ``{"cell", "t": [t0, t1], "lo": [...], "hi": [...]}``."""
        return [{"cell": c, "t": t, "lo": lo, "hi": hi}
                for c, t, lo, hi in zip(self.cell.tolist(), self.t.tolist(), self.lo.tolist(), self.hi.tolist())]
