"""Sets: boxes, zonotopes, structured zonotopes, order reduction, Taylor model conversions, reach tubes.

Every set is exact float64 data; every operation that rounds returns a
superset of the exact result ("returns Z such that X ⊆ Z" in its docstring),
the others say "exact". The protocol all of them implement is
:class:`ConvexSet`.
"""

from fmireach.sets.protocol import ConvexSet
from fmireach.sets.box import Box
from fmireach.sets.conversions import to_taylor_model, to_zonotope
from fmireach.sets.tube import Tube
from fmireach.sets.zonotope import StructuredZonotope, Zonotope

__all__ = ["Box", "ConvexSet", "StructuredZonotope", "Tube", "Zonotope", "to_taylor_model", "to_zonotope"]
