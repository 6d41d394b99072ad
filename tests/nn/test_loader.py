"""Loader: every unsupported operator and bad shape is one ONNXError naming the file, the node and the fix."""

from __future__ import annotations

import numpy as np
import onnx
import pytest
from nn_nets import Builder
from onnx import TensorProto, helper

from fmireach.errors import InputError, ONNXError
from fmireach.nn import load
from fmireach.nn.ops import REGISTRY

SUPPORTED = {"Gemm", "MatMul", "Add", "Sub", "Mul", "Div", "Relu", "LeakyRelu", "Tanh", "Sigmoid", "Softplus",
             "Identity", "Flatten", "Reshape", "Squeeze", "Unsqueeze", "Cast", "Clip", "BatchNormalization"}


def _save(tmp_path, b: Builder, check=True):
    model = b.model() if check else _unchecked(b)
    path = tmp_path / "net.onnx"
    onnx.save(model, str(path))
    return path


def _unchecked(b: Builder):
    t = TensorProto.DOUBLE
    graph = helper.make_graph(b.nodes, "net", [helper.make_tensor_value_info("x", t, [b.batch, b.n_in])],
                              [helper.make_tensor_value_info(b.cur, t, [b.batch, "M"])], b.inits)
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", b.opset)])


def _fails(tmp_path, b: Builder, *fragments):
    path = _save(tmp_path, b)
    with pytest.raises(ONNXError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(str(path) + ":"), message
    for f in fragments:
        assert f in message, message
    assert "\n" not in message
    return message


def test_registry_holds_exactly_the_supported_operators():
    assert set(REGISTRY) == SUPPORTED
    for cls in REGISTRY.values():
        assert cls.kind in ("affine", "pass", "activation")
        needed = {"affine": "linear_form", "pass": "pass_error", "activation": "relaxation"}[cls.kind]
        assert callable(getattr(cls, needed)) and callable(cls.evaluate)


def test_unsupported_operator_names_operator_node_and_file(tmp_path):
    b = Builder(3).gemm(4, 3).node("Exp")
    _fails(tmp_path, b, "node 'exp_", "uses operator Exp, which is not supported", "supported: Add, BatchNormalization")


def test_custom_domain(tmp_path):
    b = Builder(3)
    b.nodes.append(helper.make_node("Relu", ["x"], ["y"], name="custom", domain="com.example"))
    b.cur = "y"
    path = tmp_path / "net.onnx"
    graph = helper.make_graph(b.nodes, "g", [helper.make_tensor_value_info("x", TensorProto.DOUBLE, ["N", 3])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, ["N", 3])])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17), helper.make_opsetid("com.example", 1)])
    onnx.save(model, str(path))
    with pytest.raises(ONNXError, match=r"node 'custom' \(Relu\) is in domain 'com.example'"):
        load(path)


def test_missing_file_and_garbage(tmp_path):
    with pytest.raises(ONNXError, match="no such ONNX file"):
        load(tmp_path / "absent.onnx")
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"\x00\xffnot a protobuf at all" * 10)
    with pytest.raises(ONNXError, match="bad.onnx: not a readable ONNX model|bad.onnx: rejected by onnx.checker"):
        load(bad)


def test_checker_rejection(tmp_path):
    b = Builder(3).node("Relu")
    b.nodes[0].input[0] = "undefined_tensor"
    path = _save(tmp_path, b, check=False)
    with pytest.raises(ONNXError, match="rejected by onnx.checker"):
        load(path)


@pytest.mark.parametrize("opset", [6, 22])
def test_opset_out_of_range(tmp_path, opset):
    b = Builder(3, opset=17).node("Relu")
    model = b.model()
    model.opset_import[0].version = opset
    path = tmp_path / "net.onnx"
    onnx.save(model, str(path))
    with pytest.raises(ONNXError, match=f"opset {opset} of the default domain is not supported \\(need 7..21\\)"):
        load(path)


def test_input_signature_errors(tmp_path):
    def make(inputs, nodes, out="y"):
        graph = helper.make_graph(nodes, "g", inputs, [helper.make_tensor_value_info(out, TensorProto.DOUBLE, ["N", 2])])
        model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
        path = tmp_path / "sig.onnx"
        onnx.save(model, str(path))
        return path

    vi = helper.make_tensor_value_info
    two = make([vi("a", TensorProto.DOUBLE, ["N", 2]), vi("b", TensorProto.DOUBLE, ["N", 2])],
               [helper.make_node("Add", ["a", "b"], ["y"])])
    with pytest.raises(ONNXError, match=r"the graph has 2 inputs \['a', 'b'\]; a controller takes exactly one"):
        load(two)
    ints = make([vi("a", TensorProto.INT64, ["N", 2])], [helper.make_node("Identity", ["a"], ["y"])])
    with pytest.raises(ONNXError, match="input 'a' has element type INT64; need FLOAT or DOUBLE"):
        load(ints)
    rank1 = make([vi("a", TensorProto.DOUBLE, [2])], [helper.make_node("Relu", ["a"], ["y"])])
    with pytest.raises(ONNXError, match=r"input 'a' must have shape \(batch, features...\)"):
        load(rank1)
    free = make([vi("a", TensorProto.DOUBLE, ["N", "M"])], [helper.make_node("Relu", ["a"], ["y"])])
    with pytest.raises(ONNXError, match="input 'a' axis 1 has no fixed size"):
        load(free)


def test_two_data_tensors_combined(tmp_path):
    b = Builder(3).node("Relu")
    first = b.cur
    b.node("Tanh")
    b.node("Add", first)
    _fails(tmp_path, b, "(Add) combines several tensors that depend on the network input")


def test_branching(tmp_path):
    b = Builder(3).node("Relu")
    first = b.cur
    b.node("Tanh")
    b.nodes.append(helper.make_node("Sigmoid", [first], ["z"], name="second_reader"))
    b.nodes.append(helper.make_node("Add", [b.cur, "z"], ["w"], name="join"))
    b.cur = "w"
    _fails(tmp_path, b, "node 'second_reader' (Sigmoid) reads", "branching graphs are not supported")


def test_output_not_at_the_end(tmp_path):
    b = Builder(3).node("Relu")
    b.nodes.append(helper.make_node("Constant", [], ["k"], name="k", value=helper.make_tensor("v", TensorProto.DOUBLE, [1, 3], [1, 2, 3])))
    b.cur = "k"
    _fails(tmp_path, b, "output 'y' is a constant")


@pytest.mark.parametrize("builder, fragments", [
    (lambda b: b.node("Div", b.const([1.0, 2.0, 3.0]), data_first=False), ["(Div)", "division of a constant by the network input"]),
    (lambda b: b.node("Div", b.const([1.0, 0.0, 3.0])), ["the constant divisor contains 0"]),
    (lambda b: b.node("Add", b.const(np.ones((4, 3)))), ["constant of shape (4, 3) would broadcast the data to shape (4, 3)"]),
    (lambda b: b.node("Mul", b.const(np.ones((2, 1, 3)))), ["would broadcast the data"]),
    (lambda b: b.node("Sub", b.const(np.ones(5))), ["constant of shape (5,) does not broadcast"]),
    (lambda b: b.node("Gemm", b.const(np.ones((3, 2))), transA=1), ["(Gemm)", "transA = 1"]),
    (lambda b: b.node("Gemm", b.const(np.ones((2, 3))), data_first=False), ["only the first input (A)"]),
    (lambda b: b.node("Gemm", b.const(np.ones((4, 2)))), ["A has 3 columns but B' has 4 rows"]),
    (lambda b: b.node("Gemm", b.const(np.ones((3, 2))), b.const(np.ones((2, 2)))), ["bias C of shape (2, 2) is not a row"]),
    (lambda b: b.node("MatMul", b.const(np.ones((2, 3))), data_first=False), ["(MatMul)", "constant @ data is not supported"]),
    (lambda b: b.node("MatMul", b.const(np.ones((2, 3, 2)))), ["the weight must be a matrix, got shape (2, 3, 2)"]),
    (lambda b: b.node("MatMul", b.const(np.ones((4, 2)))), ["does not fit a weight of shape (4, 2)"]),
    (lambda b: b.node("Reshape", b.const(np.array([1, 3]), dtype=np.int64)), ["(Reshape)", "target shape [1, 3] changes the batch dimension (N)"]),
    (lambda b: b.node("Reshape", b.const(np.array([0, 2, -1]), dtype=np.int64)), ["cannot infer the -1 in [0, 2, -1] from 3 features"]),
    (lambda b: b.node("Reshape", b.const(np.array([0, 4]), dtype=np.int64)), ["does not hold the 3 features"]),
    (lambda b: b.node("Flatten", axis=0), ["(Flatten)", "axis 0 would merge the batch dimension"]),
    (lambda b: b.node("Unsqueeze", b.const(np.array([0]), dtype=np.int64)), ["(Unsqueeze)", "insert an axis before the batch axis"]),
    (lambda b: b.node("Unsqueeze", b.const(np.array([1]), dtype=np.int64)).node("Squeeze", b.const(np.array([0]), dtype=np.int64)), ["(Squeeze)", "remove the batch axis"]),
    (lambda b: b.node("Squeeze", b.const(np.array([1]), dtype=np.int64)), ["axes [1] are not all of size 1"]),
    (lambda b: b.node("Squeeze"), ["without explicit axes it would also squeeze a batch of size 1"]),
    (lambda b: b.node("Cast", to=TensorProto.INT32), ["(Cast)", "cast of the network input to INT32; only FLOAT and DOUBLE"]),
    (lambda b: b.node("Clip", b.const(np.array(1.0)), b.const(np.array(-1.0))), ["(Clip)", "min 1.0 exceeds max -1.0"]),
    (lambda b: b.node("Clip", b.const(np.array([0.0, 1.0]))), ["min must be a scalar"]),
    (lambda b: b.node("BatchNormalization", *[b.const(np.ones(3)) for _ in range(4)], outputs=3, training_mode=1),
     ["(BatchNormalization)", "training mode"]),
    (lambda b: b.node("BatchNormalization", *[b.const(np.ones(2)) for _ in range(4)]), ["scale must have shape (3,)"]),
    (lambda b: b.node("Exp"), ["uses operator Exp"]),
])
def test_bad_nodes(tmp_path, builder, fragments):
    b = Builder(3)
    builder(b)
    _fails(tmp_path, b, "node '", *fragments)


def test_constant_subgraph_of_an_unsupported_kind(tmp_path):
    b = Builder(3)
    k = b.const(np.ones(3))
    b.nodes.append(helper.make_node("Exp", [k], ["ek"], name="exp_const"))
    b.node("Add", "ek")
    _fails(tmp_path, b, "node 'exp_const' (Exp) on constants only is not supported")


def test_a_constant_node_whose_value_cannot_be_read_names_the_node(tmp_path):
    b = Builder(2)
    value = onnx.numpy_helper.from_array(np.eye(2), "w")
    value.data_type = 99  # not an ONNX type: onnx.checker lets it pass, numpy_helper raises KeyError
    b.nodes.append(helper.make_node("Constant", [], ["w"], name="weights", value=value))
    b.node("MatMul", "w")
    _fails(tmp_path, b, "node 'weights' (Constant): its value cannot be read (KeyError: 99)", "re-export")


def test_data_dependent_parameter(tmp_path):
    b = Builder(3)
    b.nodes.append(helper.make_node("Relu", ["x"], ["r"], name="r"))
    b.nodes.append(helper.make_node("Reshape", ["r", "x"], ["y"], name="reshape_by_data"))
    b.cur = "y"
    path = _save(tmp_path, b, check=False)
    with pytest.raises(ONNXError):
        load(path)


def test_errors_are_input_errors_with_exit_code_2(tmp_path):
    b = Builder(3).node("Exp")
    with pytest.raises(InputError) as info:
        load(_save(tmp_path, b))
    assert info.value.exit_code == 2


def test_initializers_listed_as_inputs_and_attributes_of_old_opsets(tmp_path):
    b = Builder(3, opset=7).gemm(4, 3).node("Clip", min=-0.5, max=0.5).node("Unsqueeze", axes=[1]).node("Squeeze", axes=[1])
    net = load(_save(tmp_path, b))
    assert (net.n_inputs, net.n_outputs, net.opset) == (3, 4, 7)
    assert [type(op).__name__ for op in net.layers] == ["Gemm", "Clip", "Unsqueeze", "Squeeze"]
