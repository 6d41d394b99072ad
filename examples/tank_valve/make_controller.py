"""Write controller.onnx: a tanh network fitted by least squares to a proportional level controller.

The law is qp = 0.48 + 1.5*(1 - h2) - 0.5*(h1 - 1): the pump flow that holds the lower tank at
h2 = 1 (both valves pass 0.48 m3/s at a level of 1 m), more where the lower tank is low, less
where the upper one is high. The network is 2 -> 8 tanh -> 1: its hidden weights are drawn once
from a seeded generator (numpy's default_rng(15)), its output layer is the least-squares fit of
the law on a 41 x 41 grid of the levels over [0, 2] x [0, 2]. Gemm + Tanh + Gemm in float64,
ONNX opset 17; running this script again writes the same bytes.

    python examples/tank_valve/make_controller.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

HIDDEN, SEED = 8, 15


def law(h1: np.ndarray, h2: np.ndarray) -> np.ndarray:
    """Return the proportional law the network is fitted to."""
    return 0.48 + 1.5 * (1.0 - h2) - 0.5 * (h1 - 1.0)


def grid() -> np.ndarray:
    """Return the fitting points, one (h1, h2) per row."""
    levels = np.linspace(0.0, 2.0, 41)
    return np.array([(a, b) for a in levels for b in levels])


def weights() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (W1, b1, W2, b2) with the network y = W2 tanh(W1 [h1, h2] + b1) + b2 (Gemm's transB layout)."""
    rng = np.random.default_rng(SEED)
    w1 = rng.normal(0.0, 0.6, (HIDDEN, 2))
    b1 = rng.normal(0.0, 0.3, HIDDEN) - w1 @ np.array([1.0, 1.0])  # units centred on the levels' middle
    points = grid()
    features = np.hstack([np.tanh(points @ w1.T + b1), np.ones((len(points), 1))])
    solution, *_ = np.linalg.lstsq(features, law(points[:, 0], points[:, 1]), rcond=None)
    return w1, b1, solution[None, :HIDDEN], solution[HIDDEN:]


def model() -> onnx.ModelProto:
    """Return the ONNX model of ``weights``."""
    w1, b1, w2, b2 = weights()
    inits = [numpy_helper.from_array(np.ascontiguousarray(a, dtype=np.float64), name)
             for a, name in ((w1, "W1"), (b1, "b1"), (w2, "W2"), (b2, "b2"))]
    nodes = [helper.make_node("Gemm", ["x", "W1", "b1"], ["h"], transB=1),
             helper.make_node("Tanh", ["h"], ["t"]),
             helper.make_node("Gemm", ["t", "W2", "b2"], ["y"], transB=1)]
    graph = helper.make_graph(nodes, "tank_valve_level",
                              [helper.make_tensor_value_info("x", TensorProto.DOUBLE, ["N", 2])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, ["N", 1])], inits)
    onnx_model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                                   producer_name="examples/tank_valve/make_controller.py")
    onnx_model.ir_version = 8
    onnx.checker.check_model(onnx_model)
    return onnx_model


if __name__ == "__main__":
    out = Path(__file__).with_name("controller.onnx")
    out.write_bytes(model().SerializeToString())
    print(f"wrote {out}")
