"""Operators that are the identity over the reals: Identity, Flatten, Reshape, Squeeze, Unsqueeze, Cast.

All keep the batch axis first and the C-order of the features, so on flattened
features they are the identity; Cast to float32 adds the evaluator's rounding.
"""

from __future__ import annotations

import numpy as np

from fmireach.nn.bounds import eval_error
from fmireach.nn.ops import NodeInput, features, register


class _Pass:
    """A node that only reshapes: the identity on flattened features."""

    kind = "pass"

    def _setup(self, node: NodeInput, out_shape):
        if node.data_index() != 0:
            raise node.error("the network input must be the first input")
        self.out_shape = tuple(int(v) for v in out_shape)
        self.out_precision = node.precision

    def evaluate(self, x):
        """Return ``x`` with the node's output shape."""
        return x.reshape((x.shape[0],) + self.out_shape)

    def pass_error(self, magnitude):
        """Return 0: reshaping is exact."""
        return np.zeros_like(magnitude)


def _axes(node: NodeInput, rank: int):
    """Return the node's axes (attribute before opset 13, else input 1), normalised to ``0..rank-1``."""
    axes = node.attrs.get("axes") if node.opset < 13 else node.constant(1, "axes")
    if axes is None:
        return None
    out = sorted(int(a) % rank for a in np.atleast_1d(axes))
    if len(set(out)) != len(out) or any(not -rank <= int(a) < rank for a in np.atleast_1d(axes)):
        raise node.error(f"axes {list(np.atleast_1d(axes))} are repeated or out of range for rank {rank}")
    return out


@register
class Identity(_Pass):
    """``y = x``."""

    op_type = "Identity"

    def __init__(self, node: NodeInput):
        self._setup(node, node.in_shape)


@register
class Flatten(_Pass):
    """``(N, d1, ..., dk) -> (N, d1 * ... * dk)``; the axes before ``axis`` other than the batch must be 1."""

    op_type = "Flatten"

    def __init__(self, node: NodeInput):
        rank = len(node.in_shape) + 1
        axis = int(node.attrs.get("axis", 1))
        axis = axis + rank if axis < 0 else axis
        if axis == 0 or features(node.in_shape[: axis - 1]) != 1:
            raise node.error(f"axis {node.attrs.get('axis', 1)} would merge the batch dimension into the features")
        self._setup(node, (features(node.in_shape),))


@register
class Reshape(_Pass):
    """Reshape to a constant shape that keeps the batch dimension first."""

    op_type = "Reshape"

    def __init__(self, node: NodeInput):
        target = [int(v) for v in node.constant(1, "shape")]
        allow_zero = node.attrs.get("allowzero", 0)
        if not target:
            raise node.error("the target shape is empty (a scalar has no batch dimension)")
        head, tail = target[0], target[1:]
        if allow_zero and 0 in target:
            raise node.error("allowzero = 1 with a 0 in the shape would make an empty tensor")
        inferred = head == -1 and -1 not in tail and 0 not in tail
        keeps_batch = head == 0 or inferred or (isinstance(node.batch, int) and head == node.batch)
        if not keeps_batch:
            raise node.error(f"target shape {target} changes the batch dimension ({node.batch})")
        dims = []
        for i, v in enumerate(tail):
            if v == 0 and i >= len(node.in_shape):
                raise node.error(f"target shape {target} copies axis {i + 1}, which the input does not have")
            dims.append(node.in_shape[i] if v == 0 else v)
        n = features(node.in_shape)
        if dims.count(-1) > 1 or (-1 in dims and head == -1):
            raise node.error(f"target shape {target} has more than one -1")
        if -1 in dims:
            known = features([v for v in dims if v != -1])
            if known == 0 or n % known:
                raise node.error(f"cannot infer the -1 in {target} from {n} features")
            dims[dims.index(-1)] = n // known
        if features(dims) != n:
            raise node.error(f"target shape {target} does not hold the {n} features "
                             f"per sample of shape {node.in_shape}")
        self._setup(node, dims)


@register
class Squeeze(_Pass):
    """Remove feature axes of size 1 (never the batch axis)."""

    op_type = "Squeeze"

    def __init__(self, node: NodeInput):
        rank = len(node.in_shape) + 1
        axes = _axes(node, rank)
        if axes is None:
            if not isinstance(node.batch, int) or node.batch == 1:
                raise node.error("without explicit axes it would also squeeze a batch of size 1; give the axes")
            axes = [i + 1 for i, v in enumerate(node.in_shape) if v == 1]
        if 0 in axes:
            raise node.error("it would remove the batch axis")
        if any(node.in_shape[a - 1] != 1 for a in axes):
            raise node.error(f"axes {axes} are not all of size 1 in shape (batch,) + {node.in_shape}")
        self._setup(node, [v for i, v in enumerate(node.in_shape) if i + 1 not in axes])


@register
class Unsqueeze(_Pass):
    """Insert feature axes of size 1 (never before the batch axis)."""

    op_type = "Unsqueeze"

    def __init__(self, node: NodeInput):
        axes = node.attrs.get("axes") if node.opset < 13 else node.constant(1, "axes")
        if axes is None:
            raise node.error("no axes given")
        rank = len(node.in_shape) + 1 + len(np.atleast_1d(axes))
        axes = _axes(node, rank)
        if 0 in axes:
            raise node.error("it would insert an axis before the batch axis")
        dims = list(node.in_shape)
        for a in axes:
            dims.insert(a - 1, 1)
        self._setup(node, dims)


@register
class Cast(_Pass):
    """Cast between float32 and float64; the identity over the reals, a rounding in the evaluator."""

    op_type = "Cast"

    #: ONNX ``TensorProto.DataType`` codes of FLOAT and DOUBLE (fixed by the standard).
    _TARGETS = {1: "float32", 11: "float64"}

    def __init__(self, node: NodeInput):
        to = node.attrs.get("to")
        if to not in self._TARGETS:
            from onnx import TensorProto  # only to name the type in the message

            name = TensorProto.DataType.Name(to) if isinstance(to, int) and to in TensorProto.DataType.values() else to
            raise node.error(f"cast of the network input to {name}; only FLOAT and DOUBLE are supported")
        self._setup(node, node.in_shape)
        self.narrowing = node.precision == "float64" and self._TARGETS[to] == "float32"
        self.out_precision = self._TARGETS[to]

    def evaluate(self, x):
        """Return ``x`` converted to the target precision."""
        return x.astype(self.out_precision)

    def pass_error(self, magnitude):
        """Return the rounding of a float64 -> float32 conversion (0 for a widening cast)."""
        return eval_error(magnitude, 1, "float32") if self.narrowing else np.zeros_like(magnitude)
