"""The inspection of an FMU (``fmireach inspect``): variables, extracted equations and the cross-check result.

An FMU that cannot be analysed raises ``FMUError`` with the reason on one line.
``binary`` says whether that binary is the FMU's own ("shipped") or was
compiled from its sources because it ships none for this platform ("compiled
here").
"""

from __future__ import annotations

from fmireach.fmu import read_model_description
from fmireach.fmu.cache import extract_cached
from fmireach.fmu.extract.crosscheck import MIN_POINTS


def inspect_fmu(path: str, points: int = MIN_POINTS) -> dict:
    """Return the inspection report of the FMU at ``path`` (the fields of ``--json``)."""
    info = read_model_description(path)
    ode, check = extract_cached(path, None, points=points)
    return {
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
        "variables": [{"name": v.name, "causality": v.causality, "variability": v.variability,
                       "type": v.type, "start": v.start} for v in info.variables],
    }
