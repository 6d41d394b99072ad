"""Reading ONNX controllers: checker, opset, the one input, constant folding, a chain of registered nodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from fmireach.errors import ONNXError
from fmireach.nn.ops import REGISTRY, NodeInput

#: Opsets of the default domain accepted (ONNX 1.2 .. 1.16).
OPSETS = range(7, 22)
_PRECISIONS = {TensorProto.FLOAT: "float32", TensorProto.DOUBLE: "float64"}


def read_model(path) -> tuple[onnx.ModelProto, int]:
    """Return the checked model and its default-domain opset; raise ``ONNXError`` otherwise."""
    path = Path(path)
    try:
        model = onnx.load(str(path))
    except FileNotFoundError:
        raise ONNXError(f"{path}: no such ONNX file") from None
    except Exception as exc:  # protobuf raises a variety of decode errors
        raise ONNXError(f"{path}: not a readable ONNX model ({type(exc).__name__}: {exc})") from None
    try:
        onnx.checker.check_model(model)
    except onnx.checker.ValidationError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ONNXError(f"{path}: rejected by onnx.checker: {first}") from None
    except UnicodeDecodeError as exc:  # the checker's message quotes a name that is not UTF-8
        raise ONNXError(f"{path}: rejected by onnx.checker, which quotes a name that is not UTF-8 "
                        f"({exc.reason} at byte {exc.start}); expected UTF-8 names") from None
    opsets = {o.domain: o.version for o in model.opset_import}
    opset = opsets.get("", opsets.get("ai.onnx"))
    if opset is None or opset not in OPSETS:
        raise ONNXError(f"{path}: opset {opset} of the default domain is not supported "
                        f"(need {OPSETS.start}..{OPSETS.stop - 1}); re-export the network")
    return model, opset


def _input_signature(graph, constants, path):
    """Return ``(name, batch, feature_shape, precision)`` of the graph's one non-constant input."""
    inputs = [i for i in graph.input if i.name not in constants]
    if len(inputs) != 1:
        names = [i.name for i in inputs]
        raise ONNXError(f"{path}: the graph has {len(inputs)} inputs {names}; a controller takes exactly one")
    inp = inputs[0]
    ttype = inp.type.tensor_type
    if ttype.elem_type not in _PRECISIONS:
        known = ttype.elem_type in TensorProto.DataType.values()
        kind = TensorProto.DataType.Name(ttype.elem_type) if known else f"{ttype.elem_type} (not an ONNX type)"
        raise ONNXError(f"{path}: input '{inp.name}' has element type {kind}; need FLOAT or DOUBLE")
    if not ttype.HasField("shape") or len(ttype.shape.dim) < 2:
        raise ONNXError(f"{path}: input '{inp.name}' must have shape (batch, features...), rank >= 2")
    dims = list(ttype.shape.dim)
    batch = dims[0].dim_value if dims[0].HasField("dim_value") else (dims[0].dim_param or "N")
    feats = []
    for i, d in enumerate(dims[1:], start=1):
        if not d.HasField("dim_value") or d.dim_value <= 0:
            raise ONNXError(f"{path}: input '{inp.name}' axis {i} has no fixed size; "
                            "only the batch axis may be symbolic")
        feats.append(d.dim_value)
    return inp.name, batch, tuple(feats), _PRECISIONS[ttype.elem_type]


def _initializer(tensor, path) -> np.ndarray:
    """Return the value of an initializer; ``ONNXError`` naming it when its type or data cannot be read."""
    try:
        return numpy_helper.to_array(tensor)
    except Exception as exc:  # onnx raises KeyError (unknown type), ValueError (data of the wrong size), ...
        raise ONNXError(f"{path}: initializer '{tensor.name}' cannot be read "
                        f"({type(exc).__name__}: {exc}); re-export the network") from None


def _constant_node(node, label, path) -> np.ndarray:
    """Return the value of a ``Constant`` node; ``ONNXError`` naming it when its value cannot be read."""
    for attr in node.attribute:
        if attr.name == "value":
            try:
                return numpy_helper.to_array(attr.t)
            except Exception as exc:  # as for initializers: KeyError, ValueError, ... from onnx
                raise ONNXError(f"{path}: node '{label}' (Constant): its value cannot be read "
                                f"({type(exc).__name__}: {exc}); re-export the network") from None
        if attr.name in ("value_float", "value_floats", "value_int", "value_ints"):
            value = helper.get_attribute_value(attr)
            return np.asarray(value, dtype=np.float32 if "float" in attr.name else np.int64)
    raise ONNXError(f"{path}: node '{label}' (Constant): only tensor and numeric values are supported")


def _fold(node, values, attrs, opset, path) -> np.ndarray:
    """Return the output of a node whose inputs are all constants."""
    op = node.op_type
    x = values[0] if values else None

    def axes(i):
        a = attrs.get("axes") if opset < 13 else (values[i] if len(values) > i and values[i] is not None else None)
        return None if a is None else tuple(int(v) for v in np.atleast_1d(a))

    if op == "Identity":
        return x
    if op == "Cast":
        return x.astype(helper.tensor_dtype_to_np_dtype(attrs["to"]))
    if op == "Concat":
        return np.concatenate(values, axis=int(attrs["axis"]))
    if op == "Reshape":
        shape = [x.shape[i] if v == 0 and not attrs.get("allowzero", 0) else int(v) for i, v in enumerate(values[1])]
        return x.reshape(shape)
    if op == "Flatten":
        axis = int(attrs.get("axis", 1)) % (x.ndim + 1) if x.ndim else 0
        return x.reshape(int(np.prod(x.shape[:axis], dtype=np.int64)), -1)
    if op == "Squeeze":
        a = axes(1)
        return np.squeeze(x, axis=a) if a is not None else np.squeeze(x)
    if op == "Unsqueeze":
        return np.expand_dims(x, axis=axes(1))
    if op in ("Add", "Sub", "Mul", "Div", "MatMul"):
        fn = {"Add": np.add, "Sub": np.subtract, "Mul": np.multiply, "Div": np.divide, "MatMul": np.matmul}[op]
        return fn(values[0], values[1]).astype(np.result_type(values[0], values[1]))
    raise ONNXError(f"{path}: node '{node.name}' ({op}) on constants only is not supported; fold it before export")


def _check_finite(node, label, inputs, path) -> None:
    """Raise ``ONNXError`` naming the node when a constant operand holds NaN, or an infinity outside Clip's bounds."""
    for i, value in enumerate(inputs):
        if not isinstance(value, np.ndarray) or value.dtype.kind not in "fc":
            continue
        # Clip's min and max may be infinite: an absent bound; nowhere else is a non-finite weight meaningful
        bad = np.isnan(value) if node.op_type == "Clip" else ~np.isfinite(value)
        if bad.any():
            raise ONNXError(f"{path}: node '{label}' ({node.op_type}): input {i} '{node.input[i]}' holds "
                            f"{value[bad].flat[0]} at {np.argwhere(bad)[0].tolist()}; expected finite weights")


def parse(path):
    """Return ``(ops, info)``: the chain of propagation objects and a dict describing the graph."""
    model, opset = read_model(path)
    path = str(path)
    graph = model.graph
    constants = {t.name: _initializer(t, path) for t in graph.initializer}
    name, batch, in_shape, precision = _input_signature(graph, constants, path)
    data = {name: (in_shape, precision)}
    consumed, last = set(), name
    ops = []
    for node in graph.node:
        label = node.name or (node.output[0] if node.output else "?")
        if node.domain not in ("", "ai.onnx"):
            raise ONNXError(f"{path}: node '{label}' ({node.op_type}) is in domain '{node.domain}'; "
                            "only standard ONNX operators are supported")
        attrs = {a.name: helper.get_attribute_value(a) for a in node.attribute}
        if node.op_type == "Constant":
            constants[node.output[0]] = _constant_node(node, label, path)
            continue
        on_data = [n for n in node.input if n in data]
        missing = [n for n in node.input if n and n not in data and n not in constants]
        if missing:
            raise ONNXError(f"{path}: node '{label}' ({node.op_type}) reads undefined tensors {missing}")
        if not on_data:
            values = [constants[n] if n else None for n in node.input]
            constants[node.output[0]] = _fold(node, values, attrs, opset, path)
            continue
        cls = REGISTRY.get(node.op_type)
        if cls is None:
            raise ONNXError(f"{path}: node '{label}' uses operator {node.op_type}, which is not supported "
                            f"(supported: {', '.join(sorted(REGISTRY))})")
        if len(set(on_data)) > 1 or len(on_data) > 1:
            raise ONNXError(f"{path}: node '{label}' ({node.op_type}) combines several tensors that depend on "
                            "the network input; only chains are supported")
        src = on_data[0]
        if src in consumed:
            raise ONNXError(f"{path}: node '{label}' ({node.op_type}) reads '{src}', which another node already "
                            "read; branching graphs are not supported")
        consumed.add(src)
        shape, prec = data[src]
        inputs = [None if n == src else (... if not n else constants[n]) for n in node.input]
        _check_finite(node, label, inputs, path)
        ni = NodeInput(label, node.op_type, attrs, inputs, shape, batch, prec, opset, path,
                       {"n_outputs": sum(1 for o in node.output if o)})
        op = cls(ni)
        op.name, op.in_shape, op.in_precision = label, shape, prec
        ops.append(op)
        data[node.output[0]] = (op.out_shape, op.out_precision)
        last = node.output[0]
    if len(graph.output) != 1:
        raise ONNXError(f"{path}: the graph has {len(graph.output)} outputs; a controller has exactly one")
    out = graph.output[0].name
    if out != last:
        where = "a constant" if out in constants else f"not the end of the chain ('{last}' is)"
        raise ONNXError(f"{path}: output '{out}' is {where}")
    out_shape, out_precision = data[out]
    declared = graph.output[0].type.tensor_type.elem_type
    if declared != TensorProto.UNDEFINED and _PRECISIONS.get(declared) != out_precision:
        kind = TensorProto.DataType.Name(declared) if declared in TensorProto.DataType.values() else str(declared)
        raise ONNXError(f"{path}: output '{out}' is declared {kind} but the chain computes {out_precision}; "
                        "expected the declared type to match")
    info = {"input": name, "output": out, "batch": batch, "in_shape": in_shape, "out_shape": out_shape,
            "precision": precision, "out_precision": out_precision, "opset": opset}
    return ops, info
