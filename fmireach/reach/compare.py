"""Regression check of two reports of one problem (``fmireach compare OLD.json NEW.json``).

Two things are compared: the verdict (holds < unknown < violated, a move to
the right is a regression) and the width of the reach tube over time, state
by state. The tube of a report at time t is the interval hull of every segment
(of every cell) whose time interval contains t, as docs/reference.md#json-report
defines the segments. Both tubes are piecewise constant in t between the segment end
points of the two reports together, so evaluating them at every end point and
at the midpoint between consecutive end points visits every value the width
ratio takes: the maximum found is the maximum over all times both tubes cover.

``Comparison.exit_code`` is the command's: 0 within tolerance, 1 a regression
(verdict worse, a width ratio new/old above 1 + tolerance, or a tube that stops
earlier); bad input (unreadable report, different problems or states) raises
``InputError`` (exit 2).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmireach.errors import InputError

#: Verdicts from best to worst.
VERDICT_RANK = {"holds": 0, "unknown": 1, "violated": 2}
EXIT_WITHIN, EXIT_REGRESSION = 0, 1
_REQUIRED = ("problem", "verdict", "states", "segments")


@dataclass(frozen=True)
class Tube:
    """Return value of ``tube``: lower and upper bounds (T x n) of a report's tube at ``times``; NaN where uncovered."""

    times: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def width(self) -> np.ndarray:
        """Return hi - lo (T x n): +inf where a bound is unbounded, NaN where uncovered."""
        with np.errstate(invalid="ignore"):
            return self.hi - self.lo


@dataclass(frozen=True)
class Comparison:
    """Return value of ``compare_reports``: verdicts, widths and their ratio on the common time grid, the worst growth.

    ``ratio[i, j]`` is new/old width of state ``states[j]`` at ``times[i]``
    (1 where both are zero or both unbounded); ``max_ratio`` is its maximum,
    reached first at ``max_time`` in ``max_state`` (None without common times).
    ``reasons`` lists every regression found; ``regression`` is True iff it is non-empty.
    """

    problem: str
    states: tuple[str, ...]
    old_verdict: str
    new_verdict: str
    tolerance: float
    times: np.ndarray
    old_width: np.ndarray
    new_width: np.ndarray
    ratio: np.ndarray
    max_ratio: float
    max_time: float | None
    max_state: str | None
    reasons: tuple[str, ...]

    @property
    def regression(self) -> bool:
        """Return True iff the new report is worse than the old beyond the tolerance."""
        return bool(self.reasons)

    @property
    def exit_code(self) -> int:
        """Return 1 on a regression, else 0."""
        return EXIT_REGRESSION if self.regression else EXIT_WITHIN

    def table(self) -> str:
        """Return the short text table: verdicts; per state the largest widths, the largest ratio and its time."""
        lines = [f"{self.problem}: verdict {self.old_verdict} -> {self.new_verdict}",
                 f"  {'state':<16} {'old max width':>14} {'new max width':>14} {'max ratio':>10} {'at t':>10}"]
        for j, state in enumerate(self.states):
            if len(self.times) == 0:
                lines.append(f"  {state:<16} {'-':>14} {'-':>14} {'-':>10} {'-':>10}")
                continue
            i = int(np.argmax(self.ratio[:, j]))
            lines.append(f"  {state:<16} {np.max(self.old_width[:, j]):>14.6g} {np.max(self.new_width[:, j]):>14.6g} "
                         f"{self.ratio[i, j]:>10.4g} {self.times[i]:>10.6g}")
        if self.max_time is not None:
            lines.append(f"  largest growth: x{self.max_ratio:.4g} in {self.max_state} at t = {self.max_time:g}")
        else:
            lines.append("  no time covered by both tubes: widths not compared")
        verdict = "REGRESSION: " + "; ".join(self.reasons) if self.reasons else \
            f"within tolerance (width ratios <= 1 + {self.tolerance:g})"
        lines.append(f"  {verdict}")
        return "\n".join(lines)


def load_report(path) -> dict:
    """Return the JSON report at ``path``, checked to have the keys a comparison reads; InputError naming the file."""
    path = Path(path)
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc}); expected a report of fmireach verify "
                         "--report") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a JSON report ({exc})") from None
    return _checked(report, str(path))


def _checked(report, name: str) -> dict:
    if not isinstance(report, dict):
        raise InputError(f"{name}: expected a JSON object (a report of fmireach verify --report)")
    missing = [k for k in _REQUIRED if k not in report]
    if missing:
        raise InputError(f"{name}: key {missing[0]!r} is missing; expected a report of fmireach verify --report")
    if report["verdict"] not in VERDICT_RANK:
        raise InputError(f"{name}: verdict {report['verdict']!r}: expected one of {', '.join(VERDICT_RANK)}")
    n = len(report["states"])
    for k, seg in enumerate(report["segments"]):
        try:
            t0, t1 = (float(t) for t in seg["t"])
            ok = len(seg["lo"]) == n and len(seg["hi"]) == n and t0 <= t1
        except (KeyError, TypeError, ValueError):
            ok = False
        if not ok:
            raise InputError(f"{name}: segments[{k}]: expected {{'t': [t0, t1], 'lo': [...], 'hi': [...]}} "
                             f"with t0 <= t1 and {n} bounds each")
    return report


def _bounds(values, fill: float) -> np.ndarray:
    """Return the bounds as floats, None (a non-finite number in JSON) as ``fill``."""
    return np.array([fill if v is None else float(v) for v in values], dtype=np.float64)


def tube(report: dict, times) -> Tube:
    """Return the bounds of ``report``'s tube at ``times``: the hull of the segments whose interval contains each."""
    times = np.asarray(times, dtype=np.float64)
    n = len(report["states"])
    lo = np.full((len(times), n), np.inf)
    hi = np.full((len(times), n), -np.inf)
    for seg in report["segments"]:
        t0, t1 = (float(t) for t in seg["t"])
        i0, i1 = np.searchsorted(times, t0, "left"), np.searchsorted(times, t1, "right")
        if i0 < i1:
            lo[i0:i1] = np.minimum(lo[i0:i1], _bounds(seg["lo"], -np.inf))
            hi[i0:i1] = np.maximum(hi[i0:i1], _bounds(seg["hi"], np.inf))
    uncovered = lo > hi
    lo[uncovered], hi[uncovered] = np.nan, np.nan
    return Tube(times, lo, hi)


def _covered_until(report: dict) -> float:
    """Return the end of the time span covered without gap from the earliest segment (-inf without segments)."""
    spans = sorted((float(s["t"][0]), float(s["t"][1])) for s in report["segments"])
    if not spans:
        return -math.inf
    end = spans[0][1]
    for t0, t1 in spans[1:]:
        if t0 > end:
            break
        end = max(end, t1)
    return end


def common_grid(old: dict, new: dict) -> np.ndarray:
    """Return the segment end points of both reports and the midpoints between them, where both tubes are defined."""
    ends = np.unique([float(t) for r in (old, new) for s in r["segments"] for t in s["t"]])
    grid = np.union1d(ends, (ends[:-1] + ends[1:]) / 2) if len(ends) else ends
    if not len(grid):
        return grid
    defined = ~np.isnan(tube(old, grid).lo).any(axis=1) & ~np.isnan(tube(new, grid).lo).any(axis=1)
    return grid[defined]


def _ratio(old_w: np.ndarray, new_w: np.ndarray) -> np.ndarray:
    """Return new/old: 1 where both are equal (zero or unbounded alike), inf where only the old is zero."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = new_w / old_w
    r[new_w == old_w] = 1.0
    r[(old_w == 0) & (new_w > 0)] = np.inf
    r[np.isinf(old_w) & np.isfinite(new_w)] = 0.0
    return r


def compare_reports(old, new, tolerance: float = 0.05) -> Comparison:
    """Return the Comparison of report ``new`` with baseline ``old`` (dicts or paths); InputError if not comparable."""
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise InputError(f"--tolerance {tolerance!r}: expected a finite number >= 0 (0.05 allows 5 % wider tubes)")
    old = load_report(old) if isinstance(old, (str, Path)) else _checked(old, "old report")
    new = load_report(new) if isinstance(new, (str, Path)) else _checked(new, "new report")
    if old["problem"] != new["problem"]:
        raise InputError(f"the reports are of different problems ({old['problem']!r} and {new['problem']!r}); "
                         "compare two runs of the same problem")
    if list(old["states"]) != list(new["states"]):
        raise InputError(f"the reports of {old['problem']!r} have different states ({', '.join(old['states'])} and "
                         f"{', '.join(new['states'])}); compare two runs of the same plant")
    states = tuple(old["states"])
    times = common_grid(old, new)
    old_w, new_w = tube(old, times).width(), tube(new, times).width()
    ratio = _ratio(old_w, new_w)
    reasons = []
    if VERDICT_RANK[new["verdict"]] > VERDICT_RANK[old["verdict"]]:
        reasons.append(f"verdict {old['verdict']} -> {new['verdict']}")
    old_end, new_end = _covered_until(old), _covered_until(new)
    if new_end < old_end:
        reasons.append(f"the new tube ends at t = {new_end:g}, the old one at t = {old_end:g}")
    max_ratio, max_time, max_state = 1.0, None, None
    if ratio.size:
        i, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        max_ratio, max_time, max_state = float(ratio[i, j]), float(times[i]), states[j]
        if max_ratio > 1 + tolerance:
            reasons.append(f"tube of {max_state} {max_ratio:.4g} times as wide at t = {max_time:g} "
                           f"(tolerance {tolerance:g})")
    return Comparison(str(old["problem"]), states, old["verdict"], new["verdict"], float(tolerance), times,
                      old_w, new_w, ratio, max_ratio, max_time, max_state, tuple(reasons))
