"""Closed-loop reachability: problem files, specifications, Algorithm 1 on cells, executors, verdicts.

The package itself is callable: ``fmireach.reach(problem, options)`` returns the
``Solution`` (``fmireach.reach.solution.reach``), so the subpackage and the API
function share one name.
"""

import sys
import types

from fmireach.reach.problem import AnalysisOptions, Controller, Problem, load_problem
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, SegmentCheck, Spec, SpecResult, TrajectoryCheck

_LAZY = {"Solution": "fmireach.reach.solution", "ReachOptions": "fmireach.reach.solution"}


class _Package(types.ModuleType):
    def __call__(self, problem, options=None, progress=None):
        """Return the Solution of ``problem`` (verdict, every cell's segments, control sets, witness)."""
        from fmireach.reach.solution import ReachOptions, reach

        return reach(problem, options if options is not None else ReachOptions(), progress)

    def __getattr__(self, name):
        if name in _LAZY:
            import importlib

            return getattr(importlib.import_module(_LAZY[name]), name)
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")


sys.modules[__name__].__class__ = _Package

__all__ = ["load_problem", "Problem", "Controller", "AnalysisOptions",
           "Spec", "SegmentCheck", "SpecResult", "TrajectoryCheck", "HOLDS", "VIOLATED", "UNKNOWN",
           "Solution", "ReachOptions"]
