"""The subset's refusals: one message for each Modelica construct outside it, by the word that opens it.

docs/modelica.md shows each one with its message.
"""

WHEN_EXAMPLE = "when h < 0 then reinit(v, -0.8*pre(v)); end when;"
FLATTEN = ("export a flattened model of Real variables, or the tool's own FMU (fmireach extracts OpenModelica's "
           "and Dymola's)")
IF_EQUATION = ("if-equations are not in the subset: write an if-expression on the right side "
               "(der(x) = if x > 0 then -1 else 1;)")
ARRAYS = "arrays are not in the subset: declare one Real per element (x1, x2, ...)"
#: Messages by the word that opens the construct.
OUTSIDE = {
    "if": IF_EQUATION,
    "elsewhen": "elsewhen is not in the subset: write one when-equation per condition",
    "algorithm": "algorithm sections are not in the subset: write the assignments as equations 'y = ...;'",
    "initial": "initial equations are not in the subset: give start values (Real x(start = 1.0))",
    "for": "for-loops are not in the subset: write one equation per element",
    "while": "while-loops are not in the subset: write the equations out",
    "connect": f"connect() / components of other classes are not in the subset: {FLATTEN}",
    "extends": f"extends is not in the subset: copy the base class's declarations and equations in, or {FLATTEN}",
    "function": ("functions are not in the subset, except the table functions fmireach_table1d and "
                 "fmireach_table1d_hold of docs/modelica.md, declared inside the model: write the function's body "
                 "into the equations"),
    "package": "packages are not in the subset: one model per file ('within Package;' above it is accepted)",
    "type": "type definitions are not in the subset: declare Real variables with attributes (unit = \"m\")",
    "flow": f"flow and stream variables are not in the subset (they belong to connectors): {FLATTEN}",
    "stream": f"flow and stream variables are not in the subset (they belong to connectors): {FLATTEN}",
    "Integer": "Integer variables are not in the subset: it has Real variables only",
    "Boolean": "Boolean variables are not in the subset: it has Real variables only",
    "String": "String variables are not in the subset: it has Real variables only",
}
OUTSIDE.update({word: f"'{word}' classes are not in the subset: write one 'model Name ... end Name;' per file"
                for word in ("block", "class", "record", "connector", "operator", "partial", "encapsulated",
                             "expandable")})
OUTSIDE.update({word: f"'{word}' is not in the subset: remove it, or {FLATTEN}"
                for word in ("final", "each", "inner", "outer", "redeclare", "replaceable")})
#: Messages by the function called.
OUTSIDE_FUNCTIONS = {
    "pre": "pre() is read only inside a when-equation, in its reinit() and assignments: "
           f"{WHEN_EXAMPLE}",
    "reinit": f"reinit() is only allowed inside a when-equation: {WHEN_EXAMPLE}",
    "sample": "sample() is not in the subset: sampled parts have no clocks here; a time event is a relation on "
              "time (when time >= 1.5 then ...)",
    "initial": "initial() is not in the subset: a when-equation fires at events after the start; give start "
               "values (Real x(start = 1.0))",
    "terminal": "terminal() is not in the subset: nothing the plant does happens at the end of a simulation",
}
OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset: a when-condition is one relation (when h < 0 then)"
                          for name in ("edge", "change")})
OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset: it is piecewise constant in its argument, and "
                                "its jumps are events; the subset has min, max, abs, sign, semiLinear and "
                                "if-expressions"
                          for name in ("floor", "ceil", "integer", "mod", "rem", "div")})
OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset: remove it (a specification states what must hold)"
                          for name in ("assert", "terminate")})
RELATION = "a when-condition is one relation of two Real expressions in the subset (when h < 0 then)"
#: Conditions and values in expressions.
BOOLEAN_VALUE = ("a condition (a relation, and, or, not) is not a Real value: choose between values with an "
                 "if-expression (if x > 0 then 1 else 0)")
NOT_CONDITION = "expected a condition here: a relation (x > 0), or conditions joined by and, or, not"
EQUALITY = ("== and <> of Real values are not in the subset (Modelica allows them in functions only): use <, <=, > "
            "or >=")
BOOLEAN_LITERAL = ("Boolean literals (true, false) are not in the subset: a condition is a relation (x > 0), or "
                   "relations joined by and, or, not")
IF_IN_ARITHMETIC = ("an if-expression inside an arithmetic expression needs parentheses, as in Modelica: "
                    "2*(if x > 0 then x else 0)")
#: The when-equations' own refusals.
WHEN_VECTOR = ("a when-equation with a vector of conditions ({c1, c2}) is not in the subset: write one "
               "when-equation per condition")
WHEN_ONE_RELATION = ("a when-condition is one relation in the subset (when h < 0 then): and, or and not are not; "
                     "write one when-equation per relation")
WHEN_EQUALITY = "== and <> are not when-conditions in the subset: use <, <=, > or >= (when h <= 0 then)"
WHEN_NESTED = "when-equations cannot be nested (Modelica forbids it): write them one after the other"
WHEN_IN_IF = ("when-equations inside if-equations are not in the subset: write the when-equation on its own, "
              "outside the if")
DISCRETE_PREFIX = ("a discrete variable is a local of the model in the subset (discrete Real d(start = 0);): "
                   "it cannot also be declared {}")
