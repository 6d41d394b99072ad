"""Controllers from ONNX: loading, point evaluation equal to onnxruntime, sound zonotope propagation.

``load(path) -> Network``; ``Network.evaluate(x)``; ``Network.propagate(zonotope)``
returns a zonotope containing the network's image of every point of the input
(DeepZ transformers, back-substitution bounds, rounding of analysis and evaluator bounded).
"""

from fmireach.nn.network import Network, PropagationOptions, load

__all__ = ["Network", "PropagationOptions", "load"]
