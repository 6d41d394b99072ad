"""Problem files: the example of docs/reference.md loads as plain data; every invalid key gets its own message."""

import copy
import dataclasses
import json
import os
import math
import pickle
import tomllib
from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

from fmireach.errors import ProblemFileError
from fmireach.expr import parse, var
from fmireach.reach.problem import parse_problem

STATES = ("x_lead", "v_lead", "x_ego", "v_ego")
START = {"x_lead": 100.0, "v_lead": 32.0, "x_ego": 10.0, "v_ego": 30.0}


def model_info(states=STATES, inputs=("a_ego", "w", "road_grade"), parameters=None, start=START):
    by_name = {s: SimpleNamespace(start=start.get(s)) for s in states}
    return SimpleNamespace(states=states, inputs=inputs,
                           parameters={"mu": 0.0001, "T_gap": 1.4} if parameters is None else parameters,
                           variable=lambda n: by_name[n])


NETWORK = SimpleNamespace(n_inputs=5, n_outputs=1)


def base():
    return {
        "name": "ACC",
        "plant": {"fmu": "ACC.fmu", "parameters": {"mu": 0.0002}},
        "controller": {"onnx": "controller.onnx", "period": 0.1,
                       "inputs": ["30", "T_gap", "v_ego", "x_lead - x_ego", "v_lead - v_ego"],
                       "outputs": {"a_ego": "y[0]"}},
        "inputs": {"w": [-1e-4, 1e-4], "road_grade": 0.0},
        "initial": {"x_lead": [90, 110], "v_ego": [30, 30.2]},
        "spec": [{"kind": "always", "during": [0, 5], "where": "x_lead - x_ego >= 10 + T_gap * v_ego"}],
        "analysis": {"steps": 50, "taylor_order": 8, "split": {"x_lead": 2}},
    }


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        # JSON escapes are TOML basic-string escapes; TOML also forbids a raw DEL
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, float):
        return "inf" if v == math.inf else "-inf" if v == -math.inf else "nan" if v != v else repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def to_toml(doc: dict) -> str:
    """Serialise the small documents of these tests (top-level tables, arrays of tables)."""
    lines = [f"{json.dumps(k)} = {_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                lines.append(f"[[{json.dumps(k)}]]")
                lines += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "ACC.fmu").write_bytes(b"")
    (tmp_path / "controller.onnx").write_bytes(b"")
    return tmp_path


def write(folder, doc, name="problem.toml"):
    p = folder / name
    p.write_text(to_toml(doc) if isinstance(doc, dict) else doc, encoding="utf-8")
    return p


def reference_example() -> str:
    """Return the example problem file of docs/reference.md, its FMU beside it."""
    text = (Path(__file__).parents[2] / "docs" / "reference.md").read_text(encoding="utf-8")
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    assert 'fmu = "../../fmus/ACC.fmu"' in example
    return example.replace('fmu = "../../fmus/ACC.fmu"', 'fmu = "ACC.fmu"')


def test_reference_example_loads_as_plain_data(folder):
    assert tomllib.loads(reference_example()) == base()  # the other tests vary this same example
    p = parse_problem(write(folder, reference_example()))
    assert p.name == "ACC" and p.path == (folder / "problem.toml").resolve()
    assert p.fmu == (folder / "ACC.fmu").resolve()
    assert p.parameters == {"mu": 0.0002}
    c = p.controller
    assert c.onnx == (folder / "controller.onnx").resolve() and c.period == 0.1
    assert c.inputs == (parse("30"), var("T_gap"), var("v_ego"), parse("x_lead - x_ego"), parse("v_lead - v_ego"))
    assert c.outputs == {"a_ego": var("y[0]")}
    assert p.inputs == {"w": (-1e-4, 1e-4), "road_grade": (0.0, 0.0)}
    assert p.initial == {"x_lead": (90.0, 110.0), "v_ego": (30.0, 30.2)}
    assert p.steps == 50 and p.horizon == 50 * 0.1
    assert p.analysis.taylor_order == 8 and p.analysis.split == {"x_lead": 2} and p.analysis.space_order == 2
    (s,) = p.specs
    assert s.kind == "always" and s.window == (0.0, 5.0)
    assert s.conditions[0].expr is parse("x_lead - x_ego - (10 + T_gap * v_ego)")
    assert p.expect is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.name = "other"
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.deepcopy(p) == p


def test_names_checked_and_parameters_substituted_with_model_info(folder):
    p = parse_problem(write(folder, base()), model_info=model_info(), network=NETWORK)
    assert p.controller.inputs[1] is parse("1.4")
    assert p.specs[0].conditions[0].expr is parse("x_lead - x_ego - (10 + 1.4 * v_ego)")
    # unlisted states take their start values, listed ones keep their box
    assert p.initial == {"x_lead": (90.0, 110.0), "v_lead": (32.0, 32.0), "x_ego": (10.0, 10.0),
                         "v_ego": (30.0, 30.2)}
    # an override replaces the FMU's value where it is used
    doc = base()
    doc["spec"][0]["where"] = "x_lead >= mu * 1e6"
    p = parse_problem(write(folder, doc), model_info=model_info())
    assert p.specs[0].conditions[0].expr is parse("x_lead - 0.0002 * 1e6")


def test_dotted_fmu_names_in_tables(folder):
    info = model_info(states=("body.x", "body.v"), inputs=("u",), parameters={"body.m": 2.0},
                      start={"body.x": 0.0, "body.v": 0.0})
    text = to_toml({
        "plant": {"fmu": "ACC.fmu"},
        "controller": {"onnx": "controller.onnx", "period": 0.5, "inputs": ["body.x * body.m"],
                       "outputs": {"u": "y[0]"}},
        "spec": [{"kind": "always", "during": [0, 1], "where": "body.v <= 3"}],
        "analysis": {"steps": 2},
    }) + "[initial]\nbody.x = [0, 1]\n"
    p = parse_problem(write(folder, text), model_info=info, network=SimpleNamespace(n_inputs=1, n_outputs=1))
    assert p.initial == {"body.x": (0.0, 1.0), "body.v": (0.0, 0.0)}
    assert p.controller.inputs == (var("body.x") * 2.0,)
    assert p.specs[0].conditions[0].expr is 3 - var("body.v")
    with pytest.raises(ProblemFileError, match=r"initial.body.y: 'body.y' is not a state of the FMU; did you mean"):
        parse_problem(write(folder, text.replace("body.x = [0, 1]", "body.y = [0, 1]")), model_info=info)


def test_overrides_are_substituted_without_model_info(folder):
    doc = base()
    doc["spec"][0]["where"] = "x_lead * mu >= T_gap"
    p = parse_problem(write(folder, doc))
    assert p.specs[0].conditions[0].expr is parse("x_lead * 0.0002 - T_gap")


def test_open_loop_and_horizon_forms(folder):
    doc = base()
    del doc["controller"]
    doc["inputs"]["a_ego"] = [-1, 1]
    doc["analysis"] = {"horizon": 2.5}
    doc["spec"] = [{"kind": "at", "time": 2.5, "where": "x_lead <= 200"},
                   {"kind": "eventually", "during": [1, 2], "where": "v_ego > 0", "name": "moving"},
                   {"kind": "never", "during": [0, 2.5], "where": "x_lead < x_ego"}]
    p = parse_problem(write(folder, doc), model_info=model_info())
    assert p.controller is None and p.steps is None and p.horizon == 2.5
    assert [s.kind for s in p.specs] == ["at", "eventually", "never"]
    assert p.specs[0].window == (2.5, 2.5) and p.specs[1].text == "moving: v_ego > 0"
    doc = base()
    doc["analysis"] = {"horizon": 0.3}
    doc["spec"][0]["during"] = [0, 0.3]
    assert parse_problem(write(folder, doc)).steps == 3
    doc["name"] = None
    del doc["name"]
    assert parse_problem(write(folder, doc, "other.toml")).name == "other"


def test_paths_are_relative_to_the_problem_file(folder, monkeypatch):
    sub = folder / "examples" / "acc"
    sub.mkdir(parents=True)
    doc = base()
    doc["plant"]["fmu"] = "../../ACC.fmu"
    doc["controller"]["onnx"] = "../../controller.onnx"
    monkeypatch.chdir(sub.parent)
    p = parse_problem(write(sub, doc))
    assert p.fmu == (folder / "ACC.fmu").resolve()


def _drop(d, *keys):
    for k in keys[:-1]:
        d = d[k]
    del d[keys[-1]]


def _put(value, *keys):
    def edit(d):
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value
    return edit


MI = model_info()

CASES = [
    # (edit, key in the message, message fragment, with model_info / network)
    (_put(1, "spex"), "spex", "unknown key; did you mean 'spec'", False),
    (_put(3, "name"), "name", "expected a string, got an integer", False),
    (lambda d: _drop(d, "plant"), "plant", "missing; expected a [plant] table", False),
    (_put("x", "plant"), "plant", "expected a table, got the string 'x'", False),
    (lambda d: _drop(d, "plant", "fmu"), "plant.fmu", "missing; expected the FMU path", False),
    (_put("nothere.fmu", "plant", "fmu"), "plant.fmu", "'nothere.fmu' does not exist", False),
    (_put(1, "plant", "model"), "plant.model", "unknown key; expected one of fmu, parameters", False),
    (_put({"muu": 1.0}, "plant", "parameters"), "plant.parameters.muu",
     "'muu' is not a parameter of the FMU; did you mean 'mu'", True),
    (_put({"mu": "0.1"}, "plant", "parameters"), "plant.parameters.mu", "expected a number, got the string", False),
    (_put({"mu": math.inf}, "plant", "parameters"), "plant.parameters.mu", "inf is not finite", False),
    (_put({"mu": True}, "plant", "parameters"), "plant.parameters.mu", "expected a number, got a boolean", False),
    (lambda d: _drop(d, "controller", "period"), "controller.period", "missing; expected the control period", False),
    (lambda d: _drop(d, "controller", "onnx"), "controller.onnx", "missing; expected the ONNX path", False),
    (lambda d: _drop(d, "controller", "inputs"), "controller.inputs", "missing; expected a list", False),
    (lambda d: _drop(d, "controller", "outputs"), "controller.outputs", "missing; expected a table", False),
    (_put("none.onnx", "controller", "onnx"), "controller.onnx", "'none.onnx' does not exist", False),
    (_put(0, "controller", "period"), "controller.period", "0 is not positive; expected a number > 0", False),
    (_put(-0.1, "controller", "period"), "controller.period", "not positive", False),
    (_put(math.nan, "controller", "period"), "controller.period", "nan is not finite", False),
    (_put("0.1", "controller", "period"), "controller.period", "expected a number", False),
    (_put([], "controller", "inputs"), "controller.inputs", "expected a non-empty array", False),
    (_put(["x_lead"], "controller", "inputs"), "controller.inputs",
     "1 expression for a network with 5 inputs", True),
    (_put(["30", "x_lead ^ 2", "v_ego", "x_lead", "v_lead"], "controller", "inputs"), "controller.inputs[1]",
     "'^' is not a power here; use '**'", False),
    (_put(["30", "1.4", "v_eg", "x_lead", "v_lead"], "controller", "inputs"), "controller.inputs[2]",
     "unknown name 'v_eg'; did you mean 'v_ego'", True),
    (_put(["30", "1.4", "floor(v_ego)", "x_lead", "v_lead"], "controller", "inputs"), "controller.inputs[2]",
     "floor is not supported yet", False),
    (_put({}, "controller", "outputs"), "controller.outputs", "empty; expected at least one", False),
    (_put({"a_eg": "y[0]"}, "controller", "outputs"), "controller.outputs.a_eg",
     "'a_eg' is not an input of the FMU; did you mean 'a_ego'", True),
    (_put({"a_ego": "y[0] + v_ego"}, "controller", "outputs"), "controller.outputs.a_ego",
     "'v_ego' is not a network output", False),
    (_put({"a_ego": "y[1]"}, "controller", "outputs"), "controller.outputs.a_ego",
     "unknown name 'y[1]'; did you mean 'y[0]'", True),
    (_put(1.0, "inputs", "a_ego"), "inputs.a_ego", "driven by [controller].outputs", False),
    (_put(1.0, "inputs", "wind"), "inputs.wind", "'wind' is not an input of the FMU", True),
    (_put([1, 0], "inputs", "w"), "inputs.w", "[1, 0] has lo > hi; expected lo <= hi", False),
    (_put([1, 2, 3], "inputs", "w"), "inputs.w", "expected a number or [lo, hi], got an array", False),
    (lambda d: _drop(d, "inputs", "road_grade"), "inputs",
     "FMU input 'road_grade' is neither driven by [controller].outputs nor listed", True),
    (_put([110, 90], "initial", "x_lead"), "initial.x_lead", "lo > hi", False),
    (_put([0, math.inf], "initial", "x_lead"), "initial.x_lead", "inf is not finite", False),
    (_put("90", "initial", "x_lead"), "initial.x_lead", "expected a number, got the string '90'", False),
    (_put([0, 1], "initial", "x_led"), "initial.x_led", "'x_led' is not a state of the FMU; did you mean 'x_lead'",
     True),
    (_put({"kind": "always"}, "spec"), "spec", "expected an array of tables [[spec]], got a table", False),
    (lambda d: _drop(d, "spec", 0, "kind"), "spec[0].kind", "missing; expected one of always", False),
    (_put("allways", "spec", 0, "kind"), "spec[0].kind", "'allways' is not a kind; did you mean 'always'", False),
    (_put("at", "spec", 0, "kind"), "spec[0]", "kind 'at' takes time = T", False),
    (_put(3.0, "spec", 0, "time"), "spec[0]", "kind 'always' takes during = [t0, t1]", False),
    (_put([3, 1], "spec", 0, "during"), "spec[0].during", "lo > hi", False),
    (_put([-1, 1], "spec", 0, "during"), "spec[0].during", "starts before t = 0", False),
    (_put(3, "spec", 0, "during"), "spec[0].during", "expected [lo, hi], got an integer", False),
    (_put([0, 6], "spec", 0, "during"), "spec[0].during", "ends at 6 s, after the analysis horizon 5 s", False),
    (lambda d: _drop(d, "spec", 0, "where"), "spec[0].where", "missing; expected a condition", False),
    (_put("x_lead - x_ego", "spec", 0, "where"), "spec[0].where", "expected an inequality", False),
    (_put("x_lead >= 1 or v_ego > 2", "spec", 0, "where"), "spec[0].where", "'or' is not allowed", False),
    (_put("x_lead >= xego", "spec", 0, "where"), "spec[0].where", "did you mean 'x_ego'", True),
    (_put("safe", "spec", 0, "label"), "spec[0].label", "unknown key", False),
    (_put(1.0, "analysis", "horizon"), "analysis", "give exactly one of steps", False),
    (lambda d: _drop(d, "analysis", "steps"), "analysis", "give exactly one of steps", False),
    (_put(0, "analysis", "steps"), "analysis.steps", "0 is out of range; expected an integer >= 1", False),
    (_put(2.0, "analysis", "steps"), "analysis.steps", "expected an integer, got a float", False),
    (_put(0, "analysis", "taylor_order"), "analysis.taylor_order", "expected an integer in [1, 30]", False),
    (_put(0, "analysis", "network_pieces"), "analysis.network_pieces", "expected an integer in [1, 4096]", False),
    (_put(-1e-9, "analysis", "abs_tol"), "analysis.abs_tol", "not positive", False),
    (_put({"x_leed": 2}, "analysis", "split"), "analysis.split.x_leed", "did you mean 'x_lead'", False),
    (_put({"x_lead": 0}, "analysis", "split"), "analysis.split.x_lead", "expected an integer in [1, 10000]",
     False),
    (_put({"x_lead": 1000, "v_ego": 1001}, "analysis", "split"), "analysis.split", "1001000 cells is too many",
     False),
    (_put(1, "analysis", "order"), "analysis.order", "unknown key; did you mean", False),
    (_put("safe", "expect"), "expect", "'safe' is not a verdict; expected one of holds, violated", False),
]


@pytest.mark.parametrize("edit, key, fragment, informed", CASES, ids=[f"{c[1]}-{i}" for i, c in enumerate(CASES)])
def test_each_invalid_key_has_its_message(folder, edit, key, fragment, informed):
    doc = base()
    edit(doc)
    path = write(folder, doc)
    kwargs = {"model_info": MI, "network": NETWORK} if informed else {}
    with pytest.raises(ProblemFileError) as info:
        parse_problem(path, **kwargs)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}: "), message
    assert fragment in message, message


def test_open_loop_needs_horizon_and_steps_need_a_period(folder):
    doc = base()
    del doc["controller"]
    path = write(folder, doc)
    with pytest.raises(ProblemFileError, match=r": analysis.steps: counts control periods but there is no"):
        parse_problem(path)
    doc = base()
    doc["analysis"] = {"horizon": 0.25}
    with pytest.raises(ProblemFileError, match="analysis.horizon: 0.25 s is not a whole number of control periods"):
        parse_problem(write(folder, doc))


def test_missing_start_values_must_be_given(folder):
    info = model_info(start={"x_lead": 1.0, "v_lead": None, "x_ego": 0.0, "v_ego": 0.0})
    with pytest.raises(ProblemFileError, match=r"initial.v_lead: state 'v_lead' has no numeric start value"):
        parse_problem(write(folder, base()), model_info=info)


def test_unreadable_files(folder):
    with pytest.raises(ProblemFileError, match=r"missing.toml: cannot be read"):
        parse_problem(folder / "missing.toml")
    with pytest.raises(ProblemFileError, match=r"bad.toml: TOML syntax: .*expected a TOML problem file"):
        parse_problem(write(folder, "name = \n", "bad.toml"))
    (folder / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ProblemFileError, match="not UTF-8 text"):
        parse_problem(folder / "bin.toml")
    with pytest.raises(ProblemFileError, match="too large"):
        parse_problem(write(folder, "# " + "x" * 1_000_001 + "\n", "big.toml"))
    with pytest.raises(ProblemFileError, match="cannot be read"):
        parse_problem(folder)


def _paths(d, prefix=()):
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        yield prefix + (k,)
        if isinstance(v, (dict, list)):
            yield from _paths(v, prefix + (k,))


PATHS = list(_paths(base()))
_EXPRESSIONS = st.lists(st.sampled_from(["x_lead", "v_ego", "y[0]", "y[3]", "T_gap", "+", "-", "*", "**", "^",
                                         "(", ")", "sin(", ">=", "<", "and", "2", "1e400", "abs(", "zz"]),
                        max_size=8).map(" ".join)
_VALUES = st.recursive(
    st.one_of(st.integers(-3, 100), st.floats(), st.booleans(),
              st.text(st.characters(blacklist_categories=("Cs",)), max_size=8), _EXPRESSIONS,
              st.sampled_from(["ACC.fmu", "controller.onnx", "always", "at", "never", "eventually", "holds"])),
    lambda c: st.one_of(st.lists(c, max_size=3),
                        st.dictionaries(st.sampled_from(["x_lead", "v_ego", "a_ego", "w", "kind", "time", "steps",
                                                         "where", "during", "q"]), c, max_size=3)),
    max_leaves=6)
_EDITS = st.lists(st.tuples(st.sampled_from(PATHS), st.one_of(st.none(), _VALUES)), min_size=1, max_size=4)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=_EDITS, informed=st.booleans())
def test_fuzzed_problem_files_load_or_give_a_problem_file_error(folder, edits, informed):
    doc = base()
    for path, value in edits:
        parent = doc
        try:
            for k in path[:-1]:
                parent = parent[k]
            if value is None:
                del parent[path[-1]]
            else:
                parent[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue
    p = write(folder, doc)
    kwargs = {"model_info": MI, "network": NETWORK} if informed else {}
    try:
        problem = parse_problem(p, **kwargs)
    except ProblemFileError as exc:
        assert str(exc).startswith(f"{p}: "), str(exc)
        event("refused at " + str(exc)[len(str(p)) + 2:].split(":")[0].split("[")[0].split(".")[0])
        return
    event("loaded")
    assert all(lo <= hi and math.isfinite(lo) and math.isfinite(hi) for lo, hi in problem.initial.values())
    assert problem.horizon > 0 and all(0 <= s.window[0] <= s.window[1] <= problem.horizon for s in problem.specs)


REPO = Path(__file__).resolve().parents[2]


def test_loads_against_a_real_fmu_and_network(tmp_path):
    fmu = REPO / "fmus" / "ACC.fmu"
    onnx = REPO / "examples" / "acc" / "controller_relu.onnx"
    from fmireach.fmu import read_model_description
    from fmireach.nn import load

    info, network = read_model_description(fmu), load(onnx)
    doc = {
        "name": "ACC",
        "plant": {"fmu": os.path.relpath(fmu, tmp_path)},
        "controller": {"onnx": os.path.relpath(onnx, tmp_path), "period": 0.1,
                       "inputs": ["30", "1.4", "v_ego", "x_lead - x_ego", "v_lead - v_ego"],
                       "outputs": {"a_ego": "y[0]"}},
        "initial": {"x_lead": [90, 110], "v_lead": [32, 32.2], "gamma_lead": 0, "x_ego": [10, 11],
                    "v_ego": [30, 30.2], "gamma_ego": 0},
        "spec": [{"kind": "always", "during": [0, 5], "where": "x_lead - x_ego >= 10 + 1.4 * v_ego"}],
        "analysis": {"steps": 50},
        "expect": "holds",
    }
    p = parse_problem(write(tmp_path, doc), model_info=info, network=network)
    assert set(p.initial) == set(info.states) and p.expect == "holds"
    assert len(p.controller.inputs) == network.n_inputs
    doc["controller"]["outputs"] = {"a_ego": "y[1]"}
    with pytest.raises(ProblemFileError, match=r"controller.outputs.a_ego: .*unknown name 'y\[1\]'"):
        parse_problem(write(tmp_path, doc), model_info=info, network=network)
    doc["controller"]["outputs"] = {"a_ego": "y[0]"}
    doc["spec"][0]["where"] = "x_lead - x_ego >= mu"
    p = parse_problem(write(tmp_path, doc), model_info=info, network=network)
    assert p.specs[0].conditions[0].expr.variables() == {"x_lead", "x_ego"}
