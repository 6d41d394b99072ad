"""Layout (c): Dymola's source-code export (``dsmodel.c``: the model function ``equations_`` and its runtime).

Dymola writes the model as one C function, ``equations_``: the translated
equations between section macros (``InitialSection``, ``BoundParameterSection``,
``OutputSection``, ``DynamicsSection``, ``AcceptedSection1``...), each of which
closes the previous section and opens an ``if`` on the instance data ``did_``
and the demand level ``idemand_`` (initialisation, outputs, derivatives,
accepted step, event). Its runtime sits in the same file: ``dsblock_did`` (one
call of the model with its event iteration and homotopy bookkeeping),
``declareNew2_`` (the start values), the instance data. The FMI library
(``fmi2Functions.c``, ``fmiMEFunctions_int.c``, ``util.c``) only calls
``dsblock_did`` through ``util_refresh_cache``.

The adapter interprets dsmodel.c as the build compiles it (the listed
``all.c`` up to its ``#include "dsmodel.c"``, so that the defines it sets
first hold, without the FMI library and CVODE after it) and plays the FMI
library's part, as fmireach drives the binary: the instance of
``fmi2Instantiate`` (see ``_Instance``), the parameters of ``fmi2SetReal``, the
``dsblock_did`` calls of ``fmi2EnterInitializationMode``,
``fmi2ExitInitializationMode`` and ``fmi2NewDiscreteStates`` at t = 0, then, with
states, inputs and time set, the call of ``fmi2GetDerivatives`` in
continuous-time mode, each with the instance fields ``util_refresh_cache``
sets. What initialisation leaves behind (the auxiliaries bound to parameters,
``W_[3] = DP_[0]*(1 + ...)``) is then read by the derivative call, as in the
binary.

During initialisation the states and inputs are symbols of their own
(``x@initialization``). A derivative that still depends on one afterwards (a
parameter computed from start values) is refused, since it would hold for the
start values only. Branches on them are decided at the start values, where
fmireach initialises the binary as well (the runtime compares each input with
the value it kept, to raise input events); the conditions they record concern
the initialisation, not the equations, and are not kept.

A real variable's value reference encodes its array: Dymola's category
``(vr >> 24) & 0xF`` (``dsCategory``: parameter, state, derivative, output,
input, auxiliary) and the index ``vr & 0xFFFFFF``; bits 28-31 carry the demand
level the library computes before reading the variable. A wrong mapping cannot
pass unnoticed: the cross-check compares with the binary.

No runtime call is a builtin here: the runtime functions this path calls have
their source in dsmodel.c (memory marks, delay buffers, thread data, the
remembered guesses behind ``RememberSimple_``) and are interpreted as written.
``SolveScalarLinear*`` and ``AssertModelica`` are macros: the test ``a != 0`` of
the one and the condition of the other are assertion guards (side conditions:
their other side calls ``SolveScalarError``/``AssertModelicaF``) or, over
parameters alone, decided at the parameters' values.
"""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

from fmireach.errors import FMUError
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.interpreter import Interpreter
from fmireach.fmu.extract.values import Expr, Ptr, var

NAME = "dymola"
#: Dymola's value-reference category ((vr >> 24) & 0xF, ``dsCategory``) -> the ``dsblock_did`` array holding it.
CATEGORIES = {1: "DP_", 2: "X_", 3: "F_", 4: "Y_", 5: "U_", 6: "W_"}
#: ``IDemandLevel`` of the FMI library: what a ``dsblock_did`` call is asked to compute.
DEMAND_START, DEMAND_DERIVATIVE, DEMAND_EVENT = 0, 2, 5
#: Calls of ``fmi2NewDiscreteStates`` allowed for the event iteration at initialisation to converge.
EVENT_CALLS = 25
#: The unit the adapter writes beside ``all.c``: its text up to and including ``#include "dsmodel.c"``.
MODEL_UNIT = "fmireach_dsmodel_unit.c"
#: Suffix of the symbols that stand for the states and inputs during initialisation.
INITIAL = "@initialization"
_INCLUDE_DSMODEL = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"dsmodel\.c"[^\n]*\n?', re.MULTILINE)
#: What the adapter runs of dsmodel.c: the model function, the runtime's entry and the parts of instantiation.
_RUNTIME = ("equations_", "dsblock_did", "GetDimensions4", "DYNInitializeDid", "declareNew2_",
            "InitializeDymosimStruct", "SetDymolaOneIteration", "SetDymolaEventOptional")


def detect(texts: dict[str, str]) -> bool:
    """Return whether the sources are Dymola's: a ``dsmodel.c`` whose model sits between the section macros."""
    text = texts.get("dsmodel.c", "")
    return "TranslatedEquations" in text and "EndTranslatedEquations" in text


def translation_units(files: list[Path], info) -> list[Path]:
    """Return the unit holding dsmodel.c as the build compiles it.

    A listed file that includes ``dsmodel.c`` (``all.c``) is cut after that
    include, so every define it sets before (``DYMOLA_STATIC``,
    ``FMU_SOURCE_SINGLE_UNIT``...) holds and the FMI library and CVODE after
    it are not parsed; a listed ``dsmodel.c`` is taken as it is.
    """
    for f in files:
        text = f.read_text(errors="replace")
        match = _INCLUDE_DSMODEL.search(text)
        if match is None:
            continue
        head = text[:match.end()]
        opened = len(re.findall(r"^[ \t]*#[ \t]*if", head, re.MULTILINE))
        closed = len(re.findall(r"^[ \t]*#[ \t]*endif", head, re.MULTILINE))
        unit = f.with_name(MODEL_UNIT)
        # the line directive keeps coordinates in the listed file's own name and numbering
        spelt = str(f.resolve()).replace("\\", "\\\\").replace('"', '\\"')
        unit.write_text(f'#line 1 "{spelt}"\n' + head + "\n#endif\n" * (opened - closed))
        return [unit]
    chosen = [f for f in files if f.name == "dsmodel.c"]
    if not chosen:
        raise FMUError("Dymola layout: no listed source file includes dsmodel.c")
    return chosen


def roots(info) -> set[str]:
    """Return the functions the adapter calls or looks up by name: the parse keeps their bodies and all they reach."""
    return {*_RUNTIME, "setBasicStruct"}


def split(vr: int) -> tuple[str, int]:
    """Return the ``dsblock_did`` array name and the index a Dymola value reference encodes."""
    category, index = (vr >> 24) & 0xF, vr & 0xFFFFFF
    if category not in CATEGORIES:
        raise FMUError(f"Dymola layout: value reference {vr} has category {category}, which holds no real "
                       f"state, derivative, input, output, parameter or auxiliary")
    return CATEGORIES[category], index


class _Instance:
    """The FMI library's component as ``dsblock_did`` sees it: arrays, basic structs, instance data, time.

    Built as ``fmi2Instantiate`` builds it: ``calloc``-ed (zero) arrays sized by
    ``GetDimensions4`` plus one element, zero ``BasicDDymosimStruct`` and
    ``BasicIDymosimStruct``, the instance data from ``DYNInitializeDid`` pointing
    to both, the start values ``declareNew2_`` writes, time 0.
    """

    def __init__(self, interp: Interpreter):
        self.interp = interp
        missing = [f for f in _RUNTIME if f not in interp.program.functions]
        if missing:
            raise FMUError(f"Dymola layout: dsmodel.c defines no {missing[0]} (a Dymola runtime this adapter "
                           "does not know)")
        sizes = [self._cell("dimension", ctype.INT, 0) for _ in range(14)]
        interp.call("GetDimensions4", sizes)
        nx, _, nu, ny, nw, np_, nsp, _, nrel = (self.read(p) for p in sizes[:9])
        self.sizes = {"X_": nx, "F_": nx, "DP_": np_, "U_": nu, "Y_": ny, "W_": nw}
        self.arrays = {name: self._doubles(name, n) for name, n in self.sizes.items()}
        self.crossing = self._doubles("crossingFunctions", 2 * nrel)
        nominal = self._doubles("statesNominal", nx)
        self.strings = Ptr(interp.memory.new("sParameters", ("array", ("ptr", ctype.VOID), nsp + 1), zero=True), (0,))
        self.dstruct = self._struct("dstruct", "BasicDDymosimStruct")
        self.istruct = self._struct("istruct", "BasicIDymosimStruct")
        self.did = self._struct("did", "DYNInstanceData")
        self.icall = self._cell("icall", ctype.INT, 0)
        self.qierr = self._cell("QiErr", ctype.INT, 0)
        self.time = self._cell("time", ctype.DOUBLE, Fraction(0))
        interp.call("DYNInitializeDid", [self.did])
        self.set_field(self.did, "basicD", self.dstruct)
        self.set_field(self.did, "basicI", self.istruct)
        if "setBasicStruct" in interp.program.functions:
            interp.call("setBasicStruct", [self.dstruct, self.istruct])
        a = self.arrays
        interp.call("declareNew2_", [a["X_"], a["F_"], a["DP_"], a["U_"], a["Y_"], a["W_"], nominal, self.strings,
                                     self.qierr, 0, 0])
        if self.read(self.qierr) != 0:
            raise FMUError(f"Dymola layout: declareNew2_ (the start values) reports QiErr = {self.read(self.qierr)}")

    def _cell(self, name: str, t: tuple, value: object) -> Ptr:
        pointer = Ptr(self.interp.memory.new(name, ("array", t, 1)), (0,))
        self.write(pointer, value)
        return pointer

    def _doubles(self, name: str, n: int) -> Ptr:
        return Ptr(self.interp.memory.new(name, ("array", ctype.DOUBLE, n + 1), zero=True), (0,))

    def _struct(self, name: str, tag: str) -> Ptr:
        if tag not in self.interp.types.structs:
            raise FMUError(f"Dymola layout: dsmodel.c defines no struct {tag}")
        return Ptr(self.interp.memory.new(name, ("struct", tag), zero=True), ())

    def read(self, pointer: Ptr) -> object:
        """Return the value ``pointer`` points to."""
        return self.interp.memory.load(pointer.obj, pointer.path)

    def write(self, pointer: Ptr, value: object) -> None:
        """Store ``value`` where ``pointer`` points."""
        self.interp.memory.store(pointer.obj, pointer.path, value)

    def element(self, array: str, index: int, name: str) -> Ptr:
        """Return a pointer to element ``index`` of one of the ``dsblock_did`` arrays, which holds ``name``."""
        if index >= self.sizes[array]:
            raise FMUError(f"Dymola layout: the value reference of {name!r} encodes {array}[{index}], but "
                           f"GetDimensions4 gives {array} {self.sizes[array]} elements")
        return self.arrays[array].offset(index)

    def set_field(self, struct: Ptr, name: str, value: object) -> None:
        """Write ``struct->name``; FMUError when the runtime's struct has no such member."""
        t = self.interp.memory.type_at(struct.obj, struct.path)
        if self.interp.types.field(t, name) is None:
            raise FMUError(f"Dymola layout: {struct.obj.name} (struct {t[1]}) has no member {name}")
        self.interp.memory.store(struct.obj, struct.path + (name,), value)

    def refresh(self, idemand: int, one_iteration: int, caller: str) -> bool:
        """Run ``dsblock_did`` as ``util_refresh_cache`` does; return whether its event iteration converged.

        ``DymolaOneIteration`` is set before and reset after; the iteration has
        converged when the runtime left it at 0.
        """
        interp = self.interp
        interp.call("SetDymolaOneIteration", [self.did, one_iteration])
        self.write(self.qierr, 0)
        a = self.arrays
        interp.call("dsblock_did", [self._cell("idemand", ctype.INT, idemand), self.icall, self.time, a["X_"], 0,
                                    a["U_"], a["DP_"], 0, 0, a["F_"], a["Y_"], a["W_"], self.crossing, self.dstruct,
                                    self.istruct, self.strings, self.did, self.qierr])
        err = self.read(self.qierr)
        # -995 to -990 report events that needed no iteration; the library ignores them
        if err != 0 and not -995 <= err <= -990:
            raise FMUError(f"Dymola layout: dsblock_did reports QiErr = {err} in {caller}")
        converged = interp.memory.load(self.did.obj, ("DymolaOneIteration_var",)) == 0
        interp.call("SetDymolaOneIteration", [self.did, 0])
        return converged

    def initialise(self) -> None:
        """Run the ``dsblock_did`` calls of fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2NewDiscreteStates.

        As ``util_initialize_model`` (``DymolaOneIteration`` 2: one pass, the
        library drives the event iteration), ``util_exit_model_initialization_mode``
        (4), then ``fmi2NewDiscreteStates`` until the iteration converged, as
        fmireach calls it (2 on the first call in event mode, 3 after).
        """
        self.interp.call("InitializeDymosimStruct", [self.dstruct, self.istruct])
        self.interp.call("SetDymolaEventOptional", [self.did, 0])
        self.write(self.icall, DEMAND_START - 1)
        self.refresh(DEMAND_START, 2, "fmi2EnterInitializationMode")
        self.refresh(DEMAND_START, 4, "fmi2ExitInitializationMode")
        one_iteration = 2
        for _ in range(EVENT_CALLS):
            self.write(self.icall, DEMAND_START)
            if self.refresh(DEMAND_EVENT, one_iteration, "fmi2NewDiscreteStates"):
                return
            one_iteration = 3
        raise FMUError(f"Dymola layout: the event iteration at initialisation does not converge in {EVENT_CALLS} "
                       "calls of fmi2NewDiscreteStates")

    def derivatives(self) -> None:
        """Run the ``dsblock_did`` call of ``fmi2GetDerivatives`` after states and inputs were set."""
        self.write(self.icall, DEMAND_START)
        self.refresh(DEMAND_DERIVATIVE, 0, "fmi2GetDerivatives")


def run(interp: Interpreter, info, symbols: list) -> list:
    """Return the derivative values, in state order, of the Dymola-layout model."""
    instance = _Instance(interp)
    placed = {v.name: instance.element(*_place(info, v), v.name) for v in symbols}
    parameters = [name for name, cell in placed.items() if cell.obj is instance.arrays["DP_"].obj]
    for name in parameters:
        instance.write(placed[name], var(name))
    if parameters:
        # what fmi2SetReal does on a changed parameter: the next dsblock_did call sees new parameters
        count = interp.memory.load(instance.istruct.obj, ("mParametersNr",))
        instance.set_field(instance.istruct, "mParametersNr", count + 1)
    varying = [name for name in placed if name not in parameters]
    starts = {}
    for name in varying:
        start = instance.read(placed[name])
        starts[name + INITIAL] = float(start) if isinstance(start, Fraction) else 0.0
        instance.write(placed[name], var(name + INITIAL))
    # branches on the initial values are decided at the start values, where the binary is initialised
    interp.parameters.update(starts)
    instance.initialise()
    for name in starts:
        del interp.parameters[name]
    for name in varying:
        instance.write(placed[name], var(name))
    instance.write(instance.time, var("time"))
    instance.derivatives()
    result = []
    for state in info.states:
        derivative = info.variable(info.derivatives[state])
        value = instance.read(instance.element(*_place(info, derivative, "F_"), derivative.name))
        early = sorted(n for n in value.variables() if n.endswith(INITIAL)) if isinstance(value, Expr) else []
        if early:
            raise FMUError(f"Dymola layout: der({state}) depends on the value of {early[0][:-len(INITIAL)]} "
                           "at initialisation (a parameter computed from start values, fixed=false); the "
                           "equations would hold for the start values only")
        result.append(value)
    # conditions on the initial values were decided at the start values and constrain no state or input
    interp.side_conditions[:] = [(c, w) for c, w in interp.side_conditions
                                 if not any(n.endswith(INITIAL) for n in c.lhs.variables() | c.rhs.variables())]
    return result


def _place(info, variable, expected: str | None = None) -> tuple[str, int]:
    """Return the array and index of ``variable``; FMUError when its category does not fit its role."""
    array, index = split(variable.value_reference)
    if expected is None:
        expected = "X_" if variable.name in info.states else "U_" if variable.name in info.inputs else "DP_"
    if array != expected:
        raise FMUError(f"Dymola layout: the value reference {variable.value_reference} of {variable.name!r} "
                       f"encodes {array}[{index}], not the {expected} array its role needs")
    return array, index
