"""Expression nodes: hash-consing, exact simplification, rejection of non-smooth functions."""

import copy
import gc
import pickle
from fractions import Fraction

import pytest
from expr_trees import trees
from hypothesis import given, settings

from fmireach.errors import ExpressionError
from fmireach.expr import call, const, var
from fmireach.expr.nodes import postorder

x, y = var("x"), var("y")


def test_equal_structure_is_the_same_object():
    a = x * x + call("sin", y) / 3
    b = var("x") * var("x") + call("sin", var("y")) / 3
    assert a is b
    assert const(0.5) is const(Fraction(1, 2)) is const(Fraction(2, 4))
    assert const(3) is const(3.0)


def test_constants_stay_exact():
    assert const(0.1).value == Fraction(0.1)
    assert (const(Fraction(1, 3)) + Fraction(1, 6)).value == Fraction(1, 2)
    assert (const(Fraction(2, 3)) ** 3).value == Fraction(8, 27)
    assert (const(10) ** -2).value == Fraction(1, 100)
    assert (1 / const(3)).value == Fraction(1, 3)


def test_exact_simplifications_only():
    assert x + 0 is x and 0 + x is x and x - 0 is x
    assert 0 - x is -x and -(-x) is x
    assert x * 1 is x and 1 * x is x and x / 1 is x
    assert x ** 1 is x and (x ** 0).value == 1
    assert x ** Fraction(1, 2) is call("sqrt", x)
    # not exact on every domain, so left alone
    assert (x * 0).kind == "mul" and (x - x).kind == "sub"
    assert call("exp", 0).value == 1 and call("sigmoid", 0).value == Fraction(1, 2)
    assert call("exp", 1).kind == "exp"


def test_power_with_variable_exponent_is_exp_log():
    assert x ** y is call("exp", y * call("log", x))
    assert 2 ** x is call("exp", x * call("log", const(2)))


@pytest.mark.parametrize("fname", ["floor", "ceil", "round", "fabs", "fmin", "fmax"])
def test_non_smooth_functions_are_rejected_naming_the_expression(fname):
    # abs, min, max and sign are piecewise nodes of their own constructors, not calls
    with pytest.raises(ExpressionError, match=rf"{fname}\(x \+ 1\): {fname} is not supported yet"):
        call(fname, x + 1)


def test_bad_constructions_raise_expression_error():
    with pytest.raises(ExpressionError, match="unknown function 'erf'"):
        call("erf", x)
    with pytest.raises(ExpressionError, match="not finite"):
        const(float("nan"))
    with pytest.raises(ExpressionError, match="not finite"):
        const(float("inf"))
    with pytest.raises(ExpressionError, match="not a real number"):
        const(True)
    with pytest.raises(ExpressionError, match="not a real number"):
        x + "1"
    with pytest.raises(ExpressionError, match="division by the constant zero"):
        x / 0
    with pytest.raises(ExpressionError, match="negative power"):
        const(0) ** -1
    with pytest.raises(ExpressionError, match="logarithm of a non-positive constant"):
        call("log", 0)
    with pytest.raises(ExpressionError, match="non-empty string"):
        var("")


def test_nodes_are_immutable():
    e = x + y
    with pytest.raises(AttributeError):
        e.kind = "sub"
    assert copy.copy(e) is e and copy.deepcopy(e) is e


def test_table_does_not_keep_dead_nodes():
    from fmireach.expr import nodes

    before = len(nodes._table)
    for k in range(1000):
        var("tmp") * (k + 7919)
    gc.collect()
    assert len(nodes._table) <= before + 2


@settings(max_examples=100, deadline=None)
@given(trees())
def test_pickle_round_trip_is_identity(e):
    assert pickle.loads(pickle.dumps(e)) is e


def test_deep_expressions_do_not_recurse():
    e = x
    for k in range(20000):
        e = e * y + k
    assert e.variables() == {"x", "y"}
    assert pickle.loads(pickle.dumps(e)) is e
    # one mul per level, one add per level but the first (+ 0 vanishes), x and y, the constants 1..19999
    assert sum(1 for _ in postorder([e])) == 20000 + 19999 + 2 + 19999
    assert e.substitute({"y": 1}).variables() == {"x"}


def test_postorder_visits_shared_nodes_once_children_first():
    s = x * y
    e = call("sin", s) + call("cos", s) * s
    order = list(postorder([e, s]))
    assert len(order) == len({id(n) for n in order}) == 7
    position = {id(n): i for i, n in enumerate(order)}
    assert all(position[id(c)] < position[id(n)] for n in order for c in n.args)


def test_substitute():
    e = x ** 2 + call("exp", x * y)
    assert e.substitute({"x": y + 1}) is (y + 1) ** 2 + call("exp", (y + 1) * y)
    assert e.substitute({"x": 0}) is call("exp", const(0) * y)
    assert e.substitute({"z": 5}) is e
    assert e.variables() == {"x", "y"}
