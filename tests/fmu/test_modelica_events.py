"""When-equations in the Modelica subset: what the parser reads (relations, reinits, discrete assignments,
pre-event values) and what it refuses, with file:line:col."""

import pytest

from fmireach.errors import InputError
from fmireach.fmu import modelica
from fmireach.fmu.modelica import Binary, Name, Neg, Number

BALL = """\
model Ball
  parameter Real e = 0.8;
  Real h(start = 1.0);
  Real v;
  discrete Real n(start = 2);
  Real y;
equation
  der(h) = v;
  der(v) = -9.81 + 0*n;
  y = 2*h;
  when h < 0 then
    reinit(v, -e*pre(v));
    n = pre(n) + 1;
  end when;
end Ball;
"""


def _ball(old: str, new: str) -> str:
    assert old in BALL
    return BALL.replace(old, new)


def test_when_equation_structure():
    model = modelica.parse(BALL, "Ball.mo")
    assert [(d.kind, d.name, d.start) for d in model.declarations if d.kind == "discrete"] == [("discrete", "n", 2.0)]
    (when,) = model.whens
    assert (when.op, when.left, when.right, when.line) == ("<", Name("h"), Number(0.0, "0"), 11)
    # pre(v) and pre(n) are the values before the event, which every read in the update is
    assert when.reinits == (("v", Neg(Binary("*", Name("e"), Name("v")))),)
    assert when.assignments == (("n", Binary("+", Name("n"), Number(1.0, "1"))),)


@pytest.mark.parametrize("condition, indicator", [
    ("h < 0", Name("h")),
    ("h <= 0", Name("h")),
    ("h > 0", Neg(Name("h"))),
    ("h >= 0.5", Binary("-", Number(0.5, "0.5"), Name("h"))),
    ("h < 2*time", Binary("-", Name("h"), Binary("*", Number(2.0, "2"), Name("time")))),
])
def test_the_indicator_is_at_most_0_where_the_relation_holds(condition, indicator):
    (when,) = modelica.parse(_ball("when h < 0 then", f"when {condition} then"), "Ball.mo").whens
    assert when.indicator == indicator


@pytest.mark.parametrize("old, new, message", [
    ("reinit(v, -e*pre(v));", "reinit(e, 1);",
     "Ball.mo:12:5: reinit(e, ...): 'e' is a parameter; reinit() takes a state (a variable with der(e) = ...)"),
    ("reinit(v, -e*pre(v));", "reinit(n, 1);",
     "Ball.mo:12:5: reinit(n, ...): 'n' is a discrete; reinit() takes a state (a variable with der(n) = ...), "
     "a discrete variable is assigned: n = ...;"),
    ("n = pre(n) + 1;", "n = n + 1;",
     "Ball.mo:13:5: the assignment of 'n' reads discrete 'n': write pre(n), its value before the event"),
    ("n = pre(n) + 1;", "n = pre(e);",
     "Ball.mo:13:5: pre(e) in the assignment of 'n': 'e' is a parameter, and pre() reads states and discrete "
     "variables"),
    ("n = pre(n) + 1;", "n = y;",
     "Ball.mo:13:5: the assignment of 'n' reads local 'y': a when-equation reads states, discrete variables "
     "(pre(d)), parameters, inputs and time; write its expression"),
    ("n = pre(n) + 1;", "h = 0;",
     "Ball.mo:13:5: 'h' is a state: a when-equation assigns discrete variables only; reinit(h, ...) changes a "
     "state"),
    ("n = pre(n) + 1;", "n = 1; n = 2;",
     "Ball.mo:13:12: 'n' is reinitialised or assigned a second time (first on line 13): the subset changes "
     "each variable in one when-equation"),
    ("n = pre(n) + 1;", "",
     "Ball.mo:5:17: discrete 'n' is never assigned: assign it in a when-equation (when h < 0 then n = ...; end "
     "when;), or declare it a parameter"),
    ("y = 2*h;", "y = 2*h;\n  n = 1;",
     "Ball.mo:11:3: discrete 'n' changes at events only: assign it inside a when-equation (when h < 0 then "
     "n = ...; end when;)"),
    ("when h < 0 then", "when e < 0 then",
     "Ball.mo:11:3: the when-condition reads parameters only, so it never changes: a when-equation fires when "
     "its relation of states, inputs or time becomes true"),
    ("when h < 0 then", "when h == 0 then",
     "Ball.mo:11:10: == and <> are not when-conditions in the subset: use <, <=, > or >= (when h <= 0 then)"),
    ("when h < 0 then", "when h then", "Ball.mo:11:10: expected a relation (<, <=, > or >=) in the when-condition, "
     "found 'then'"),
    ("when h < 0 then", "when pre(h) < 0 then",
     "Ball.mo:11:8: pre() is read only inside a when-equation, in its reinit() and assignments: when h < 0 then "
     "reinit(v, -0.8*pre(v)); end when;"),
    ("n = pre(n) + 1;", "when v > 0 then n = 1; end when;",
     "Ball.mo:13:5: when-equations cannot be nested (Modelica forbids it): write them one after the other"),
    ("discrete Real n(start = 2);", "discrete output Real n(start = 2);",
     "Ball.mo:5:12: a discrete variable is a local of the model in the subset (discrete Real d(start = 0);): it "
     "cannot also be declared output"),
    ("discrete Real n(start = 2);", "discrete Real n = 2;",
     "Ball.mo:5:17: discrete 'n' cannot have a binding; give its start value, discrete Real n(start = ...)"),
    ("end when;", "end if;", "Ball.mo:14:7: expected 'when' after 'end' (end when;), found 'if'"),
])
def test_when_errors_name_the_place_and_the_fix(old, new, message):
    with pytest.raises(InputError) as info:
        modelica.parse(_ball(old, new), "Ball.mo")
    assert str(info.value) == message
