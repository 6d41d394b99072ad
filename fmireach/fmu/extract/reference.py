"""Layout (a): the Modelica Association's Reference FMUs (``all.c``, ``config.h``, ``model.c``, ``M(v)``).

The build compiles one file, ``all.c``, which includes the FMI layer
(``fmi2Functions.c`` or ``fmi3Functions.c``), the model (``model.c``) and
``cosimulation.c`` (``createModelInstance``, the integrator). The adapter drives
the model the way an importer does through those FMI functions in model
exchange:

1. instantiate: the FMU's own ``fmi3InstantiateModelExchange`` or
   ``fmi2Instantiate`` when the sources define it, called with the model
   description's instantiation token and the adapter's callbacks (a logger
   that does nothing and, for FMI 2, ``calloc``/``free`` as
   ``allocateMemory``/``freeMemory``). It allocates the instance and its
   ``ModelData``, sets what a fresh instance holds (interface type, state,
   time...) and runs ``setStartValues``. Without it the instance is a lazy
   object given the fields a Reference instantiate sets (``type``
   ModelExchange, ``state`` Instantiated, ``time`` 0, ``isDirtyValues``), its
   pointer members (``comp->modelData``) bound to fresh objects on first use,
   and ``setStartValues`` is run on it.
2. set: ``setFloat64(comp, vr, values, nValues, &index)`` (or ``setReal``),
   the function ``fmi3SetFloat64``/``fmi2SetReal`` runs for each value
   reference, once per real parameter, input and state with the value
   ``var(name)``, in the Instantiated state where all of them may be set; then
   ``isDirtyValues`` as those setters leave it.
3. continuous-time mode: ``state`` ContinuousTimeMode and ``time``
   ``var("time")``, the fields initialisation, ``fmi*EnterContinuousTimeMode``
   and ``fmi*SetTime`` set.
4. derivatives: ``getDerivatives(comp, dx, nx)``, what ``fmi2GetDerivatives``
   and ``fmi3GetContinuousStateDerivatives`` run; without it,
   ``calculateValues(comp)`` and ``getFloat64`` of each derivative.

The FMI layer's setters and getters themselves are not run: around the
model's functions they only check their arguments and the call sequence.
"""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

from fmireach.errors import FMUError
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.interpreter import Interpreter, Program
from fmireach.fmu.extract.values import FuncRef, Opaque, Ptr, Text, var

NAME = "reference"
#: Instance name and resource location the adapter instantiates with.
INSTANCE_NAME = "fmireach"
RESOURCES = ""

_QUOTED_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.MULTILINE)
#: Callbacks of the importer the adapter plays, by the names its function pointers carry.
_LOGGER, _ALLOCATE, _FREE = "fmireach_logger", "fmireach_allocate_memory", "fmireach_free_memory"


def detect(texts: dict[str, str]) -> bool:
    """Return whether the sources look like the Reference FMUs layout."""
    joined = "\n".join(texts.values())
    return ("calculateValues" in joined or "getDerivatives" in joined) and "setStartValues" in joined


def translation_units(files: list[Path], info) -> list[Path]:
    """Return the listed sources the build compiles on their own (``all.c``; not the files it includes)."""
    included = {Path(name).name for f in files for name in _QUOTED_INCLUDE.findall(f.read_text(errors="replace"))}
    return [f for f in files if f.name not in included] or files


# -- the C library and the importer's callbacks, as far as instantiation needs them ---------------

def _strcmp(interp, args, node):
    a, b = args[0], args[1]
    if isinstance(a, Text) and isinstance(b, Text):
        return (a.value > b.value) - (a.value < b.value)
    return Opaque("comparison of strings not known here")


def _strdup(interp, args, node):
    # Strings never hold model reals: the copy is the string itself.
    return args[0]


def _nothing(interp, args, node):
    return None


def _allocate(interp, args, node):
    return interp.builtins["calloc"](interp, args, node)


def _environment(interp: Interpreter) -> None:
    """Add the string functions and the importer's callbacks to the interpreter's builtins."""
    for name, fn in (("strcmp", _strcmp), ("strdup", _strdup), (_LOGGER, _nothing), (_ALLOCATE, _allocate),
                     (_FREE, _nothing)):
        interp.builtins.setdefault(name, fn)


# -- the instance ------------------------------------------------------------------------------

def _instance_fields(interp: Interpreter, fn_name: str) -> tuple[tuple, dict]:
    """Return the instance type (the pointee of ``fn_name``'s first parameter) and its fields."""
    fn = interp.program.functions[fn_name]
    t = interp.types.resolve(fn.decl.type.args.params[0].type)
    if t[0] != "ptr":
        raise FMUError(f"{fn_name}: first parameter is not a pointer to the model instance")
    return t[1], interp.types.fields(t[1][1]) if t[1][0] == "struct" else {}


def _enumerator(interp: Interpreter, *names: str) -> int | None:
    """Return the value of the first enumerator of ``names`` the sources define, else None."""
    for name in names:
        if name in interp.program.enumerators:
            return interp.lookup(name, None)
    return None


def _set_field(interp: Interpreter, comp: Ptr, fields: dict, name: str, value: object) -> None:
    """Store ``value`` in the instance field ``name``, when the instance has it and the value is known."""
    if name in fields and value is not None:
        interp.memory.store(comp.obj, comp.path + (name,), value)


def _instantiate(interp: Interpreter, info, instance_type: tuple, fields: dict) -> Ptr:
    """Return the instance created by the FMU's own model-exchange instantiate, else a lazy one."""
    program: Program = interp.program
    fmi3 = info.fmi_version.startswith("3")
    name = program.find("fmi3InstantiateModelExchange" if fmi3 else "fmi2Instantiate")
    if name is None:
        comp = Ptr(interp.memory.new("comp", instance_type, lazy=True), ())
        _set_field(interp, comp, fields, "type", _enumerator(interp, "ModelExchange"))
        _set_field(interp, comp, fields, "state", _enumerator(interp, "Instantiated", "modelInstantiated"))
        _set_field(interp, comp, fields, "time", Fraction(0))
        _set_field(interp, comp, fields, "isDirtyValues", 1)
        start = program.find("setStartValues")
        if start is not None:
            interp.call(start, [comp])
        return comp
    token, resources = Text(info.guid), Text(RESOURCES)
    if fmi3:
        args = [Text(INSTANCE_NAME), token, resources, 0, 0, 0, FuncRef(_LOGGER)]
    else:
        args = [Text(INSTANCE_NAME), 0, token, resources, _callbacks(interp, name), 0, 0]  # 0: fmi2ModelExchange
    comp = interp.call(name, args)
    if not isinstance(comp, Ptr):
        returned = "NULL" if comp in (0, None) else repr(comp)
        raise FMUError(f"{name} created no instance (it returned {returned}): does the sources' instantiation "
                       "token match the model description's?")
    return comp


def _callbacks(interp: Interpreter, instantiate: str) -> Ptr:
    """Return a pointer to the ``fmi2CallbackFunctions`` the FMI 2 instantiate receives."""
    params = interp.program.functions[instantiate].decl.type.args.params
    t = interp.types.resolve(params[4].type)
    target = t[1] if t[0] == "ptr" else None
    callbacks = interp.memory.new("functions", target, zero=True)
    fields = interp.types.fields(target[1]) if target is not None and target[0] == "struct" else {}
    for field, callback in (("logger", _LOGGER), ("allocateMemory", _ALLOCATE), ("freeMemory", _FREE)):
        if field in fields:
            interp.memory.store(callbacks, (field,), FuncRef(callback))
    return Ptr(callbacks, ())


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
    _environment(interp)
    instance_type, fields = _instance_fields(interp, setter)
    comp = _instantiate(interp, info, instance_type, fields)
    for variable in symbols:
        values = Ptr(interp.memory.new("values", ("array", ctype.DOUBLE, 1)), (0,))
        interp.memory.store(values.obj, (0,), var(variable.name))
        interp.call(setter, _accessor_args(interp, setter, comp, variable.value_reference, values))
    _set_field(interp, comp, fields, "isDirtyValues", 1)
    _set_field(interp, comp, fields, "state", _enumerator(interp, "ContinuousTimeMode", "modelContinuousTimeMode"))
    _set_field(interp, comp, fields, "time", var("time"))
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
