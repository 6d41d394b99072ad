"""Layout (c): Dymola's ``dsmodel.c`` (one translation unit, ``equations_`` over arrays ``X_ F_ U_ DP_ W_``).

A real variable's value reference encodes its array: the category is
``vr >> 24`` and the element ``vr & 0xFFFFFF``. The categories are those of
Dymola's FMUs as far as this adapter knows them (``CATEGORIES``); a wrong
mapping cannot pass unnoticed, since the cross-check compares with the binary.
The adapter binds the arrays and ``Time_`` by the parameter names of the
equations function, fills ``X_``, ``U_`` and ``DP_`` with the symbols, runs it
and reads ``F_``. Dymola's guarded division (``divmacro``, a ternary whose
other side reports an error) records its divisor as a side condition.
"""

from __future__ import annotations

from fmireach.errors import FMUError
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.interpreter import Interpreter
from fmireach.fmu.extract.values import Ptr, var

NAME = "dymola"
#: Value-reference category (vr >> 24) -> array name.
CATEGORIES = {1: "DP_", 2: "X_", 20: "Y_", 21: "U_", 35: "F_", 54: "W_"}
_ENTRIES = ("equations_", "dsblock_")


def detect(texts: dict[str, str]) -> bool:
    """Return whether the sources look like Dymola's generated code."""
    joined = "\n".join(texts.values())
    return "dsmodel.c" in texts or ("equations_" in joined and "DP_" in joined and "X_" in joined)


def translation_units(files, info):
    """Return ``dsmodel.c`` when present (everything is in that one unit), else all files."""
    chosen = [f for f in files if f.name == "dsmodel.c"]
    return chosen or files


def split(vr: int) -> tuple[str, int]:
    """Return the array name and the index a Dymola value reference encodes."""
    category, index = vr >> 24, vr & 0xFFFFFF
    if category not in CATEGORIES:
        raise FMUError(f"Dymola layout: value reference {vr} has unknown category {category}")
    return CATEGORIES[category], index


def run(interp: Interpreter, info, symbols: list) -> list:
    """Return the derivative values, in state order, of the Dymola-layout model."""
    program = interp.program
    entry = next((program.find(e) for e in _ENTRIES if program.find(e)), None)
    if entry is None:
        raise FMUError("Dymola layout: no equations_ function in dsmodel.c")
    arrays = {name: Ptr(interp.memory.new(name, ("array", ctype.DOUBLE, None)), (0,))
              for name in CATEGORIES.values()}
    for variable in symbols:
        name, index = split(variable.value_reference)
        interp.memory.store(arrays[name].obj, (index,), var(variable.name))
    args = []
    for param in program.functions[entry].decl.type.args.params:
        if param.name in arrays:
            args.append(arrays[param.name])
        elif param.name in ("Time_", "time", "Time"):
            args.append(var("time"))
        else:
            raise FMUError(f"Dymola layout: cannot bind parameter {param.name!r} of {entry}")
    interp.call(entry, args)
    result = []
    for state in info.states:
        name, index = split(info.variable(info.derivatives[state]).value_reference)
        result.append(interp.memory.load(arrays[name].obj, (index,)))
    return result
