"""Layout (a): the Modelica Association's Reference FMUs (``config.h``, ``model.c``, ``M(v)``).

The model's own accessors say where each variable lives, so the adapter needs
no knowledge of ``ModelData``: it runs ``setStartValues(comp)``, then
``setFloat64(comp, vr, values, ...)`` (or ``setReal``) once per state, input
and real parameter with the value ``var(name)``, sets ``comp->time`` to
``var("time")`` and runs ``getDerivatives(comp, dx, nx)``; without one,
``calculateValues(comp)`` and ``getFloat64`` of each derivative. The instance
is a lazy object: pointer members (``comp->modelData``) are bound to fresh
objects on first use, in place of the allocation the adapter does not run.
"""

from __future__ import annotations

from fractions import Fraction

from fmireach.errors import FMUError
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.interpreter import Interpreter, Program
from fmireach.fmu.extract.values import Ptr, var

NAME = "reference"
MARKERS = ("calculateValues", "getDerivatives", "setStartValues")


def detect(texts: dict[str, str]) -> bool:
    """Return whether the sources look like the Reference FMUs layout."""
    joined = "\n".join(texts.values())
    return ("calculateValues" in joined or "getDerivatives" in joined) and "setStartValues" in joined


def _instance(interp: Interpreter, fn_name: str) -> Ptr:
    fn = interp.program.functions[fn_name]
    first = fn.decl.type.args.params[0]
    t = interp.types.resolve(first.type)
    if t[0] != "ptr":
        raise FMUError(f"{fn_name}: first parameter is not a pointer to the model instance")
    return Ptr(interp.memory.new("comp", t[1], lazy=True), ())


def _accessor_args(interp: Interpreter, fn_name: str, comp: Ptr, vr: int, values: Ptr) -> list:
    """Return arguments for ``set/getFloat64``-like accessors, matched by parameter type.

    A pointer to reals receives ``values``, a real the value it points to, another
    pointer a fresh index 0, the first integer ``vr`` and any further one 1.
    """
    fn = interp.program.functions[fn_name]
    args: list = [comp]
    ints = 0
    for param in fn.decl.type.args.params[1:]:
        t = interp.types.resolve(param.type)
        if t[0] in ("ptr", "array") and ctype.is_float(t[1]):
            args.append(values)
        elif ctype.is_float(t):
            args.append(interp.memory.load(values.obj, values.path))
        elif t[0] in ("ptr", "array"):
            args.append(Ptr(interp.memory.new("index", t[1]), ()))
            interp.memory.store(args[-1].obj, (), 0)
        else:
            args.append(vr if ints == 0 else 1)
            ints += 1
    return args


def run(interp: Interpreter, info, symbols: list) -> list:
    """Return the derivative values, in state order, of the Reference-layout model."""
    program: Program = interp.program
    setter = program.find("setFloat64") or program.find("setReal")
    derivatives_fn = program.find("getDerivatives")
    if setter is None or (derivatives_fn is None and program.find("calculateValues") is None):
        raise FMUError("Reference FMUs layout: setFloat64/setReal and getDerivatives/calculateValues "
                       "are needed in the sources")
    comp = _instance(interp, setter)
    t = interp.memory.ctypes[comp.obj]
    if t[0] == "struct" and "time" in interp.types.fields(t[1]):
        interp.memory.store(comp.obj, ("time",), var("time"))
    start = program.find("setStartValues")
    if start is not None:
        interp.call(start, [comp])
    for variable in symbols:
        values = Ptr(interp.memory.new("values", ("array", ctype.DOUBLE, 1)), (0,))
        interp.memory.store(values.obj, (0,), var(variable.name))
        interp.call(setter, _accessor_args(interp, setter, comp, variable.value_reference, values))
    n = len(info.states)
    if derivatives_fn is not None:
        dx = Ptr(interp.memory.new("dx", ("array", ctype.DOUBLE, n)), (0,))
        params = program.functions[derivatives_fn].decl.type.args.params
        args = [comp, dx] + [n] * (len(params) - 2)
        interp.call(derivatives_fn, args)
        return [interp.memory.load(dx.obj, (i,)) for i in range(n)]
    interp.call(program.find("calculateValues"), [comp])
    getter = program.find("getFloat64") or program.find("getReal")
    result = []
    for state in info.states:
        vr = info.variable(info.derivatives[state]).value_reference
        out = Ptr(interp.memory.new("values", ("array", ctype.DOUBLE, 1)), (0,))
        interp.memory.store(out.obj, (0,), Fraction(0))
        interp.call(getter, _accessor_args(interp, getter, comp, vr, out))
        result.append(interp.memory.load(out.obj, (0,)))
    return result
