"""Validated Taylor-model integration of nonlinear ODEs: flowpipes of time-stamped segments.

``reach_ode`` is the script API over equations as text; ``integrate`` is the
core used by the closed-loop engine (Taylor models in, flowpipe and Taylor
models at the end out); ``IntegratorOptions`` documents the method and its
references.
"""

from fmireach.ode.flowpipe import Flowpipe, Segment, TMVector
from fmireach.ode.integrator import VectorField, integrate
from fmireach.ode.options import IntegratorOptions
from fmireach.ode.problem import load_problem, reach_ode

__all__ = ["reach_ode", "integrate", "load_problem", "IntegratorOptions", "VectorField",
           "Flowpipe", "Segment", "TMVector"]
