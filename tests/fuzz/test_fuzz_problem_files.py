"""Fuzzing problem files: mutated example problems and random TOML end in a Problem or one ProblemFileError.

Every input is loaded against the FMU's model description and the network, as
``fmireach verify`` does; a load that succeeds must have validated what it
returns (finite ranges with lo <= hi, a positive period, at least one step).
A sample also goes through ``fmireach simulate`` in a subprocess: exit 2, one
line on stderr, no traceback.
"""

from __future__ import annotations

import copy
import functools
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from fuzz_support import EXAMPLES, TRIED, Raw, check_clean, guard, toml_document, toml_value
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fmireach.errors import ProblemFileError
from fmireach.fmu import read_model_description
from fmireach.nn import load as load_network
from fmireach.reach.problem import parse_problem

PROBLEMS = sorted(EXAMPLES.glob("*/problem*.toml"))
pytestmark = pytest.mark.skipif(not PROBLEMS, reason="no example problem files")

SUITE = "problem files"
# tmp_path is shared by the examples of one test: each writes the same file anew before reading it.
FUZZ = settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
SWEEP = settings(max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@functools.cache
def _base(path: Path) -> dict:
    """Return the example's document with its FMU and ONNX paths made absolute, so a copy elsewhere finds them."""
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    doc["plant"]["fmu"] = str((path.parent / doc["plant"]["fmu"]).resolve())
    if "controller" in doc and "networks" in doc["controller"]:  # a mode controller: a network per mode
        doc["controller"]["networks"] = [str((path.parent / p).resolve()) for p in doc["controller"]["networks"]]
    elif "controller" in doc:
        doc["controller"]["onnx"] = str((path.parent / doc["controller"]["onnx"]).resolve())
    return doc


@functools.cache
def _context(path: Path):
    """Return the model description and network the example names."""
    doc = _base(path)
    info = read_model_description(doc["plant"]["fmu"])
    c = doc.get("controller")
    network = None if c is None else load_network(c["networks"][0] if "networks" in c else c["onnx"])
    return info, network


def _deep(depth: int, opening: str, closing: str) -> Raw:
    return Raw(opening * depth + "1" + closing * depth)


HOSTILE = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0, 0.0, -0.0, -1, -1e-300, 1e308, 5e-324, 10**20, -(10**20),
                     2**63 - 1, 10**400, -(10**400), True, False, "", " ", "\u212b", "../../etc/passwd", "/", ".",
                     [], {}, [1], [1, 2, 3], [2.0, 1.0], [math.nan, 1.0], [-math.inf, math.inf], [[0, 1]],
                     "x" * 100_000, "y[0" * 300, "(" * 5000, "__import__('os')", "y[-1]", "y[99]",
                     "always", "never", "at", "holds", "violated"]).map(copy.deepcopy),  # mutations edit them
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.lists(st.floats(allow_nan=False, width=32), max_size=3),
    st.integers(0, 3000).map(lambda d: _deep(d, "{a = ", "}")),
    st.integers(0, 3000).map(lambda d: _deep(d, "[", "]")),
)
KEYS = st.one_of(st.sampled_from(["name", "plant", "controller", "inputs", "initial", "spec", "analysis", "expect",
                                  "fmu", "onnx", "period", "outputs", "parameters", "kind", "during", "time",
                                  "where", "steps", "horizon", "split", "taylor_order", "samples", "seed",
                                  "max_cells", "x", "y[0]", "a.b", ""]),
                 st.text(max_size=12))


def _containers(node, prefix=()):
    """Yield ``(path, container)`` for every table and array inside ``node`` (itself included)."""
    yield prefix, node
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        if isinstance(v, (dict, list)):
            yield from _containers(v, prefix + (k,))


def _mutate(data, doc: dict) -> None:
    """Apply one drawn mutation to ``doc`` in place."""
    places = [c for _, c in _containers(doc)]
    target = data.draw(st.sampled_from(places))
    keys = list(target) if isinstance(target, dict) else list(range(len(target)))
    ops = ["add"] + (["delete", "replace", "swap", "scale"] if keys else [])
    op = data.draw(st.sampled_from(ops))
    if op == "add":
        value = data.draw(HOSTILE)
        if isinstance(target, dict):
            target[data.draw(KEYS)] = value
        else:
            target.append(value)
        return
    key = data.draw(st.sampled_from(keys))
    if op == "delete":
        del target[key]
    elif op == "replace":
        target[key] = data.draw(HOSTILE)
    elif op == "swap" and isinstance(target[key], list) and len(target[key]) == 2:
        target[key] = target[key][::-1] if target[key][0] != target[key][1] else [1.0, -1.0]
    elif op == "scale" and isinstance(target[key], (int, float)) and not isinstance(target[key], bool):
        factor = data.draw(st.sampled_from([-1, 0, 1e300, 1e-300, 10**30]))
        try:
            target[key] = target[key] * factor
        except OverflowError:  # an integer beyond float64 times a float
            target[key] = math.inf
    else:
        target[key] = data.draw(HOSTILE)


def _check_problem(problem) -> None:
    """Assert that a loaded problem is within the validated ranges."""
    for what in (problem.initial, problem.inputs):
        for name, (lo, hi) in what.items():
            assert math.isfinite(lo) and math.isfinite(hi) and lo <= hi, (name, lo, hi)
    assert math.isfinite(problem.horizon) and problem.horizon > 0
    if problem.controller is not None:
        assert math.isfinite(problem.controller.period) and problem.controller.period > 0
        assert problem.steps >= 1
    for spec in problem.specs:
        assert 0 <= spec.window[0] <= spec.window[1]
    for value in problem.parameters.values():
        assert math.isfinite(value)


def _load(path: Path, source: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")
    info, network = _context(source)
    with guard(SUITE):
        try:
            problem = parse_problem(path, model_info=info, network=network)
        except Exception as exc:  # the property: only a clean ProblemFileError naming the file
            check_clean(exc, ProblemFileError, str(path))
            return
    _check_problem(problem)
    TRIED[SUITE + " (loaded)"] += 1


def _mutated(data, tmp_path: Path) -> tuple[Path, str]:
    source = data.draw(st.sampled_from(PROBLEMS), label="example")
    doc = tomllib.loads(toml_document(_base(source)))
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        _mutate(data, doc)
    return source, toml_document(doc)


def _mutation_test(data, tmp_path):
    source, text = _mutated(data, tmp_path)
    _load(tmp_path / "problem.toml", source, text)


@FUZZ
@given(st.data())
def test_mutated_examples_load_or_fail_cleanly(tmp_path, data):
    _mutation_test(data, tmp_path)


@pytest.mark.slow
@SWEEP
@given(st.data())
def test_mutated_examples_sweep(tmp_path, data):
    _mutation_test(data, tmp_path)


TOML_TEXT = st.one_of(
    st.text(max_size=300),
    st.lists(st.sampled_from(["[", "]", "[[", "]]", "=", "\"", "'", "{", "}", ",", ".", "\n", "a", "plant",
                              "spec", "1", "1.5", "nan", "inf", "true", "#", "\\", "\u00e9", " ", "\x00"]),
             max_size=60).map("".join),
)


@FUZZ
@given(st.data())
def test_random_text_fails_cleanly(tmp_path, data):
    text = data.draw(TOML_TEXT)
    _load(tmp_path / "problem.toml", PROBLEMS[0], text)


def test_unreadable_bytes_and_oversized_files_fail_cleanly(tmp_path):
    path = tmp_path / "problem.toml"
    for content in (b"\xff\xfe name = 1", b"name = \"\xc3\x28\"", b"a = 1\n" * 200_000,
                    b"a = " + b"[" * 100_000 + b"]" * 100_000, b"a = " + b"{b = " * 50_000 + b"1" + b"}" * 50_000):
        path.write_bytes(content)
        with guard(SUITE):
            with pytest.raises(ProblemFileError) as info:
                parse_problem(path)
        check_clean(info.value, ProblemFileError, str(path))
    with pytest.raises(ProblemFileError) as info:
        parse_problem(tmp_path / "missing.toml")
    check_clean(info.value, ProblemFileError, "missing.toml")
    with pytest.raises(ProblemFileError) as info:
        parse_problem(tmp_path)
    check_clean(info.value, ProblemFileError, str(tmp_path))


@pytest.mark.parametrize("key, value, fragment", [
    (("controller", "period"), -0.1, "controller.period"),
    (("controller", "period"), math.nan, "controller.period"),
    (("analysis", "steps"), 0, "analysis.steps"),
    (("analysis", "steps"), 10**400, "analysis.steps"),
    (("analysis", "steps"), 10**309, "overflow float64"),
    (("analysis", "horizon"), 1e308, "analysis.horizon"),
    (("initial", "x_lead"), [110.0, 90.0], "initial.x_lead"),
    (("initial", "x_lead"), [10**400, 10**401], "initial.x_lead"),
    (("plant", "fmu"), "nowhere.fmu", "plant.fmu"),
    (("plant", "fmu"), "x" * 5000, "cannot be looked up"),
    (("plant", "fmu"), "ACC\x00.fmu", "embedded null byte"),
    (("plant", "fmu"), "A\nB.fmu", "A\\nB.fmu"),
    (("controller", "onnx"), "a/" * 3000, "controller.onnx"),
    (("initial", "x_leed"), [0.0, 1.0], "did you mean 'x_lead'?"),
])
def test_named_mutations_name_the_key(tmp_path, key, value, fragment):
    source = EXAMPLES / "acc" / "problem.toml"
    if not source.exists():
        pytest.skip("the ACC example is absent")
    doc = tomllib.loads(toml_document(_base(source)))
    doc[key[0]][key[1]] = value
    if key == ("analysis", "horizon"):
        del doc["analysis"]["steps"]
    path = tmp_path / "problem.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    info, network = _context(source)
    with pytest.raises(ProblemFileError) as exc:
        parse_problem(path, model_info=info, network=network)
    check_clean(exc.value, ProblemFileError, str(path), fragment)


@pytest.mark.parametrize("table, key", [(None, "\n"), ("initial", "x\ny"), ("controller", "outputs.\n")])
def test_keys_with_control_characters_give_one_line(tmp_path, table, key):
    source = EXAMPLES / "acc" / "problem.toml"
    if not source.exists():
        pytest.skip("the ACC example is absent")
    doc = tomllib.loads(toml_document(_base(source)))
    if table == "controller":
        doc["controller"]["outputs"] = {key[:-2]: {key[-1]: "y[0]"}}
    else:
        (doc[table] if table else doc)[key] = 1.0
    path = tmp_path / "problem.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    info, network = _context(source)
    with pytest.raises(ProblemFileError) as exc:
        parse_problem(path, model_info=info, network=network)
    check_clean(exc.value, ProblemFileError, str(path), repr(key.rsplit(".", 1)[-1])[1:-1])


def _cli(path: Path):
    return subprocess.run([sys.executable, "-m", "fmireach.cli", "simulate", str(path), "--samples", "0"],
                          capture_output=True, text=True, timeout=120)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.data())
def test_cli_simulate_exits_2_with_one_line(tmp_path, data):
    source, text = _mutated(data, tmp_path)
    path = tmp_path / "problem.toml"
    path.write_text(text, encoding="utf-8")
    info, network = _context(source)
    try:
        parse_problem(path, model_info=info, network=network)
    except ProblemFileError:
        pass
    else:
        return  # a valid problem: simulating it is the job of the simulate tests
    TRIED[SUITE + " (CLI)"] += 1
    result = _cli(path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fmireach: ") and str(path) in lines[0], result.stderr


def test_toml_writer_round_trips():
    for source in PROBLEMS:
        assert tomllib.loads(toml_document(_base(source))) == _base(source)
    assert tomllib.loads("v = " + toml_value("a\x7f\x00\"\\\u00e9")) == {"v": "a\x7f\x00\"\\\u00e9"}


@pytest.mark.parametrize("broken", ["truncated FMU", "not an ONNX file"])
def test_cli_simulate_broken_plant_or_controller_exits_2(tmp_path, broken):
    source = EXAMPLES / "acc" / "problem.toml"
    if not source.exists():
        pytest.skip("the ACC example is absent")
    doc = tomllib.loads(toml_document(_base(source)))
    if broken == "truncated FMU":
        blob = Path(doc["plant"]["fmu"]).read_bytes()
        (tmp_path / "plant.fmu").write_bytes(blob[: len(blob) // 2])
        doc["plant"]["fmu"] = "plant.fmu"
    else:
        (tmp_path / "net.onnx").write_bytes(b"\x08\x07garbage" * 10)
        doc["controller"]["onnx"] = "net.onnx"
    path = tmp_path / "problem.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    TRIED[SUITE + " (CLI)"] += 1
    result = _cli(path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fmireach: ") and "Traceback" not in result.stderr, result.stderr
