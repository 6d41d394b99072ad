"""Equation extraction from source-code FMUs, behind a cross-check against the FMU binary.

``extract(path, parameters=None) -> ExtractedODE`` interprets the FMU's C
sources symbolically (``gcc -E`` + pycparser, one interpreter, one thin adapter
per code layout); ``cross_check(path, ode, region=None, points=100)`` compares
the extracted right-hand side with the binary's derivatives and raises
``FMUError`` on a mismatch. An extracted ODE is only used after it matched.
"""

from fmireach.fmu.extract.crosscheck import CrossCheckResult, cross_check
from fmireach.fmu.extract.ode import ExtractedODE, extract

__all__ = ["CrossCheckResult", "ExtractedODE", "cross_check", "extract"]
