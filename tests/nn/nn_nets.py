"""Small ONNX networks built with onnx.helper for the nn tests, and the benchmark networks' copies in examples/."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

REPO = Path(__file__).parents[2]
EXAMPLES = REPO / "examples"

#: Benchmark network (its path under examples/) -> its input box (network inputs) from the benchmark's initial set.
BENCHMARK_BOXES = {
    "acc/controller_relu.onnx": ([30, 1.4, 30, 79, 1.8], [30, 1.4, 30.2, 100, 2.2]),
    "acc/controller_tanh.onnx": ([30, 1.4, 30, 79, 1.8], [30, 1.4, 30.2, 100, 2.2]),
    "airplane/controller.onnx": ([0] * 12, [0] * 3 + [1] * 6 + [0] * 3),
    "airplane/controller_fullprecision.onnx": ([0] * 12, [0] * 3 + [1] * 6 + [0] * 3),
    "double_pendulum/controller_less_robust.onnx": ([1] * 4, [1.3] * 4),
    "double_pendulum/controller_more_robust.onnx": ([1] * 4, [1.3] * 4),
    "quadrotor/controller.onnx": ([-0.4] * 6 + [0] * 6, [0.4] * 6 + [0] * 6),
    "single_pendulum/controller.onnx": ([1, 0], [1.2, 0.2]),
    "single_pendulum/controller_fullprecision.onnx": ([1, 0], [1.2, 0.2]),
    "spacecraft_docking/controller.onnx": ([70, 70, -0.28, -0.28], [106, 106, 0.28, 0.28]),
    "tora/controller.onnx": ([0.6, -0.7, -0.4, 0.5], [0.7, -0.6, -0.3, 0.6]),
    "tora_heterogeneous/controller_relu_tanh.onnx": ([-0.77, -0.45, 0.51, -0.3], [-0.75, -0.43, 0.54, -0.28]),
    "tora_heterogeneous/controller_sigmoid.onnx": ([-0.77, -0.45, 0.51, -0.3], [-0.75, -0.43, 0.54, -0.28]),
    "unicycle/controller.onnx": ([9.5, -4.5, 2.1, 1.5], [9.55, -4.45, 2.11, 1.51]),
}


def benchmark_path(name: str) -> Path:
    """Return the path of a benchmark network: the repository's copy under examples/."""
    return EXAMPLES / name


_TYPES = {"float32": TensorProto.FLOAT, "float64": TensorProto.DOUBLE}


class Builder:
    """A chain of nodes from input ``x`` of shape (batch, n) to output ``y``; constants become initializers."""

    def __init__(self, n_in: int, dtype: str = "float64", opset: int = 17, batch="N"):
        self.dtype, self.opset, self.batch = dtype, opset, batch
        self.n_in = n_in
        self.nodes, self.inits = [], []
        self.cur = "x"
        self.count = 0
        self.rng = np.random.default_rng(n_in * 1000 + opset)

    def const(self, value, dtype=None) -> str:
        """Return the name of a new initializer holding ``value``."""
        self.count += 1
        name = f"k{self.count}"
        arr = np.asarray(value, dtype=dtype or self.dtype)
        self.inits.append(numpy_helper.from_array(arr, name))
        return name

    def node(self, op, *extra, data_first=True, outputs=1, **attrs) -> "Builder":
        """Append ``op`` applied to the current tensor and the named ``extra`` inputs."""
        self.count += 1
        out = f"t{self.count}"
        ins = [self.cur, *extra] if data_first else [*extra, self.cur]
        outs = [out] + [f"{out}_{i}" for i in range(1, outputs)]
        self.nodes.append(helper.make_node(op, ins, outs, name=f"{op.lower()}_{self.count}", **attrs))
        self.cur = out
        return self

    def weights(self, n_out: int, n_in: int, scale: float = 1.0):
        """Return random weights of shape (n_out, n_in) scaled by ``scale / sqrt(n_in)``."""
        return self.rng.normal(size=(n_out, n_in)) * scale / np.sqrt(n_in)

    def gemm(self, n_out: int, n_in: int, **attrs) -> "Builder":
        """Append ``Gemm(transB=1)`` with random weights and bias."""
        w = self.weights(n_out, n_in)
        return self.node("Gemm", self.const(w), self.const(self.rng.normal(size=n_out) * 0.3), transB=1, **attrs)

    def model(self) -> onnx.ModelProto:
        """Return the model (checked)."""
        t = _TYPES[self.dtype]
        graph = helper.make_graph(
            self.nodes, "net",
            [helper.make_tensor_value_info("x", t, [self.batch, self.n_in])],
            [helper.make_tensor_value_info(self.cur, t, [self.batch, "M"])], self.inits)
        graph.node[-1].output[0] = "y"
        graph.output[0].name = "y"
        if self.opset < 9:  # IR version 3: initializers are also graph inputs
            graph.input.extend(helper.make_tensor_value_info(t.name, t.data_type, list(t.dims)) for t in self.inits)
        opsets = [helper.make_opsetid("", self.opset)]
        model = helper.make_model(graph, opset_imports=opsets, ir_version=helper.find_min_ir_version_for(opsets))
        onnx.checker.check_model(model)
        return model

    def save(self, path: Path) -> Path:
        """Write the model to ``path`` and return it."""
        onnx.save(self.model(), str(path))
        return path


def _axes(b: Builder, op: str, axes):
    """Append Squeeze/Unsqueeze with ``axes`` as an attribute (opset < 13) or an input."""
    if b.opset < 13:
        return b.node(op, axes=axes)
    return b.node(op, b.const(np.array(axes), dtype=np.int64))


def _clip(b: Builder, lo, hi):
    if b.opset < 11:
        return b.node("Clip", min=float(lo), max=float(hi))
    return b.node("Clip", b.const(np.array(lo)), b.const(np.array(hi)))


def net_affine_relu(b: Builder):
    """Gemm (transB) -> Relu -> MatMul + Add -> LeakyRelu -> Gemm (alpha, beta) : 3 -> 12 -> 8 -> 2."""
    b.gemm(12, 3).node("Relu")
    b.node("MatMul", b.const(b.weights(8, 12).T)).node("Add", b.const(b.rng.normal(size=8) * 0.2))
    b.node("LeakyRelu", alpha=0.1)
    w, c = b.weights(2, 8), b.rng.normal(size=(1, 2))
    return b.node("Gemm", b.const(w.T), b.const(c), alpha=0.5, beta=2.0)


def net_normalised_tanh_sigmoid(b: Builder):
    """(x - m) / s -> Gemm -> Tanh -> Gemm -> Sigmoid -> k - y -> * 3 -> + 1 : 4 -> 10 -> 3 -> 3."""
    b.node("Sub", b.const([1.0, -2.0, 0.5, 3.0])).node("Div", b.const([2.0, 0.3, 1.5, 4.0]))
    b.gemm(10, 4).node("Tanh").gemm(3, 10).node("Sigmoid")
    b.node("Sub", b.const([[0.5] * 3]), data_first=False)
    return b.node("Mul", b.const(3.0)).node("Add", b.const(1.0))


def net_shapes_softplus_clip(b: Builder):
    """Reshape (2, 2) -> Unsqueeze -> Squeeze -> MatMul (2, 3) -> Flatten -> Identity -> Softplus -> Gemm -> Clip : 4 -> 6 -> 3."""
    b.node("Reshape", b.const(np.array([-1, 2, 2]), dtype=np.int64))
    _axes(b, "Unsqueeze", [1])
    _axes(b, "Squeeze", [1])
    b.node("MatMul", b.const(b.weights(3, 2).T * 2.0)).node("Flatten", axis=1).node("Identity")
    b.node("Softplus").gemm(3, 6)
    return _clip(b, -0.4, 0.6)


def net_cast_batchnorm_concat(b: Builder):
    """Cast (to the other precision and back) -> BatchNormalization -> Gemm with bias from Concat of Constants -> Relu -> Clip : 5 -> 7."""
    other = "float32" if b.dtype == "float64" else "float64"
    b.node("Cast", to=_TYPES[other]).node("Cast", to=_TYPES[b.dtype])
    n = b.n_in
    params = [b.const(v) for v in (b.rng.uniform(0.5, 2, n), b.rng.normal(size=n), b.rng.normal(size=n), b.rng.uniform(0.1, 2, n))]
    bn = {"epsilon": 1e-3} if b.opset >= 9 else {"epsilon": 1e-3, "spatial": 1}
    b.node("BatchNormalization", *params, **bn)
    parts = []
    for half in (b.rng.normal(size=3), b.rng.normal(size=4)):
        b.count += 1
        name = f"c{b.count}"
        tensor = numpy_helper.from_array(np.asarray(half, dtype=b.dtype), name + "_v")
        b.nodes.append(helper.make_node("Constant", [], [name], name=f"constant_{b.count}", value=tensor))
        parts.append(name)
    b.count += 1
    bias = f"bias{b.count}"
    b.nodes.append(helper.make_node("Concat", parts, [bias], name=f"concat_{b.count}", axis=0))
    b.node("Gemm", b.const(b.weights(7, n)), bias, transB=1).node("Relu")
    if b.dtype == "float64" and b.opset < 12:
        return b  # onnxruntime has no float64 Clip before opset 12 (the other nets cover Clip there)
    if b.opset >= 11:  # min omitted: an empty optional input
        return b.node("Clip", "", b.const(np.array(0.8)))
    return _clip(b, -3.4e38, 0.8)


#: Generated networks: name -> (builder function, number of inputs).
GENERATED = {
    "affine_relu": (net_affine_relu, 3),
    "normalised_tanh_sigmoid": (net_normalised_tanh_sigmoid, 4),
    "shapes_softplus_clip": (net_shapes_softplus_clip, 4),
    "cast_batchnorm_concat": (net_cast_batchnorm_concat, 5),
}


def generated(tmp_path: Path, name: str, dtype: str, opset: int = 17, batch="N") -> Path:
    """Write the generated network ``name`` and return its path."""
    fn, n_in = GENERATED[name]
    b = Builder(n_in, dtype, opset, batch)
    fn(b)
    return b.save(tmp_path / f"{name}_{dtype}_{opset}_{batch}.onnx")


def reference_outputs(path: Path, x: np.ndarray, precision: str) -> np.ndarray:
    """Return onnxruntime's outputs, or the ONNX reference evaluator's where onnxruntime has no kernel."""
    import onnxruntime as ort

    feed = x.astype(precision)
    try:
        sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime lacks some float64 kernels (Softplus, LeakyRelu)
        if "NOT_IMPLEMENTED" not in str(exc):
            raise
        from onnx.reference import ReferenceEvaluator

        return ReferenceEvaluator(str(path)).run(None, {"x": feed})[0]
    name = sess.get_inputs()[0].name
    shape = sess.get_inputs()[0].shape
    if isinstance(shape[0], int) and shape[0] != x.shape[0]:
        return np.concatenate([sess.run(None, {name: feed[i : i + shape[0]]})[0] for i in range(0, x.shape[0], shape[0])])
    return sess.run(None, {name: feed})[0]
