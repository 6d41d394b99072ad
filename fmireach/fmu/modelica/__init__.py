"""The flat Modelica subset that fmireach exports to FMUs: ``parse`` and ``read`` return its ``Model``.

The subset (a strict subset of Modelica 3, so any Modelica tool accepts it;
docs/modelica.md has an example of every construct)::

    within Plants;
    model Name "doc"
      import SI = Modelica.Units.SI;
      constant Real g = 9.81 "doc";
      parameter Real m(min = 0) = 1.0 "doc";
      parameter SI.Length l = 0.5;
      parameter Real J = m*l^2;      // bound: computed from other parameters
      input Real u(start = 0.0, min = -1, max = 1);
      output Real y;
      SI.Length x(start = 0.5, unit = "m", fixed = true) "doc";
      Real a;                        // algebraic (a local variable)
      discrete Real d(start = 0);    // changes at events only
    equation
      J*der(x) = -m*g*x + u;         // linear in one der(): solved for der(x)
      a = x^2 "doc";
      y = 2*a;
      when x > 2 then                // an event: the relation becomes true
        reinit(x, 0.5*pre(x));       // a state's new value, from pre-event values
        d = pre(d) + 1;              // a discrete variable's new value
      end when;
      annotation(experiment(StopTime = 1));
    end Name;

Expressions follow the Modelica grammar: ``[+|-] term {(+|-) term}``, terms of
factors joined by ``*`` and ``/``, a factor is ``primary [^ primary]``, a
primary a number, a name, a call of one of ``FUNCTIONS`` or ``BUILTINS``
(``min max abs sign semiLinear``), of ``noEvent``/``smooth``, of a table
function (``tables``) or a parenthesised expression; an equation's right side
may be ``if c then a {elseif c then a} else b``, conditions being relations
joined by ``and``, ``or``, ``not`` (``Model.relations`` lists those that
generate events). ``time`` is the built-in independent variable: any equation may
read it (``der(x) = -x + sin(time);``), none may declare or define it; in the
generated C it is the instance's time. Comments ``//`` and ``/* */``. Every
``Real`` with a ``der(x)`` equation is a state; an equation holding one
``der(x)`` is solved for it (``der(x) = (rhs - rest)/coefficient``, the
coefficient free of der()); every output and local has exactly one algebraic
equation ``y = ...`` (or a binding ``Real y = ...``); algebraic equations are
sorted by dependency and cycles refused. Constants are replaced by their
values; a parameter bound to an expression of other parameters is
"calculated": computed from them, in dependency order. Annotations are read
and ignored; so are ``displayUnit``, ``quantity``, ``nominal``, ``fixed`` and
``stateSelect``. Type names ``Modelica.Units.SI.X``, ``Modelica.SIunits.X``
(and their imported short forms, ``SI.X``) are ``Real``.

A when-equation's condition is one relation (``<``, ``<=``, ``>``, ``>=``) of
expressions; its body ``reinit``s states and assigns discrete variables, each
variable changed by one when-equation, reading ``pre(v)`` of states and
discrete variables, states, parameters, inputs and time (``Model.whens``).

Errors are ``InputError`` with ``file:line:col`` and what was expected; a
Modelica construct outside the subset is named as such, in one message.

The package, in the order a text goes through it: ``lexer`` (tokens,
keywords, string literals), ``parser`` (declarations and equations as
written), ``refusals`` (the message for each construct outside the subset),
``solve`` (an equation linear in one der() solved for it), ``check`` (kinds,
values and the order of equations; ``parse``, ``read``), over ``expr`` (the
expression tree), ``tables`` (the table functions a model declares) and
``model`` (the ``Model`` it produces); ``symbolic`` gives the equations as
fmireach expressions.
"""

from fmireach.fmu.modelica.check import parse, read
from fmireach.fmu.modelica.expr import (BUILTINS, FUNCTIONS, TIME, Binary, Builtin, Call, Expr, If, Logical, Name, Neg,
                                        Not, Number, Relation, Table, evaluate, names, relations, table_calls)
from fmireach.fmu.modelica.model import RELATIONS, Declaration, Equation, Model, When, indicator
from fmireach.fmu.modelica.parser import ATTRIBUTES, SI_PACKAGES
from fmireach.fmu.modelica.parser import Parser as _Parser  # the tests of the lexer read its tokens

__all__ = [
    "ATTRIBUTES", "BUILTINS", "FUNCTIONS", "SI_PACKAGES", "TIME", "Binary", "Builtin", "Call", "Declaration",
    "Equation", "Expr", "If", "Logical", "Model", "Name", "Neg", "Not", "Number", "RELATIONS", "Relation", "Table",
    "When", "evaluate", "indicator", "names", "parse", "read", "relations", "table_calls",
]
