"""One propagation class per ONNX operator, behind a registry.

Protocol (every registered class implements it):

- ``__init__(node: NodeInput)`` reads attributes and constant inputs, checks
  them and sets ``out_shape`` (feature shape without the batch dimension) and
  ``out_precision``; bad input raises :class:`~fmireach.errors.ONNXError`
  through ``node.error``.
- ``evaluate(x)`` maps a batch ``(N,) + in_shape`` to ``(N,) + out_shape`` in
  the node's precision, as onnxruntime does.
- ``kind`` is one of ``"affine"`` (defines ``linear_form()``), ``"pass"`` (a
  real identity; defines ``pass_error(magnitude)``, the evaluator's error) or
  ``"activation"`` (an elementwise function; defines ``relaxation(lo, hi)`` and
  ``lines(lo, hi)``, see :mod:`.activation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fmireach.errors import ONNXError

#: ONNX operator name -> propagation class.
REGISTRY: dict[str, type] = {}


def register(cls):
    """Return ``cls`` after registering it under its ``op_type``."""
    REGISTRY[cls.op_type] = cls
    return cls


@dataclass
class NodeInput:
    """What a propagation class sees of one ONNX node on the data path.

    ``inputs`` lists, per ONNX input, ``None`` for the data tensor, an array for a
    constant, or ``...`` for an omitted optional input.
    """

    name: str
    op_type: str
    attrs: dict
    inputs: list
    in_shape: tuple
    batch: int | str
    precision: str
    opset: int
    path: str
    extra: dict = field(default_factory=dict)

    def error(self, what: str) -> ONNXError:
        """Return an ``ONNXError`` naming the file, the node and its operator."""
        return ONNXError(f"{self.path}: node '{self.name}' ({self.op_type}): {what}")

    def constant(self, index: int, what: str) -> np.ndarray | None:
        """Return constant input ``index`` (``None`` if omitted); raise if it is the data tensor."""
        if index >= len(self.inputs) or self.inputs[index] is ...:
            return None
        value = self.inputs[index]
        if value is None:
            raise self.error(f"its {what} (input {index}) depends on the network input; "
                             "only constants are supported there")
        return value

    def data_index(self) -> int:
        """Return the position of the data tensor among the inputs."""
        return next(i for i, v in enumerate(self.inputs) if v is None)


@dataclass(frozen=True)
class LinearForm:
    """A real affine map ``y = A x + b`` known up to ``A`` in ``a ± a_rad``, ``b`` in ``b ± b_rad``.

    ``diagonal`` maps keep ``a`` and ``a_rad`` as vectors. ``n_eval_ops`` bounds
    the number of roundings the evaluator spends on one output; ``eval_extra``
    bounds intermediate values it forms beyond ``|A| |x| + |b|`` (e.g. ``x - mean``).
    """

    a: np.ndarray
    a_rad: np.ndarray
    b: np.ndarray
    b_rad: np.ndarray
    eval_extra: np.ndarray
    n_eval_ops: int
    diagonal: bool
    a_abs: np.ndarray = field(init=False, repr=False)
    b_abs: np.ndarray = field(init=False, repr=False)
    inexact: bool = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "a_abs", np.abs(self.a))
        object.__setattr__(self, "b_abs", np.abs(self.b))
        object.__setattr__(self, "inexact", bool(np.any(self.a_rad)))


def features(shape: tuple) -> int:
    """Return the number of features of a per-sample shape."""
    return int(np.prod(shape, dtype=np.int64))


from fmireach.nn.ops import activation, linear, shape  # noqa: E402,F401  (fills REGISTRY)
