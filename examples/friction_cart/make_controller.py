"""Write controller.onnx: a hand-built ReLU network computing a saturated PD law for the cart, exactly.

The law is F = clamp(z, -3, 3) with z = 4*(1 - x) - 3*v (position error to the target x = 1,
damping on the velocity). Four ReLU units give it without approximation: relu(z) - relu(-z)
is z, and relu(z - 3), relu(-z - 3) cut it at +-3 (the plant's actuator saturates at +-2 itself,
so the network asks for more than the motor gives while the cart is far from the target).
One Gemm + Relu + Gemm chain in float64, ONNX opset 17; running this script again writes the
same bytes.

    python examples/friction_cart/make_controller.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

KP, KD, TARGET, LIMIT = 4.0, 3.0, 1.0, 3.0


def weights() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (W1, b1, W2, b2) with the network y = W2 relu(W1 [x, v] + b1) + b2 (Gemm's transB layout)."""
    z = np.array([-KP, -KD])  # z = KP*TARGET - KP*x - KD*v
    w1 = np.array([z, -z, z, -z])
    b1 = np.array([KP * TARGET, -KP * TARGET, KP * TARGET - LIMIT, -KP * TARGET - LIMIT])
    w2 = np.array([[1.0, -1.0, -1.0, 1.0]])
    b2 = np.array([0.0])
    return w1, b1, w2, b2


def law(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return the saturated PD law the network computes."""
    return np.clip(KP * (TARGET - x) - KD * v, -LIMIT, LIMIT)


def model() -> onnx.ModelProto:
    """Return the ONNX model of ``weights``."""
    w1, b1, w2, b2 = weights()
    inits = [numpy_helper.from_array(a, name) for a, name in ((w1, "W1"), (b1, "b1"), (w2, "W2"), (b2, "b2"))]
    nodes = [helper.make_node("Gemm", ["x", "W1", "b1"], ["h"], transB=1),
             helper.make_node("Relu", ["h"], ["r"]),
             helper.make_node("Gemm", ["r", "W2", "b2"], ["y"], transB=1)]
    graph = helper.make_graph(nodes, "friction_cart_pd",
                              [helper.make_tensor_value_info("x", TensorProto.DOUBLE, ["N", 2])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, ["N", 1])], inits)
    onnx_model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                                   producer_name="examples/friction_cart/make_controller.py")
    onnx_model.ir_version = 8
    onnx.checker.check_model(onnx_model)
    return onnx_model


if __name__ == "__main__":
    out = Path(__file__).with_name("controller.onnx")
    out.write_bytes(model().SerializeToString())
    print(f"wrote {out}")
