"""``extract_hybrid``: the hybrid automaton of a source-code FMU with events, or a refusal naming why.

The FMU's own FMI 2 model-exchange functions are interpreted the way an
importer calls them (``fmi2Instantiate``, ``fmi2SetReal``, initialisation,
``fmi2NewDiscreteStates`` until ``newDiscreteStatesNeeded`` is false,
``fmi2EnterContinuousTimeMode``, ``fmi2SetTime``, ``fmi2SetContinuousStates``,
``fmi2GetDerivatives``, ``fmi2GetEventIndicators``, ``fmi2EnterEventMode``,
``fmi2GetContinuousStates``): the layout of the model behind them (the FMU
SDK's ``fmuTemplate.c`` with ``getEventIndicator``/``eventUpdate``, the
Reference FMUs' ``fmi2Functions.c`` with ``getEventIndicators``/``eventUpdate``)
does not matter as long as the sources define those functions.

A *mode* is what the instance's memory holds, outside the states, inputs and
time, when the importer has left an event (or the initialisation) and set
the states: the cells every later call can read (the instance and what it
points to, the globals). Cells that hold a value computed from the states
or inputs before the event (the FMU SDK's ``prevV``) are unknown in the new
mode: a derivative, indicator or branch that reads one before writing it is
refused by name. A mode also carries the domain each indicator keeps in it
(its invariant: z > 0 or z <= 0, decided at every entry into the mode), so
modes that differ only there are distinct. Modes are explored from the
initial one: in each, the right-hand side and the indicators are read with
states, inputs and time symbolic, and for each indicator the event update of
the crossing out of its domain (of both crossings where the domain is not
known) is run on symbolic pre-event values. Its branches are decided as
follows (``crossing`` below):

- a comparison over parameters alone: decided at their values, as always;
- one whose truth on the crossing's surface ``z = 0`` stays the same on the
  whole side past it where the importer locates the event (``h <= 0`` at a
  falling ``z = h``; ``h > 0`` at a falling ``z = h + 1e-14``): decided;
- one that reads none of the indicator's variables (``v < 1e-3`` at ``z = h``):
  the update splits into two transitions guarded by the condition and its
  negation, at most ``MAX_PATHS`` per crossing;
- anything else (``h < 0`` at ``z = h``: false on the surface, true just past
  it; ``h > 0`` at a rising ``z = h + 1e-14``: false on the surface, true from
  1e-14 past it) is refused naming the condition and its file:line.

A refusal concerns one crossing of one mode (``RefusedCrossing``): whether the
flow ever crosses there is not the extraction's to say (the Reference ball,
once below the floor, would rise through it only if thrown up from there), so
the rest of the automaton is kept, and an analysis that may reach the crossing
stops with the reason.

During the initialisation the states and inputs are symbolic too, and a
branch on them is decided at their start values; the condition that held is
kept in ``initial_conditions`` (the initial mode is the model's wherever they
hold). Time events (``nextEventTimeDefined``) and terminations are refused;
so is an event iteration that has not ended after ``MAX_EVENT_ITERATIONS``
calls of ``fmi2NewDiscreteStates``.
"""

from __future__ import annotations

import importlib
import re
import tempfile
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from fmireach.errors import FMUError
from fmireach.expr import Expr, const, var
from fmireach.fmu import archive, read_model_description
from fmireach.fmu.extract.ode import LAYOUTS, _parameter_values, _refuse_wrapper, _source_texts, _sources
from fmireach.fmu.extract.values import COMPARE, Opaque, Ptr, SymCond, Text, concrete, evaluate_float

#: Calls of ``fmi2NewDiscreteStates`` allowed for one event's iteration to end.
MAX_EVENT_ITERATIONS = 10
#: Modes explored before the extraction is refused (a counter that grows at every event has no bound).
MAX_MODES = 32
#: Transitions one crossing may split into (branches on values the crossing does not decide).
MAX_PATHS = 16
#: The directions of a crossing: z from > 0 to <= 0 (``FALLING``), from <= 0 to > 0 (``RISING``).
FALLING, RISING = -1, 1
#: The crossings out of an indicator's domain in a mode (both where the domain is not known).
_DIRECTIONS = {">": (FALLING,), "<=": (RISING,), None: (FALLING, RISING)}
#: Fields of the FMI event information that only report to the importer what an event did.
EVENT_FLAGS = ("newDiscreteStatesNeeded", "terminateSimulation", "nominalsOfContinuousStatesChanged",
               "valuesOfContinuousStatesChanged")
#: Functions of the FMI 2 model-exchange interface the extraction calls.
FMI2_FUNCTIONS = ("fmi2Instantiate", "fmi2SetupExperiment", "fmi2SetReal", "fmi2EnterInitializationMode",
                  "fmi2ExitInitializationMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
                  "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetContinuousStates", "fmi2GetDerivatives",
                  "fmi2GetEventIndicators", "fmi2EnterEventMode")
NAME = "fmi2"


@dataclass(frozen=True)
class Mode:
    """One mode of the automaton: the discrete variables' values, the right-hand side and the indicators there.

    ``values`` maps each discrete variable (``ExtractedHybrid.discrete``) to
    its value in this mode, an expression over parameters (None: a value left
    from before an event, refused wherever it is read); ``derivatives`` maps
    each state to dx/dt and ``indicators[i]`` is z_i, both over states,
    inputs, parameters and time. ``invariant[i]`` is the domain z_i keeps in
    this mode until it crosses, as FMI divides them: ``">"`` (z_i > 0) or
    ``"<="`` (z_i <= 0), decided at every entry into the mode (the start
    values, the post-event states of each transition into it), None where an
    entry does not decide it. Only the crossing out of that domain is
    explored (both where it is None).
    """

    index: int
    values: dict[str, Expr | None]
    derivatives: dict[str, Expr]
    indicators: tuple[Expr, ...]
    invariant: tuple[str | None, ...] = ()


@dataclass(frozen=True)
class Transition:
    """An event: indicator ``indicator`` of mode ``source`` crossing in ``direction``, where ``guard`` holds.

    ``direction`` is ``FALLING`` (z from > 0 to <= 0) or ``RISING``; ``guard``
    lists further conditions ``(op, g)``, ``g op 0`` over the pre-event
    values, that select this transition among the crossing's (empty when the
    update does not branch); ``resets`` maps each state the event changes to
    its new value and ``discrete`` each discrete variable that changes, both
    as expressions of the pre-event states, inputs, parameters and time; the
    automaton continues in mode ``target``. ``origins[i]`` is the file:line
    of the branch behind ``guard[i]``; ``iterations`` the calls of
    ``fmi2NewDiscreteStates`` the event took.
    """

    source: int
    indicator: int
    direction: int
    guard: tuple[tuple[str, Expr], ...]
    resets: dict[str, Expr]
    discrete: dict[str, Expr | None]
    target: int
    origins: tuple[str, ...] = ()
    iterations: int = 1


@dataclass(frozen=True)
class RefusedCrossing:
    """A crossing whose event update could not be extracted: analyses that may reach it must stop with ``reason``.

    Whether a crossing happens depends on the flow, which the extraction does
    not integrate, so a crossing that cannot be extracted is recorded here
    rather than refusing the model: the automaton is exact on every other
    crossing.
    """

    source: int
    indicator: int
    direction: int
    reason: str


@dataclass(frozen=True)
class ExtractedHybrid:
    """Return value of ``extract_hybrid``: the modes, the transitions between them and the initial mode.

    ``refusals`` lists the crossings whose update could not be extracted;
    ``discrete`` names the discrete variables (the cells that differ between
    modes, spelt as the C code reaches them: ``comp->isPositive[0]``);
    ``initial_conditions`` are the conditions ``(op, g)`` on the start values
    under which the initialisation chooses ``modes[initial]`` (origins in
    ``initial_origins``); ``side_conditions``/``origins``/``constraints`` are
    the domain conditions of every expression, as in ``ExtractedODE``.
    """

    path: str
    fmi_version: str
    generation_tool: str | None
    layout: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: dict[str, float]
    discrete: tuple[str, ...]
    modes: tuple[Mode, ...]
    initial: int
    transitions: tuple[Transition, ...]
    refusals: tuple["RefusedCrossing", ...] = ()
    initial_conditions: tuple[tuple[str, Expr], ...] = ()
    initial_origins: tuple[str, ...] = ()
    side_conditions: tuple[str, ...] = ()
    origins: tuple[str, ...] = ()
    constraints: tuple[tuple[str, Expr], ...] = ()

    @property
    def event_indicators(self) -> int:
        """Return the number of event indicators."""
        return len(self.modes[self.initial].indicators)


def _condition(op: str, g: Expr) -> str:
    return f"{g.to_string()} {op} 0"


def describe(automaton: ExtractedHybrid) -> list[str]:
    """Return the automaton as lines of text: modes with their equations, invariant and transitions out."""
    a = automaton
    lines = [f"hybrid automaton: {len(a.modes)} mode(s), {a.event_indicators} event indicator(s), "
             f"{len(a.transitions)} transition(s), {len(a.refusals)} crossing(s) not extracted"]
    if a.discrete:
        lines.append(f"discrete variables: {', '.join(a.discrete)}")
    where = " and ".join(_condition(op, g) for op, g in a.initial_conditions)
    lines.append(f"initial mode: {a.initial}" + (f" (where {where})" if where else ""))
    for mode in a.modes:
        values = ", ".join(f"{n} = {v.to_string() if v is not None else 'unknown'}" for n, v in mode.values.items())
        domains = ", ".join(f"z{i} {d} 0" for i, d in enumerate(mode.invariant) if d is not None)
        lines.append(f"mode {mode.index}:" + (f" {values};" if values else "")
                     + (f" invariant {domains}" if domains else ""))
        lines += [f"  der({s}) = {e.to_string()}" for s, e in mode.derivatives.items()]
        lines += [f"  z{i} = {z.to_string()}" for i, z in enumerate(mode.indicators)]
        for t in (t for t in a.transitions if t.source == mode.index):
            side = "falls to" if t.direction == FALLING else "rises above"
            guard = " and ".join(_condition(op, g) for op, g in t.guard)
            changes = [f"{s} := {e.to_string()}" for s, e in t.resets.items()]
            changes += [f"{n} := {v.to_string() if v is not None else 'unknown'}" for n, v in t.discrete.items()]
            lines.append(f"  z{t.indicator} {side} 0" + (f" where {guard}" if guard else "") + ": "
                         + ("; ".join(changes) or "no change") + f" -> mode {t.target}"
                         + (f" ({', '.join(t.origins)})" if t.origins else ""))
        for r in (r for r in a.refusals if r.source == mode.index):
            side = "falls to" if r.direction == FALLING else "rises above"
            lines.append(f"  z{r.indicator} {side} 0: not extracted ({r.reason})")
    return lines


def affine_form(e: Expr, parameters: dict[str, float]) -> tuple[dict[str, Fraction], Fraction] | None:
    """Return ``(coefficients, constant)`` of ``e`` as an affine function, else None.

    Exact: parameters stand for their values, as exact rationals.
    """
    if e.kind == "const":
        return {}, e.value
    if e.kind == "var":
        if e.value in parameters:
            return {}, Fraction(parameters[e.value])
        return {e.value: Fraction(1)}, Fraction(0)
    parts = [affine_form(a, parameters) for a in e.args]
    if any(p is None for p in parts):
        return None
    if e.kind == "neg":
        (c, k), = parts
        return {n: -v for n, v in c.items()}, -k
    if e.kind in ("add", "sub"):
        (ca, ka), (cb, kb) = parts
        s = 1 if e.kind == "add" else -1
        out = dict(ca)
        for n, v in cb.items():
            out[n] = out.get(n, Fraction(0)) + s * v
        return {n: v for n, v in out.items() if v != 0}, ka + s * kb
    if e.kind == "mul":
        (ca, ka), (cb, kb) = parts
        if ca and cb:
            return None
        (c, k), f = ((ca, ka), kb) if not cb else ((cb, kb), ka)
        return {n: v * f for n, v in c.items() if v * f != 0}, k * f
    if e.kind == "div":
        (ca, ka), (cb, kb) = parts
        if cb or kb == 0:
            return None
        return {n: v / kb for n, v in ca.items()}, ka / kb
    return None


#: What ``crossing`` returns for a condition the crossing does not read: the update splits on it.
SPLIT = "split"


def crossing(op: str, g: Expr, z: Expr, direction: int, symbols: set[str], parameters: dict[str, float]
             ) -> bool | str:
    """Return the truth of ``g op 0`` at a crossing of ``z`` in ``direction``, ``SPLIT``, or why it is undecided.

    Exact: the affine forms are computed with the parameters' values as
    exact rationals (see the module docstring for the rules).
    """
    crossed = z.variables() & symbols
    if not g.variables() & symbols & crossed:
        return SPLIT
    zs, gs = affine_form(z, parameters), affine_form(g, parameters)
    if zs is None or gs is None:
        return "the condition or the indicator is not affine in the indicator's variables"
    (a, a0), (b, b0) = zs, gs
    if not a:
        return "the indicator does not vary with its variables"
    pivot = min(a)
    # on the surface z = zeta the pivot is (zeta - a0 - sum a_j x_j) / a_pivot, so g = c + k zeta + sum w_j x_j
    k = b.get(pivot, Fraction(0)) / a[pivot]
    c = b0 - k * a0
    others = (set(a) | set(b)) - {pivot}
    if any(b.get(n, Fraction(0)) - k * a.get(n, Fraction(0)) != 0 for n in others):
        return SPLIT if k == 0 else "on the crossing's surface it still depends on other values"
    if c != 0:
        # beyond the surface g moves by k per unit of z: decided if it never reaches its boundary on that side
        on = COMPARE[op](c, 0)
        if k * direction == 0 or (k * direction > 0) == (c > 0):
            return on
        return (f"{str(on).lower()} on the surface {z.to_string()} = 0, {str(not on).lower()} from "
                f"{float(abs(c / k))!r} past it")
    on, past = COMPARE[op](0, 0), COMPARE[op](k * direction, 0)
    if on == past:
        return on
    return f"{str(on).lower()} on the surface {z.to_string()} = 0, {str(past).lower()} just past it"


class _Snapshot:
    """A copy of the interpreter's memory (cells, types, lazy and zero objects)."""

    def __init__(self, memory):
        self.cells = {obj: dict(cells) for obj, cells in memory.cells.items()}
        self.ctypes, self.lazy, self.zero = dict(memory.ctypes), set(memory.lazy), set(memory.zero)

    def restore(self, memory) -> None:
        """Put this copy back into ``memory`` (objects created since are forgotten)."""
        memory.cells = {obj: dict(cells) for obj, cells in self.cells.items()}
        memory.ctypes, memory.lazy, memory.zero = dict(self.ctypes), set(self.lazy), set(self.zero)


def _event_interpreter(interpreter_class):
    """Return the interpreter class whose comparisons and branches ask ``decider`` first (None: as usual).

    Built when an extraction starts, so that importing this module does not load the C front end.
    """

    class EventInterpreter(interpreter_class):
        decider = None

        def truth(self, value, node):
            cond = concrete(value)
            if self.decider is not None and isinstance(cond, SymCond):
                decided = self.decider(cond, node)
                if decided is not None:
                    return decided
            return super().truth(value, node)

        def binary(self, op, a, b, node):
            result = super().binary(op, a, b, node)
            if self.decider is not None and isinstance(result, SymCond):
                decided = self.decider(result, node)
                if decided is not None:
                    return int(decided)
            return result

    return EventInterpreter


class _Driver:
    """Calls the FMU's FMI 2 functions in the interpreter as an importer does, on symbolic values."""

    def __init__(self, interp, info):
        from fmireach.fmu.extract import reference

        self.interp, self.info = interp, info
        self.program = interp.program
        missing = [f for f in FMI2_FUNCTIONS if f not in self.program.functions]
        if missing:
            raise FMUError(f"hybrid extraction drives the FMI 2 model-exchange functions, and the sources do "
                           f"not define {', '.join(missing)}")
        reference._environment(interp)
        self.callbacks = reference._callbacks(interp, "fmi2Instantiate")
        self.n, self.nz = len(info.states), info.event_indicator_count
        self.inputs = tuple(n for n in info.inputs if info.variable(n).is_real)
        interp.entry_points.update(FMI2_FUNCTIONS)

    def fmi(self, name: str, *args) -> object:
        """Return what the FMI function ``name`` returns; refuse an error status."""
        status = concrete(self.interp.call(name, list(args)))
        if name != "fmi2Instantiate" and status not in (0, 1, None):
            raise FMUError(f"{name} returned status {status!r} at {_where(self.program, name)}")
        return status

    def array(self, name: str, index: int, values: list) -> Ptr:
        """Return a pointer to a fresh array of the pointee type of parameter ``index`` of ``name``."""
        t = self.interp.types.resolve(self.program.functions[name].decl.type.args.params[index].type)
        element = t[1] if t[0] in ("ptr", "array") else t
        obj = self.interp.memory.new(f"{name}.arg{index}", ("array", element, max(len(values), 1)), zero=True)
        for i, value in enumerate(values):
            self.interp.memory.store(obj, (i,), value)
        return Ptr(obj, (0,))

    def read(self, pointer: Ptr, n: int) -> list:
        """Return the ``n`` values ``pointer`` points to."""
        return [self.interp.memory.load(pointer.obj, pointer.offset(i).path) for i in range(n)]

    def set_reals(self, comp: Ptr, names: list[str], values: list) -> None:
        """Set real variables through ``fmi2SetReal``, one call per variable."""
        for name, value in zip(names, values):
            vr = self.array("fmi2SetReal", 1, [self.info.variable(name).value_reference])
            self.fmi("fmi2SetReal", comp, vr, 1, self.array("fmi2SetReal", 3, [value]))

    def instantiate(self, parameters: list[str]) -> Ptr:
        """Return the instance after instantiation, the parameters (symbolic) and initialisation."""
        comp = self.fmi("fmi2Instantiate", Text("fmireach"), 0, Text(self.info.guid), Text(""), self.callbacks, 0, 0)
        if not isinstance(comp, Ptr):
            raise FMUError("fmi2Instantiate created no instance: does the sources' GUID match the model description's?")
        self.fmi("fmi2SetupExperiment", comp, 0, Fraction(0), Fraction(0), 0, Fraction(0))
        self.set_reals(comp, parameters, [var(p) for p in parameters])
        self.fmi("fmi2EnterInitializationMode", comp)
        names = list(self.info.states) + list(self.inputs)
        self.set_reals(comp, names, [var(n) for n in names])
        self.fmi("fmi2ExitInitializationMode", comp)
        return comp

    def event_iteration(self, comp: Ptr) -> int:
        """Return the calls of ``fmi2NewDiscreteStates`` until ``newDiscreteStatesNeeded`` is false; refuse more."""
        for iteration in range(1, MAX_EVENT_ITERATIONS + 1):
            t = self.interp.types.resolve(self.program.functions["fmi2NewDiscreteStates"].decl.type.args.params[1].type)
            info = Ptr(self.interp.memory.new("eventInfo", t[1], zero=True), ())
            self.fmi("fmi2NewDiscreteStates", comp, info)
            flags = {f: concrete(self.interp.memory.load(info.obj, (f,)))
                     for f in ("newDiscreteStatesNeeded", "terminateSimulation", "nextEventTimeDefined")}
            here = _where(self.program, "fmi2NewDiscreteStates")
            for flag, value in flags.items():
                if not isinstance(value, int):
                    raise FMUError(f"fmi2NewDiscreteStates leaves {flag} unknown ({_spell_value(value)}) at {here}")
            if flags["terminateSimulation"]:
                raise FMUError(f"the event update terminates the simulation (terminateSimulation) at {here}")
            if flags["nextEventTimeDefined"]:
                raise FMUError(f"the event update schedules a time event (nextEventTimeDefined) at {here}: time "
                               "events are not extracted")
            if not flags["newDiscreteStatesNeeded"]:
                return iteration
        raise FMUError(f"the event iteration does not end: fmi2NewDiscreteStates still asks for "
                       f"newDiscreteStatesNeeded after {MAX_EVENT_ITERATIONS} calls (at {here})")

    def continuous(self, comp: Ptr) -> None:
        """Enter continuous-time mode and set time, states and inputs to their symbols."""
        self.fmi("fmi2EnterContinuousTimeMode", comp)
        self.fmi("fmi2SetTime", comp, var("time"))
        self.fmi("fmi2SetContinuousStates", comp,
                 self.array("fmi2SetContinuousStates", 1, [var(s) for s in self.info.states]), self.n)
        self.set_reals(comp, list(self.inputs), [var(n) for n in self.inputs])

    def values(self, comp: Ptr, name: str, count: int) -> list:
        """Return the ``count`` reals an FMI getter (derivatives, indicators, states) writes."""
        out = self.array(name, 1, [Fraction(0)] * count)
        self.fmi(name, comp, out, count)
        return self.read(out, count)


def _where(program, name: str) -> str:
    from fmireach.fmu.extract.preprocess import where

    return where(program.functions[name])


def _spell_value(value: object) -> str:
    if isinstance(value, Opaque):
        return value.reason
    if isinstance(value, (Expr, SymCond)):
        return value.to_string()
    return repr(value)


class _Explorer:
    """Explores the modes reachable from the initial one and the transitions between them."""

    def __init__(self, path: Path, interp, info, values: dict[str, float]):
        self.path, self.interp, self.info, self.parameters = path, interp, info, values
        self.states = tuple(info.states)
        self.driver = _Driver(interp, info)
        self.inputs = self.driver.inputs
        self.symbols = set(self.states) | set(self.inputs) | {"time"}
        self.allowed = self.symbols | set(values)
        self.initial_conditions: list[tuple[SymCond, str]] = []
        #: The mode being explored, for the refusals' messages.
        self._index = 0

    # -- modes ---------------------------------------------------------------

    def _roots(self, comp: Ptr) -> dict:
        """Return the spelling of every object the instance and the globals reach, by object."""
        interp = self.interp
        names = {comp.obj: "comp"}
        for name, obj in interp.global_objects().items():
            names.setdefault(obj, name)
        pending = deque(names)
        while pending:
            obj = pending.popleft()
            for path, value in interp.memory.cells.get(obj, {}).items():
                if isinstance(value, Ptr) and value.obj not in names and value.obj in interp.memory.cells:
                    names[value.obj] = _spell(names[obj], path, pointer=True)
                    pending.append(value.obj)
        return names

    def _mask(self, comp: Ptr) -> None:
        """Make every persistent cell that holds a pre-event value of the states or inputs unknown."""
        memory = self.interp.memory
        for obj, spelt in self._roots(comp).items():
            for path, value in list(memory.cells[obj].items()):
                flag = bool(path) and path[-1] in EVENT_FLAGS
                if flag or isinstance(value, SymCond) or (
                        isinstance(value, Expr) and value.variables() & self.symbols):
                    what = "an FMI event flag as the last event left it" if flag else \
                        "a value computed from the states or inputs at an earlier event"
                    memory.cells[obj][path] = Opaque(f"{_spell(spelt, path)} holds {what}")

    def _key(self, comp: Ptr) -> dict:
        """Return the persistent cells and their values, by (spelling): what identifies a mode."""
        memory = self.interp.memory
        key = {}
        for obj, spelt in self._roots(comp).items():
            for path, value in memory.cells[obj].items():
                if isinstance(value, Expr) and value.variables() & self.symbols:
                    continue  # the states, inputs and time the importer has just set
                key[_spell(spelt, path)] = value
        return key

    def _settle(self, comp: Ptr) -> tuple[_Snapshot, dict]:
        """Enter continuous-time mode with symbolic time, states and inputs; return the mode's memory and key."""
        self.interp.decider = None
        self._mask(comp)
        self.driver.continuous(comp)
        return _Snapshot(self.interp.memory), self._key(comp)

    def _mode_equations(self, comp: Ptr, snapshot: _Snapshot, index: int) -> tuple[dict, tuple]:
        snapshot.restore(self.interp.memory)
        dx = self.driver.values(comp, "fmi2GetDerivatives", len(self.states))
        derivatives = {s: self._expression(f"der({s}) in mode {index}", v) for s, v in zip(self.states, dx)}
        return derivatives, self._indicators(comp, snapshot, index)

    def _indicators(self, comp: Ptr, snapshot: _Snapshot, index: int | str) -> tuple[Expr, ...]:
        snapshot.restore(self.interp.memory)
        z = self.driver.values(comp, "fmi2GetEventIndicators", self.driver.nz) if self.driver.nz else []
        return tuple(self._expression(f"event indicator {i} in mode {index}", v) for i, v in enumerate(z))

    def _start_domain(self, i: int, z: Expr) -> str | None:
        """Return the domain of indicator ``i`` at the start values (an initial condition); None if too close."""
        from fmireach.fmu.extract.interpreter import DECISION_MARGIN

        value = evaluate_float(z, self._start_values())
        if not abs(value) > DECISION_MARGIN * max(1.0, abs(value)):
            return None
        domain = ">" if value > 0 else "<="
        self._initially(SymCond(domain, z, const(0)), f"event indicator {i} at the start values")
        return domain

    def _entry_domains(self, comp: Ptr, target: _Snapshot, post: dict[str, Expr], z: Expr, direction: int
                       ) -> tuple[str | None, ...]:
        """Return the domains of the target mode's indicators after an event, as the crossing decides them."""
        domains = []
        for entry in self._indicators(comp, target, "after an event"):
            g = entry.substitute(post) if post else entry
            if g.variables() & self.symbols:
                verdict = crossing(">", g, z, direction, self.symbols, self.parameters)
            else:
                form = affine_form(g, self.parameters)
                verdict = form[1] > 0 if form is not None else None
            domains.append({True: ">", False: "<="}.get(verdict) if isinstance(verdict, bool) else None)
        return tuple(domains)

    def _expression(self, what: str, value: object) -> Expr:
        value = concrete(value)
        if isinstance(value, Opaque):
            raise FMUError(f"an unknown value reaches {what}: {value.reason}")
        if isinstance(value, (int, Fraction)):
            return const(value)
        if not isinstance(value, Expr):
            raise FMUError(f"{what} is not a real value (got {_spell_value(value)})")
        stray = sorted(value.variables() - self.allowed)
        if stray:
            raise FMUError(f"{what} depends on {stray[0]!r}, which is not a state, input, parameter or time")
        return value

    # -- deciders --------------------------------------------------------------

    def _initialisation(self, cond: SymCond, node) -> bool | None:
        """Decide a branch of the initialisation on the states or inputs at their start values."""
        if not (cond.lhs.variables() | cond.rhs.variables()) & self.symbols:
            return None
        from fmireach.fmu.extract.interpreter import DECISION_MARGIN
        from fmireach.fmu.extract.preprocess import where

        env = self._start_values()
        lhs, rhs = evaluate_float(cond.lhs, env), evaluate_float(cond.rhs, env)
        if not abs(lhs - rhs) > DECISION_MARGIN * max(1.0, abs(lhs), abs(rhs)) and lhs != rhs:
            raise self.interp.refuse(f"the initialisation branches on {cond.to_string()}, too close to its "
                                     f"boundary at the start values to decide ({lhs!r} vs {rhs!r})", node)
        decided = bool(COMPARE[cond.op](lhs, rhs))
        self._initially(cond if decided else cond.negate(), where(node))
        return decided

    def _start_values(self) -> dict[str, float]:
        """Return the parameters, the start values of states and inputs, and the start time."""
        from fmireach.fmu.extract.interpreter import START_TIME

        env = dict(self.parameters, time=START_TIME)
        for name in self.states + self.inputs:
            start = self.info.variable(name).start
            env[name] = float(start) if isinstance(start, (int, float)) else 0.0
        return env

    def _initially(self, cond: SymCond, origin: str) -> None:
        """Keep ``cond`` as a condition on the start values (once per normalised form)."""
        if all(c.normalised() != cond.normalised() for c, _ in self.initial_conditions):
            self.initial_conditions.append((cond, origin))

    # -- exploration -------------------------------------------------------------

    def run(self) -> ExtractedHybrid:
        interp, driver = self.interp, self.driver
        interp.decider = self._initialisation
        comp = driver.instantiate([p for p in self.parameters])
        driver.event_iteration(comp)
        snapshot, key = self._settle(comp)
        domains = tuple(self._start_domain(i, z) for i, z in enumerate(self._indicators(comp, snapshot, 0)))
        modes: list[tuple[_Snapshot, dict, tuple]] = [(snapshot, key, domains)]
        equations = []
        transitions: list = []
        refusals: list[RefusedCrossing] = []
        queue = deque([0])
        while queue:
            index = queue.popleft()
            snapshot, key, domains = modes[index]
            self._index = index
            derivatives, indicators = self._mode_equations(comp, snapshot, index)
            equations.append((derivatives, indicators))
            for i, z in enumerate(indicators):
                for direction in _DIRECTIONS[domains[i]]:
                    try:
                        paths = list(self._crossings(comp, snapshot, i, z, direction))
                    except FMUError as exc:
                        refusals.append(RefusedCrossing(source=index, indicator=i, direction=direction,
                                                        reason=str(exc)))
                        continue
                    for guard, origins, post, (target_snapshot, target_key), count in paths:
                        entry = self._entry_domains(comp, target_snapshot, post, z, direction)
                        target = next((j for j, (_, k, d) in enumerate(modes) if k == target_key and d == entry),
                                      None)
                        if target is None:
                            if len(modes) >= MAX_MODES:
                                raise FMUError(f"more than {MAX_MODES} modes: the event update keeps changing "
                                               f"discrete values ({_changed(key, target_key)}) at each event")
                            target = len(modes)
                            modes.append((target_snapshot, target_key, entry))
                            queue.append(target)
                        transitions.append((index, i, direction, guard, origins, post, target, count))
        return self._automaton(modes, equations, transitions, tuple(refusals))

    def _crossings(self, comp: Ptr, snapshot: _Snapshot, i: int, z: Expr, direction: int):
        """Yield (guard, origins, post-event states, target mode, iterations) for each path of the update."""
        side = "falling" if direction == FALLING else "rising"
        try:
            yield from self._paths(comp, snapshot, i, z, direction)
        except FMUError as exc:
            raise FMUError(f"{side} crossing of event indicator {i} ({z.to_string()} = 0) in mode "
                           f"{self._index}: {exc}") from None

    def _paths(self, comp: Ptr, snapshot: _Snapshot, i: int, z: Expr, direction: int):
        from fmireach.fmu.extract.preprocess import where

        pending = [[]]
        paths = 0
        while pending:
            prefix = pending.pop()
            paths += 1
            if paths > MAX_PATHS:
                raise FMUError(f"the event update branches into more than {MAX_PATHS} paths on values the "
                               "crossing does not decide")
            decisions: list[bool] = []
            guard: list[tuple[SymCond, str]] = []

            def decide(cond: SymCond, node, prefix=prefix, decisions=decisions, guard=guard) -> bool | None:
                if not (cond.lhs.variables() | cond.rhs.variables()) & self.symbols:
                    return None
                op, g = cond.normalised()
                verdict = crossing(op, g, z, direction, self.symbols, self.parameters)
                if isinstance(verdict, bool):
                    return verdict
                if verdict != SPLIT:
                    raise self.interp.refuse(f"the event update branches on {cond.to_string()}, which the "
                                             f"crossing does not decide ({verdict})", node)
                k = len(decisions)
                taken = prefix[k] if k < len(prefix) else True
                if k >= len(prefix):
                    pending.append(decisions + [False])
                decisions.append(taken)
                guard.append((cond if taken else cond.negate(), where(node)))
                return taken

            snapshot.restore(self.interp.memory)
            self.interp.decider = decide
            try:
                self.driver.fmi("fmi2EnterEventMode", comp)
                count = self.driver.event_iteration(comp)
                post = self.driver.values(comp, "fmi2GetContinuousStates", len(self.states))
            finally:
                self.interp.decider = None
            resets = {}
            for state, value in zip(self.states, post):
                value = self._expression(f"the value of {state} after an event of indicator {i}", value)
                if value is not var(state):
                    resets[state] = value
            yield (tuple(c.normalised() for c, _ in guard), tuple(w for _, w in guard), resets,
                   self._settle(comp), count)

    def _automaton(self, modes, equations, transitions, refusals) -> ExtractedHybrid:
        keys = [k for _, k, _ in modes]
        names = sorted({n for k in keys for n in k}, key=str)
        discrete = tuple(n for n in names if len({_identity(k.get(n)) for k in keys}) > 1)

        def value(k: dict, n: str) -> Expr | None:
            v = concrete(k.get(n))
            if isinstance(v, (int, Fraction)):
                return const(v)
            return v if isinstance(v, Expr) else None

        built_modes = tuple(Mode(index=j, values={n: value(k, n) for n in discrete},
                                 derivatives=equations[j][0], indicators=equations[j][1], invariant=d)
                            for j, (_, k, d) in enumerate(modes))
        built = []
        for source, i, direction, guard, origins, resets, target, count in transitions:
            changed = {n: value(keys[target], n) for n in discrete
                       if _identity(keys[target].get(n)) != _identity(keys[source].get(n))}
            built.append(Transition(source=source, indicator=i, direction=direction, guard=guard, resets=resets,
                                    discrete=changed, target=target, origins=origins, iterations=count))
        conditions = self.interp.side_conditions
        info = self.info
        return ExtractedHybrid(
            path=str(self.path), fmi_version=info.fmi_version, generation_tool=info.generation_tool, layout=NAME,
            states=self.states, inputs=self.inputs, parameters=self.parameters, discrete=discrete,
            modes=built_modes, initial=0, transitions=tuple(built), refusals=refusals,
            initial_conditions=tuple(c.normalised() for c, _ in self.initial_conditions),
            initial_origins=tuple(w for _, w in self.initial_conditions),
            side_conditions=tuple(c.to_string() for c, _ in conditions),
            origins=tuple(w for _, w in conditions), constraints=tuple(c.normalised() for c, _ in conditions))


def _identity(value: object) -> object:
    value = concrete(value)
    return value if not isinstance(value, int) else Fraction(value)


def _changed(before: dict, after: dict) -> str:
    names = [n for n in after if _identity(after.get(n)) != _identity(before.get(n))]
    return ", ".join(f"{n} = {_spell_value(after[n])}" for n in names[:3]) or "none"


def _spell(base: str, path: tuple, pointer: bool = False) -> str:
    """Return the C spelling of cell ``path`` of the object spelt ``base`` (``comp->r[3]``)."""
    text = base
    parts = list(path)
    if parts and parts[0] == 0 and len(parts) > 1 and isinstance(parts[1], str):
        text += "->" + parts[1]
        parts = parts[2:]
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else f".{part}"
    return text


_TIME_RELATION = re.compile(r"\b(?:Less|Greater)(?:Eq)?ZC\(\s*data->localData\[0\]->timeValue\b")
_ANY_RELATION = re.compile(r"\b(?:Less|Greater)(?:Eq)?ZC\(")


def _zero_crossings(info, texts: dict[str, str]) -> str:
    """Return what OpenModelica's ``<model>_function_ZeroCrossings`` compares, for the refusal."""
    for text in texts.values():
        start = text.find(f"{info.model_identifier}_function_ZeroCrossings(DATA")
        if start < 0:
            continue
        body = text[start:text.find("\n}\n", start)]
        total, timed = len(_ANY_RELATION.findall(body)), len(_TIME_RELATION.findall(body))
        if total:
            return f"; {timed} of its {total} zero-crossing relation(s) compare time (time events)"
    return ""


def _refuse_layout(layout, info, texts: dict[str, str]) -> None:
    """Refuse the layouts whose event handling lives outside the sources the extraction interprets."""
    states = "" if info.states else "; the model has no continuous states either"
    if layout.NAME == "openmodelica":
        raise FMUError("OpenModelica layout: the event update is the simulation runtime's (fmi2NewDiscreteStates "
                       "in fmu2_model_interface.c runs the event iteration over the relations and pre values of "
                       "data->simulationInfo), which is not interpreted, so its "
                       f"{info.event_indicator_count} event indicator(s) and when-clauses cannot be extracted as "
                       f"an automaton{_zero_crossings(info, texts)}{states}")
    if layout.NAME == "dymola":
        raise FMUError("Dymola layout: events are handled inside dsblock_did's event iteration, which hybrid "
                       f"extraction does not drive{states}")


def extract_hybrid(path: str | Path, parameters: dict[str, float] | None = None) -> ExtractedHybrid:
    """Return the hybrid automaton of the source-code FMU at ``path``; FMUError (exit 2) naming the cause."""
    path = Path(path)
    info = read_model_description(path)
    if not info.fmi_version.startswith("2"):
        raise FMUError(f"{path}: hybrid extraction drives FMI 2 model exchange; this FMU is FMI {info.fmi_version}")
    values = _parameter_values(path, info, parameters)
    from fmireach.fmu.extract import builtins
    from fmireach.fmu.extract.interpreter import Interpreter, Program
    from fmireach.fmu.extract.preprocess import parse_files, where

    with tempfile.TemporaryDirectory(prefix="fmireach-") as tmp:
        root = archive.extract(path, Path(tmp) / "fmu")
        sources, files = _sources(path, info, root)
        texts = _source_texts(files, sources, info.include_dirs)
        layouts = [importlib.import_module(f"fmireach.fmu.extract.{name}") for name in LAYOUTS]
        layout = next((m for m in layouts if m.detect(texts)), None)
        try:
            if layout is not None:
                _refuse_layout(layout, info, texts)
            if not info.states:
                raise FMUError("the model has no continuous states")
            if not any("fmi2NewDiscreteStates" in text for text in texts.values()):
                _refuse_wrapper(path, root, texts)
            from fmireach.fmu.extract.reference import translation_units

            units = parse_files(translation_units(files, info), sources, info.defines, info.include_dirs)
            interp = _event_interpreter(Interpreter)(Program(units), builtins.library(), parameters=values)
            return _Explorer(path, interp, info, values).run()
        except FMUError as exc:
            if str(exc).startswith(str(path)):
                raise
            raise FMUError(f"{path}: {exc}") from None
        except RecursionError:
            raise FMUError(f"{path}: the code nests expressions or statements too deeply to interpret "
                           f"(near {where(interp.node)})") from None
