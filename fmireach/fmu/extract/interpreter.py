"""The symbolic C interpreter: runs a derivative computation with real values kept symbolic.

Integers, pointers, loop bounds, flags and indices are concrete, so loops are
unrolled and calls inlined as the code runs; reals are exact (``values``). A
``goto`` resumes at its label in the innermost enclosing block that holds it
(runtimes jump to a function's exit or back to an iteration's start); a label
inside a nested statement is refused.
A branch on a condition over parameters alone is decided at the parameter
values given (one that reads ``time`` too at the start time), and the
condition that held is recorded as a side condition. An *assertion guard*, a
branch whose other side only reports an error (calls a function named like
``error``/``assert``/``abort``/``throw``), records the side taken as a side
condition. A branch on a condition over states or inputs (``<``, ``<=``,
``>``, ``>=``, joined by ``&&``, ``||``, ``!``) runs both sides and merges
them: a ternary's value and each memory cell either side writes become
``ite(cond, then, else)`` (``values.select``), and a ``return`` (``break``,
``continue``, ``goto``) that both sides take alike is taken with the merged
value. A ``return`` or ``break`` one side only takes leaves on its path,
which rejoins the other where the call or loop ends. A loop on such a
condition is a search: each iteration's exit is one path, and its exits must
compare one value with constants (breakpoints). Refused, naming the
file:line: a ``continue`` or ``goto`` out of one side only, an equality of
symbolic reals branched on, and a loop whose exits compare changing values
(a nonlinear algebraic loop solved by iteration).

Divisions by, square roots and logarithms of symbolic values record their
domain conditions as side conditions too. Every refusal is an ``FMUError``
naming the cause and the file:line.
"""

from __future__ import annotations

import math
import re
import sys
from fractions import Fraction

import numpy as np
from pycparser import c_ast

from fmireach.errors import FMUError
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.memory import Memory, Snapshot, convert
from fmireach.fmu.extract.preprocess import TranslationUnit, where
from fmireach.fmu.extract.prune import PrunedFunction
from fmireach.fmu.extract.values import (
    CONDITIONS, Aggregate, BoolOp, Choice, Expr, FuncRef, Obj, Opaque, Ptr, SymCond, Text, Unmergeable, arith, compare,
    concrete, const, evaluate_float, indicator, is_real, negate, select,
)

#: Statements and expressions evaluated before the interpreter gives up (runaway loops).
DEFAULT_BUDGET = 20_000_000
#: Relative gap below which a parameter-only comparison, evaluated in floats, is not decided.
DECISION_MARGIN = 1e-9
#: Deepest nesting of inlined calls (C recursion has no concrete bound here).
MAX_CALL_DEPTH = 200
#: Iterations a loop may run on a condition over states or inputs (a search over constant breakpoints).
MAX_SEARCH = 512
#: Names of functions whose call marks a branch as error reporting (assertion guards).
ERROR_CALL = re.compile(r"error|assert|abort|throw|fatal|terminate|exit", re.IGNORECASE)

_INT_BINOPS = {
    "+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b,
    "%": lambda a, b: a - b * int(a / b), "<<": lambda a, b: a << b, ">>": lambda a, b: a >> b,
    "&": lambda a, b: a & b, "|": lambda a, b: a | b, "^": lambda a, b: a ^ b,
}


class SymbolicBranch(FMUError):
    """A branch on a condition over states or inputs: ``truth`` cannot decide it (callers that merge catch it)."""


class _Frame:
    """A loop or a call being run: the exits (break, return) that some paths of a symbolic branch took.

    ``pending`` holds (guard, value, memory) for each: the path's condition
    since the frame began, the value returned, the memory it left. They are
    merged where the frame ends. A loop's ``searched`` is the one value its
    symbolic exits compare with constants (a search over constant breakpoints).
    """

    def __init__(self, kind: str, depth: int):
        self.kind, self.depth = kind, depth
        self.pending: list[tuple] = []
        self.searched: Expr | None = None


class _Break(Exception):
    pass


class _Continue(Exception):
    pass


class _Return(Exception):
    def __init__(self, value: object):
        self.value = value


class _Goto(Exception):
    def __init__(self, label: str, node: c_ast.Node):
        self.label = label
        self.node = node


#: The time at which fmireach starts every run of a model: analyses, the cross-check, simulations.
START_TIME = 0.0


class Program:
    """The translation units of an FMU in one name space; ``static`` names stay in their own unit.

    External (non-static) definitions are shared, the first one winning;
    a call or name inside a unit sees that unit's static functions and
    variables first, as the C linker would.
    """

    def __init__(self, units: list[TranslationUnit]):
        self.units = units
        self.functions: dict[str, c_ast.FuncDef] = {}
        self.statics: list[dict[str, c_ast.FuncDef]] = []
        self.home: dict[int, int] = {}
        self.prototypes: set[str] = set()
        #: Functions whose bodies the parse left out as unreachable: calling one raises ``PrunedFunction``.
        self.pruned: set[str] = set()
        typedefs: dict[str, c_ast.Node] = {}
        structs: dict[str, c_ast.Node] = {}
        self.enumerators: dict[str, c_ast.Node] = {}
        #: (unit index, declaration) of every file-scope variable.
        self.globals: list[tuple[int, c_ast.Decl]] = []
        for i, unit in enumerate(units):
            own = {}
            for name, fn in unit.functions.items():
                self.home[id(fn)] = i
                if "static" in fn.decl.storage:
                    own[name] = fn
                else:
                    self.functions.setdefault(name, fn)
            self.statics.append(own)
            self.prototypes |= unit.prototypes
            self.pruned |= unit.pruned
            for name, t in unit.typedefs.items():
                typedefs.setdefault(name, t)
            for name, s in unit.structs.items():
                structs.setdefault(name, s)
            for name, e in unit.enumerators.items():
                self.enumerators.setdefault(name, e)
            self.globals += [(i, d) for d in unit.globals]
        for own in self.statics:
            for name, fn in own.items():
                self.functions.setdefault(name, fn)
        self.types = ctype.TypeTable(typedefs, structs)

    def function(self, name: str, unit: int | None) -> c_ast.FuncDef | None:
        """Return the definition ``name`` denotes inside ``unit`` (its statics first)."""
        if unit is not None and name in self.statics[unit]:
            return self.statics[unit][name]
        return self.functions.get(name)

    def find(self, suffix: str) -> str | None:
        """Return the defined function called ``suffix`` or ``<prefix>_suffix``, if exactly one."""
        if suffix in self.functions:
            return suffix
        hits = [n for n in self.functions if n.endswith("_" + suffix)]
        return hits[0] if len(hits) == 1 else None


class Interpreter:
    """Symbolic execution of a Program's functions over one ``Memory``."""

    def __init__(self, program: Program, builtins: dict, parameters: dict[str, float] | None = None,
                 budget: int = DEFAULT_BUDGET):
        self.program = program
        self.types = program.types
        self.types.dims = self._dimension
        self.memory = Memory(self.types)
        self.builtins = builtins
        #: Names whose builtin is used even where the sources define the function: a runtime's
        #: helpers (OpenModelica's checked division) whose meaning the layout states exactly.
        self.overrides: set[str] = set()
        #: Functions an adapter calls as the importer does (``fmi2ExitInitializationMode``): never error reports.
        self.entry_points: set[str] = set()
        self.parameters = dict(parameters or {})
        self.side_conditions: list[tuple[SymCond, str]] = []
        self.budget = budget
        self._enum_values: dict[str, int] = {}
        self._globals: dict[str, Obj] = {}
        self._scopes: list[dict[str, Obj]] = []
        self.node: c_ast.Node | None = None
        self._loops = 0
        #: The conditions of the symbolic branches being run, outermost first, and the loops and calls open.
        self._path: list = []
        self._frames: list[_Frame] = []
        self._depth = 0
        #: Matrices being collected by a layout's linear-system builtin, by system address.
        self.linear_systems: dict = {}
        # Generated code nests expressions deeply; the AST walk recurses once per level.
        sys.setrecursionlimit(max(sys.getrecursionlimit(), 20_000))
        self._unit: int | None = None
        self._unit_statics: list[dict[str, Obj]] = [{} for _ in program.units]
        defined: set[str] = set()
        for unit, decl in program.globals:
            self._unit = unit
            if "static" in decl.storage:
                self._declare(decl, self._unit_statics[unit], static=True)
            elif "extern" in decl.storage and decl.init is None:
                self._declare(decl, self._globals)
            elif decl.name not in defined or decl.init is not None:
                self._declare(decl, self._globals, static=True)
                defined.add(decl.name)
        self._unit = None

    def global_objects(self) -> dict:
        """Return the objects of the file-scope variables (external ones, then each unit's statics), by name."""
        objects = dict(self._globals)
        for statics in self._unit_statics:
            for name, obj in statics.items():
                objects.setdefault(name, obj)
        return objects

    def define_global(self, name: str, zero: bool = False) -> None:
        """Give a global the sources only declare (``extern``, defined in a runtime library) a value.

        With ``zero`` it reads 0 everywhere, as the runtime's static storage does
        before anything writes it (logging flags, counters).
        """
        if name in self._globals and zero:
            self.memory.zero.add(self._globals[name])

    # -- errors and side conditions ------------------------------------------

    def refuse(self, message: str, node: c_ast.Node | None = None) -> FMUError:
        """Return the FMUError ``message at file:line`` for the node being interpreted."""
        return FMUError(f"{message} at {where(node or self.node)}")

    def require(self, cond: SymCond, node: c_ast.Node | None = None) -> None:
        """Record ``cond`` as a side condition of the extracted equations (once per text)."""
        text = cond.to_string()
        if all(c.to_string() != text for c, _ in self.side_conditions):
            self.side_conditions.append((cond, where(node or self.node)))

    def truth(self, value: object, node: c_ast.Node) -> bool:
        """Return the truth of a condition; refuse symbolic ones unless they involve parameters and time only.

        A condition over parameters is decided for their values; one that reads
        ``time`` too is decided at ``START_TIME``, and either way the condition
        that held is recorded as a side condition: over time it bounds how long
        the branch taken is the one the model takes (a time event ends it).
        """
        value = concrete(value)
        if isinstance(value, (int, Fraction)):
            return value != 0
        if isinstance(value, (Ptr, FuncRef, Text)):
            return True
        if isinstance(value, Expr):
            value = SymCond("!=", value, const(0))
        if isinstance(value, BoolOp):
            settled = self.settle(value, node)
            if isinstance(settled, bool):
                return settled
            value = settled
        if isinstance(value, BoolOp):
            raise SymbolicBranch(f"{self._symbolic_branch(value)} at {where(node or self.node)}")
        if isinstance(value, SymCond):
            names = value.lhs.variables() | value.rhs.variables()
            if names <= set(self.parameters) | {"time"}:
                # a condition on time is decided where every run starts; its side condition then says how
                # long the branch taken is the model's (callers check it over the time they analyse)
                env = {**self.parameters, "time": START_TIME}
                lhs, rhs = evaluate_float(value.lhs, env), evaluate_float(value.rhs, env)
                # the binary compares these floats; they decide as the reals do where no rounding changed them
                sides = [side.substitute(env) for side in (value.lhs, value.rhs)]
                exact = all(side.kind in ("var", "const") for side in (value.lhs, value.rhs)) or all(
                    side.is_const and math.isfinite(f) and Fraction(f) == side.value for side, f in zip(sides, (lhs, rhs)))
                if not exact and not abs(lhs - rhs) > DECISION_MARGIN * max(1.0, abs(lhs), abs(rhs)):
                    what = "condition" if "time" in names else "parameter condition"
                    raise self.refuse(f"the {what} {value.to_string()} is too close to its boundary "
                                      f"to decide in floating point ({lhs!r} vs {rhs!r})", node)
                decided = bool(compare(value.op, Fraction(lhs), Fraction(rhs)))
                self.require(value if decided else value.negate(), node)
                return decided
            raise SymbolicBranch(f"{self._symbolic_branch(value)} at {where(node or self.node)}")
        if isinstance(value, Opaque):
            raise self.refuse(f"branch on an unknown value ({value.reason})", node)
        raise self.refuse(f"branch on a {type(value).__name__} value", node)

    def _symbolic_branch(self, cond: SymCond | BoolOp) -> str:
        if self._loops:
            return (f"iteration on the symbolic condition {cond.to_string()} (a nonlinear algebraic loop solved "
                    "numerically)")
        return (f"branch on the symbolic condition {cond.to_string()} (a state- or input-dependent branch: "
                "an event or when-clause)")

    def settle(self, value: object, node: c_ast.Node) -> bool | SymCond | BoolOp:
        """Return a condition's truth where ``truth`` decides it, else the part of it over states or inputs.

        ``a && b`` with ``a`` decided false is false whatever ``b`` is, as in
        C; with ``a`` undecided and ``b`` true it is ``a``.
        """
        value = concrete(value)
        if isinstance(value, Expr):
            value = SymCond("!=", value, const(0))
        if isinstance(value, Choice):
            value = self._join(value.cond, self.settle(value.a, node), self.settle(value.b, node), node)
            if isinstance(value, int):
                return bool(value)
        if isinstance(value, BoolOp):
            left = self.settle(value.left, node)
            if isinstance(left, bool) and left == (value.op == "or"):
                return left
            right = self.settle(value.right, node)
            if isinstance(left, bool):
                return right
            if isinstance(right, bool):
                return left if right == (value.op == "and") else right
            return BoolOp(value.op, left, right)
        if isinstance(value, SymCond):
            try:
                return self.truth(value, node)
            except SymbolicBranch:
                return value
        return self.truth(value, node)

    # -- merging the two sides of a symbolic branch ---------------------------

    def fork(self, cond: SymCond | BoolOp, node: c_ast.Node, then, otherwise) -> object:
        """Return ``select(cond, then(), otherwise())`` with both run on the memory before, their stores merged.

        A jump (``return``, ``break``, ``continue``, ``goto``) that both sides
        take alike is taken after the merge (a return with the merged value);
        a return or break only one side takes is left pending (``_leave``),
        the other side going on. A side condition recorded in
        a side and implied by the side's condition is dropped (``x > 0 ?
        sqrt(x) : 0`` needs no ``x >= 0``); any other holds everywhere.
        """
        before = self.memory.snapshot()
        first = self._outcome(then, cond)
        memory = self.memory
        taken = Snapshot(memory.cells, memory.ctypes, memory.lazy, memory.zero)
        memory.restore(before)
        second = self._outcome(otherwise, cond.negate())
        if first[0] != second[0]:
            self._leave(cond, first, second, taken, node)
            return None
        memory.merge(taken, lambda a, b: self._join(cond, a, b, node))
        kind, value = first[0], self._join(cond, first[1], second[1], node)
        if kind == "return":
            raise _Return(value)
        if kind == "break":
            raise _Break()
        if kind == "continue":
            raise _Continue()
        if kind.startswith("goto "):
            raise _Goto(kind[5:], node)
        return value

    def _leave(self, cond: SymCond | BoolOp, first: tuple, second: tuple, taken: Snapshot, node: c_ast.Node) -> None:
        """Let the path of a fork that breaks or returns leave (pending in its frame), the other go on.

        Refused: other jumps out of one side only, a break out of a loop that
        is no search (``_search``), a break whose innermost frame is a switch.
        """
        kinds = {first[0], second[0]}
        jump = (kinds - {"value"}).pop() if "value" in kinds and len(kinds) == 2 else None
        frame = None
        if jump in ("break", "return"):
            frame = next((f for f in reversed(self._frames) if f.kind in (("loop", "switch") if jump == "break"
                                                                             else ("call",))), None)
        if frame is None or frame.kind == "switch":
            inside = (" (a loop left on a condition over states or inputs: a nonlinear algebraic loop solved "
                      "numerically, or a search whose end the states decide)") if self._loops else ""
            raise self.refuse(f"{_jump(first[0])} in one side of the symbolic condition {cond.to_string()} and "
                              f"{_jump(second[0])} in the other: the two paths cannot be merged{inside}", node)
        left = first[0] == jump
        guard = cond if left else cond.negate()
        if jump == "break":
            self._search(frame, guard, node)
        memory = self.memory
        if left:
            frame.pending.append((self._guard(frame, guard), first[1], taken))
        else:
            frame.pending.append((self._guard(frame, guard), second[1], memory.snapshot()))
            memory.restore(taken)

    def _guard(self, frame: _Frame, cond: SymCond | BoolOp) -> SymCond | BoolOp:
        """Return ``cond`` and the conditions of the branches entered since ``frame`` began."""
        guard = cond
        for outer in reversed(self._path[frame.depth:]):
            guard = BoolOp("and", outer, guard)
        return guard

    def _search(self, frame: _Frame, cond: SymCond | BoolOp, node: c_ast.Node) -> None:
        """Refuse a symbolic exit of a loop unless it compares the one value the loop searches with a constant."""
        parts = cond.comparisons() if isinstance(cond, BoolOp) else [cond]
        for part in parts:
            side = part.rhs if part.lhs.is_const else part.lhs if part.rhs.is_const else None
            if side is None or (frame.searched is not None and side is not frame.searched):
                raise self.refuse(f"iteration on the symbolic condition {cond.to_string()} (a nonlinear algebraic "
                                  "loop solved numerically; a search compares one value with constants)", node)
            frame.searched = side

    def _close(self, frame: _Frame, result: object, node: c_ast.Node | None) -> object:
        """Return ``result`` with the frame's pending exits merged in: their memory and values where they hold."""
        for guard, value, memory in reversed(frame.pending):
            self.memory.merge(memory, lambda a, b, guard=guard: self._join(guard, a, b, node or self.node))
            result = self._join(guard, value, result, node or self.node)
        return result

    def _outcome(self, run, cond: SymCond | BoolOp) -> tuple[str, object]:
        """Return how ``run()`` ends: ("value", "return", "break", "continue" or "goto L", value).

        Side conditions it records that ``cond`` implies are dropped.
        """
        recorded = len(self.side_conditions)
        self._path.append(cond)
        try:
            return "value", run()
        except _Return as ret:
            return "return", ret.value
        except _Break:
            return "break", None
        except _Continue:
            return "continue", None
        except _Goto as jump:
            return f"goto {jump.label}", None
        finally:
            self._path.pop()
            known = cond.comparisons() if isinstance(cond, BoolOp) and cond.op == "and" else [cond]
            self.side_conditions[recorded:] = [(c, w) for c, w in self.side_conditions[recorded:]
                                               if not any(_implies(k, c) for k in known if isinstance(k, SymCond))]

    def _join(self, cond: SymCond | BoolOp, a: object, b: object, node: c_ast.Node) -> object:
        try:
            return select(cond, a, b)
        except Unmergeable as exc:
            return Opaque(f"{exc} at {where(node)}")

    # -- names ---------------------------------------------------------------

    def _dimension(self, node: c_ast.Node) -> int | None:
        value = self.eval(node)
        return value if isinstance(value, int) else None

    def _enum_value(self, name: str) -> int:
        if name not in self._enum_values:
            enum = self.program.enumerators[name]
            value = -1
            for e in enum.values.enumerators:
                value = self.eval(e.value) if e.value is not None else value + 1
                self._enum_values[e.name] = value
        return self._enum_values[name]

    def lookup(self, name: str, node: c_ast.Node) -> object:
        """Return the object, function or enumerator value a name denotes."""
        for scope in reversed(self._scopes):
            if name in scope:
                return scope[name]
        if self._unit is not None and name in self._unit_statics[self._unit]:
            return self._unit_statics[self._unit][name]
        if name in self._globals:
            return self._globals[name]
        if self._unit is not None and name in self.program.statics[self._unit]:
            return FuncRef(name, self._unit)
        if name in self.program.functions or name in self.builtins or name in self.program.prototypes:
            return FuncRef(name)
        if name in self.program.enumerators:
            return self._enum_value(name)
        if name == "__func__":
            return Text("")
        raise self.refuse(f"undeclared name {name}", node)

    def _declare(self, decl: c_ast.Decl, scope: dict, static: bool = False) -> None:
        if decl.name is None or isinstance(decl.type, c_ast.FuncDecl):
            return
        if "extern" in decl.storage and decl.init is None:
            # A declaration only: the definition, when the sources hold one, replaces this placeholder.
            if decl.name not in self._globals:
                self._globals[decl.name] = self.memory.new(decl.name, self.types.resolve(decl.type))
            if scope is not self._globals:
                scope[decl.name] = self._globals[decl.name]
            return
        t = self.types.resolve(decl.type)
        listed = isinstance(decl.init, c_ast.InitList)
        if t[0] == "array" and t[2] is None and listed:
            t = ("array", t[1], len(decl.init.exprs))
        # Static storage and brace initialisers leave every element not given equal to zero.
        obj = self.memory.new(decl.name, t, zero=static or listed or "static" in decl.storage)
        scope[decl.name] = obj
        if decl.init is not None:
            self._initialise(obj, (), t, decl.init)

    def _initialise(self, obj: Obj, path: tuple, t: tuple, init: c_ast.Node) -> None:
        if not isinstance(init, c_ast.InitList):
            value = self.eval(init)
            if isinstance(value, Text) and t[0] == "array":
                return
            self.memory.store(obj, path, value)
            return
        if t[0] == "array":
            for i, item in enumerate(init.exprs):
                if isinstance(item, c_ast.NamedInitializer):
                    i = self.eval(item.name[0])
                    item = item.expr
                self._initialise(obj, path + (i,), t[1], item)
        elif t[0] == "struct":
            names = list(self.types.fields(t[1]).items())
            for i, item in enumerate(init.exprs):
                if isinstance(item, c_ast.NamedInitializer):
                    name = item.name[0].name
                    self._initialise(obj, path + (name,), self.types.fields(t[1])[name], item.expr)
                elif i < len(names):
                    self._initialise(obj, path + (names[i][0],), names[i][1], item)
        elif init.exprs:
            self._initialise(obj, path, t, init.exprs[0])

    # -- calls ---------------------------------------------------------------

    def call(self, name: str, args: list, node: c_ast.Node | None = None, unit: int | None = None) -> object:
        """Return the result of calling function ``name`` (a static one of ``unit``) on ``args`` (inlined)."""
        if name not in self.builtins and name not in self.entry_points and ERROR_CALL.search(name):
            said = next((a.value for a in args if isinstance(a, Text)), "")
            raise self.refuse(f"the model reports an error on this path ({name}{': ' + said if said else ''}; "
                              "parameters or inputs out of range?)", node)
        fn = None if name in self.overrides else self.program.function(name, self._unit if unit is None else unit)
        if fn is None:
            builtin = self.builtins.get(name)
            if builtin is not None:
                return builtin(self, args, node)
            return self._external(name, args, node)
        if name in self.program.pruned:
            raise PrunedFunction(name, where(node))
        params = fn.decl.type.args.params if fn.decl.type.args is not None else []
        scope: dict[str, Obj] = {}
        for i, param in enumerate(params):
            if isinstance(param, c_ast.EllipsisParam) or param.name is None:
                continue
            t = self.types.resolve(param.type)
            if t[0] == "array":
                t = ("ptr", t[1])
            obj = self.memory.new(param.name, t)
            scope[param.name] = obj
            self.memory.store(obj, (), args[i] if i < len(args) else Opaque("missing argument"))
        if self._depth >= MAX_CALL_DEPTH:
            raise self.refuse(f"calls nested deeper than {MAX_CALL_DEPTH} (recursion in {name})", node)
        saved, saved_unit = self._scopes, self._unit
        self._scopes = [scope]
        self._unit = self.program.home[id(fn)]
        self._depth += 1
        frame = _Frame("call", len(self._path))
        self._frames.append(frame)
        try:
            self.execute(fn.body)
            result = None
        except _Return as ret:
            result = ret.value
        except _Goto as jump:
            raise self.refuse(f"unsupported C construct: goto {jump.label} into a nested statement (the label "
                              "is not in a block enclosing the goto)", jump.node) from None
        finally:
            self._frames.pop()
            self._scopes, self._unit = saved, saved_unit
            self._depth -= 1
        result = self._close(frame, result, node)
        t = self.types.resolve(fn.decl.type.type)
        return convert(result, t) if result is not None else None

    def _external(self, name: str, args: list, node: c_ast.Node | None) -> Opaque:
        for arg in args:
            if isinstance(arg, Ptr):
                raise self.refuse(f"external function {name} (no source) receives a pointer to model data "
                                  f"({arg.describe()}) and may change it", node)
        kind = "table lookup" if "table" in name.lower() else "external function"
        return Opaque(f"{kind} {name} (no source) at {where(node)}")

    # -- statements ----------------------------------------------------------

    def execute(self, stmt: c_ast.Node | None) -> None:
        """Run one statement (raises the private control-flow exceptions for break/continue/return)."""
        if stmt is None:
            return
        self.budget -= 1
        if self.budget < 0:
            raise self.refuse("interpretation budget exhausted (a loop that does not end?)", stmt)
        self.node = stmt
        method = getattr(self, "_s_" + type(stmt).__name__, None)
        if method is None:
            self.eval(stmt)
        else:
            method(stmt)

    def _s_Compound(self, stmt: c_ast.Compound) -> None:
        items = stmt.block_items or []
        self._scopes.append({})
        try:
            i = 0
            while i < len(items):
                try:
                    self.execute(items[i])
                    i += 1
                except _Goto as jump:
                    # A goto resumes at its label when the label is an item of this block (or of one enclosing it).
                    i = next((k for k, item in enumerate(items) if jump.label in _labels(item)), None)
                    if i is None:
                        raise
        finally:
            self._scopes.pop()

    def _s_Decl(self, stmt: c_ast.Decl) -> None:
        self._declare(stmt, self._scopes[-1])

    def _s_DeclList(self, stmt: c_ast.DeclList) -> None:
        for decl in stmt.decls:
            self._declare(decl, self._scopes[-1])

    def _s_Typedef(self, stmt: c_ast.Typedef) -> None:
        self.types.typedefs[stmt.name] = stmt.type

    def _s_EmptyStatement(self, stmt: c_ast.Node) -> None:
        return

    def _s_Pragma(self, stmt: c_ast.Node) -> None:
        return

    def _s_Return(self, stmt: c_ast.Return) -> None:
        raise _Return(self.eval(stmt.expr) if stmt.expr is not None else None)

    def _s_Break(self, stmt: c_ast.Node) -> None:
        raise _Break()

    def _s_Continue(self, stmt: c_ast.Node) -> None:
        raise _Continue()

    def _s_Label(self, stmt: c_ast.Label) -> None:
        self.execute(stmt.stmt)

    def _s_Goto(self, stmt: c_ast.Goto) -> None:
        raise _Goto(stmt.name, stmt)

    def _s_If(self, stmt: c_ast.If) -> None:
        cond = self._branch(stmt.cond, stmt.iftrue, stmt.iffalse, stmt)
        if isinstance(cond, bool):
            self.execute(stmt.iftrue if cond else stmt.iffalse)
            return
        self.fork(cond, stmt, lambda: self.execute(stmt.iftrue), lambda: self.execute(stmt.iffalse))

    def _branch(self, test: c_ast.Node, then: c_ast.Node | None, otherwise: c_ast.Node | None,
                node: c_ast.Node) -> bool | SymCond | BoolOp:
        """Return which side of a branch runs (True: ``then``), or the condition over states or inputs to merge on.

        An assertion guard's side is taken and its condition recorded.
        """
        cond = concrete(self.eval(test))
        if isinstance(cond, Expr):
            cond = SymCond("!=", cond, const(0))
        if isinstance(cond, SymCond) and not self._parameter_only(cond):
            then_error, else_error = _reports_error(then), _reports_error(otherwise)
            if then_error != else_error:
                self.require(cond.negate() if then_error else cond, node)
                return not then_error
        return self.settle(cond, test)

    def _parameter_only(self, cond: SymCond) -> bool:
        return (cond.lhs.variables() | cond.rhs.variables()) <= set(self.parameters)

    def _loop(self, cond: c_ast.Node | None, body: c_ast.Node, step: c_ast.Node | None, first: bool) -> None:
        """Run a loop; a path that left it on a symbolic condition rejoins where the loop ends."""
        self._loops += 1
        frame = _Frame("loop", len(self._path))
        self._frames.append(frame)
        try:
            self._iterate(cond, body, step, first, frame, 0)
        except (_Return, _Goto, _Continue):
            if frame.pending:
                raise self.refuse("a jump out of a loop that other paths left on a symbolic condition", body)
            raise
        finally:
            self._frames.pop()
            self._loops -= 1
        self._close(frame, None, body)

    def _iterate(self, cond: c_ast.Node | None, body: c_ast.Node, step: c_ast.Node | None, first: bool,
                 frame: _Frame, done: int) -> None:
        while True:
            if not first and cond is not None:
                test = self.settle(self.eval(cond), cond)
                if not isinstance(test, bool):
                    self._search_on(test, cond, body, step, frame, done)
                    return
                if not test:
                    return
            first = False
            done += 1
            if not self._pass(body, step):
                return

    def _pass(self, body: c_ast.Node, step: c_ast.Node | None) -> bool:
        """Run one iteration's body and step; return False where the body breaks out of the loop."""
        try:
            self.execute(body)
        except _Break:
            return False
        except _Continue:
            pass
        if step is not None:
            self.eval(step)
        return True

    def _search_on(self, test: SymCond | BoolOp, cond: c_ast.Node, body: c_ast.Node, step: c_ast.Node | None,
                   frame: _Frame, done: int) -> None:
        """Run the rest of a loop whose condition is symbolic: one path goes on, the other ends here."""
        self._search(frame, test, cond)
        if done >= MAX_SEARCH:
            raise self.refuse(f"a search over more than {MAX_SEARCH} iterations on {test.to_string()}", cond)

        def more() -> None:
            if self._pass(body, step):
                self._iterate(cond, body, step, False, frame, done + 1)

        self.fork(test, cond, more, lambda: None)

    def _s_For(self, stmt: c_ast.For) -> None:
        self._scopes.append({})
        try:
            if isinstance(stmt.init, c_ast.DeclList):
                self._s_DeclList(stmt.init)
            elif stmt.init is not None:
                self.eval(stmt.init)
            self._loop(stmt.cond, stmt.stmt, stmt.next, first=False)
        finally:
            self._scopes.pop()

    def _s_While(self, stmt: c_ast.While) -> None:
        self._loop(stmt.cond, stmt.stmt, None, first=False)

    def _s_DoWhile(self, stmt: c_ast.DoWhile) -> None:
        self._loop(stmt.cond, stmt.stmt, None, first=True)

    def _s_Switch(self, stmt: c_ast.Switch) -> None:
        value = concrete(self.eval(stmt.cond))
        if not isinstance(value, int):
            raise self.refuse("switch on a value that is not a concrete integer", stmt)
        items = stmt.stmt.block_items if isinstance(stmt.stmt, c_ast.Compound) else [stmt.stmt]
        items = items or []
        start = None
        for i, item in enumerate(items):
            if isinstance(item, c_ast.Case) and self.eval(item.expr) == value:
                start = i
                break
        if start is None:
            start = next((i for i, item in enumerate(items) if isinstance(item, c_ast.Default)), None)
        if start is None:
            return
        self._frames.append(_Frame("switch", len(self._path)))
        try:
            for item in items[start:]:
                for s in item.stmts if isinstance(item, (c_ast.Case, c_ast.Default)) else [item]:
                    self.execute(s)
        except _Break:
            return
        finally:
            self._frames.pop()

    # -- expressions ---------------------------------------------------------

    def eval(self, node: c_ast.Node) -> object:
        """Return the value of an expression node."""
        self.budget -= 1
        method = getattr(self, "_e_" + type(node).__name__, None)
        if method is None:
            raise self.refuse(f"unsupported C construct: {type(node).__name__}", node)
        return method(node)

    def _e_Constant(self, node: c_ast.Constant) -> object:
        return constant(node)

    def _e_ID(self, node: c_ast.ID) -> object:
        target = self.lookup(node.name, node)
        if isinstance(target, Obj):
            return self.rvalue(target, ())
        return target

    def rvalue(self, obj: Obj, path: tuple) -> object:
        """Return the value of an lvalue: arrays decay to pointers, functions to references."""
        t = self.memory.type_at(obj, path)
        if t is not None and t[0] == "array":
            return Ptr(obj, path + (0,))
        return self.memory.load(obj, path)

    def lvalue(self, node: c_ast.Node) -> tuple[Obj, tuple]:
        """Return the (object, path) an lvalue expression designates."""
        if isinstance(node, c_ast.ID):
            target = self.lookup(node.name, node)
            if isinstance(target, Obj):
                return target, ()
            raise self.refuse(f"{node.name} is not an object", node)
        if isinstance(node, c_ast.StructRef):
            if node.type == ".":
                obj, path = self.lvalue(node.name)
            else:
                obj, path = self.deref(self.eval(node.name), node)
            return obj, path + (node.field.name,)
        if isinstance(node, c_ast.ArrayRef):
            base = self.eval(node.name)
            index = concrete(self.eval(node.subscript))
            if isinstance(base, int) and isinstance(index, Ptr):
                base, index = index, base
            if not isinstance(index, int):
                raise self.refuse(f"array index is not a concrete integer ({_describe(index)})", node)
            return self.deref(self._offset(base, index, node), node)
        if isinstance(node, c_ast.UnaryOp) and node.op == "*":
            return self.deref(self.eval(node.expr), node)
        if isinstance(node, c_ast.Cast):
            return self.lvalue(node.expr)
        raise self.refuse(f"unsupported lvalue {type(node).__name__}", node)

    def deref(self, pointer: object, node: c_ast.Node) -> tuple[Obj, tuple]:
        """Return the (object, path) a pointer value points to; refuse null and unknown pointers."""
        if isinstance(pointer, Ptr):
            return pointer.obj, pointer.path
        if isinstance(pointer, Opaque):
            raise self.refuse(f"dereference of an unknown pointer ({pointer.reason})", node)
        raise self.refuse(f"dereference of {_describe(pointer)} (null or not a pointer)", node)

    def _offset(self, pointer: object, k: int, node: c_ast.Node) -> Ptr | Opaque:
        """Return ``pointer + k``; outside an array an opaque pointer, refused only where it is dereferenced.

        Runtimes compute such pointers for bookkeeping the model never reads back
        (OpenModelica's tagged string literals, ``(char*)&lit.header + 3``).
        """
        if not isinstance(pointer, Ptr):
            self.deref(pointer, node)
        try:
            return pointer.offset(k)
        except ValueError as exc:
            return Opaque(f"{exc} at {where(node)}")

    def _e_StructRef(self, node: c_ast.StructRef) -> object:
        return self.rvalue(*self.lvalue(node))

    def _e_ArrayRef(self, node: c_ast.ArrayRef) -> object:
        base = self.eval(node.name)
        index = concrete(self.eval(node.subscript))
        if isinstance(base, int) and isinstance(index, Ptr):
            base, index = index, base
        # a read at an index a search chose reads both elements and selects (a store there is refused)
        return self._read_choice(base, index, node)

    def _read_choice(self, base: object, index: object, node: c_ast.Node) -> object:
        if isinstance(index, Choice):
            return self._join(index.cond, self._read_choice(base, index.a, node),
                              self._read_choice(base, index.b, node), node)
        if not isinstance(index, int):
            raise self.refuse(f"array index is not a concrete integer ({_describe(index)})", node)
        return self.rvalue(*self.deref(self._offset(base, index, node), node))

    def _e_ExprList(self, node: c_ast.ExprList) -> object:
        value = None
        for e in node.exprs:
            value = self.eval(e)
        return value

    def _e_Typename(self, node: c_ast.Typename) -> object:
        return self.types.resolve(node.type)

    def _e_InitList(self, node: c_ast.InitList) -> object:
        raise self.refuse("unsupported C construct: compound literal", node)

    def _e_CompoundLiteral(self, node: c_ast.Node) -> object:
        raise self.refuse("unsupported C construct: compound literal", node)

    def _e_Assignment(self, node: c_ast.Assignment) -> object:
        obj, path = self.lvalue(node.lvalue)
        value = self.eval(node.rvalue)
        if node.op != "=":
            value = self.binary(node.op[:-1], self.rvalue(obj, path), value, node)
        self.memory.store(obj, path, value)
        return self.memory.load(obj, path)

    def _e_Cast(self, node: c_ast.Cast) -> object:
        value = self.eval(node.expr)
        t = self.types.resolve(node.to_type.type)
        if isinstance(value, Choice):
            return convert(value, t) if t[0] in ("int", "float") else value
        if t[0] == "int" and isinstance(value, Fraction):
            return int(value)
        return convert(value, t) if t[0] in ("int", "float") else value

    def _e_TernaryOp(self, node: c_ast.TernaryOp) -> object:
        cond = self._branch(node.cond, node.iftrue, node.iffalse, node)
        if isinstance(cond, bool):
            return self.eval(node.iftrue if cond else node.iffalse)
        return self.fork(cond, node, lambda: self.eval(node.iftrue), lambda: self.eval(node.iffalse))

    def _e_FuncCall(self, node: c_ast.FuncCall) -> object:
        callee = self.eval(node.name)
        if isinstance(callee, Ptr):
            callee = self.memory.load(callee.obj, callee.path)
        if not isinstance(callee, FuncRef):
            reason = callee.reason if isinstance(callee, Opaque) else _describe(callee)
            raise self.refuse(f"call through an unknown function pointer ({reason})", node)
        args = [self.eval(a) for a in node.args.exprs] if node.args is not None else []
        self.node = node
        return self.call(callee.name, args, node, callee.unit)

    def _e_UnaryOp(self, node: c_ast.UnaryOp) -> object:
        op = node.op
        if op == "sizeof":
            if isinstance(node.expr, c_ast.Typename):
                return self.types.sizeof(self.types.resolve(node.expr.type))
            return self._sizeof_expr(node.expr)
        if op == "&":
            if isinstance(node.expr, c_ast.ID) and not isinstance(self.lookup(node.expr.name, node), Obj):
                return self.lookup(node.expr.name, node)
            return Ptr(*self.lvalue(node.expr))
        if op == "*":
            obj, path = self.lvalue(node)
            return self.rvalue(obj, path)
        if op in ("++", "--", "p++", "p--"):
            obj, path = self.lvalue(node.expr)
            old = self.rvalue(obj, path)
            new = self.binary("+" if "+" in op else "-", old, 1, node)
            self.memory.store(obj, path, new)
            return old if op.startswith("p") else self.memory.load(obj, path)
        value = self.eval(node.expr)
        if op == "+":
            return value
        if op == "-" and isinstance(value, Choice):
            return self.binary("-", 0, value, node)
        if op == "-":
            value = concrete(value)
            if isinstance(value, int):
                return -value
            if is_real(value):
                return negate(value)
            return _poison(value, "negation")
        if op == "!":
            value = concrete(value)
            if isinstance(value, CONDITIONS):
                return value.negate()
            if isinstance(value, Expr):
                return SymCond("==", value, const(0))
            if isinstance(value, Opaque):
                return value
            settled = self.settle(value, node)
            return int(not settled) if isinstance(settled, bool) else settled.negate()
        if op == "~":
            if isinstance(value, int):
                return ~value
            return _poison(value, "bitwise complement")
        raise self.refuse(f"unsupported operator {op}", node)

    def _sizeof_expr(self, expr: c_ast.Node) -> int:
        try:
            obj, path = self.lvalue(expr)
        except FMUError:
            return 8
        return self.types.sizeof(self.memory.type_at(obj, path))

    def _e_BinaryOp(self, node: c_ast.BinaryOp) -> object:
        op = node.op
        if op in ("&&", "||"):
            left = self.settle(self.eval(node.left), node.left)
            if isinstance(left, bool) and left == (op == "||"):
                return int(left)
            # C skips the right side where the left decides; evaluating it anyway records its side conditions
            # everywhere, which only ever asks more
            right = self.settle(self.eval(node.right), node.right)
            if isinstance(left, bool):
                return int(right) if isinstance(right, bool) else right
            if isinstance(right, bool):
                return left if right == (op == "&&") else int(right)
            return BoolOp("and" if op == "&&" else "or", left, right)
        return self.binary(op, self.eval(node.left), self.eval(node.right), node)

    def binary(self, op: str, a: object, b: object, node: c_ast.Node) -> object:
        """Return ``a op b`` with C semantics on integers and pointers, exact on reals."""
        a, b = concrete(a), concrete(b)
        if isinstance(a, Choice):
            return self._join(a.cond, self.binary(op, a.a, b, node), self.binary(op, a.b, b, node), node)
        if isinstance(b, Choice):
            return self._join(b.cond, self.binary(op, a, b.a, node), self.binary(op, a, b.b, node), node)
        for v in (a, b):
            if isinstance(v, Opaque):
                return v
        if isinstance(a, Ptr) or isinstance(b, Ptr):
            return self._pointer_op(op, a, b, node)
        if isinstance(a, CONDITIONS) or isinstance(b, CONDITIONS):
            cond, other = (a, b) if isinstance(a, CONDITIONS) else (b, a)
            if op in ("==", "!=") and isinstance(other, int) and other in (0, 1):
                return cond if (other == 1) == (op == "==") else cond.negate()
            numeric = isinstance(other, (int, Fraction, Expr, *CONDITIONS))
            if op in ("+", "-", "*", "/", "<", "<=", ">", ">=") and numeric:
                # a C truth value in arithmetic is the integer 1 or 0
                a, b = (indicator(v) if isinstance(v, CONDITIONS) else v for v in (a, b))
        non_numbers = (*CONDITIONS, Aggregate, FuncRef, Text)
        if isinstance(a, non_numbers) or isinstance(b, non_numbers):
            raise self.refuse(f"unsupported operands of {op} ({_describe(a)}, {_describe(b)})", node)
        if isinstance(a, int) and isinstance(b, int):
            if op == "/":
                if b == 0:
                    raise self.refuse("integer division by zero", node)
                return int(a / b) if abs(a) < 2**52 and abs(b) < 2**52 else _int_div(a, b)
            if op in _INT_BINOPS:
                if op == "%" and b == 0:
                    raise self.refuse("integer remainder by zero", node)
                return _INT_BINOPS[op](a, b)
            return compare(op, a, b)
        if op in ("+", "-", "*"):
            return arith(op, a, b)
        if op == "/":
            if isinstance(b, (int, Fraction)):
                if b == 0:
                    raise self.refuse("division by the constant zero", node)
            else:
                self.require(SymCond("!=", b, const(0)), node)
            return arith("/", a, b)
        if op in ("<", "<=", ">", ">=", "==", "!="):
            return compare(op, a, b)
        raise self.refuse(f"operator {op} on real values", node)

    def _pointer_op(self, op: str, a: object, b: object, node: c_ast.Node) -> object:
        if op == "+" and isinstance(a, Ptr) and isinstance(b, int):
            return self._offset(a, b, node)
        if op == "+" and isinstance(b, Ptr) and isinstance(a, int):
            return self._offset(b, a, node)
        if op == "-" and isinstance(a, Ptr) and isinstance(b, int):
            return self._offset(a, -b, node)
        if op == "-" and isinstance(a, Ptr) and isinstance(b, Ptr) and a.obj == b.obj:
            return a.path[-1] - b.path[-1]
        if op in ("==", "!="):
            same = isinstance(a, Ptr) and isinstance(b, Ptr) and a == b
            return int(same == (op == "=="))
        if op in ("<", "<=", ">", ">=") and isinstance(a, Ptr) and isinstance(b, Ptr) and a.obj == b.obj:
            return compare(op, a.path[-1], b.path[-1])
        raise self.refuse(f"unsupported pointer operation {op}", node)


def _jump(kind: str) -> str:
    return "no jump" if kind == "value" else f"a {kind}"


def _implies(known: SymCond, cond: SymCond) -> bool:
    """Return whether ``known`` implies ``cond`` by their normal forms alone (``g > 0``: ``g >= 0``, ``g != 0``)."""
    op, g = known.normalised()
    other, h = cond.normalised()
    return g is h and (op == other or (op == ">" and other in (">=", "!=")))


def _int_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def _poison(value: object, what: str) -> object:
    if isinstance(value, Opaque):
        return value
    return Opaque(f"{what} of {_describe(value)}")


def _describe(value: object) -> str:
    if isinstance(value, Ptr):
        return f"pointer to {value.describe()}"
    if isinstance(value, Opaque):
        return f"unknown value: {value.reason}"
    if isinstance(value, Expr):
        return value.to_string()
    if isinstance(value, (*CONDITIONS, Choice)):
        return spell(value)
    return repr(value)


def _reports_error(stmt: c_ast.Node | None) -> bool:
    """Return whether a branch only reports an error: it calls an error-reporting function."""
    if stmt is None:
        return False
    for node in _walk(stmt):
        if isinstance(node, c_ast.FuncCall) and isinstance(node.name, c_ast.ID) and ERROR_CALL.search(node.name.name):
            return True
    return False


def _labels(stmt: c_ast.Node) -> tuple[str, ...]:
    """Return the names of the labels a block item carries (``a: b: stmt`` carries both)."""
    names = []
    while isinstance(stmt, c_ast.Label):
        names.append(stmt.name)
        stmt = stmt.stmt
    return tuple(names)


def _walk(node: c_ast.Node):
    yield node
    for _, child in node.children():
        yield from _walk(child)


def constant(node: c_ast.Constant) -> object:
    """Return the exact value of a C literal: int, Fraction (float32 literals rounded), Text or char code."""
    text = node.value
    if node.type == "string":
        return Text(text[1:-1])
    if node.type == "char":
        body = text[1:-1]
        return ord(body.encode().decode("unicode_escape")) if body else 0
    if node.type in ("float", "double", "long double"):
        digits = text.rstrip("fFlL")
        value = float.fromhex(digits) if digits.lower().startswith("0x") else float(digits)
        if text[-1] in "fF":
            value = float(np.float32(value))
        return Fraction(value)
    digits = text.rstrip("uUlL")
    if digits.lower().startswith("0x"):
        return int(digits, 16)
    if digits.lower().startswith("0b"):
        return int(digits, 2)
    if len(digits) > 1 and digits.startswith("0"):
        return int(digits, 8)
    return int(digits)

