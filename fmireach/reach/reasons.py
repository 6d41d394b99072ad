"""Explanations of undecided specs: where, by how much, what made the enclosure wide, what to try.

An unknown verdict says more than where it stopped. For the segment that keeps
a spec from a verdict (``Spec.undecided``) the explanation (the report's
``explanation``, docs/reference.md#json-report) holds:

- the spec (its ``name``, else ``spec[i]`` and its text), the times (inside the
  window), the conjunct whose enclosure meets the boundary, that enclosure, the
  bound it must respect, its width and how far it crosses;
- what made it wide, measured on the conjunct's Taylor model over those times
  with the integrator's remainder coordinates as variables of their own: the
  initial set (terms in the cell's domain variables only, per state), the
  remainders (terms in the remainder coordinates, which carry earlier periods'
  relaxation, disturbance and truncation errors, plus the interval remainder);
  the remainders are put down to the network relaxation when most of the width
  of the network's output zonotope in that period lies in the generators its
  activations' relaxation added, else to the integration;
- suggestions among the problem's knobs, each with the value to try: splitting
  the initial set (``[analysis].split``) along the state the cell's split scores
  name (the side refinement bisects first), or refinement (``--max-cells``), ``network_pieces``, ``space_order`` /
  ``taylor_order``.

The number of pieces comes from a model of how a split narrows the enclosure:
the linear terms in the domain variables do not narrow in the union of the
pieces (the worst corner stays in one of them), everything else is taken to
shrink at least in proportion to the pieces' width (nonlinear terms and
relaxations shrink faster). With ``s`` the slack of the linear part (how far
its own extreme stays inside the bound) and ``a`` the rest of the enclosure's
reach across, ``N = ceil(a / s)`` pieces. A heuristic for the value to try, never a claim: only the new run decides.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Sequence

import numpy as np

from fmireach.arith import TaylorModel
from fmireach.ode import TMVector
from fmireach.reach.segments import local_times, segment_models
from fmireach.reach.spec import UNKNOWN, SegmentCheck, Spec

#: Most pieces a split suggestion asks for along one state; beyond it the next knob is suggested instead.
MAX_PIECES = 64
#: Most coefficients per Taylor model for which ``breakdown`` unfolds the remainder coordinates.
MAX_UNFOLDED = 20000
#: Share of the network output's width in relaxation generators above which the remainders are the network's.
RELAXED = 0.5


def breakdown(spec: Spec, check: SegmentCheck, seg, names: Sequence[str], wide: Sequence[str]) -> dict | None:
    """Return the shares of the worst conjunct's width over the check's times: initial set (per state), remainders.

    The conjunct is evaluated on the segment's Taylor models with the
    remainder coordinates unfolded into variables of their own (up to
    ``MAX_UNFOLDED`` coefficients; beyond, bounded into the remainder); None
    when it leaves its domain or is no Taylor model there.
    """
    k = spec.worst(check.bounds)
    rows = [list(names).index(v) for v in spec.variables]
    first = seg.jet[0]
    # the spec's variables only; their remainder coordinates unfolded unless that makes the models too large
    # (then they are bounded into the remainder, which takes their share)
    unfold = math.comb(first.nvars + first.extra + first.order, first.order) <= MAX_UNFOLDED
    jet = []
    for v in seg.jet:
        v = TMVector(v.coeffs[rows], v.lo[rows], v.hi[rows], v.nvars, v.order, v.extra)
        jet.append(v.unfold() if unfold else v)
    sl, sh = local_times(seg, *check.t)
    x = segment_models(SimpleNamespace(jet=tuple(jet), lagrange_lo=seg.lagrange_lo[rows],
                                       lagrange_hi=seg.lagrange_hi[rows]), len(rows), sl, sh)
    tms = {v: TaylorModel(x.coeffs[i], (float(x.lo[i]), float(x.hi[i])), x.nvars, x.order)
           for i, v in enumerate(spec.variables)}
    g = spec.condition_values(tms)[k]
    if not isinstance(g, TaylorModel) or not np.all(np.isfinite(g.coeffs)):
        return None
    q = len(wide)
    e = g.exponents
    size = np.abs(g.coeffs)
    carried = np.any(e[:, q:] > 0, axis=1)
    plain = ~carried & (np.sum(e, axis=1) > 0)
    linear = plain & (np.sum(e, axis=1) == 1)
    r = g.remainder
    remainder = 0.5 * (float(r.hi) - float(r.lo))
    per_state = {s: float(np.sum(size[plain & (e[:, v] > 0)])) for v, s in enumerate(wide)}
    centre = g.constant_term + 0.5 * (float(r.lo) + float(r.hi))
    return {"initial set": float(np.sum(size[plain])), "linear": float(np.sum(size[linear])),
            "carried": float(np.sum(size[carried])), "remainder": remainder, "centre": centre,
            "states": per_state}


def relaxation_share(network, z) -> float:
    """Return the largest share, over the network's outputs, of their zonotope's width in the generators the
    relaxation of the activations adds (the columns after the input's own, ``Network.propagate``)."""
    g = np.abs(network.propagate(z).generators)
    total = np.sum(g, axis=1)
    added = np.sum(g[:, z.generators.shape[1]:], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(total > 0, added / total, 0.0)
    return float(np.max(share)) if share.size else 0.0


def explain(spec: Spec, index: int, check: SegmentCheck, shares: dict | None, relaxation: float | None,
            analysis, cells: int = 1, scores: dict | None = None) -> dict:
    """Return the explanation of the undecided ``check`` of ``spec``: margin, dominant cause, suggestions.

    ``shares`` is ``breakdown``'s result (None: not known), ``relaxation`` the
    network relaxation's share of that period (``relaxation_share``; None: no controller), ``analysis``
    the problem's ``[analysis]`` settings, ``cells`` the cells of its grid and ``scores`` the cell's split
    scores per state (``CellResult.sensitivity``: refinement bisects along the best; the split suggested is
    along it too, or along the state whose terms weigh most in the conjunct when no score is positive).
    """
    m = spec.margin(check, index)
    m["dominant"] = None
    m["shares"] = None
    if shares is not None:
        init = shares["initial set"]
        rest = shares["carried"] + shares["remainder"]
        total = init + rest
        if total > 0:
            m["shares"] = {"initial set": init / total, "remainders": rest / total,
                           "states": {s: v / total for s, v in shares["states"].items()}}
        if init >= rest:
            m["dominant"] = "initial set"
        else:
            network = relaxation is not None and relaxation >= RELAXED
            m["dominant"] = "network relaxation" if network else "integration remainder"
    m["suggestions"] = _suggestions(spec, m, shares, relaxation, analysis, cells, scores or {})
    return m


def _suggestions(spec: Spec, m: dict, shares: dict | None, relaxation: float | None, analysis, cells: int,
                 scores: dict) -> list[dict]:
    """Return the knobs to try, best first, each with its value and one line of text.

    A split first (it narrows every part of the enclosure but the linear one),
    unless the network relaxation dominates (``network_pieces`` is cheaper and
    aims at it); then refinement, the orders, ``network_pieces``.
    """
    out = []
    split = _split(spec, shares, analysis, scores)
    if split is not None:
        out.extend([split[0], _more_cells(cells, split[1])])
    orders = _orders(analysis)
    out.extend(orders if m["dominant"] == "integration remainder" else orders[:1])
    if relaxation is not None:
        network = {"knob": "network_pieces", "value": 2 * analysis.network_pieces,
                   "text": f"network_pieces = {2 * analysis.network_pieces} in [analysis] "
                           "(bound the network over more pieces of each cell)"}
        out.insert(0 if m["dominant"] == "network relaxation" else len(out), network)
    return out


def _split(spec: Spec, shares: dict | None, analysis, scores: dict) -> tuple[dict, int] | None:
    """Return the split suggestion and its pieces along the best-scored state (``explain``; their number: module
    docstring), or None when the linear part alone crosses the bound (no split proves it) or the pieces would
    exceed MAX_PIECES."""
    if shares is None or not shares["states"]:
        return None
    weights = scores if scores and max(scores.values()) > 0 and set(scores) == set(shares["states"]) \
        else shares["states"]
    state = max(weights, key=weights.get)
    sign = -1.0 if spec.kind == "never" else 1.0
    slack = sign * shares["centre"] - shares["linear"]
    rest = shares["initial set"] - shares["linear"] + shares["carried"] + shares["remainder"]
    if shares["states"][state] <= 0 or slack <= 0:
        return None
    pieces = max(2, math.ceil(rest / slack))
    if pieces > MAX_PIECES:
        return None
    why = (f"{pieces} pieces along {state}, where splitting narrows most: smaller cells shrink the nonlinear "
           f"terms and remainders, {rest:.3g}, toward the linear part's slack, {slack:.3g}")
    return _split_knob(analysis, state, pieces, why), pieces


def stopped_flowpipe(reason: str, when: float | None, scores: dict, analysis, cells: int = 1) -> dict:
    """Return the explanation of a cell whose flowpipe stopped (a step that cannot be proved): ``reason`` at
    ``when``, no spec or margin, and the knobs that keep an enclosure from blowing up: smaller cells along the
    best-scored state (``scores``: ``explain``), then the space order."""
    out = []
    if scores and max(scores.values()) > 0:
        state = max(scores, key=scores.get)
        out = [_split_knob(analysis, state, 2, f"halve the cells along {state}, where splitting narrows most: "
                                               "smaller cells keep the Taylor models from blowing up"),
               _more_cells(cells, 2)]
    t = [when, when] if when is not None else None
    return {"spec": None, "text": reason, "time": t, "condition": None, "relation": None, "bound": None,
            "enclosure": None, "width": None, "crossing": None, "dominant": "integration remainder",
            "shares": None, "suggestions": out + _orders(analysis)}


#: A state's enclosure that grew at least this many times from its narrowest is called diverged in a reason.
DIVERGED = 100.0


def divergence(states: Sequence[str], segments: Sequence) -> str | None:
    """Return how the enclosure blew up before a flowpipe stopped, or None when no state's width grew ``DIVERGED``
    times: the state whose segment width grew most from its narrowest to the last segment, both widths and times,
    and the doubling time of that growth. ``segments`` are the cell's ``(t0, t1, lo, hi)`` in time order."""
    if len(segments) < 2:
        return None
    t_end = segments[-1][1]
    widths = np.array([[h - l for l, h in zip(seg[2], seg[3])] for seg in segments], dtype=np.float64)
    best = None
    for j, name in enumerate(states):
        w = widths[:, j]
        i = len(w) - 2 - int(np.argmin(w[-2::-1]))  # the last of the narrowest: where the growth starts
        if not (w[i] > 0 and np.isfinite(w[-1])):
            continue
        ratio = w[-1] / w[i]
        if ratio >= DIVERGED and (best is None or ratio > best[0]):
            best = (ratio, name, w[i], segments[i][1], w[-1])
    if best is None:
        return None
    ratio, name, w0, t0, w1 = best
    doubling = (t_end - t0) * math.log(2.0) / math.log(ratio)
    return (f"the enclosure diverged: the width of {name} grew from {w0:.3g} at t = {t0:.6g} to {w1:.3g} at "
            f"t = {t_end:.6g} (x{ratio:.3g}, doubling every {doubling:.3g} s)")


def with_divergence(reason: str, states: Sequence[str], segments: Sequence) -> str:
    """Return ``reason`` followed by ``divergence``'s account of the enclosure blowing up, where it did."""
    diverged = divergence(states, segments)
    return reason if diverged is None else f"{reason}; {diverged}"


def _split_knob(analysis, state: str, pieces: int, why: str) -> dict:
    """Return the suggestion of ``[analysis].split`` with ``pieces`` times the pieces along ``state``."""
    value = dict(analysis.split)
    value[state] = value.get(state, 1) * pieces
    written = ", ".join(f"{s} = {n}" for s, n in value.items())
    return {"knob": "split", "value": value, "text": f"split = {{ {written} }} in [analysis] ({why})"}


def _more_cells(cells: int, pieces: int) -> dict:
    """Return the suggestion of refinement with ``pieces`` times the grid's ``cells``."""
    return {"knob": "max_cells", "value": cells * pieces,
            "text": f"--max-cells {cells * pieces} (refine the unknown cells automatically instead)"}


def _orders(analysis) -> list[dict]:
    """Return the order suggestions: one more space order, two more Taylor orders in time."""
    return [{"knob": "space_order", "value": analysis.space_order + 1,
             "text": f"space_order = {analysis.space_order + 1} in [analysis] "
                     "(keep more of the Taylor models' dependence on the initial set)"},
            {"knob": "taylor_order", "value": analysis.taylor_order + 2,
             "text": f"taylor_order = {analysis.taylor_order + 2} in [analysis] (smaller integration remainders)"}]


def for_run(cells: Sequence, first: int, grid_cells: int, states: Sequence[str]) -> dict | None:
    """Return the run's explanation: that of its first undecided cell, with the count and hull of the unknown cells.

    ``cells`` are the run's (cell, result) pairs over ``states``, ``cells[first]``
    the cell the verdict's reason names (None when it has no explanation) and
    ``grid_cells`` the cells of ``[analysis].split``. When refinement ran (more
    cells than the grid) and ran out of cells, the first suggestion says so and
    asks for more cells for the unknown ones (or the next knob when the cell's
    own estimate gives no split).
    """
    result = cells[first][1]
    if result.explanation is None:
        return None
    e = dict(result.explanation)
    open_ = [c for c, r in cells if r.status == UNKNOWN]
    lo = np.min([c.lo for c in open_], axis=0).tolist()
    hi = np.max([c.hi for c in open_], axis=0).tolist()
    e["cell"] = first
    e["cells"] = {"unknown": len(open_), "total": len(cells), "lo": lo, "hi": hi}
    rest = [s for s in e["suggestions"] if s["knob"] not in ("split", "max_cells")]
    more = next((s for s in e["suggestions"] if s["knob"] == "max_cells"), None)
    if len(cells) > grid_cells:
        where = ", ".join(f"{s} in [{a:.4g}, {b:.4g}]" for s, a, b in zip(states, lo, hi) if b > a)
        ran_out = f"refinement ran out of cells: {len(open_)} of {len(cells)} ended unknown ({where})"
        if more is not None:
            budget = len(cells) + len(open_) * (more["value"] // grid_cells - 1)
            rest.insert(0, {"knob": "max_cells", "value": budget, "text": f"--max-cells {budget} ({ran_out})"})
        elif rest:
            rest[0] = dict(rest[0], text=f"{rest[0]['text']} ({ran_out}; smaller cells do not prove it)")
        e["suggestions"] = rest
    return e

