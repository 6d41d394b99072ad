"""ODE reachability problems: the ``reach_ode`` Python API and the TOML file the ``reach-ode`` command reads."""

from __future__ import annotations

import dataclasses
import numbers
import tomllib
from pathlib import Path
from typing import Mapping

import numpy as np

from fmireach.errors import ExpressionError, InputError, ProblemFileError
from fmireach.expr import Expr, parse
from fmireach.ode.flowpipe import Flowpipe, TMVector
from fmireach.ode.integrator import VectorField, integrate
from fmireach.ode.options import IntegratorOptions

#: The independent variable, which right-hand sides may read.
TIME = "time"


def _pair(value, what: str) -> tuple[float, float]:
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value), float(value)
    if (isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value)):
        lo, hi = float(value[0]), float(value[1])
        if np.isfinite(lo) and np.isfinite(hi) and lo <= hi:
            return lo, hi
    raise InputError(f"{what} = {value!r}: expected a number or a pair [lo, hi] of finite numbers with lo <= hi")


def reach_ode(equations: Mapping[str, str], initial: Mapping[str, object], t_end: float,
              parameters: Mapping[str, object] | None = None,
              options: IntegratorOptions | None = None) -> Flowpipe:
    """Return the validated flowpipe of ``x' = f(x, time)`` from the box ``initial`` over ``[0, t_end]``.

    ``equations`` maps state names to right-hand sides in the problem-file
    expression language, which may read ``time`` (the independent variable,
    0 at the start: a non-autonomous ODE; it is not a state of the flowpipe),
    ``initial`` maps every state to ``(lo, hi)`` (or a
    number), ``parameters`` maps names to numbers (substituted exactly) or to
    ``(lo, hi)`` (uncertain constants, one domain variable each). Every
    solution from the box, for every parameter value, lies at each time of
    ``[0, segments[-1].t[1]]`` in the segment covering it; ``status`` is
    "unknown" with a ``reason`` when the horizon could not be completed.
    """
    opt = options or IntegratorOptions()
    states = tuple(equations)
    if not states:
        raise InputError("reach_ode: no equations; expected a mapping from state names to right-hand sides")
    missing = [s for s in states if s not in initial]
    extra = [s for s in initial if s not in equations]
    if missing or extra:
        raise InputError(f"reach_ode initial set: states without a box {missing}, boxes for unknown states {extra}; "
                         f"give one (lo, hi) per state of {list(states)}")
    taken = [n for n in (*states, *(parameters or {})) if n == TIME]
    if taken:
        raise InputError(f"{TIME!r} is the independent variable, which the equations may read; "
                         "name the state or parameter otherwise")
    fixed, uncertain = {}, {}
    for name, value in (parameters or {}).items():
        if name in equations:
            raise InputError(f"parameter {name!r} is also a state; rename one of them")
        lo, hi = _pair(value, f"parameter {name}")
        if lo == hi:
            fixed[name] = lo
        else:
            uncertain[name] = (lo, hi)
    clock = TIME if any(_reads_time(rhs) for rhs in equations.values()) else None
    boxes = [_pair(initial[s], f"initial {s}") for s in states] + [(0.0, 0.0)] * (clock is not None)
    boxes += list(uncertain.values())
    field = VectorField.from_equations(equations, constants=tuple(uncertain), parameters=fixed, clock=clock)
    x0 = TMVector.from_box([b[0] for b in boxes], [b[1] for b in boxes], opt.order_q)
    return integrate(field, x0, 0.0, float(t_end), opt, states=states)


def _reads_time(rhs) -> bool:
    """Return whether a right-hand side reads ``time`` (False when it does not parse: the field reports that)."""
    try:
        return TIME in (rhs if isinstance(rhs, Expr) else parse(str(rhs))).variables()
    except ExpressionError:
        return False


_ANALYSIS_KEYS = {f.name for f in dataclasses.fields(IntegratorOptions)}


def load_problem(path: str | Path) -> dict:
    """Return the keyword arguments of ``reach_ode`` (plus ``name``) read from a TOML problem file.

    Tables: ``[equations]`` (state = "rhs"), ``[initial]`` (state = [lo, hi]),
    optional ``[parameters]`` (name = number or [lo, hi]); ``[analysis]`` holds
    ``t_end`` and any field of ``IntegratorOptions``.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: not valid TOML ({exc})") from None
    for key in ("equations", "initial", "analysis"):
        if not isinstance(data.get(key), dict):
            raise ProblemFileError(f"{path}: missing table [{key}]")
    unknown = sorted(set(data) - {"name", "equations", "initial", "parameters", "analysis"})
    if unknown:
        raise ProblemFileError(f"{path}: unknown key(s) {unknown}; expected name, [equations], [initial], "
                               "[parameters], [analysis]")
    analysis = dict(data["analysis"])
    if "t_end" not in analysis:
        raise ProblemFileError(f"{path}: [analysis] needs t_end (the horizon in seconds)")
    t_end = analysis.pop("t_end")
    bad = sorted(set(analysis) - _ANALYSIS_KEYS)
    if bad:
        raise ProblemFileError(f"{path}: [analysis] key(s) {bad} unknown; expected t_end or {sorted(_ANALYSIS_KEYS)}")
    if not isinstance(t_end, numbers.Real) or isinstance(t_end, bool) or not t_end >= 0:
        raise ProblemFileError(f"{path}: [analysis] t_end = {t_end!r}: expected a non-negative number")
    for key, rhs in data["equations"].items():
        if not isinstance(rhs, str):
            raise ProblemFileError(f"{path}: [equations] {key} = {rhs!r}: expected an expression string")
    try:
        options = IntegratorOptions(**analysis)
    except InputError as exc:
        if getattr(exc, "option", None) in analysis:  # the file's key, as every other error names it
            raise ProblemFileError(f"{path}: analysis.{exc.option} = {analysis[exc.option]!r}: expected "
                                   f"{exc.expected}") from None
        raise ProblemFileError(f"{path}: [analysis]: {exc}") from None
    except TypeError as exc:
        raise ProblemFileError(f"{path}: [analysis]: {exc}") from None
    return {"name": str(data.get("name", path.stem)), "equations": data["equations"], "initial": data["initial"],
            "parameters": data.get("parameters"), "t_end": float(t_end), "options": options}
