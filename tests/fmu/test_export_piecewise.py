"""Exported piecewise equations: if-expressions, min/max/abs/sign/semiLinear, noEvent/smooth and 1-D tables in C.

The binary (FMI 2 and 3, through fmpy) computes exactly the doubles of the
model's float evaluation and of its fmireach expressions (``symbolic``)
evaluated with C's float semantics and by fmireach's FloatDomain, at random points and on both sides of every switching surface
and breakpoint; it has one event indicator per relation outside noEvent/smooth,
the difference of its sides; fmpy's model exchange locates the switch of a
falling mass on its closed form; extraction reads the equations back.
"""

from __future__ import annotations

import ctypes
import math
from fractions import Fraction
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from fmpy.validation import validate_fmu
from lxml import etree

from fmireach import expr
from fmireach.errors import InputError
from fmireach.expr import nodes
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu import archive, export, modelica, read_model_description
from fmireach.fmu.modelica import symbolic, tables

PIECEWISE = f"""\
model Piecewise "every piecewise construct of the subset"
{tables.DEFINITIONS[tables.LINEAR]}{tables.DEFINITIONS[tables.HOLD]}  parameter Real c = 0.5;
  parameter Real fmax = 2;
  input Real u(start = 0.0);
  Real x(start = 1.0);
  Real v(start = 0.0);
  Real w(start = 0.0);
  Real q;
  Real s;
equation
  q = fmireach_table1d(x, {{-1, 0, 0.5, 2}}, {{3, 1, 0.25, -0.5}});
  s = fmireach_table1d_hold(w, {{0, 0.3, 1.1}}, {{0, 0.7, 0.1}});
  der(x) = v + q;
  der(v) = min(max(u, -fmax), fmax) - c*sign(v) - 0.1*abs(x) + semiLinear(w, 2, 0.5);
  der(w) = if x > 0.5 and not v <= -0.25 then -w elseif noEvent(x < -0.5) or w >= 1 then s
           else smooth(0, if v < 0 then v else 0) + s;
end Piecewise;
"""
STATES = ("x", "v", "w")
# where the right-hand side switches, by variable: relations, kinks of min/max/abs/sign/semiLinear, breakpoints
SURFACES = {"x": (-1.0, -0.5, 0.0, 0.5, 2.0), "v": (-0.25, 0.0), "w": (0.0, 0.3, 1.0, 1.1), "u": (-2.0, 2.0)}
RANGE = {"x": (-3.0, 3.0), "v": (-2.0, 2.0), "w": (-1.0, 2.0), "u": (-4.0, 4.0)}


@pytest.fixture(scope="module")
def model():
    return modelica.parse(PIECEWISE, "Piecewise.mo")


@pytest.fixture(scope="module")
def fmus(model, tmp_path_factory):
    folder = tmp_path_factory.mktemp("piecewise")
    return {version: export.export(model, folder / f"Piecewise{version}.fmu", version) for version in ("2", "3")}


def _near(value: float, rng) -> list[float]:
    """Return ``value`` and points on both sides of it: one ulp, 1e-12, 1e-6 and a random distance away."""
    offsets = [1e-12, 1e-6, rng.uniform(1e-3, 0.2)]
    sides = [np.nextafter(value, -np.inf), np.nextafter(value, np.inf)]
    return [value, *sides, *(value + s * d for d in offsets for s in (-1, 1))]


def _points(seed: int) -> list[dict[str, float]]:
    """Return points (states and the input): random ones, then each variable on and around each of its surfaces."""
    rng = np.random.default_rng(seed)

    def random_point():
        return {n: rng.uniform(*RANGE[n]) for n in RANGE}

    points = [random_point() for _ in range(200)]
    for name, surfaces in SURFACES.items():
        for surface in surfaces:
            for value in _near(surface, rng):
                for _ in range(3):
                    points.append({**random_point(), name: float(value)})
    return points


def _binary(fmu, version: str, points: list[dict[str, float]]) -> tuple[list[list[float]], list[list[float]]]:
    """Return der(x) and the event indicators from the binary (model exchange) at each point."""
    info = read_model_description(fmu)
    unzipped = archive.extract(fmu, fmu.with_suffix(".d"))
    vr = {v.name: v.value_reference for v in info.variables}
    cls = FMU2Model if version == "2" else FMU3Model
    instance = cls(guid=info.guid, unzipDirectory=str(unzipped), modelIdentifier=info.model_identifier,
                   instanceName="piecewise")
    set_real = instance.setReal if version == "2" else instance.setFloat64
    nx, nz = len(STATES), info.event_indicator_count
    derivatives, indicators = [], []
    try:
        instance.instantiate()
        if version == "2":
            instance.setupExperiment(startTime=0.0)
            instance.enterInitializationMode()
        else:
            instance.enterInitializationMode(startTime=0.0)
        instance.exitInitializationMode()
        instance.enterContinuousTimeMode()
        for point in points:
            set_real([vr["u"]], [point["u"]])
            instance.setContinuousStates((ctypes.c_double * nx)(*(point[x] for x in STATES)), nx)
            dx, z = (ctypes.c_double * nx)(), (ctypes.c_double * nz)()
            if version == "2":
                instance.getDerivatives(dx, nx)
            else:
                instance.getContinuousStateDerivatives(dx, nx)
            instance.getEventIndicators(z, nz)
            derivatives.append(list(dx))
            indicators.append(list(z))
        instance.terminate()
    finally:
        instance.freeInstance()
    return derivatives, indicators


_ARITHMETIC = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
               "div": lambda a, b: a / b}


def _c_float(node: nodes.Expr, env: dict[str, float]) -> float:
    """Return the float value of an fmireach expression with C's semantics (the contract of fmireach.expr.nodes)."""
    args = [_c_float(a, env) for a in node.args]
    kind = node.kind
    if kind == "const":
        return float(node.value)
    if kind == "var":
        return env[node.value]
    if kind in _ARITHMETIC:
        return _ARITHMETIC[kind](*args)
    if kind == "neg":
        return -args[0]
    if kind == "ite":
        left, right, a, b = args
        return a if (left < right if node.value == "<" else left <= right) else b
    if kind in ("min", "max"):
        return float((np.fmin if kind == "min" else np.fmax)(*args))
    if kind == "abs":
        return math.fabs(args[0])
    if kind == "table":
        table, x = node.value, args[0]
        if table.extrapolation == "hold" and not float(table.xs[0]) <= x <= float(table.xs[-1]):
            return float(table.ys[0] if x < table.xs[0] else table.ys[-1])
        i = table.segment(Fraction(x))
        x0, x1, y0, y1 = map(float, (table.xs[i], table.xs[i + 1], table.ys[i], table.ys[i + 1]))
        return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    raise AssertionError(f"no C semantics for {kind} in this test")


def test_the_model_reads_every_construct(model):
    assert [(r.op, r.event) for r in model.relations] == [(">", True), ("<=", True), (">=", True)]
    kinds = {type(node).__name__ for rhs in list(model.derivatives.values()) + [eq.rhs for eq in model.algebraic]
             for node in modelica.expr.walk(rhs)}
    assert {"If", "Relation", "Logical", "Not", "Builtin", "Table"} <= kinds
    q = next(eq.rhs for eq in model.algebraic if eq.target == "q")
    assert (q.xs, q.ys, q.hold) == ((-1.0, 0.0, 0.5, 2.0), (3.0, 1.0, 0.25, -0.5), False)


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_export_validates_with_one_indicator_per_relation(fmus, version):
    assert validate_fmu(str(fmus[version])) == []
    info = read_model_description(fmus[version])
    assert info.event_indicator_count == 3
    root = etree.fromstring(archive.read_member(fmus[version], "modelDescription.xml"))
    described = [v.get("description") for v in root.iter("ScalarVariable", "Float64") if v.get("name", "")[:2] == "_z"]
    assert described == [
        "event indicator of the relation '>' of an if-condition on line 47: the relation holds where this is < 0",
        "event indicator of the relation '<=' of an if-condition on line 47: the relation holds where this is <= 0",
        "event indicator of the relation '>=' of an if-condition on line 47: the relation holds where this is <= 0"]


def test_the_c_is_comparisons_ternaries_and_math_functions(fmus):
    source = archive.read_member(fmus["2"], "sources/model.c").decode()
    assert "fmin(fmax(M(u), (-M(fmax))), M(fmax))" in source and "fabs(M(x))" in source
    assert "((M(v) > 0.0) ? 1.0 : ((M(v) < 0.0) ? -1.0 : 0.0))" in source
    assert "((M(w) >= 0.0) ? (2.0 * M(w)) : (0.5 * M(w)))" in source
    assert "M(q) = _t1(M(x));" in source and "M(s) = _t2(M(w));" in source
    # the breakpoint search, then the formula y0 + (y1 - y0)*(x - x0)/(x1 - x0) in that order
    assert ("return (u < 0.0) ? (3.0 + (1.0 - 3.0) * (u - -1.0) / (0.0 - -1.0))\n"
            "        : (u < 0.5) ? (1.0 + (0.25 - 1.0) * (u - 0.0) / (0.5 - 0.0))\n"
            "        : (0.25 + (-0.5 - 0.25) * (u - 0.5) / (2.0 - 0.5));") in source
    assert "return (u < 0.0) ? 0.0\n        : (u > 1.1000000000000001) ? 0.10000000000000001\n" in source
    assert "M(_z1) = (0.5 - M(x));" in source and "M(_z2) = (M(v) - (-0.25));" in source
    assert "M(_z3) = (1.0 - M(w));" in source


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_binary_computes_the_float_evaluation_on_both_sides_of_every_switch(fmus, model, version):
    points = _points(1)
    derivatives, indicators = _binary(fmus[version], version, points)
    parameters = {"c": 0.5, "fmax": 2.0}
    expressions = symbolic.derivatives(model)
    assert {n for e in expressions.values() for n in e.variables()} == {"x", "v", "w", "u", "c", "fmax"}
    # fmireach's own float evaluation of those expressions (FloatDomain, vectorised) gives the same doubles
    names = ["x", "v", "w", "u", "c", "fmax"]
    program = expr.compile([expressions[x] for x in STATES], names)
    columns = [np.array([{**parameters, **p}[n] for p in points]) for n in names]
    assert np.array_equal(np.column_stack(program.evaluate(columns, expr.FloatDomain())), np.array(derivatives))
    for point, got, z in zip(points, derivatives, indicators):
        env = {**parameters, **point}
        expected = model.rhs({x: point[x] for x in STATES}, env)
        assert got == [expected[x] for x in STATES], point
        assert got == [_c_float(expressions[x], env) for x in STATES], point
        # each relation holds exactly where its indicator is below 0 (at most 0 for <= and >=)
        for relation, value in zip(model.relations, z):
            holds = modelica.evaluate(relation, env)
            assert holds == (value <= 0 if relation.op.endswith("=") else value < 0), (relation, point)


def test_extraction_reads_the_exported_equations_back(fmus):
    # the extracted right-hand side holds the piecewise nodes and computes what the binary computes, up to the
    # rounding of a table's exact segment formulas against the C's float ones
    ode = extract(fmus["2"])
    kinds = {node.kind for node in nodes.postorder(ode.derivatives.values())}
    assert {"ite", "min", "max", "abs", "table"} <= kinds
    result = cross_check(fmus["2"], ode)
    assert result.passed and result.max_rel_err <= 1e-15


def test_the_switching_points_are_sampled_on_both_sides():
    points = _points(1)
    for name, surfaces in SURFACES.items():
        for surface in surfaces:
            values = [p[name] for p in points]
            assert surface in values
            assert any(surface - 1e-6 <= v < surface for v in values) and any(surface < v <= surface + 1e-6
                                                                           for v in values)


FALLING = """\
model Falling "a mass whose acceleration switches where it passes x = 0"
  Real x(start = 1.0);
  Real v(start = 0.0);
equation
  der(x) = v;
  der(v) = if x > 0 then -1 else -2;
end Falling;
"""


@pytest.mark.parametrize("version", ["2", "3"])
def test_model_exchange_locates_the_switch_on_the_closed_form(tmp_path, version):
    # x = 1 - t^2/2 until t1 = sqrt(2), where v = -sqrt(2); then x = -sqrt(2) (t - t1) - (t - t1)^2
    fmu = export.export(modelica.parse(FALLING, "Falling.mo"), tmp_path / "Falling.fmu", version)
    result = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=2.5, output=["x", "v"],
                               relative_tolerance=1e-10, output_interval=0.01)
    t1 = math.sqrt(2)
    assert np.min(np.abs(result["time"] - t1)) < 1e-8  # the event, located
    after = result["time"] > t1 + 1e-6
    tau = result["time"][after] - t1
    assert np.max(np.abs(result["x"][after] - (-t1 * tau - tau**2))) < 1e-6
    assert np.max(np.abs(result["v"][after] - (-t1 - 2 * tau))) < 1e-6


def test_relations_over_parameters_or_inside_no_event_have_no_indicator():
    model = modelica.parse("model M parameter Real p = 1; Real x(start = 1); equation der(x) = (if p > 0 then -x "
                           "else x) + noEvent(if x > 1 then 1 else 0) + smooth(1, if x < 2 then x^2 else 4*x - 4)"
                           " + (if x > 3 then 1 else 0) + (if x > 3 then 2 else 0); end M;", "M.mo")
    assert [(r.op, r.right) for r in model.relations] == [(">", modelica.Number(3.0, "3"))]
    assert "#define NZ 1\n" in export.generate_sources(model)["config.h"]


def test_a_model_without_piecewise_constructs_exports_as_before():
    model = modelica.parse("model M Real x(start = 1); equation der(x) = -x; end M;", "M.mo")
    source = export.generate_sources(model)["model.c"]
    assert "#define NZ 0\n" in export.generate_sources(model)["config.h"]
    assert "static double" not in source and "?" not in source


@pytest.mark.parametrize(("text", "col", "expected"), [
    ("fmireach_table1d(x, {0, 1}, {0})", 32, "fmireach_table1d() has 2 breakpoints and 1 values: it needs as many "
                                             "values as breakpoints, at least two"),
    ("fmireach_table1d(x, {0}, {0})", 32, "fmireach_table1d() has 1 breakpoints and 1 values"),
    ("fmireach_table1d(x, {0, 1, 1}, {0, 1, 2})", 32, "the breakpoints of fmireach_table1d() are not strictly "
                                                      "increasing: 1.0 (x2) then 1.0 (x3)"),
    ("fmireach_table1d(x, {0, p}, {0, 1})", 36, "the data of fmireach_table1d() are number literals in the subset"),
    ("fmireach_table1d_hold(x, {0, 1}, {0, 1})", 12, "fmireach_table1d_hold() is called but not declared: copy "
                                                     "its definition from docs/modelica.md into the model"),
])
def test_table_calls_are_checked(text, col, expected):
    declaration = tables.DEFINITIONS[tables.LINEAR]
    source = f"model M\n{declaration}  parameter Real p = 1;\n  Real x;\nequation\n  der(x) = {text};\nend M;\n"
    line = source.splitlines().index(f"  der(x) = {text};") + 1
    with pytest.raises(InputError) as info:
        modelica.parse(source, "bad.mo")
    assert str(info.value).startswith(f"bad.mo:{line}:{col}: {expected}")


def test_a_table_function_not_written_as_documented_is_refused_at_the_first_difference():
    changed = tables.DEFINITIONS[tables.LINEAR].replace("u >= x[i + 1]", "u > x[i + 1]")
    text = f"model M\n{changed}  Real x;\nequation\n  der(x) = fmireach_table1d(x, {{0, 1}}, {{0, 1}});\nend M;\n"
    with pytest.raises(InputError) as info:
        modelica.parse(text, "bad.mo")
    assert str(info.value) == ("bad.mo:10:36: function fmireach_table1d differs from its definition in "
                               "docs/modelica.md: expected '>=', found '>'; copy the definition in as written")


def test_other_functions_in_a_model_are_refused():
    text = "model M\n  function f\n    input Real u;\n  end f;\n  Real x;\nequation\n  der(x) = -x;\nend M;\n"
    with pytest.raises(InputError) as info:
        modelica.parse(text, "bad.mo")
    assert str(info.value).startswith("bad.mo:2:3: functions are not in the subset, except the table functions "
                                      "fmireach_table1d and fmireach_table1d_hold")


def test_docs_show_the_table_functions_as_the_exporter_checks_them():
    page = (Path(__file__).parents[2] / "docs" / "modelica.md").read_text(encoding="utf-8")
    for definition in tables.DEFINITIONS.values():
        assert f"```modelica\n{definition}```" in page


def test_an_event_of_a_relation_changes_nothing(tmp_path):
    # on the switching surface and on both sides of it the event update leaves the states, asks no other pass
    fmu = export.export(modelica.parse(FALLING, "Falling.mo"), tmp_path / "Falling.fmu", "2")
    info = read_model_description(fmu)
    instance = FMU2Model(guid=info.guid, unzipDirectory=str(archive.extract(fmu, tmp_path / "x")),
                         modelIdentifier="Falling", instanceName="event")
    try:
        instance.instantiate()
        instance.setupExperiment(startTime=0.0)
        instance.enterInitializationMode()
        instance.exitInitializationMode()
        for x in (np.nextafter(0.0, -1.0), 0.0, np.nextafter(0.0, 1.0), 0.3):
            instance.enterContinuousTimeMode()
            instance.setContinuousStates((ctypes.c_double * 2)(x, -1.0), 2)
            instance.enterEventMode()
            needed, terminate, _, changed, _, _ = instance.newDiscreteStates()
            assert not (needed or terminate or changed)
            states = (ctypes.c_double * 2)()
            instance.getContinuousStates(states, 2)
            assert list(states) == [x, -1.0]
            z = (ctypes.c_double * 1)()
            instance.getEventIndicators(z, 1)
            assert z[0] == -x  # x > 0 holds where -x < 0
        instance.terminate()
    finally:
        instance.freeInstance()
