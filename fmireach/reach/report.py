"""The JSON report of a verification (docs/reference.md#json-report), written atomically."""

from __future__ import annotations

import json
import math

from fmireach.files import write_atomically
from fmireach.reach.solution import Solution
from fmireach.version import __version__


def to_json(solution: Solution) -> dict:
    """Return the report object: verdict, reason, every segment of every cell, control sets, witness, settings."""
    witness = solution.witness
    out = {
        "fmireach_version": __version__,
        "problem": solution.problem.name,
        "verdict": solution.verdict,
        "reason": solution.reason,
        "time": solution.time,
        "elapsed_s": solution.elapsed_s,
        "states": list(solution.states),
        "controls": list(solution.controls),
        "cells": len(solution.cells),
        "cell_boxes": solution.cell_boxes,
        "segments": solution.segments,
        "control_sets": solution.control_sets,
        "witness": None if witness is None else witness.to_json(),
        "explanation": solution.explanation,
        "settings": dict(solution.settings),
    }
    c = solution.problem.controller
    if c is not None and c.modes is not None:
        out["mode"] = c.modes.name
        out["branches"] = sum(r.branches for _, r in solution.cells)
        out["mode_sequences"] = solution.mode_sequences
    return out


def _finite(value):
    """Return ``value`` with non-finite floats as None (JSON has no inf or NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def write(solution: Solution, path) -> None:
    """Return nothing; write the report to ``path`` through a temporary file and a rename (never half written)."""
    write_data(to_json(solution), path)


def write_data(data: dict, path) -> None:
    """Return nothing; write a report object already made by ``to_json`` (atomically, non-finite numbers as null)."""
    write_atomically(path, json.dumps(_finite(data), allow_nan=False), "--report")
