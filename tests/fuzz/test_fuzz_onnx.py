"""Fuzzing ONNX controllers: random small graphs load into a network equal to onnxruntime, or one ONNXError.

Graphs are chains built with ``onnx.helper`` from supported and unsupported
operators with random shapes (often wrong), weights with NaN or infinities,
initializers dropped, cycles, bad opsets, wrong element types and output
names; serialized models are also truncated and bit-flipped.
"""

from __future__ import annotations

import numpy as np
import onnx
import pytest
from fuzz_support import TRIED, check_clean, guard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from onnx import TensorProto, helper, numpy_helper

from fmireach.errors import ONNXError
from fmireach.nn import load

SUITE = "ONNX graphs"
# tmp_path is shared by the examples of one test: each writes the same file anew before reading it.
FUZZ = settings(max_examples=800, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
SWEEP = settings(max_examples=10_000, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
#: Largest relative difference to onnxruntime accepted, per precision (that of the nn tests).
TOLERANCE = {"float64": 1e-12, "float32": 1e-5}
TYPES = {"float64": TensorProto.DOUBLE, "float32": TensorProto.FLOAT}

ACTIVATIONS = ["Relu", "Tanh", "Sigmoid", "Identity"]
UNSUPPORTED = ["Exp", "Abs", "Softmax", "Neg", "Floor", "Foo", "Conv", "Max", "LSTM", "Where"]
SPECIAL = [np.nan, np.inf, -np.inf]


class _Graph:
    """A chain under construction: nodes, initializers, the current tensor and its feature count."""

    def __init__(self, data, n: int, dtype: str):
        self.data, self.n, self.dtype = data, n, dtype
        self.nodes, self.inits = [], []
        self.cur, self.count = "x", 0
        self.non_finite = False

    def const(self, value) -> str:
        self.count += 1
        name = f"c{self.count}"
        self.inits.append(numpy_helper.from_array(np.asarray(value), name))
        return name

    def weights(self, shape) -> np.ndarray:
        w = np.asarray(self.data.draw(st.lists(st.floats(-2, 2, width=32), min_size=int(np.prod(shape)),
                                               max_size=int(np.prod(shape)))), dtype=self.dtype).reshape(shape)
        if w.size and self.data.draw(st.integers(0, 9)) == 0:
            w.flat[self.data.draw(st.integers(0, w.size - 1))] = self.data.draw(st.sampled_from(SPECIAL))
            self.non_finite = True
        return w

    def node(self, op: str, *extra: str, **attrs) -> None:
        self.count += 1
        out = f"t{self.count}"
        self.nodes.append(helper.make_node(op, [self.cur, *extra], [out], name=f"{op.lower()}_{self.count}", **attrs))
        self.cur = out

    def layer(self) -> None:
        kind = self.data.draw(st.sampled_from(["Gemm", "MatMul", "Add", "Mul", "Div", "Sub", "act", "act",
                                               "LeakyRelu", "Clip", "Flatten", "Reshape", "unsupported"]))
        # a wrong size one time in eight: the loader must refuse it, naming the node
        off = self.data.draw(st.sampled_from([0] * 7 + [1]))
        m = self.data.draw(st.integers(1, 4))
        if kind == "Gemm":
            trans = self.data.draw(st.booleans())
            w = self.weights((m, self.n + off) if trans else (self.n + off, m))
            self.node("Gemm", self.const(w), self.const(self.weights((m,))), transB=int(trans))
            self.n = m
        elif kind == "MatMul":
            self.node("MatMul", self.const(self.weights((self.n + off, m))))
            self.n = m
        elif kind in ("Add", "Mul", "Sub", "Div"):
            w = self.weights((self.n + off,))
            if kind == "Div":
                w = np.where(w == 0, 1, w).astype(self.dtype)
            self.node(kind, self.const(w))
        elif kind == "act":
            self.node(self.data.draw(st.sampled_from(ACTIVATIONS)))
        elif kind == "LeakyRelu":
            self.node("LeakyRelu", alpha=self.data.draw(st.sampled_from([0.01, 0.2, 1.0, -0.5])))
        elif kind == "Clip":
            lo, hi = sorted(self.data.draw(st.lists(st.floats(-3, 3), min_size=2, max_size=2)))
            self.node("Clip", self.const(np.asarray(lo, self.dtype)), self.const(np.asarray(hi, self.dtype)))
        elif kind == "Flatten":
            self.node("Flatten", axis=1)
        elif kind == "Reshape":
            self.node("Reshape", self.const(np.array([-1, self.n + off], dtype=np.int64)))
        else:
            self.node(self.data.draw(st.sampled_from(UNSUPPORTED)))

    def model(self) -> onnx.ModelProto:
        vi = helper.make_tensor_value_info
        t = TYPES[self.dtype]
        graph = helper.make_graph(self.nodes, "fuzz", [vi("x", t, ["N", self.n_in])], [vi(self.cur, t, ["N", self.n])],
                                  self.inits)
        return helper.make_model(graph, opset_imports=[helper.make_opsetid("", self.opset)])


def _graph(data) -> _Graph:
    n = data.draw(st.integers(1, 4), label="inputs")
    g = _Graph(data, n, data.draw(st.sampled_from(["float64", "float32"]), label="precision"))
    g.n_in = n
    g.opset = data.draw(st.sampled_from([13, 13, 13, 17, 11, 7, 1, 6, 22, 99]), label="opset")
    for _ in range(data.draw(st.integers(1, 5), label="layers")):
        g.layer()
    return g


def _break(data, model: onnx.ModelProto) -> None:
    """Apply one structural damage to ``model`` in place (or none)."""
    graph = model.graph
    damage = data.draw(st.sampled_from(["none", "none", "none", "drop initializer", "cycle", "output name",
                                        "element type", "second input", "dangling input", "custom domain"]))
    if damage == "drop initializer" and graph.initializer:
        del graph.initializer[data.draw(st.integers(0, len(graph.initializer) - 1))]
    elif damage == "cycle" and graph.node:
        node = graph.node[data.draw(st.integers(0, len(graph.node) - 1))]
        node.input[0] = graph.node[-1].output[0]
    elif damage == "output name":
        graph.output[0].name = data.draw(st.sampled_from(["x", "nowhere", graph.node[0].output[0] if graph.node else "y"]))
    elif damage == "element type":
        graph.input[0].type.tensor_type.elem_type = data.draw(st.sampled_from([TensorProto.INT64, TensorProto.FLOAT16,
                                                                               TensorProto.STRING]))
    elif damage == "second input":
        graph.input.append(helper.make_tensor_value_info("z", TensorProto.DOUBLE, ["N", 1]))
    elif damage == "dangling input" and graph.node:
        graph.node[0].input.append("undefined_tensor")
    elif damage == "custom domain" and graph.node:
        graph.node[-1].domain = "com.example"


def _reference(path, x: np.ndarray, dtype: str) -> np.ndarray | None:
    """Return onnxruntime's outputs, the ONNX reference evaluator's where onnxruntime has no kernel, or None."""
    import onnxruntime as ort
    from onnx.reference import ReferenceEvaluator

    feed = x.astype(dtype)
    options = ort.SessionOptions()
    # the plain kernels, not fused ones: onnxruntime's Relu+Clip fusion fails on float64 bounds
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    try:
        sess = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        return sess.run(None, {sess.get_inputs()[0].name: feed})[0]
    except Exception as exc:  # onnxruntime lacks some float64 kernels (LeakyRelu); its error types are not exported
        if "NOT_IMPLEMENTED" not in str(exc):
            return None
    return ReferenceEvaluator(str(path)).run(None, {"x": feed})[0]


def _load_and_compare(path, data, non_finite: bool = False) -> None:
    """Load ``path``: a clean ONNXError (always, when a weight is not finite), or a network equal to onnxruntime."""
    with guard(SUITE):
        try:
            net = load(path)
        except Exception as exc:  # the property: only a clean ONNXError naming the file
            check_clean(exc, ONNXError, str(path))
            return
    assert not non_finite, "a network with a non-finite weight was loaded"
    x = np.asarray(data.draw(st.lists(st.floats(-10, 10), min_size=3 * net.n_inputs, max_size=3 * net.n_inputs)),
                   dtype=np.float64).reshape(3, net.n_inputs)
    got = net.evaluate(x)
    want = _reference(path, x, net.precision)
    assert want is not None, "fmireach loads a model onnxruntime cannot run"
    want = want.reshape(got.shape)
    both = np.isfinite(got) & np.isfinite(want)
    assert np.array_equal(got[~both], want[~both], equal_nan=True), (got, want)
    err = np.abs(got[both] - want[both]) / np.maximum(1.0, np.abs(want[both]))
    assert np.all(err <= TOLERANCE[net.precision]), (got, want)
    TRIED[SUITE + " (loaded, equal to onnxruntime)"] += 1


def _graph_test(tmp_path, data) -> None:
    g = _graph(data)
    model = g.model()
    _break(data, model)
    path = tmp_path / "net.onnx"
    path.write_bytes(model.SerializeToString())
    _load_and_compare(path, data, g.non_finite)


@FUZZ
@given(st.data())
def test_random_graphs_load_equal_to_onnxruntime_or_fail_cleanly(tmp_path, data):
    _graph_test(tmp_path, data)


@pytest.mark.slow
@SWEEP
@given(st.data())
def test_random_graphs_sweep(tmp_path, data):
    _graph_test(tmp_path, data)


def _bytes_test(tmp_path, data) -> None:
    blob = bytearray(_graph(data).model().SerializeToString())
    if data.draw(st.booleans(), label="truncate"):
        del blob[data.draw(st.integers(0, len(blob))):]
    for _ in range(data.draw(st.integers(0, 6), label="flips")):
        if blob:
            blob[data.draw(st.integers(0, len(blob) - 1))] ^= 1 << data.draw(st.integers(0, 7))
    path = tmp_path / "net.onnx"
    path.write_bytes(bytes(blob))
    _load_and_compare(path, data)


@FUZZ
@given(st.data())
def test_corrupted_protobuf_bytes_fail_cleanly(tmp_path, data):
    _bytes_test(tmp_path, data)


@pytest.mark.slow
@SWEEP
@given(st.data())
def test_corrupted_protobuf_bytes_sweep(tmp_path, data):
    _bytes_test(tmp_path, data)


@pytest.mark.parametrize("value", SPECIAL)
@pytest.mark.parametrize("op", ["Gemm", "MatMul", "Add", "Clip"])
def test_non_finite_weights_are_refused_naming_the_node(tmp_path, op, value):
    vi = helper.make_tensor_value_info
    w = {"Gemm": np.eye(2), "MatMul": np.eye(2), "Add": np.ones(2), "Clip": np.array(1.0)}[op]
    w.flat[0] = value
    inputs = ["x", "w"] + (["b"] if op == "Gemm" else [])
    inits = [numpy_helper.from_array(w, "w"), numpy_helper.from_array(np.zeros(2), "b")]
    if op == "Clip":
        inputs = ["x", "w", "w"]
        inits = inits[:1]
    node = helper.make_node(op, inputs, ["y"], name="layer_1")
    graph = helper.make_graph([node], "g", [vi("x", TensorProto.DOUBLE, ["N", 2])], [vi("y", TensorProto.DOUBLE, ["N", 2])],
                              inits)
    path = tmp_path / "net.onnx"
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]), str(path))
    if op == "Clip" and np.isinf(value):
        net = load(path)  # an infinite bound is an absent one
        x = np.array([[-5.0, 5.0]])
        assert np.array_equal(net.evaluate(x), _reference(path, x, "float64"))
        return
    with pytest.raises(ONNXError) as info:
        load(path)
    check_clean(info.value, ONNXError, str(path), "node 'layer_1'", "expected finite weights")


def test_checker_messages_quoting_bytes_that_are_not_utf8_fail_cleanly(tmp_path):
    # onnx.checker quotes the unknown operator in its message, whose decoding then fails
    vi = helper.make_tensor_value_info
    node = helper.make_node("Relu", ["x"], ["y"], name="relu")
    graph = helper.make_graph([node], "g", [vi("x", TensorProto.DOUBLE, ["N", 2])], [vi("y", TensorProto.DOUBLE, ["N", 2])])
    blob = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]).SerializeToString()
    path = tmp_path / "net.onnx"
    path.write_bytes(blob.replace(b"Relu", b"R\xc3\x28u"))
    with pytest.raises(ONNXError) as info:
        load(path)
    check_clean(info.value, ONNXError, str(path), "not UTF-8")


def _add_model(tmp_path, damage) -> "Path":
    vi = helper.make_tensor_value_info
    node = helper.make_node("Add", ["x", "c"], ["y"], name="add")
    graph = helper.make_graph([node], "g", [vi("x", TensorProto.DOUBLE, ["N", 2])], [vi("y", TensorProto.DOUBLE, ["N", 2])],
                              [numpy_helper.from_array(np.zeros(2), "c")])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    damage(model.graph)
    path = tmp_path / "net.onnx"
    path.write_bytes(model.SerializeToString())
    return path


def test_an_input_of_an_unknown_element_type_fails_cleanly(tmp_path):
    path = _add_model(tmp_path, lambda g: setattr(g.input[0].type.tensor_type, "elem_type", 43))
    with pytest.raises(ONNXError) as info:
        load(path)
    check_clean(info.value, ONNXError, str(path), "'x'", "43 (not an ONNX type)")


def test_an_initializer_of_an_unknown_type_fails_cleanly(tmp_path):
    # onnx.checker lets it pass; numpy_helper.to_array raises KeyError
    path = _add_model(tmp_path, lambda g: setattr(g.initializer[0], "data_type", 43))
    with pytest.raises(ONNXError) as info:
        load(path)
    check_clean(info.value, ONNXError, str(path), "initializer 'c' cannot be read")


def test_an_output_declared_of_another_type_fails_cleanly(tmp_path):
    # onnxruntime refuses such a model; the loader used to ignore the declaration
    path = _add_model(tmp_path, lambda g: setattr(g.output[0].type.tensor_type, "elem_type", TensorProto.FLOAT16))
    with pytest.raises(ONNXError) as info:
        load(path)
    check_clean(info.value, ONNXError, str(path), "output 'y' is declared FLOAT16", "float64")
