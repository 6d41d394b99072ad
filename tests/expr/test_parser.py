"""The problem-file language: what is accepted, what is refused and how the refusal reads."""

import operator
from fractions import Fraction

import pytest
from hypothesis import given, settings, strategies as st

from fmireach.errors import ExpressionError
from fmireach.expr import MAX_DEPTH, MAX_LENGTH, call, const, names, parse, parse_condition, var

x, y = var("x"), var("y")


def test_accepted_forms():
    assert parse("x**2 + 3*sin(y) - exp(-x)/2") is x ** 2 + 3 * call("sin", y) - call("exp", -x) / 2
    assert parse("  +x  ") is x
    assert parse("0.1").value == Fraction(0.1)
    assert parse("1/3").value == Fraction(1, 3)
    assert parse("y[0] * 2 + y[12]") is var("y[0]") * 2 + var("y[12]")
    assert parse("sigmoid(tanh(atan(tan(cos(log(sqrt(x)))))))").kind == "sigmoid"
    assert parse("body.v + 1", names={"body.v"}) is var("body.v") + 1
    assert parse("x ** y") is call("exp", y * call("log", x))
    long_sum = " + ".join(["x"] * 2000)
    assert parse(long_sum).kind == "add"


def test_piecewise_functions():
    from fmireach.expr import nodes

    assert parse("ite(x < y, x, 2)") is nodes.ite("<", x, y, x, 2)
    assert parse("ite(x >= y + 1, x, 2)") is nodes.ite("<=", y + 1, x, x, 2)
    assert parse("ite(x > 0, 1, ite(x <= -1, 2, 3))") is nodes.ite("<", 0, x, 1, nodes.ite("<=", x, -1, 2, 3))
    assert parse("min(x, y) + max(x, 1) - abs(y)") is nodes.minimum(x, y) + nodes.maximum(x, 1) - nodes.absolute(y)
    assert parse("sign(x)") is nodes.sign(x) and parse("clamp(x, -1, 2)") is nodes.clamp(x, -1, 2)
    assert parse("semilinear(x, 2, y)") is nodes.semilinear(x, 2, y)
    data = nodes.make_table([0, Fraction(1, 10), 2], [1, -2, 3.5])
    assert parse("table(x + 1, [0, 1/10, 2], [1, -2, 3.5])") is nodes.table(x + 1, data)
    assert parse("table_hold(x, [-1, 1], [0, 2 * 3])").value == nodes.make_table([-1, 1], [0, 6], "hold")
    assert parse("table(0.5, [0, 1], [2, 4])") is const(3)  # constants fold exactly
    assert parse("min(x, x)") is x and parse("ite(1 < 2, x, y)") is x


@pytest.mark.parametrize("text, message", [
    ("ite(x, 1, 2)", "at column 5: the first argument of ite is one relation l < r, l <= r, l > r or l >= r"),
    ("ite(x == 1, 1, 2)", "at column 5: .*'==' and '!=' cannot be decided on sets"),
    ("ite(0 < x < 1, 1, 2)", "at column 5: a chain of 2 relations"),
    ("ite(x < 1 and x > 0, 1, 2)", "at column 5: the first argument of ite is one relation"),
    ("ite(x < 1, 2)", r"at column 1: ite takes 3 arguments, got 2: write ite\(l < r, a, b\)"),
    ("1 + min(x)", r"at column 5: min takes 2 arguments, got 1: write min\(a, b\)"),
    ("abs(x, y)", "abs takes 1 argument, got 2"),
    ("max(a=x, b=y)", "max takes 2 arguments, got 2"),
    ("clamp(x, 2, 1)", "at column 1: clamp to \\[2, 1\\]: the lower limit exceeds the upper one"),
    ("table(x, [0, 1], 2)", "at column 18: the table's values are a list of numbers"),
    ("table(x, (0, 1), [1, 2])", "at column 10: the table's breakpoints are a list of numbers"),
    ("table(x, [0, y], [1, 2])", "at column 14: the table's breakpoints are numbers or constant arithmetic"),
    ("table(x, [0, 1], [1, sin(x)])", "at column 22: the table's values are numbers"),
    ("table(x, [0, 2, 1], [1, 2, 3])", "at column 17: breakpoint 1 after 2: the breakpoints must be strictly increasing"),
    ("table(x, [0, 0.5, 0.5], [1, 2, 3])", "at column 19: breakpoint 0.5 after 0.5"),
    ("table(x, [0, 1], [1, 2, 3])", "at column 18: 2 breakpoints and 3 values: a table needs as many values"),
    ("table_hold(x, [0], [1])", "1 breakpoint and 1 value: a table needs"),
    ("table(x, [0, 1/0], [1, 2])", "division by the constant zero"),
    ("fmin(x, y)", r"fmin is C's name; write min\(a, b\)"),
    ("ceil(x)", "ceil is not supported yet"),
    ("ite(x < 1, 1, x if x else 2)", "conditional expressions are written ite"),
])
def test_piecewise_refusals_name_the_text_and_column(text, message):
    with pytest.raises(ExpressionError, match=message) as info:
        parse(text)
    assert str(info.value).startswith(f"expression {text!r}")


@pytest.mark.parametrize("text, message", [
    ("x ^ 2", r"at column 1: '\^' is not a power here; use '\*\*'"),
    ("x // 2", "'//' is not allowed; use '/'"),
    ("x % 2", "'%' is not allowed"),
    ("(x).real", "attribute access is not allowed"),
    ("x. real", "attribute access is not allowed"),
    ("__import__('os').system('true')", "only calls of sqrt"),
    ("().__class__", "attribute access is not allowed"),
    ("eval('1')", "unknown function 'eval'"),
    ("floor(x)", "floor is not supported yet"),
    ("round(x, 2)", "round is not supported yet"),
    ("fabs(x)", r"fabs is C's name; write abs\(a\)"),
    ("fmax(x, y)", r"fmax is C's name; write max\(a, b\)"),
    ("x if y else 1", r"conditional expressions are written ite\(l < r, a, b\)"),
    ("sin(x, y)", "sin takes exactly one argument"),
    ("sin(x=1)", "sin takes exactly one argument"),
    ("sine(x)", "unknown function 'sine'; did you mean 'sin'"),
    ("x[y]", r"subscripts are only allowed as name\[integer\]"),
    ("x[1][2]", r"subscripts are only allowed as name\[integer\], part of the name"),
    ("y [0]", r"no space before '\['"),
    ("x[-1]", r"subscripts are only allowed"),
    ('"a"', "not a real number"),
    ("b'a.b'", "not a real number"),
    ("True", "not a real number"),
    ("1j", "not a real number"),
    ("1e400", "overflows to infinity"),
    ("[x]", "list is not allowed"),
    ("lambda: 0", "lambda is not allowed"),
    ("x < 1", "a comparison or 'and' is not an expression here"),
    ("x +", "syntax error"),
    ("x = 1", "syntax error"),
    ("", "empty"),
    ("   ", "empty"),
    ("x / 0", "division by the constant zero"),
    ("sqrt(-1)", "square root of a negative constant"),
    ("not x", "'not' is not allowed"),
    ("1and x", r"syntax error \(invalid decimal literal\)"),
])
def test_refusals_name_text_position_and_expectation(text, message):
    with pytest.raises(ExpressionError, match=message) as info:
        parse(text)
    assert str(info.value).startswith("expression ")


def test_error_positions_are_columns_of_the_text():
    with pytest.raises(ExpressionError, match="at column 11: unknown name 'vv'"):
        parse("  x + 1 * vv", names={"x", "v"})


def test_unknown_names_get_the_nearest_valid_name():
    with pytest.raises(ExpressionError, match="unknown name 'v_eg'; did you mean 'v_ego'"):
        parse("x_lead - v_eg", names={"x_lead", "v_ego", "x_ego"})
    with pytest.raises(ExpressionError, match="unknown name 'qqq'; known names: a, b"):
        parse("qqq", names={"a", "b"})
    with pytest.raises(ExpressionError, match=r"unknown name 'y\[2\]'; did you mean 'y\[0\]' or 'y\[1\]'\?"):
        parse("y[2]", names={"y[0]", "y[1]"})


def test_limits_on_length_and_depth():
    with pytest.raises(ExpressionError, match=f"too long; at most {MAX_LENGTH}"):
        parse("x" + " + x" * (MAX_LENGTH // 4))
    deep = "sin(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1)
    with pytest.raises(ExpressionError, match=f"nested too deeply; at most {MAX_DEPTH}"):
        parse(deep)
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse("-" * 3000 + "x")
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse("(" * 300 + "x" + ")" * 300)
    ok = "sin(" * (MAX_DEPTH - 1) + "x" + ")" * (MAX_DEPTH - 1)
    assert parse(ok).kind == "sin"


_OPS = {">=": operator.ge, ">": operator.gt, "<=": operator.le, "<": operator.lt}


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(sorted(_OPS)), min_size=1, max_size=3),
       st.lists(st.fractions(-3, 3, max_denominator=8), min_size=4, max_size=4),
       st.fractions(-3, 3, max_denominator=8))
def test_condition_normal_form_agrees_with_the_comparison(ops, coefs, value):
    # sides c_i * x, chained: c0*x op0 c1*x op1 c2*x ...
    sides = [f"{c.numerator}/{c.denominator} * x" for c in coefs[: len(ops) + 1]]
    text = sides[0] + "".join(f" {op} {s}" for op, s in zip(ops, sides[1:]))
    cond = parse_condition(text)
    assert len(cond.inequalities) == len(ops)
    expected = all(_OPS[op](coefs[i] * value, coefs[i + 1] * value) for i, op in enumerate(ops))
    got = True
    for q in cond.inequalities:
        g = q.expr.substitute({"x": value})
        assert g.is_const
        got = got and (g.value > 0 if q.strict else g.value >= 0)
    assert got == expected
    assert parse_condition(cond.to_string()).inequalities == cond.inequalities


def test_conditions():
    c = parse_condition("x >= 1 and y < x**2 and 0 <= y <= 2", names={"x", "y"})
    assert [(q.expr, q.strict) for q in c.inequalities] == [
        (x - 1, False), (x ** 2 - y, True), (y - 0, False), (2 - y, False)]
    assert c.variables() == {"x", "y"}
    assert c.text == "x >= 1 and y < x**2 and 0 <= y <= 2"


@pytest.mark.parametrize("text, message", [
    ("x >= 1 or y > 2", "'or' is not allowed"),
    ("x == 1", "'==' cannot be decided on sets"),
    ("x != 1", "only <=, <, >=, > are allowed"),
    ("x + 1", "expected an inequality"),
    ("not x > 1", "expected an inequality"),
    ("x >= 1 and (x > 2 and y ^ 2 > 1)", r"'\^' is not a power here"),
    ("x >= sqrt(zz)", "unknown name 'zz'"),
])
def test_condition_refusals(text, message):
    with pytest.raises(ExpressionError, match=message) as info:
        parse_condition(text, names={"x", "y"})
    assert str(info.value).startswith("condition ")


def test_literals_are_the_nearest_float_and_quotients_are_exact():
    assert parse("0.1").value == Fraction(0.1) != Fraction(1, 10)
    assert parse("1/10").value == Fraction(1, 10)
    assert parse("1e-200 * 1e-200").value == Fraction(1e-200) ** 2
    with pytest.raises(ExpressionError, match="underflows to 0 in float64"):
        parse("x + 1e-400")
    assert parse("0e-400").value == 0
    with pytest.raises(ExpressionError, match="4300 digits"):
        parse("1" + "0" * 5000)
    with pytest.raises(ExpressionError, match="not valid Unicode text"):
        parse("x + \ud800")


_FUZZ_NAMES = {"x", "y", "z", "sin"}  # a variable may share a function's name
_ALPHABET = "xyz019.e+-*/^()[],<>=!&|~%@:'\" \tabcdinorstlqg_\x00é"


@settings(max_examples=2000, deadline=None)
@given(st.text(alphabet=_ALPHABET, max_size=40))
def test_fuzzed_text_parses_or_gives_an_expression_error(text):
    for reader in (parse, parse_condition):
        try:
            result = reader(text, names=_FUZZ_NAMES)
        except ExpressionError as exc:
            assert str(exc).startswith(("expression ", "condition "))
            continue
        if reader is parse:
            assert parse(result.to_string(), names=_FUZZ_NAMES) is result


_TOKENS = ["x", "y", "2", "0.5", "1e308", "1e-300", "+", "-", "*", "/", "**", "(", ")", "sin(", "log(", "sqrt(",
           "exp(", "y[0]", ">=", "<", "and", "or", "^", "abs(", ".", ",", "0"]


@settings(max_examples=2000, deadline=None)
@given(st.lists(st.sampled_from(_TOKENS), max_size=30))
def test_fuzzed_token_sequences_parse_or_give_an_expression_error(tokens):
    text = " ".join(tokens)
    for reader in (parse, parse_condition):
        try:
            reader(text)
        except ExpressionError as exc:
            assert str(exc).startswith(("expression ", "condition "))


@pytest.mark.parametrize("text, name", [
    ("damper.w_rel", "damper.w_rel"),                      # a component's variable
    ("x[2]", "x[2]"),                                      # an array element
    ("fmi.AT[1, 2]", "fmi.AT[1,2]"),                       # a matrix element, indices written plainly
    ("body.frame_a.r_0[1]", "body.frame_a.r_0[1]"),
    ("inlet[1].m_flow", "inlet[1].m_flow"),                # an element of an array of components
    ("'body.frame_a.r_0[1]'", "'body.frame_a.r_0[1]'"),    # a quoted Modelica identifier, kept as written
    ("'body.frame_a.r_0'[1]", "'body.frame_a.r_0'[1]"),
    ("a.'b c'", "a.'b c'"),
    ("_D_outputStateAlias_x", "_D_outputStateAlias_x"),    # OpenModelica's escape of $outputStateAlias_x
    ("flange.lambda", "flange.lambda"),                    # a segment may be a Python keyword
])
def test_a_name_token_is_one_variable(text, name):
    assert parse(text) is var(name)
    assert parse(f"2 * sin({text}) ** 2 - {text}/3") is 2 * call("sin", var(name)) ** 2 - var(name) / 3
    assert parse_condition(f"0 <= {text} <= 1").variables() == {name}


def test_a_written_name_is_the_listed_one_it_denotes():
    listed = {"damper.w_rel", "body.frame_a.r_0[1]", "fmi.AT[1,2]", "y[0]"}
    assert parse("'damper.w_rel' - damper.w_rel", names=listed) is var("damper.w_rel") - var("damper.w_rel")
    assert parse("'body.frame_a.r_0[1]'", names=listed) is var("body.frame_a.r_0[1]")
    assert parse("'body.frame_a.r_0'[1]", names=listed) is var("body.frame_a.r_0[1]")
    assert parse("fmi.AT[1,2] + 'fmi'.AT[ 1 , 2 ]", names=listed) is var("fmi.AT[1,2]") + var("fmi.AT[1,2]")
    assert parse("y[ 0 ]", names=listed) is var("y[0]")
    # the model description's own quoted name is found under its unquoted spelling too
    assert parse("damper.w_rel", names={"'damper.w_rel'"}) is var("'damper.w_rel'")
    with pytest.raises(ExpressionError, match=r"at column 1: 'a.b' may be any of \"'a.b'\", \"a.'b'\"; write "
                                              "the name exactly as the model description lists it"):
        parse("a.b", names={"'a.b'", "a.'b'"})
    with pytest.raises(ExpressionError, match=r"unknown name 'damper.w_rl'; did you mean 'damper.w_rel'\?"):
        parse("damper.w_rl", names=listed)
    with pytest.raises(ExpressionError, match=r"unknown name 'x'; did you mean 'x\[1\]' or 'x\[2\]'\?"):
        parse("x", names={"x[1]", "x[2]"})
    with pytest.raises(ExpressionError, match="at column 3: 'I' is an output of the FMU; known names: x"):
        parse("x*I", names={"x"}, others={"I": "an output of the FMU"})


def test_columns_after_names_count_characters():
    text = "damper.w_rel + 'é.x' + zz"
    with pytest.raises(ExpressionError, match=f"at column {text.index('zz') + 1}: unknown name 'zz'"):
        parse(text, names={"damper.w_rel", "'é.x'"})
    with pytest.raises(ExpressionError, match="at column 7: unknown name 'a.b'"):  # the column in its line
        parse("(x +\n x) * a.b", names={"x"})
    with pytest.raises(ExpressionError, match="at column 16: unknown function 'damper.sin'"):
        parse("damper.w_rel + damper.sin(x)")


def test_names_print_back_to_themselves():
    for name in ("damper.w_rel", "x[2]", "fmi.AT[1,2]", "'a b'.c", "inlet[1].m_flow"):
        e = 2 * var(name) - call("sin", var(name))
        assert parse(e.to_string()) is e


_IDENTIFIERS = st.one_of(st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,4}", fullmatch=True),
                         st.sampled_from(["lambda", "if", "and", "not", "None", "True", "in", "y", "sin"]))
_QUOTED = st.lists(st.one_of(st.sampled_from(list("ab .[]()+-*/,<>=é\"")), st.sampled_from(["\\'", "\\\\"])),
                   min_size=1, max_size=5).map(lambda chars: "'" + "".join(chars) + "'")
_SEGMENTS = st.tuples(st.one_of(_IDENTIFIERS, _QUOTED),
                      st.one_of(st.just(""), st.lists(st.integers(0, 12), min_size=1, max_size=2).map(
                          lambda ix: "[" + ", ".join(map(str, ix)) + "]")))


@settings(max_examples=500, deadline=None)
@given(st.lists(_SEGMENTS, min_size=1, max_size=4), st.sampled_from(["{} + 1", "2 * ({})", "sin({}) >= -{}"]))
def test_fuzzed_name_tokens_are_one_variable_and_never_leak_into_messages(segments, template):
    token = ".".join(ident + index for ident, index in segments)
    plain = len(segments) == 1 and not segments[0][1] and not segments[0][0].startswith("'")
    text = template.format(token, token)
    try:
        found = parse_condition(text) if ">=" in template else parse(text)
    except ExpressionError as exc:
        # only a lone identifier that is a keyword or a function's name can fail, with Python's own message
        assert plain, (text, str(exc))
        assert "__" not in str(exc).replace(token, ""), str(exc)
        return
    written = names.normal(token)
    assert found.variables() == {written}
    listed = names.unquoted(written)
    resolved = parse_condition(text, names={listed}) if ">=" in template else parse(text, names={listed})
    assert resolved.variables() == {listed}
