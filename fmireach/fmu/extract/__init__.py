"""Equation extraction from source-code FMUs, behind a cross-check against the FMU binary.

``extract(path, parameters=None) -> ExtractedODE`` interprets the FMU's C
sources symbolically (``gcc -E`` against fmireach's own C99 declaration
headers, pycparser, one interpreter, one thin adapter per code layout:
``reference``, ``openmodelica``, ``dymola``); ``cross_check(path, ode,
region=None, points=100) -> CrossCheckResult`` compares the extracted
right-hand side with the binary's derivatives (and directional derivatives
where provided) and raises ``FMUError`` on a mismatch. An extracted ODE is only
used after it matched. A model with events gives its hybrid automaton through
``extract_hybrid(path, parameters=None) -> ExtractedHybrid`` (modes, event
indicators, the event update as guarded resets; ``hybrid``), checked against
the binary by ``cross_check_hybrid`` (``hybrid_crosscheck``).

What the extracted equations mean: the real-number function the C code
denotes (literals exact, arithmetic exact), valid where every side condition
holds (divisors non-zero, square-root and logarithm arguments in their domain,
assertion guards, parameter-only branches as decided for the given
parameters). Where the code branches on states or inputs (ternaries, ``if``s,
relations, ``fabs``/``fmin``/``fmax``, searches over constant breakpoints) the
equations are piecewise: ``ite``, ``min``, ``max``, ``abs`` and ``table`` nodes,
whose switching surfaces the gate samples on both sides (``surfaces``). Callers
that rely on the equations over a set must check the side conditions over that
set. What ties these reals to the binary is the gate.
"""

from fmireach.fmu.extract.crosscheck import CrossCheckResult, cross_check
from fmireach.fmu.extract.hybrid import ExtractedHybrid, extract_hybrid
from fmireach.fmu.extract.hybrid_crosscheck import HybridCrossCheckResult, cross_check_hybrid
from fmireach.fmu.extract.ode import ExtractedODE, extract

__all__ = ["CrossCheckResult", "ExtractedHybrid", "ExtractedODE", "HybridCrossCheckResult", "cross_check",
           "cross_check_hybrid", "extract", "extract_hybrid"]
