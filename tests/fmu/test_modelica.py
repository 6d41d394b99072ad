"""The Modelica-subset parser: structure, precedence (checked exactly with Fractions), errors with file:line:col."""

import operator
import re
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.errors import InputError
from fmireach.fmu import export, modelica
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


# errors of the subset of docs/modelica.md beyond its refused examples
_SUBSET_ERRORS = [
    ("model M Real x(start = 2, min = 3); equation der(x) = x; end M;", "outside its [min, max] = [3.0, inf]"),
    ("model M Real x(min = 3, max = 1); equation der(x) = x; end M;", "min = 3.0 > max = 1.0"),
    ("model M Real x(start = 1, start = 2); equation der(x) = x; end M;", "attribute start is given twice"),
    ("model M Real x(start = 1/0); equation der(x) = x; end M;", "start of 'x' cannot be computed"),
    ("model M Real x(start = zz); equation der(x) = x; end M;", "unknown variable 'zz' in start of 'x'"),
    ("model M Real x(unit = 1); equation der(x) = x; end M;", "expected a string for unit"),
    ("model M Real x(fixed = 1); equation der(x) = x; end M;", "expected true or false for fixed"),
    ("model M parameter Real p(fixed = false) = 1; Real x; equation der(x) = p; end M;", "fixed = false"),
    ("model M constant Real k; Real x; equation der(x) = k; end M;", "constant 'k' needs a value"),
    ("model M constant Real k = j; constant Real j = k; Real x; equation der(x) = k; end M;",
     "constant values form a cycle"),
    ("model M constant Real k = 1; Real x; equation der(x) = x; k = 2; end M;", "constant 'k' cannot have"),
    ("model M parameter Real p = 1; Real x; equation der(x) = p; p = 2; end M;", "cannot have an equation"),
    ("model M parameter Real p = 2*q; parameter Real q = 1; Real x; equation der(x) = p; p = 2; end M;",
     "parameter 'p' cannot have an equation"),
    ("model M input Real u = 1; Real x; equation der(x) = u; end M;", "input 'u' cannot have a binding"),
    ("model M parameter input Real u = 1; Real x; equation der(x) = u; end M;", "cannot also be an input"),
    ("model M parameter Real p = 2*zz; Real x; equation der(x) = p; end M;", "unknown variable 'zz'"),
    ("model M Real x; Real y = der(x); equation der(x) = 1; end M;", "the binding of 'y' reads der()"),
    ("model M Real x; equation der(x) = 2*der(x); end M;", "der(x) and der(x) in one equation"),
    ("model M Real x; equation der(x)*der(x) = 1; end M;", "der(x) and der(x) in one equation"),
    ("model M Real x; equation x = 1/der(x); end M;", "der() in a divisor"),
    ("model M Real x; equation der(2*x) = 1; end M;", "der() of an expression"),
    ("model M Real x; equation der(x) = atan2(x, 1); end M;", "unknown function 'atan2'"),
    ("model M Real x; equation der(x) = sin(x, 1); end M;", "sin() takes one argument"),
    ("model M Real 'x'; equation der('x') = 1; end M;", "quoted names ('x')"),
    ("model M import Modelica.Units.SI.*; Real x; equation der(x) = 1; end M;", "unqualified imports"),
    ("model M Real x; equation der(x) = {1, 2}; end M;", "arrays are not in the subset"),
    ("model M Real x; equation der(x) = x .* x; end M;", "arrays are not in the subset"),
    ("model M Real x; equation der(x) = true; end M;", "Boolean literals (true, false)"),
    ("model M Real x; equation der(x) = x and x; end M;", "1:35: expected a condition here"),
    ("model M Real x; equation der(x) = x > 0; end M;", "1:35: a condition (a relation, and, or, not) is not a Real"),
    ("model M Real x; equation der(x) = -x*(x > 0); end M;", "1:38: a condition (a relation, and, or, not)"),
    ("model M Real x; equation der(x) = if x then 1 else 0; end M;", "1:38: expected a condition here"),
    ("model M Real x; equation der(x) = if x > 0 then 1; end M;", "expected 'else' or 'elseif'"),
    ("model M Real x; equation der(x) = 2*if x > 0 then 1 else 0; end M;", "1:37: an if-expression inside"),
    ("model M Real x; equation der(x) = if x == 0 then 1 else 0; end M;", "1:40: == and <> of Real values"),
    ("model M Real x; equation der(x) = if not x then 1 else 0; end M;", "1:42: expected a condition here"),
    ("model M Real x; equation der(x) = min(x); end M;", "min() takes two arguments: min(a, b)"),
    ("model M Real x; equation der(x) = max({x, 1}); end M;", "max() of an array is not in the subset"),
    ("model M Real x; equation der(x) = semiLinear(x, 1); end M;", "semiLinear() takes three arguments"),
    ("model M Real x; equation der(x) = floor(x); end M;", "floor() is not in the subset: it is piecewise constant"),
    ("model M Real x; equation der(x) = smooth(x, x); end M;", "a non-negative integer literal"),
    ("model M Real x; equation der(x) = der(x)*min(x, 1) + 1; end M;", "der(x) and der(x) in one equation"),
    ("model M Real x; equation min(der(x), 1) = x; end M;", "der() inside min()"),
    ("model M Real x; equation (if x > 0 then der(x) else 1) = x; end M;", "der() inside an if-expression"),
    ("model M Real x; Real min; equation der(x) = x; min = 1; end M;", "'min' is reserved"),
    ("model M Real x; equation der(x) = sample(0, 1); end M;", "sample() is not in the subset"),
    ("model M Real x; equation der(x) = -x; assert(x > 0, \"x\"); end M;", "assert() is not in the subset"),
    ("model M = N(k = 2);", "short class definitions"),
    ("model M model N end N; end M;", "nested classes"),
    ("model M Real x; equation der(x) = x; end M; model N end N;", "expected end of file after the model"),
    ("model M Real x annotation(a(); equation der(x) = x; end M;", "the annotation is not closed"),
    ("model M replaceable Real x; equation der(x) = x; end M;", "'replaceable' is not in the subset"),
    ("model M flow Real i; end M;", "flow and stream variables"),
    ("model M String s; end M;", "String variables are not in the subset"),
    ("record R Real x; end R;", "'record' classes are not in the subset"),
    ("model M Real x; equation der(x) = \"a\"; end M;", "strings are not values"),
]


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
    ] + _SUBSET_ERRORS,
)
def test_errors(text, expected):
    message = _error(text)
    assert message.startswith("bad.mo:") and expected in message and "\n" not in message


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


# The subset of docs/modelica.md: details the page's examples do not pin down -------------------------


def _solved(equation: str, declarations: str = "parameter Real a = 2; parameter Real c = 3; input Real u;"):
    return modelica.parse(f"model M {declarations} Real x; equation {equation}; end M;").derivatives["x"]


@pytest.mark.parametrize(
    ("equation", "tree"),
    [
        ("der(x) = u", Name("u")),
        ("a*der(x) = u - c*x", Binary("/", Binary("-", Name("u"), Binary("*", Name("c"), Name("x"))), Name("a"))),
        ("a*der(x) + c*x = 0", Binary("/", Binary("-", Number(0.0, "0"), Binary("*", Name("c"), Name("x"))),
                                      Name("a"))),
        ("-der(x) = x", Neg(Name("x"))),
        ("u = der(x)*a", Binary("/", Name("u"), Name("a"))),
        ("c - der(x) = u", Neg(Binary("-", Name("u"), Name("c")))),
        ("(der(x)) = x", Name("x")),
    ],
)
def test_an_equation_linear_in_one_der_is_solved_for_it(equation, tree):
    assert _solved(equation) == tree


def _rational(expr, env):
    """Return the exact value of an expression without ^ or calls, names from ``env``."""
    if isinstance(expr, Number):
        return Fraction(expr.text)
    if isinstance(expr, Name):
        return env[expr.name]
    if isinstance(expr, Neg):
        return -_rational(expr.arg, env)
    return _OPERATORS[expr.op](_rational(expr.left, env), _rational(expr.right, env))


_SIDES = st.recursive(st.sampled_from(["1", "2", "3", "a", "c", "u", "x"]),
                      lambda children: st.tuples(st.sampled_from("+-*"), children, children).map(
                          lambda t: f"({t[1]} {t[0]} {t[2]})"), max_leaves=5)


def _side(text: str):
    """Return the tree of an expression over a, c, u, x and D (der(x) written as D)."""
    return modelica.parse(f"model M parameter Real a = 2; parameter Real c = 3; input Real u; Real D; Real x; "
                          f"equation der(x) = {text.replace('der(x)', 'D')}; D = 0; end M;").derivatives["x"]


@settings(max_examples=200, deadline=None)
@given(_SIDES, _SIDES, _SIDES, st.sampled_from(["{a}*der(x) + {b} = {c}", "{c} = {b} - der(x)*{a}",
                                                "der(x)/{a} - {b} = {c}", "-({a}*der(x)) = {c} + {b}"]),
       st.fractions(-5, 5, max_denominator=10), st.fractions(-5, 5, max_denominator=10))
def test_the_solved_der_satisfies_the_equation_exactly(a, b, c, form, x, u):
    # the solution, evaluated in exact rationals, makes the written equation hold exactly
    env = {"a": Fraction(2), "c": Fraction(3), "u": u, "x": x}
    assume(_rational(_side(a), env) != 0)
    equation = form.format(a=a, b=b, c=c)
    env["D"] = _rational(_solved(equation), env)
    left, right = equation.split(" = ")
    assert _rational(_side(left), env) == _rational(_side(right), env)


def test_declarations_share_a_line_and_sections_group_them():
    model = modelica.parse('within; model M "a" + " b" public Real x(start = 1) "x", v "v"; protected Real a = 2*x; '
                           "equation der(x) = v; der(v) = -a; end M;")
    assert model.description == "a b"
    assert [(d.name, d.kind, d.start, d.description) for d in model.declarations] == [
        ("x", "state", 1.0, "x"), ("v", "state", 0.0, "v"), ("a", "local", None, None)]


def test_annotations_nest_and_hold_any_token():
    model = modelica.parse(
        'model M Real x annotation(Placement(transformation(extent = {{-10, -10}, [10; 10]}), a.b <> 1, c := 2)); '
        'equation der(x) = -x "doc" annotation(x = "(unbalanced in a string"); '
        'annotation(Documentation(info = "<html>)</html>"), experiment(StopTime = 1)); end M;')
    assert model.derivatives == {"x": Neg(Name("x"))}
    assert "expected ')' in the annotation, found '}'" in _error("model M Real x annotation(a(}); equation end M;")


def test_calculated_parameters_are_sorted_and_computed_from_the_others():
    model = modelica.parse("model M parameter Real b = 2*a; parameter Real a = c + 1; parameter Real c(min = 0) = 1; "
                           "constant Real k = 3; Real x; equation der(x) = -b*k*x; end M;")
    assert [(d.name, d.kind, d.start, d.minimum) for d in model.declarations if d.name != "x"] == [
        ("b", "calculatedParameter", None, None), ("a", "calculatedParameter", None, None),
        ("c", "parameter", 1.0, 0.0)]
    assert [eq.target for eq in model.bound] == ["a", "b"]
    # constants are replaced by their values, the calculated parameters follow c
    assert model.derivatives["x"] == Neg(Binary("*", Binary("*", Name("b"), Number(3.0, "3")), Name("x")))
    assert model.rhs({"x": 1.0}, {"c": 4.0}) == {"x": -30.0}


def test_a_parameter_without_binding_takes_its_start():
    model = modelica.parse("model M parameter Real p(start = 2.5); Real x; equation der(x) = -p*x; end M;")
    assert [(d.kind, d.start) for d in model.of_kind("parameter")] == [("parameter", 2.5)]


def test_constants_and_attributes_are_computed_from_constants():
    model = modelica.parse("model M constant Real h = w/2; constant Real w = 3; Real x(start = -h, min = -w, max = w*2);"
                           " equation der(x) = h*x; end M;")
    (x,) = model.declarations
    assert (x.start, x.minimum, x.maximum) == (-1.5, -3.0, 6.0)
    assert model.derivatives["x"] == Binary("*", Number(1.5, "1.5"), Name("x"))


def test_si_type_names_are_real_through_their_imports():
    text = ("model M import Modelica.Units.SI; import U = Modelica.SIunits; import Modelica.Units.SI.Length; "
            "SI.Angle a(start = 1); U.Time t2 = 1; Length l(start = 2); Modelica.SIunits.Mass m(start = 3); "
            "equation der(a) = -a; der(l) = -l; der(m) = -m; end M;")
    assert [d.kind for d in modelica.parse(text).declarations] == ["state", "local", "state", "state"]
    assert "type 'SI.Angle'" in _error("model M SI.Angle a; equation der(a) = 1; end M;")


_DOC_MODELS = re.findall(r"```modelica\n(.*?)```", (Path(__file__).parents[2] / "docs" / "modelica.md").read_text(),
                         re.DOTALL)
_VOCABULARY = ["(", ")", "{", "}", "[", "]", "=", ";", ",", ".", "der", "x", "time", "parameter", "constant", "input",
               "output", "Real", "SI.Length", "annotation", '"s"', "1", "-", "*", "/", "^", "if", "end", "equation",
               "import", "start", "min", "'q'", "protected", "within", ":=", "<", "and", "true", "1e999", "sin", "abs",
               "fixed", "false", "StateSelect.prefer", "then", "else", "elseif", "or", "not", ">=", "noEvent", "smooth",
               "max", "sign", "semiLinear", "fmireach_table1d", "function", "algorithm", "while", "loop"]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(_DOC_MODELS), st.lists(st.tuples(st.sampled_from(["delete", "insert", "replace"]),
                                                        st.floats(0, 1, exclude_max=True),
                                                        st.sampled_from(_VOCABULARY)), min_size=1, max_size=2))
def test_a_mangled_model_parses_or_gets_an_input_error(text, edits):
    # every model the page shows, with tokens deleted, inserted or replaced: accepted (and exported), or
    # refused with an InputError, never another exception
    tokens = [t.text for t in modelica._Parser(text, "m.mo").tokens[:-1]]
    for edit, where, word in edits:
        i = int(where * len(tokens))
        if edit == "delete":
            del tokens[i]
        elif edit == "insert":
            tokens.insert(i, word)
        else:
            tokens[i] = word
    try:
        model = modelica.parse(" ".join(tokens), "m.mo")
    except InputError:
        return
    export.generate_sources(model)
    export.model_description(model, "3")
