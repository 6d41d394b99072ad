"""Layout (b): OpenModelica's generated C (``<model>_functionODE``, ``eqFunction_N``, ``DATA``).

Values live in ``data->localData[0]->realVars[...]`` (states, derivatives,
algebraics and real inputs, in value-reference order) and parameters in
``data->simulationInfo->realParameter[vr - nVariablesReal]``; time is
``data->localData[0]->timeValue``. The adapter parses only the model's own
translation units (``<model>*.c`` except the FMU wrapper ``<model>_FMU.c``;
the runtime library is not interpreted), runs ``<model>_setupDataStruc``
(sizes), ``<model>_initialLinearSystem`` (the linear systems' ``setA``/``setb``
functions), places the symbols, runs ``<model>_updateBoundParameters``
(parameters bound at initialisation) and ``<model>_functionODE``.

The runtime's entry points are builtins here: ``solve_linear_system`` collects
A and b through the system's own ``setA``/``setb`` and solves symbolically
(``linear.solve``); ``solve_nonlinear_system`` is refused (a nonlinear
algebraic loop); the ``*StreamPrint`` loggers do nothing (``throw*`` are
errors). The library's 1-D tables (``CombiTable1D``, ``CombiTable1Ds``) are
builtins too, in place of the model's own wrappers over ModelicaStandardTables:
the external object's constructor reads the table's literal data (a
``real_array`` of constants, the first column the breakpoints) and
``getTable1DValue`` is the ``table`` node of the column asked for (linear
segments; the end values held or the end segments extended). A table read
from a file, or whose data or options are not constants here, is refused
naming the function.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

from fmireach.errors import ExpressionError, FMUError
from fmireach.expr import nodes as _expr
from fmireach.fmu.extract import linear
from fmireach.fmu.extract.interpreter import Interpreter
from fmireach.fmu.extract.preprocess import where
from fmireach.fmu.extract.values import Aggregate, FuncRef, Opaque, Ptr, Text, as_expr, compare, concrete, is_real, var

NAME = "openmodelica"
#: Relations computed from the values they compare, discrete-time variables opaque
#: (``_continuous_time_mode``, ``_place``): a derivative that reads a discrete-time one is refused by name.
EVENT_STATE_OPAQUE = True


def detect(texts: dict[str, str]) -> bool:
    """Return whether the sources look like OpenModelica's generated code."""
    joined = "\n".join(texts.values())
    return "_functionODE" in joined and "localData" in joined


def _identifier(info) -> str:
    return info.model_identifier


def translation_units(files: list[Path], info) -> list[Path]:
    """Return the model's own files: ``<model>*.c`` without the FMU wrapper."""
    ident = _identifier(info)
    chosen = [f for f in files if f.name.startswith(ident) and not f.name.endswith("_FMU.c")]
    return chosen or files


def roots(info) -> set[str]:
    """Return the functions the adapter calls or looks up by name: the parse keeps their bodies and all they reach."""
    ident = _identifier(info)
    return {f"{ident}_{name}" for name in ("setupDataStruc", "initialLinearSystem", "updateBoundParameters",
                                           "functionODE")}


def _member(interp: Interpreter, pointer: Ptr, *fields: str) -> object:
    """Return ``pointer->f1->f2...`` (lazy pointers bound on the way)."""
    value: object = pointer
    for name in fields:
        if not isinstance(value, Ptr):
            raise FMUError(f"OpenModelica layout: cannot follow ->{name} (not a pointer)")
        value = interp.memory.load(value.obj, value.path + (name,))
    return value


def _slot(interp: Interpreter, pointer: Ptr, *fields: str) -> tuple:
    """Return the (object, path) of ``pointer->f1->...->fn`` as an lvalue."""
    base = _member(interp, pointer, *fields[:-1]) if len(fields) > 1 else pointer
    return base.obj, base.path + (fields[-1],)


def _solve_linear_system(interp: Interpreter, args: list, node) -> int:
    data, thread, number, aux = args[0], args[1], args[2], args[3]
    systems = _member(interp, data, "simulationInfo", "linearSystemData")
    system = systems.offset(number)
    size = _member(interp, system, "size")
    set_a, set_b = _member(interp, system, "setA"), _member(interp, system, "setb")
    if not isinstance(size, int) or not isinstance(set_a, FuncRef) or not isinstance(set_b, FuncRef):
        raise interp.refuse(f"linear system {number} is not set up by <model>_initialLinearSystem", node)
    collected = {"A": [[0] * size for _ in range(size)], "b": [0] * size}
    interp.linear_systems[(system.obj, system.path)] = collected
    interp.memory.store(system.obj, system.path + ("setAElement",), FuncRef("fmireach_set_a_element"))
    interp.memory.store(system.obj, system.path + ("setBElement",), FuncRef("fmireach_set_b_element"))
    interp.call(set_a.name, [data, thread, system], node)
    interp.call(set_b.name, [data, thread, system], node)
    try:
        x = linear.solve(collected["A"], collected["b"], lambda c: interp.require(c, node))
    except ZeroDivisionError as exc:
        raise interp.refuse(f"linear system {number}: {exc}", node) from None
    for i, value in enumerate(x):
        interp.memory.store(aux.obj, aux.offset(i).path, value)
    return 0


def _collector(interp: Interpreter, system: object, node) -> dict:
    if not isinstance(system, Ptr) or (system.obj, system.path) not in interp.linear_systems:
        raise interp.refuse("setAElement/setBElement outside solve_linear_system", node)
    return interp.linear_systems[(system.obj, system.path)]


def _set_a_element(interp: Interpreter, args: list, node) -> None:
    row, col, value, system = args[0], args[1], args[2], args[4]
    _collector(interp, system, node)["A"][row][col] = value


def _set_b_element(interp: Interpreter, args: list, node) -> None:
    row, value, system = args[0], args[1], args[2]
    _collector(interp, system, node)["b"][row] = value


def _solve_nonlinear_system(interp: Interpreter, args: list, node) -> int:
    number = args[2] if len(args) > 2 else "?"
    raise interp.refuse(f"nonlinear algebraic loop (system {number}, solve_nonlinear_system) cannot be "
                        "extracted", node)


def _quiet(interp: Interpreter, args: list, node) -> int:
    return 0


#: Runtime calls that only log, time or register resources: nothing a derivative reads.
_BOOKKEEPING = ("infoStreamPrint", "warningStreamPrint", "debugStreamPrint", "rt_tick", "rt_accumulate",
                "OpenModelica_updateUriMapping", "GC_asprintf")
#: The runtime's relation functions (``model_help.h``), by the C operator they compute.
_RELATIONS = {"Less": "<", "LessEq": "<=", "Greater": ">", "GreaterEq": ">="}


def _relation(op: str):
    """Return the builtin of a runtime relation: ``a op b``, exact on constants, symbolic otherwise.

    The zero-crossing forms (``LessZC(a, b, direction)``) differ from the plain
    ones only within the runtime's hysteresis of the boundary, where an event
    is due; the relation itself is ``a op b``.
    """
    def run(interp: Interpreter, args: list, node) -> object:
        a, b = args[0], args[1]
        for value in (a, b):
            if isinstance(value, Opaque):
                return value
            if not is_real(value) and not isinstance(value, int):
                raise interp.refuse(f"relation {op} of a non-real value ({type(value).__name__})", node)
        return compare(op, a, b)
    return run


#: OpenModelica's checked division helpers: (name, index of the dividend, index of the divisor).
_DIVISIONS = (("__OMC_DIV_SIM", 1, 2),)


def _division(dividend: int, divisor: int):
    """Return the builtin of a checked division: ``a / b`` where ``b != 0`` (a side condition).

    The runtime's helper divides when ``b != 0`` and otherwise reports the
    error (or, at initialisation, returns 0 for 0/0); its ``valid_number``
    check of the quotient is about floating-point overflow, which the real
    quotient of the extracted equations does not have (the cross-check
    compares with the binary's floats).
    """
    def run(interp: Interpreter, args: list, node) -> object:
        # the helper's parameters are doubles: an integer argument divides as a real
        a, b = (Fraction(v) if isinstance(v, int) else v for v in (args[dividend], args[divisor]))
        return interp.binary("/", a, b, node)
    return run


#: The library's table functions the adapter gives meaning to (the model defines them over ModelicaStandardTables).
TABLE_CONSTRUCTOR = "omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor"
TABLE_VALUES = tuple(f"omc_Modelica_Blocks_Tables_Internal_getTable1DValue{suffix}"
                     for suffix in ("", "NoDer", "NoDer2"))
#: Modelica.Blocks.Types.Extrapolation by number, as tables: HoldLastPoint, LastTwoPoints.
_EXTRAPOLATION = {1: "hold", 2: "linear"}
#: Modelica.Blocks.Types.Smoothness.LinearSegments: the only interpolation a table node is.
_LINEAR_SEGMENTS = 1


def _array_create(interp: Interpreter, args: list, node) -> None:
    """``integer_array_create(&a, data, ndims, dims...)`` (and ``real_array_create``): the array's fields."""
    dest, data, ndims = args[0], args[1], args[2]
    if not isinstance(dest, Ptr) or not isinstance(ndims, int):
        raise interp.refuse("an array created from values not known here", node)
    sizes = interp.memory.new(f"dims@{where_of(interp, node)}", ("array", ("int", 8, True), ndims), zero=True)
    for i, size in enumerate(args[3:3 + ndims]):
        interp.memory.store(sizes, (i,), size)
    interp.memory.store(dest.obj, dest.path + ("ndims",), ndims)
    interp.memory.store(dest.obj, dest.path + ("dim_size",), Ptr(sizes, (0,)))
    interp.memory.store(dest.obj, dest.path + ("data",), data)
    return None


def where_of(interp: Interpreter, node) -> str:
    """Return the file:line of ``node`` (or of the node being interpreted), to name objects made there."""
    return where(node or interp.node)


def _array(interp: Interpreter, value: object, what: str, node) -> tuple[list[int], list]:
    """Return the dimensions and the elements (row-major) of a runtime array passed by value."""
    cells = dict(value.cells) if isinstance(value, Aggregate) else {}
    ndims, sizes, data = (concrete(cells.get((f,))) for f in ("ndims", "dim_size", "data"))
    if not isinstance(ndims, int) or not isinstance(sizes, Ptr) or not isinstance(data, Ptr):
        raise interp.refuse(f"{TABLE_CONSTRUCTOR}: the {what} is not an array known here", node)
    dims = [concrete(interp.memory.load(sizes.obj, sizes.offset(i).path)) for i in range(ndims)]
    if not all(isinstance(d, int) for d in dims):
        raise interp.refuse(f"{TABLE_CONSTRUCTOR}: the {what}'s size is not known here", node)
    count = 1
    for d in dims:
        count *= d
    return dims, [concrete(interp.memory.load(data.obj, data.offset(k).path)) for k in range(count)]


def _tables():
    """Return the builtins of the table constructor and lookups, sharing the tables constructed."""
    tables: dict = {}

    def construct(interp: Interpreter, args: list, node) -> Ptr:
        file_name, table, columns, smoothness, extrapolation = (concrete(a) for a in args[2:7])
        if not isinstance(file_name, Text) or file_name.value not in ("NoName", ""):
            spelt = f"the file {file_name.value!r}" if isinstance(file_name, Text) else "a file"
            raise interp.refuse(f"{TABLE_CONSTRUCTOR}: the table is read from {spelt} at run time; only tables "
                                "with literal data are extracted", node)
        if smoothness != _LINEAR_SEGMENTS or extrapolation not in _EXTRAPOLATION:
            raise interp.refuse(f"{TABLE_CONSTRUCTOR}: smoothness {smoothness!r}, extrapolation {extrapolation!r}: "
                                "only linear segments, held or linearly extended ends are tables here", node)
        dims, data = _array(interp, table, "table", node)
        _, picked = _array(interp, columns, "columns", node)
        if len(dims) != 2 or dims[1] < 2 or not all(isinstance(v, (int, Fraction)) for v in data) or \
                not all(isinstance(c, int) and 2 <= c <= dims[1] for c in picked):
            raise interp.refuse(f"{TABLE_CONSTRUCTOR}: the table's data are not constants here (a {dims} matrix "
                                f"of literals, columns {picked} among its value columns, are needed)", node)
        rows, width = dims
        xs = [data[r * width] for r in range(rows)]
        try:
            made = [_expr.make_table(xs, [data[r * width + c - 1] for r in range(rows)], _EXTRAPOLATION[extrapolation])
                    for c in picked]
        except ExpressionError as exc:
            raise interp.refuse(f"{TABLE_CONSTRUCTOR}: {exc}", node) from None
        handle = interp.memory.new(f"table@{where_of(interp, node)}", None)
        tables[handle] = made
        return Ptr(handle, ())

    def lookup(name: str):
        def value(interp: Interpreter, args: list, node) -> object:
            handle, column, u = concrete(args[1]), concrete(args[2]), concrete(args[3])
            if not isinstance(handle, Ptr) or handle.obj not in tables:
                raise interp.refuse(f"{name}: a table not constructed from literal data here", node)
            made = tables[handle.obj]
            if not isinstance(column, int) or not 1 <= column <= len(made):
                raise interp.refuse(f"{name}: column {column!r} of a table with {len(made)}", node)
            if isinstance(u, Opaque):
                return u
            return concrete(_expr.table(as_expr(Fraction(u) if isinstance(u, int) else u), made[column - 1]))
        return value

    return {TABLE_CONSTRUCTOR: construct, **{name: lookup(name) for name in TABLE_VALUES}}


def builtins() -> dict:
    """Return the OpenModelica runtime functions the adapter gives meaning to."""
    table = {"solve_linear_system": _solve_linear_system, "solve_nonlinear_system": _solve_nonlinear_system,
             "fmireach_set_a_element": _set_a_element, "fmireach_set_b_element": _set_b_element,
             "integer_array_create": _array_create, "real_array_create": _array_create}
    table.update(_tables())
    table.update({name: _division(a, b) for name, a, b in _DIVISIONS})
    table.update({name: _relation(op) for name, op in _RELATIONS.items()})
    table.update({name + "ZC": _relation(op) for name, op in _RELATIONS.items()})
    table.update({name: _quiet for name in _BOOKKEEPING})
    return table


def _continuous_time_mode(interp: Interpreter, data: Ptr) -> None:
    """Set the run-time flags of ``fmi2GetDerivatives`` after initialisation, relations read as they are decided.

    Not initialising (``initial()`` false), no logging streams, division by
    zero an error. In continuous-time mode a relation reads its value of the
    last event (``relationsPre``); the adapter runs the model as in an event
    iteration instead (``discreteCall``), where each relation is computed from
    the current values: the value the model has at the current point once an
    event update there has decided its relations. A relation over states or
    inputs is then the comparison itself and a branch on it an ``ite`` (the
    gate compares after the binary's event update); one over parameters is
    decided for them; one over time and parameters is decided at the start,
    and its side condition says until when the model keeps that branch: a time
    event ends the interval the equations are valid on.
    """
    info = _member(interp, data, "simulationInfo")
    fields = interp.types.fields(interp.memory.type_at(info.obj, info.path)[1])
    for flag in ("initial", "solveContinuous", "noThrowDivZero", "noThrowAsserts"):
        if flag in fields:
            interp.memory.store(info.obj, info.path + (flag,), 0)
    if "discreteCall" in fields:
        interp.memory.store(info.obj, info.path + ("discreteCall",), 1)
    interp.define_global("useStream", zero=True)
    count = _member(interp, data, "modelData", "nRelations")
    for name in ("relationsPre", "storedRelations"):
        if name not in fields:
            continue
        cells = _member(interp, data, "simulationInfo", name)
        for i in range(count if isinstance(count, int) else 0):
            cell = cells.offset(i)
            interp.memory.store(cell.obj, cell.path, Opaque(
                f"relation {i} as decided at the last event (data->simulationInfo->{name}[{i}])"))


def _place(interp: Interpreter, info, data: Ptr, current: Ptr, symbols: list) -> None:
    """Store each variable where the generated code reads it: symbols, start values, or opaque values.

    OpenModelica numbers value references per type, variables first, then
    parameters (``realVars[vr]`` / ``realParameter[vr - nVariablesReal]``, the
    same for integers, enumerations and booleans). States, real inputs and real
    parameters are symbols; integer, enumeration and boolean parameters take their start values
    (structural: they fix array sizes and branches, and the binary uses the
    same); discrete-time variables change at events and are opaque.
    """
    arrays = {"Real": ("realVars", "realParameter", "nVariablesReal"),
              "Integer": ("integerVars", "integerParameter", "nVariablesInteger"),
              "Boolean": ("booleanVars", "booleanParameter", "nVariablesBoolean")}
    arrays["Enumeration"] = arrays["Integer"]
    symbolic = {v.name for v in symbols}
    for variable in info.variables:
        kind = "Real" if variable.is_real else variable.type if variable.type in arrays else None
        if kind is None:
            continue
        values, parameters, size = arrays[kind]
        n = _member(interp, data, "modelData", size)
        if not isinstance(n, int):
            continue
        vr = variable.value_reference
        if vr < n:
            base, index = _member(interp, current, values), vr
        else:
            base, index = _member(interp, data, "simulationInfo", parameters), vr - n
        cell = base.offset(index)
        if variable.name in symbolic:
            value = var(variable.name)
        elif variable.causality in ("parameter", "calculatedParameter") and kind != "Real":
            if variable.start is None:
                continue
            value = int(variable.start)
        elif variable.variability == "discrete" and variable.causality != "input":
            value = Opaque(f"the discrete-time variable {variable.name!r} (it changes at events; only "
                           "continuous models can be verified)")
        else:
            continue
        interp.memory.store(cell.obj, cell.path, value)


def run(interp: Interpreter, info, symbols: list) -> list:
    """Return the derivative values, in state order, of the OpenModelica-layout model."""
    program = interp.program
    ident = _identifier(info)
    ode = program.functions.get(f"{ident}_functionODE")
    if ode is None:
        raise FMUError(f"OpenModelica layout: no {ident}_functionODE in the sources")
    interp.builtins.update(builtins())
    interp.overrides.update(name for name, _, _ in _DIVISIONS)
    interp.overrides.update((TABLE_CONSTRUCTOR, *TABLE_VALUES))
    params = ode.decl.type.args.params
    data_type = interp.types.resolve(params[0].type)
    thread_type = interp.types.resolve(params[1].type)
    data = Ptr(interp.memory.new("data", data_type[1], lazy=True), ())
    thread = Ptr(interp.memory.new("threadData", thread_type[1], lazy=True), ())
    setup = program.functions.get(f"{ident}_setupDataStruc")
    if setup is not None:
        interp.call(f"{ident}_setupDataStruc", [data, thread])
    n_reals = _member(interp, data, "modelData", "nVariablesReal")
    if not isinstance(n_reals, int):
        raise FMUError(f"OpenModelica layout: data->modelData->nVariablesReal is not set by {ident}_setupDataStruc")
    if f"{ident}_initialLinearSystem" in program.functions:
        systems = _member(interp, data, "simulationInfo", "linearSystemData")
        count = _member(interp, data, "modelData", "nLinearSystems")
        interp.call(f"{ident}_initialLinearSystem", [count if isinstance(count, int) else 0, systems])
    _continuous_time_mode(interp, data)
    local = _member(interp, data, "localData")
    current = interp.memory.load(local.obj, local.path)
    interp.memory.store(*_slot(interp, current, "timeValue"), var("time"))
    _place(interp, info, data, current, symbols)
    if f"{ident}_updateBoundParameters" in program.functions:
        interp.call(f"{ident}_updateBoundParameters", [data, thread])
    interp.call(f"{ident}_functionODE", [data, thread])
    reals = _member(interp, current, "realVars")
    result = []
    for state in info.states:
        vr = info.variable(info.derivatives[state]).value_reference
        cell = reals.offset(vr)
        result.append(interp.memory.load(cell.obj, cell.path))
    return result
