"""The subset's refusals: one message for each Modelica construct outside it, by the word that opens it.

docs/modelica.md shows each one with its message.
"""

ENCLOSURES = "set-valued enclosures, which the verifier does not compute yet"
_EVENTS = "the verifier handles continuous plants only"
FLATTEN = ("export a flattened model of Real variables, or the tool's own FMU (fmireach extracts OpenModelica's "
           "and Dymola's)")
ARRAYS = "arrays are not in the subset: declare one Real per element (x1, x2, ...)"
#: Messages by the word that opens the construct.
OUTSIDE = {
    "if": f"if-expressions are not in the subset yet: their branches need {ENCLOSURES}",
    "when": f"when-equations (events) are not in the subset: {_EVENTS}",
    "algorithm": "algorithm sections are not in the subset: write the assignments as equations 'y = ...;'",
    "initial": "initial equations are not in the subset: give start values (Real x(start = 1.0))",
    "for": "for-loops are not in the subset: write one equation per element",
    "while": "while-loops are not in the subset: write the equations out",
    "connect": f"connect() / components of other classes are not in the subset: {FLATTEN}",
    "extends": f"extends is not in the subset: copy the base class's declarations and equations in, or {FLATTEN}",
    "discrete": f"discrete variables are not in the subset: {_EVENTS}",
    "function": "functions are not in the subset: write the function's body into the equations",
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
OUTSIDE_FUNCTIONS = {name: f"{name}() is not in the subset: {_EVENTS}"
                     for name in ("pre", "edge", "change", "sample", "initial", "terminal", "reinit")}
OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset yet: non-smooth functions need {ENCLOSURES}"
                          for name in ("abs", "sign", "min", "max", "floor", "ceil", "integer", "mod", "rem", "div")})
OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset: remove it (a specification states what must hold)"
                          for name in ("assert", "terminate")})
RELATION = (f"relations and Boolean expressions are not in the subset yet: they serve branches (if-expressions), "
            f"which need {ENCLOSURES}")
