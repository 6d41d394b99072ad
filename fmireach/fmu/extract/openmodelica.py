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
errors).
"""

from __future__ import annotations

from pathlib import Path

from fmireach.errors import FMUError
from fmireach.fmu.extract import linear
from fmireach.fmu.extract.interpreter import Interpreter
from fmireach.fmu.extract.values import FuncRef, Ptr, var

NAME = "openmodelica"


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


def builtins() -> dict:
    """Return the OpenModelica runtime functions the adapter gives meaning to."""
    table = {"solve_linear_system": _solve_linear_system, "solve_nonlinear_system": _solve_nonlinear_system,
             "fmireach_set_a_element": _set_a_element, "fmireach_set_b_element": _set_b_element}
    table.update({name: _quiet for name in ("infoStreamPrint", "warningStreamPrint", "debugStreamPrint",
                                            "rt_tick", "rt_accumulate")})
    return table


def run(interp: Interpreter, info, symbols: list) -> list:
    """Return the derivative values, in state order, of the OpenModelica-layout model."""
    program = interp.program
    ident = _identifier(info)
    ode = program.functions.get(f"{ident}_functionODE")
    if ode is None:
        raise FMUError(f"OpenModelica layout: no {ident}_functionODE in the sources")
    interp.builtins.update(builtins())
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
    local = _member(interp, data, "localData")
    current = interp.memory.load(local.obj, local.path)
    interp.memory.store(*_slot(interp, current, "timeValue"), var("time"))
    reals = _member(interp, current, "realVars")
    parameters = _member(interp, data, "simulationInfo", "realParameter")
    for variable in symbols:
        vr = variable.value_reference
        target = reals.offset(vr) if vr < n_reals else parameters.offset(vr - n_reals)
        interp.memory.store(target.obj, target.path, var(variable.name))
    if f"{ident}_updateBoundParameters" in program.functions:
        interp.call(f"{ident}_updateBoundParameters", [data, thread])
    interp.call(f"{ident}_functionODE", [data, thread])
    result = []
    for state in info.states:
        vr = info.variable(info.derivatives[state]).value_reference
        cell = reals.offset(vr)
        result.append(interp.memory.load(cell.obj, cell.path))
    return result

