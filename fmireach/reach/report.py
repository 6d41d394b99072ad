"""The JSON report of a verification (DESIGN §4), written atomically."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import fmireach
from fmireach.errors import InputError
from fmireach.reach.solution import Solution


def to_json(solution: Solution) -> dict:
    """Return the report object: verdict, reason, every segment of every cell, control sets, witness, settings."""
    witness = solution.witness
    return {
        "fmireach_version": fmireach.__version__,
        "problem": solution.problem.name,
        "verdict": solution.verdict,
        "reason": solution.reason,
        "time": solution.time,
        "elapsed_s": solution.elapsed_s,
        "states": list(solution.states),
        "controls": list(solution.controls),
        "cells": len(solution.cells),
        "cell_boxes": [{"cell": i, "lo": list(c.lo), "hi": list(c.hi), "status": r.status, "reason": r.reason,
                        "elapsed_s": r.elapsed_s} for i, (c, r) in enumerate(solution.cells)],
        "segments": solution.segments,
        "control_sets": solution.control_sets,
        "witness": None if witness is None else witness.to_json(),
        "settings": dict(solution.settings),
    }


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
    path = Path(path)
    text = json.dumps(_finite(to_json(solution)), allow_nan=False)
    directory = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise InputError(f"--report {path}: cannot be written ({exc.strerror or exc}); "
                         "expected a path in an existing, writable directory") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        os.unlink(tmp)
        raise InputError(f"--report {path}: cannot be written ({exc.strerror or exc})") from None
