"""Closed-loop reachability: problem files, specifications and (later) Algorithm 1 and verdicts."""

from fmireach.reach.problem import AnalysisOptions, Controller, Problem, load_problem
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, SegmentCheck, Spec, SpecResult, TrajectoryCheck

__all__ = ["load_problem", "Problem", "Controller", "AnalysisOptions",
           "Spec", "SegmentCheck", "SpecResult", "TrajectoryCheck", "HOLDS", "VIOLATED", "UNKNOWN"]
