"""The Modelica-subset parser: structure, precedence (checked exactly with Fractions), errors with file:line:col."""

import operator
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.errors import InputError
from fmireach.fmu import modelica
from fmireach.fmu.modelica import Binary, Call, Name, Neg, Number

EXAMPLE = """\
model Example "an example"
  parameter Real k = 2.5 "rate";   // a comment
  parameter Real c = -1e-3;
  input Real u(start = 0.25);
  output Real y "the output";
  /* a block comment
     over two lines */
  Real x(start = 1.0, unit = "m", fixed = true) "position";
  Real v;
  Real a;
  Real b;
equation
  der(x) = v;
  y = b + x;
  der(v) = -k*x + u - a;
  b = 2*a;
  a = 0.1*v^2/(1 + x^2) + c;
end Example;
"""

_OPERATORS = {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv}


def _exact(expr):
    """Return the exact rational value of a number-only expression without ^ or calls."""
    if isinstance(expr, Number):
        return Fraction(expr.text)
    if isinstance(expr, Neg):
        return -_exact(expr.arg)
    left, right = _exact(expr.left), _exact(expr.right)
    return _OPERATORS[expr.op](left, right)


def _expr(text: str):
    return modelica.parse(f"model M Real x; equation der(x) = {text}; end M;").derivatives["x"]


def test_example_structure():
    model = modelica.parse(EXAMPLE, "Example.mo")
    assert model.name == "Example" and model.description == "an example"
    kinds = {d.name: d.kind for d in model.declarations}
    assert kinds == {"k": "parameter", "c": "parameter", "u": "input", "y": "output", "x": "state",
                     "v": "state", "a": "local", "b": "local"}
    by_name = {d.name: d for d in model.declarations}
    assert by_name["k"].start == 2.5 and by_name["k"].description == "rate"
    assert by_name["c"].start == -1e-3 and by_name["u"].start == 0.25
    assert by_name["x"].start == 1.0 and by_name["x"].unit == "m" and by_name["x"].description == "position"
    # a state without start value starts at Modelica's default 0
    assert by_name["v"].start == 0.0
    assert model.states == ("x", "v")
    # algebraic equations sorted so that each reads only what is computed before it
    assert [eq.target for eq in model.algebraic] == ["a", "b", "y"]
    assert by_name["x"].line == 8


def test_rhs_evaluates_in_dependency_order():
    model = modelica.parse(EXAMPLE)
    x, v, k, c, u = 0.5, -1.5, 2.5, -1e-3, 0.25
    a = 0.1 * v**2 / (1 + x**2) + c
    assert model.rhs({"x": x, "v": v}, {"k": k, "c": c, "u": u}) == {"x": v, "v": -(k * x) + u - a}


@pytest.mark.parametrize(
    ("text", "tree"),
    [
        ("1 - 2 - 3", Binary("-", Binary("-", Number(1.0, "1"), Number(2.0, "2")), Number(3.0, "3"))),
        ("8/4*2", Binary("*", Binary("/", Number(8.0, "8"), Number(4.0, "4")), Number(2.0, "2"))),
        ("-x^2", Neg(Binary("^", Name("x"), Number(2.0, "2")))),
        ("-x*2 + 1", Binary("+", Neg(Binary("*", Name("x"), Number(2.0, "2"))), Number(1.0, "1"))),
        ("sin(x)^2", Binary("^", Call("sin", Name("x")), Number(2.0, "2"))),
        ("(-x)", Neg(Name("x"))),
        ("+x", Name("x")),
    ],
)
def test_precedence_and_associativity(text, tree):
    assert _expr(text) == tree


_PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2}


def _text(tree, extra_parens):
    """Return Modelica text of a tree (leaf int or (op, left, right)) with just the needed parentheses."""
    if isinstance(tree, int):
        return str(tree)
    op, left, right = tree
    text_l, text_r = _text(left, extra_parens), _text(right, extra_parens)
    if not isinstance(left, int) and _PRECEDENCE[left[0]] < _PRECEDENCE[op]:
        text_l = f"({text_l})"
    if not isinstance(right, int) and (
        _PRECEDENCE[right[0]] < _PRECEDENCE[op] or (_PRECEDENCE[right[0]] == _PRECEDENCE[op] and op in "-/")
    ):
        text_r = f"({text_r})"
    text = f"{text_l} {op} {text_r}"
    return f"({text})" if extra_parens else text


def _value(tree):
    """Return the exact value of a tree, or None when it divides by zero."""
    if isinstance(tree, int):
        return Fraction(tree)
    op, left, right = tree
    a, b = _value(left), _value(right)
    if a is None or b is None or (op == "/" and b == 0):
        return None
    return _OPERATORS[op](a, b)


_TREES = st.recursive(
    st.integers(1, 50),
    lambda children: st.tuples(st.sampled_from("+-*/"), children, children),
    max_leaves=12,
)


@settings(max_examples=200, deadline=None)
@given(_TREES, st.booleans())
def test_parsed_value_equals_exact_value(tree, extra_parens):
    value = _value(tree)
    assume(value is not None)
    assert _exact(_expr(_text(tree, extra_parens))) == value


def test_literals_are_correctly_rounded():
    assert _expr("0.1").value == 0.1 and _expr("1e-3").value == 1e-3 and _expr("12.").value == 12.0


def _error(text: str) -> str:
    with pytest.raises(InputError) as info:
        modelica.parse(text, "bad.mo")
    return str(info.value)


def test_syntax_error_names_line_and_column():
    message = _error("model M\n  Real x;\nequation\n  der(x) = 2 * ;\nend M;\n")
    assert message.startswith("bad.mo:4:16: expected a number, a name, a function call or '('")
    message = _error("model M\n  Real x\nequation\n  der(x) = x;\nend M;\n")
    assert message.startswith("bad.mo:3:1: expected ';' after the declaration, found 'equation'")


def test_line_numbers_survive_block_comments():
    message = _error("model M /* one\ntwo\nthree */ Real x;\nequation\n  der(x) = x x;\nend M;\n")
    assert message.startswith("bad.mo:5:14: expected an operator or ';'")


def test_unknown_variable_is_named():
    message = _error("model M\n  Real x;\nequation\n  der(x) = -k*x;\nend M;\n")
    assert message.startswith("bad.mo:4:3: unknown variable 'k'")
    assert "unknown variable 'z'" in _error("model M Real x; equation der(x) = x; z = x; end M;")


def test_algebraic_cycle_is_refused():
    message = _error("model M\n  Real x; Real a; Real b;\nequation\n  der(x) = a;\n  a = b + x;\n  b = 2*a;\nend M;\n")
    assert "algebraic loop a -> b -> a" in message and message.startswith("bad.mo:5:3:")
    assert "algebraic loop a -> a" in _error("model M Real x; Real a; equation der(x) = a; a = a*x; end M;")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("model M Real x; equation der(x) = x; end N;", "expected 'M' after 'end'"),
        ("model M Real x; equation der(x) = x;", "or 'end', found end of file"),
        ("model M Real x; equation der(x) = foo(x); end M;", "unknown function 'foo'"),
        ("model M Real x; equation der(x) = x^2^2; end M;", "expected an operator or ';'"),
        ("model M Real x; equation der(x) = 2*-x; end M;", "expected a number, a name"),
        ("model M Real x; equation der(x) = x; der(x) = 1; end M;", "second equation"),
        ("model M Real x; Real a; equation der(x) = x; end M;", "'a' has no equation"),
        ("model M Real x; Real x; equation der(x) = x; end M;", "declared twice"),
        ("model M Real int; equation der(int) = 1; end M;", "reserved"),
        ("model M parameter Real p = 1; Real x; equation der(x) = p; p = 2; end M;", "cannot have an equation"),
        ("model M parameter Real p; Real x; equation der(x) = p; end M;", "'=' and the parameter's value"),
        ("model M output Real y; equation der(y) = 1; end M;", "cannot be a state"),
        ("model M Real x(nominl = 1); equation der(x) = x; end M;", "an attribute: start, fixed, min, max"),
        ("model M Real x; equation der(x) = x; /* open", "an end of comment"),
        ("model M Real x; equation der(x) = x # 1; end M;", "found '#'"),
        ("model M Real x; equation der(x) = sin; end M;", "'sin' is a function"),
        ("model M Real x; equation der(x) = 1e999*x; end M;", "out of the double range"),
        ("model M Real x(start = -1e400); equation der(x) = x; end M;", "out of the double range"),
    ],
)
def test_errors(text, expected):
    message = _error(text)
    assert message.startswith("bad.mo:") and expected in message


def test_read_names_the_file(tmp_path: Path):
    missing = tmp_path / "missing.mo"
    with pytest.raises(InputError, match="missing.mo: cannot be read"):
        modelica.read(missing)
    good = tmp_path / "good.mo"
    good.write_text(EXAMPLE)
    assert modelica.read(good).name == "Example"


def test_strings_keep_unicode_and_unescape():
    model = modelica.parse('model M "caf\u00e9 \\"q\\"" Real x "a\\nb\\\\c"; equation der(x) = x; end M;')
    assert model.description == 'caf\u00e9 "q"'
    assert model.declarations[0].description == "a\nb\\c"
