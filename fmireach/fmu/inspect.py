"""The inspection of an FMU (``fmireach inspect``): variables, extracted equations and the cross-check result.

An FMU that cannot be analysed raises ``FMUError`` with the reason on one line.
``binary`` says whether that binary is the FMU's own ("shipped") or was
compiled from its sources because it ships none for this platform ("compiled
here").

A piecewise right-hand side (``ite``, ``min``, ``max``, ``abs``, tables:
branches, saturation and relations over states or inputs) is an ODE, not a
hybrid model, even where the FMU has event indicators for its relations: the
report then has ``switching_surfaces`` (their count, each relation as the
code tests it, the FMU's event indicators) and the cross-check's figures on
and beside them.

A model that continuous extraction refuses as hybrid (``HybridModelError``)
is extracted as a hybrid automaton instead and put through its gate: the
report then has ``refusal`` (that refusal) and ``hybrid`` in place of
``derivatives`` and ``cross_check``, and the inspection carries the
automaton. It still cannot be verified, which the caller says; when the
automaton cannot be extracted or fails its gate, the ``FMUError`` raised
gives the refusal and that reason in one message.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fmireach.errors import FMUError, HybridModelError
from fmireach.expr import Expr
from fmireach.fmu import read_model_description
from fmireach.fmu.cache import extract_cached
from fmireach.fmu.extract import cross_check_hybrid, extract_hybrid
from fmireach.fmu.extract.crosscheck import MIN_POINTS
from fmireach.fmu.extract.hybrid import FALLING, ExtractedHybrid
from fmireach.fmu.extract.surfaces import switching_surfaces


@dataclass(frozen=True)
class Inspection:
    """Return value of ``inspect_fmu``: the report (the fields of ``--json``) and, for a hybrid model, its automaton.

    ``automaton`` is None for a model extracted as an ODE; otherwise the
    report's ``hybrid`` gives it as data and ``refusal`` says why it is not
    an ODE.
    """

    report: dict
    automaton: ExtractedHybrid | None = None


def inspect_fmu(path: str, points: int = MIN_POINTS) -> Inspection:
    """Return the inspection of the FMU at ``path``: its report and, for a model with events, its automaton."""
    info = read_model_description(path)
    try:
        ode, check = extract_cached(path, None, points=points)
    except HybridModelError as refusal:
        return _inspect_hybrid(path, info, refusal, points)
    report = {
        "fmi_version": info.fmi_version,
        "generation_tool": info.generation_tool,
        "layout": ode.layout,
        "states": list(ode.states),
        "inputs": list(ode.inputs),
        "parameters": dict(ode.parameters),
        "derivatives": {s: e.to_string() for s, e in ode.derivatives.items()},
        "side_conditions": list(ode.side_conditions),
        "binary": "compiled here" if check.compiled else "shipped",
        "cross_check": {"points": check.points, "max_rel_err": check.max_rel_err, "passed": check.passed,
                        "compiled": check.compiled, "jacobian_checked": check.jacobian_checked},
        "variables": _variables(info),
    }
    surfaces = switching_surfaces(ode.derivatives[s] for s in ode.states)
    if surfaces:
        report["switching_surfaces"] = {"count": len(surfaces), "relations": [s.relation for s in surfaces],
                                        "event_indicators": info.event_indicator_count}
        report["cross_check"].update(surfaces_met=check.surfaces_met, surface_points=check.surface_points,
                                     event_updated=check.event_updated)
    return Inspection(report)


def _variables(info) -> list[dict]:
    return [{"name": v.name, "causality": v.causality, "variability": v.variability, "type": v.type,
             "start": v.start} for v in info.variables]


def _inspect_hybrid(path: str, info, refusal: HybridModelError, points: int) -> Inspection:
    """Return the inspection of a model refused as hybrid: its automaton and the hybrid gate's figures.

    FMUError with ``refusal`` and the reason when the automaton cannot be
    extracted or does not pass the gate.
    """
    try:
        automaton = extract_hybrid(path)
        check = cross_check_hybrid(path, automaton, points=points)
    except FMUError as exc:
        reason = str(exc).removeprefix(f"{Path(path)}: ")
        raise FMUError(f"{refusal}; nor can its hybrid automaton be shown: {reason}") from None
    except Exception as exc:
        # the refusal stands whatever went wrong here: report both on one line, as for any refusal
        raise FMUError(f"{refusal}; nor can its hybrid automaton be shown: the hybrid extraction failed "
                       f"({type(exc).__name__}: {exc})") from None
    return Inspection({
        "fmi_version": info.fmi_version,
        "generation_tool": info.generation_tool,
        "layout": automaton.layout,
        "states": list(automaton.states),
        "inputs": list(automaton.inputs),
        "parameters": dict(automaton.parameters),
        "side_conditions": list(automaton.side_conditions),
        "binary": "compiled here" if check.compiled else "shipped",
        "refusal": str(refusal),
        "hybrid": {
            **_automaton(automaton),
            "cross_check": {"modes": check.modes, "points": check.points, "transitions": check.transitions,
                            "event_points": check.event_points, "unsampled": list(check.unsampled),
                            "unreached": list(check.unreached), "max_rel_err": check.max_rel_err,
                            "compiled": check.compiled},
        },
        "variables": _variables(info),
    }, automaton)


def _direction(direction: int) -> str:
    return "falling" if direction == FALLING else "rising"


def _conditions(conditions: tuple[tuple[str, Expr], ...], origins: tuple[str, ...]) -> list[dict]:
    """Return each condition ``g op 0`` as text beside the file:line it comes from."""
    return [{"condition": f"{g.to_string()} {op} 0", "origin": origin}
            for (op, g), origin in zip(conditions, origins, strict=True)]


def _spelt(value: Expr | None) -> str | None:
    return None if value is None else value.to_string()


def _automaton(a: ExtractedHybrid) -> dict:
    """Return the automaton's modes, transitions and refused crossings as JSON data (expressions as text)."""
    return {
        "discrete": list(a.discrete),
        "initial": a.initial,
        "initial_conditions": _conditions(a.initial_conditions, a.initial_origins),
        "modes": [{"index": m.index, "values": {n: _spelt(v) for n, v in m.values.items()},
                   "derivatives": {s: e.to_string() for s, e in m.derivatives.items()},
                   "indicators": [z.to_string() for z in m.indicators], "invariant": list(m.invariant)}
                  for m in a.modes],
        "transitions": [{"source": t.source, "indicator": t.indicator, "direction": _direction(t.direction),
                         "guard": _conditions(t.guard, t.origins),
                         "resets": {s: e.to_string() for s, e in t.resets.items()},
                         "discrete": {n: _spelt(v) for n, v in t.discrete.items()}, "target": t.target,
                         "iterations": t.iterations}
                        for t in a.transitions],
        "refusals": [{"source": r.source, "indicator": r.indicator, "direction": _direction(r.direction),
                      "reason": r.reason} for r in a.refusals],
    }
