"""Controllers from ONNX: loading, point evaluation equal to onnxruntime, sound zonotope propagation.

``load(path) -> Network``; ``Network.evaluate(x)``; ``Network.propagate(zonotope)``
returns a zonotope containing the network's image of every point of the input
(DeepZ transformers, back-substitution bounds, rounding of analysis and evaluator bounded);
``propagate_pieces`` bounds it piecewise over the tracked variables and joins the pieces.
"""

from fmireach.nn.network import Network, PropagationOptions, load
from fmireach.nn.pieces import propagate_pieces

__all__ = ["Network", "PropagationOptions", "load", "propagate_pieces"]
