"""Fuzzing the expression language: any text parses to an expression that prints back to itself, or one ExpressionError.

Random texts, random token sequences over the language's own tokens and
Python's (lambda, comprehensions, f-strings, attribute access, ``__import__``),
deep nesting and long inputs. Nothing is ever executed: a text that would run
code in Python must be refused.
"""

from __future__ import annotations

import pytest
from fuzz_support import TRIED, check_clean, guard
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import ExpressionError
from fmireach.expr import FUNCTIONS, MAX_DEPTH, MAX_LENGTH, Expr, parse, parse_condition

SUITE = "expressions"
NAMES = frozenset({"x", "v_ego", "body.v", "y[0]", "y[1]", "q[2]"})
FUZZ = settings(max_examples=3000, deadline=None)
SWEEP = settings(max_examples=20_000, deadline=None)

TOKENS = [
    "x", "v_ego", "body", ".", "v", "y", "[", "]", "0", "1", "2.5", "1e309", "1e-400", "0x1F", "1j", "1_000",
    "+", "-", "*", "/", "**", "//", "%", "^", "@", "&", "|", "~", "<<", "(", ")", ",", ":", "=", "==", ":=",
    ">=", "<=", "<", ">", "!=", "and", "or", "not", "if", "else", "for", "in", "lambda", "yield", "await",
    "None", "True", "'", '"', "f'", "{", "}", "__import__", "__class__", "__builtins__", "os", "system", "eval",
    "exec", "open", "getattr", "abs", "min", "pow", "e", "pi", " ", "\t", "\n", "\\", "#", ";", "\x00", "\u00e9",
    "\u2212", "\uff58", *FUNCTIONS,
]

HOSTILE = [
    "__import__('os').system('true')", "().__class__.__bases__[0].__subclasses__()", "x.__class__",
    "lambda: 1", "(lambda x: x)(1)", "[x for x in (1, 2)]", "{x: 1 for x in y}", "f'{x}'", "f'{__import__}'",
    "eval('1')", "exec('x = 1')", "open('f')", "getattr(x, 'y')", "sqrt.__call__(x)", "x if x else 1",
    "(x := 1)", "await x", "yield x", "*x", "x[0:1]", "x[y]", "y[-1]", "y[1.0]", "y[True]", "sqrt(x, x)",
    "sqrt(x=1)", "sqrt(*x)", "floor(x)", "fabs(x)", "ite(x, 1, 2)", "table(x, [1, x], [1, 2])",
    "x;1", "x\x00", '"x"', "b'x'", "...", "None", "{}", "(1, 2)",
    "1/0", "x/(1-1)", "0**-1", "not x", "x or 1", "x == 1", "x @ x", "x ^ 2", "x // 2", "x % 2",
    "os.system", "body.__dict__", "y[0].real", "(1).__add__(2)", "1 if 1 else 1",
]


def _expect(text: str, names, condition: bool) -> None:
    """Parse ``text`` under the time guard: a clean ExpressionError, or an expression that round-trips."""
    reader = parse_condition if condition else parse
    with guard(SUITE):
        try:
            result = reader(text, names)
        except Exception as exc:  # the property: only a clean ExpressionError
            check_clean(exc, ExpressionError)
            return
        TRIED[SUITE + " (parsed)"] += 1
        printed = result.to_string()
        exprs = [q.expr for q in result.inequalities] if condition else [result]
        assert all(isinstance(e, Expr) for e in exprs)
        # the normal form may be longer (x < y becomes y - x > 0) or deeper (x ** y becomes
        # exp(y * log(x))) than the text: it round-trips unless it passes the limits
        if len(printed) <= MAX_LENGTH:
            try:
                again = reader(printed, names)
            except ExpressionError as exc:
                assert "nested too deeply" in str(exc), (text, printed, str(exc))
            else:
                assert (again.inequalities == result.inequalities) if condition else (again == result), (text, printed)
    if names is not None:
        for e in exprs:
            assert e.variables() <= names, (text, e.variables())


TEXTS = st.one_of(
    st.text(max_size=80),
    st.lists(st.sampled_from(TOKENS), max_size=40).map(" ".join),
    st.lists(st.sampled_from(TOKENS), max_size=40).map("".join),
    st.sampled_from(HOSTILE),
)


@FUZZ
@given(TEXTS, st.sampled_from([None, NAMES]), st.booleans())
def test_random_texts_parse_or_fail_cleanly(text, names, condition):
    _expect(text, names, condition)


@pytest.mark.slow
@SWEEP
@given(TEXTS, st.sampled_from([None, NAMES]), st.booleans())
def test_random_texts_sweep(text, names, condition):
    _expect(text, names, condition)


@pytest.mark.parametrize("text", HOSTILE)
def test_code_and_python_only_constructs_are_refused(text):
    for condition in (False, True):
        reader = parse_condition if condition else parse
        with guard(SUITE):
            with pytest.raises(ExpressionError) as info:
                reader(text, NAMES)
        check_clean(info.value, ExpressionError)


NESTINGS = [
    lambda n: "(" * n + "x" + ")" * n,
    lambda n: "-" * n + "x",
    lambda n: "+-" * n + "x",
    lambda n: "sin(" * n + "x" + ")" * n,
    lambda n: "x**" * n + "2",
    lambda n: "x*(" * n + "x" + ")" * n,
    lambda n: "y[" * n + "0" + "]" * n,
    lambda n: "[" * n + "x" + "]" * n,
    lambda n: "x+" * n + "x",
    lambda n: "x." * n + "x",
    lambda n: "x<" * n + "x",
    lambda n: "x>0 and " * n + "x>0",
]


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(NESTINGS), st.integers(0, 3 * MAX_LENGTH), st.sampled_from([None, NAMES]), st.booleans())
def test_deep_and_long_inputs_parse_or_fail_cleanly(make, n, names, condition):
    text = make(n)
    if len(text) > MAX_LENGTH:
        with pytest.raises(ExpressionError) as info:
            (parse_condition if condition else parse)(text, names)
        check_clean(info.value, ExpressionError, "too long")
    _expect(text, names, condition)


def test_depth_limit_is_the_documented_one():
    with guard(SUITE):
        assert parse("sin(" * (MAX_DEPTH - 1) + "x" + ")" * (MAX_DEPTH - 1)) is not None
    with pytest.raises(ExpressionError) as info:
        parse("sin(" * (MAX_DEPTH + 1) + "x" + ")" * (MAX_DEPTH + 1))
    check_clean(info.value, ExpressionError, "nested too deeply")


def test_many_literals_parse_in_linear_time():
    # Each zero literal used to re-split the whole text to read its digits: quadratic, minutes at MAX_LENGTH.
    with guard(SUITE, 3):
        assert len(parse_condition("x>0 and " * (MAX_LENGTH // 8 - 1) + "x>0").inequalities) == MAX_LENGTH // 8


def test_unknown_names_and_functions_suggest_the_nearest():
    with pytest.raises(ExpressionError) as info:
        parse("v_eog + 1", NAMES)
    check_clean(info.value, ExpressionError, "'v_eog'", "did you mean 'v_ego'?")
    with pytest.raises(ExpressionError) as info:
        parse("sinn(x)", NAMES)
    check_clean(info.value, ExpressionError, "'sinn'", "did you mean 'sin'?")
