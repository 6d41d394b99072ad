"""Problem files (TOML): read, validate every key, return a frozen ``Problem``.

The format is documented in docs/reference.md#problem-file. Every error is one ``ProblemFileError``
reading ``FILE: key: what is wrong; what is expected``. ``load_problem`` (the API's
``fmireach.load_problem``, the loader of every command) reads the FMU's model description and the
network as soon as the file has named them, before any name is read, checks every name against
them and keeps both on the Problem for the run; ``parse_problem``, which it calls, checks
against a ``model_info`` (``states``, ``inputs``, ``parameters``) and a ``network``
(``n_inputs``, ``n_outputs``) given to it, or the file alone. A name written in the file
(docs/reference.md#names: ``damper.w_rel``, ``x[2]``, ``'damper.w_rel'``) becomes the model
description's own name for that variable.

Parameters (the FMU's values when ``model_info`` is given, overridden by
``[plant].parameters``) are substituted exactly into the controller inputs and
the specifications; with ``model_info``, states missing from ``[initial]`` take
their start values. The Problem then speaks of states (and ``y[j]``) only.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from fmireach.errors import ExpressionError, ProblemFileError
from fmireach.expr import Expr, names as name_tokens, parse, parse_condition, var
from fmireach.nn.modes import ModeRule, ModeSwitch
from fmireach.ode.options import ORDER_Q_RANGE, ORDER_T_RANGE
from fmireach.reach.spec import KINDS, Spec

#: Largest problem file read (bytes): a problem file is a page, not a data set.
MAX_FILE_SIZE = 1_000_000
VERDICTS = ("holds", "violated")
_NETWORK_OUTPUT = re.compile(r"y\[\d+\]")


@dataclass(frozen=True)
class Controller:
    """The network and its wiring: ``inputs`` (network input i as an expression of states),
    ``outputs`` (FMU input -> expression of the network outputs ``y[j]``), held for ``period`` seconds."""

    onnx: Path
    period: float
    inputs: tuple[Expr, ...]
    outputs: dict[str, Expr]
    #: A controller with a discrete state (``[controller].mode``): a network per mode, argmax to the new mode, a
    #: rule to the control (``fmireach.nn.modes``); ``onnx`` is then the initial mode's network and ``outputs``
    #: the initial mode's rule. None: one network, ``outputs`` of its ``y[j]``.
    modes: ModeSwitch | None = None


@dataclass(frozen=True)
class Key:
    """One optional ``[analysis]`` key: its type, default, range and meaning, and the option it sets.

    ``kind`` is "integer", "number" (a finite float, > 0 when ``lo`` is 0 and
    ``open_lo``) or "boolean"; ``lo``/``hi`` bound it (None: unbounded);
    ``sets`` names the integrator option (``IntegratorOptions``) or network
    propagation option (``PropagationOptions``) it maps onto, one to one.
    """

    kind: str
    default: Any
    lo: float | None
    hi: float | None
    doc: str
    sets: str | None = None
    open_lo: bool = False


#: The optional keys of ``[analysis]`` besides ``steps``/``horizon`` and ``split``: one table that the loader
#: checks against, that ``AnalysisOptions`` takes its defaults from and that docs/reference.md documents.
KEYS: dict[str, Key] = {
    "taylor_order": Key("integer", 8, *ORDER_T_RANGE, "order of the Taylor expansion in time", "order_t"),
    "space_order": Key("integer", 2, *ORDER_Q_RANGE, "order of the Taylor models in the initial-set variables",
                       "order_q"),
    "abs_tol": Key("number", 1e-10, 0, None, "target size of the last Taylor term of a step, which sets the "
                   "adaptive step size", "abs_tol", open_lo=True),
    "max_step": Key("number", None, 0, None, "largest integration step in seconds (default: the control period, "
                    "the horizon without a controller)", "max_step", open_lo=True),
    "min_step": Key("number", 1e-9, 0, None, "smallest integration step in seconds (at most `max_step`); a step "
                    "that cannot be validated at this size ends the cell as unknown", "min_step", open_lo=True),
    "max_steps": Key("integer", 2000, 1, 10**7, "integration steps allowed in one control period (the horizon "
                     "without a controller); a period that needs more ends the cell as unknown", "max_steps"),
    "max_cells": Key("integer", 1, 1, 10**6, "budget of cells: unknown cells are bisected while the budget allows "
                     "(`--max-cells` overrides; never fewer than the `split` grid)"),
    "network_pieces": Key("integer", 1, 1, 4096, "pieces of a cell over which the network is bounded in each "
                          "period, joined into one enclosure"),
    "network_tighten": Key("boolean", True, None, None, "bound the pre-activations after the first activation by "
                           "back-substitution (CROWN) besides the zonotope's bounds", "tighten"),
    "network_max_generators": Key("integer", None, 1, None, "box the smallest generators of the network's "
                                  "zonotope beyond this many after each activation (default: keep them all)",
                                  "max_generators"),
    "network_monomials": Key("boolean", False, None, None, "give every monomial of the states' Taylor models a "
                             "generator of its own in the network's input, so the controls feed back the states' "
                             "non-linear dependence on the cell with its sign (default: that part is boxed)"),
    "max_branches": Key("integer", 64, 1, 10**6, "branches of a cell with a mode controller (one per mode the "
                        "network may choose and per undecided rule condition) followed apart; beyond it the branches "
                        "of one mode are joined into their box hull"),
    "join_branches": Key("boolean", False, None, None, "join the branches of one mode into their box hull every "
                         "period (a mode controller), whatever their number"),
    "samples": Key("integer", 100, 0, 10**7, "falsification simulations from random initial points after the "
                   "corners of the initial box"),
    "seed": Key("integer", 0, 0, 2**63 - 1, "seed of the random points"),
}


@dataclass(frozen=True)
class AnalysisOptions:
    """Algorithm settings the file asks for; defaults follow ClosedLoopReachability.jl's TMJets setup.

    - ``taylor_order`` (8): order of the Taylor expansion in time (``orderT``);
    - ``space_order`` (2): order in the domain variables (``orderQ``);
    - ``abs_tol`` (1e-10): absolute tolerance of the adaptive step (TaylorModels.jl ``abstol``);
    - ``max_step`` (None: the control period or the horizon): largest integration step;
    - ``min_step`` (1e-9): below it a step that cannot be validated ends as unknown;
    - ``max_steps`` (2000): integration steps allowed per control period;
    - ``split`` ({}): initial-set cells per state, e.g. ``{x1 = 4}``;
    - ``max_cells`` (1): budget of cells for automatic refinement of unknown cells;
    - ``network_pieces`` (1): pieces of a cell over which the controller network is bounded in each
      period, joined into one enclosure (``fmireach.nn.pieces``; 1: the whole cell at once);
    - ``network_tighten`` (True), ``network_max_generators`` (None): the network propagation's
      ``PropagationOptions.tighten`` and ``max_generators``;
    - ``network_monomials`` (False): the network's input zonotope with a generator per monomial of the
      states' Taylor models (``fmireach.sets.to_monomial_zonotope``), instead of their non-linear part boxed;
    - ``max_branches`` (64), ``join_branches`` (False): the branches of a mode controller kept apart up to
      that many, else (or always, with ``join_branches``) those of one mode joined;
    - ``samples`` (100): falsification simulations (corners first, then random points);
    - ``seed`` (0): seed of the random points.

    The defaults and ranges are those of ``KEYS``.
    """

    taylor_order: int = KEYS["taylor_order"].default
    space_order: int = KEYS["space_order"].default
    abs_tol: float = KEYS["abs_tol"].default
    max_step: float | None = KEYS["max_step"].default
    min_step: float = KEYS["min_step"].default
    max_steps: int = KEYS["max_steps"].default
    split: dict[str, int] = field(default_factory=dict)
    max_cells: int = KEYS["max_cells"].default
    network_pieces: int = KEYS["network_pieces"].default
    network_tighten: bool = KEYS["network_tighten"].default
    network_max_generators: int | None = KEYS["network_max_generators"].default
    network_monomials: bool = KEYS["network_monomials"].default
    max_branches: int = KEYS["max_branches"].default
    join_branches: bool = KEYS["join_branches"].default
    samples: int = KEYS["samples"].default
    seed: int = KEYS["seed"].default


@dataclass(frozen=True)
class Problem:
    """A closed-loop (or, without controller, open-loop) reachability problem, as plain data.

    ``inputs`` maps FMU inputs not driven by the controller to ``(lo, hi)``
    (``lo == hi`` when fixed); ``initial`` maps states to ``(lo, hi)``;
    ``horizon`` is in seconds, ``steps`` the number of control periods (None
    without controller).
    """

    name: str
    path: Path
    fmu: Path
    parameters: dict[str, float]
    controller: Controller | None
    inputs: dict[str, tuple[float, float]]
    initial: dict[str, tuple[float, float]]
    specs: tuple[Spec, ...]
    horizon: float
    steps: int | None
    analysis: AnalysisOptions
    expect: str | None = None
    #: The network ``fmireach.load_problem`` read and checked, kept for the run (the engine's Plant uses it);
    #: not part of the problem's value: never compared, hashed or pickled (a worker process reads its own).
    network: Any = field(default=None, compare=False, repr=False)
    #: The FMU's model description the loader read (``fmireach.fmu.ModelInfo``), kept alike for the simulations.
    model_info: Any = field(default=None, compare=False, repr=False)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["network"] = state["model_info"] = None
        return state

    @property
    def states(self) -> tuple[str, ...]:
        """Return the state names of ``initial``, in the FMU's order when it was known."""
        return tuple(self.initial)


_TOP = ("name", "plant", "controller", "inputs", "initial", "spec", "analysis", "expect")
_PLANT = ("fmu", "parameters")
_CONTROLLER = ("onnx", "period", "inputs", "outputs")
_MODE_CONTROLLER = ("networks", "period", "inputs", "mode", "select", "decision", "rule")
_SPEC = ("kind", "during", "time", "where", "name", "at_steps")
#: How far (relative) a spec window may end past the horizon: steps * period rounds, the windows are written
#: in decimal; the last period is integrated to the window's end, no further.
WINDOW_ROUNDING = 1e-12
_ANALYSIS = ("steps", "horizon", "split", *KEYS)


class _Reader:
    """Validation helpers that know the file name, so every message starts the same way."""

    def __init__(self, path: Path):
        self.path = path
        #: What each variable of the FMU is ("a state", "an output", ...), for messages; set once known.
        self.kinds: dict[str, str] = {}
        #: Alias -> the state, input or parameter whose value it shares (same type and value reference).
        self.aliases: dict[str, str] = {}
        #: Calculated parameter -> what to say where [plant].parameters sets it (the parameters to set instead).
        self.calculated: dict[str, str] = {}

    def error(self, key: str, message: str) -> ProblemFileError:
        # a key is any TOML string, newlines included: quote it unless it prints as one line
        shown = key if key.isprintable() else repr(key)
        return ProblemFileError(f"{self.path}: {shown}: {message}")

    def table(self, value, key: str, allowed: tuple[str, ...] | None = None) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table, got {_kind(value)}")
        if allowed is not None:
            for k in value:
                if k not in allowed:
                    close = difflib.get_close_matches(k, allowed, n=1)
                    hint = f"did you mean {close[0]!r}?" if close else f"expected one of {', '.join(allowed)}"
                    raise self.error(_join(key, k), f"unknown key; {hint}")
        return value

    def names_table(self, value, key: str) -> dict:
        """Return a table keyed by variable names, TOML's dotted keys and sub-tables joined back (``body.v = 1``)."""
        flat: dict = {}

        def walk(table: dict, prefix: str) -> None:
            for k, v in table.items():
                if isinstance(v, dict) and v:
                    walk(v, prefix + k + ".")
                elif prefix + k in flat:  # body.v = 1 beside "body.v" = 2
                    raise self.error(_join(key, prefix + k), "given twice (as a dotted key and as a quoted one); "
                                     "expected one entry per name")
                else:
                    flat[prefix + k] = v

        walk(self.table(value, key), "")
        return flat

    def names(self, value, key: str, known, what: str) -> dict:
        """Return ``names_table`` keyed by the names of ``known`` the keys denote (as written without ``known``)."""
        out: dict = {}
        written: dict[str, str] = {}
        for k, v in self.names_table(value, key).items():
            name = self.name(k, _join(key, k), known, what)
            if name in out:
                raise self.error(_join(key, k), f"{name!r} is given twice (also as {written[name]!r}); "
                                 "expected one entry per variable")
            out[name], written[name] = v, k
        return out

    def number(self, value, key: str, *, positive=False, nonnegative=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected a number, got {_kind(value)}")
        try:
            x = float(value)
        except OverflowError:  # TOML integers are unbounded; float64 ends near 1.8e308
            raise self.error(key, "integer too large for float64; expected a finite number") from None
        if not math.isfinite(x):
            raise self.error(key, f"{value!r} is not finite; expected a finite number")
        if positive and not x > 0:
            raise self.error(key, f"{value!r} is not positive; expected a number > 0")
        if nonnegative and x < 0:
            raise self.error(key, f"{value!r} is negative; expected a number >= 0")
        return x

    def integer(self, value, key: str, lo: int, hi: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {_kind(value)}")
        if value < lo or (hi is not None and value > hi):
            bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise self.error(key, f"{value} is out of range; expected an integer {bound}")
        return value

    def range(self, value, key: str, *, allow_number: bool) -> tuple[float, float]:
        if allow_number and not isinstance(value, list):
            x = self.number(value, key)
            return (x, x)
        if not isinstance(value, list) or len(value) != 2:
            expected = "a number or [lo, hi]" if allow_number else "[lo, hi]"
            raise self.error(key, f"expected {expected}, got {_kind(value)}")
        lo, hi = (self.number(v, key) for v in value)
        if lo > hi:
            raise self.error(key, f"[{value[0]}, {value[1]}] has lo > hi; expected lo <= hi")
        return (lo, hi)

    def string(self, value, key: str) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {_kind(value)}")
        return value

    def file(self, value, key: str) -> Path:
        name = self.string(value, key)
        try:
            p = (self.path.parent / name).resolve()
            found = p.is_file()
        except (OSError, ValueError) as exc:  # a name longer than the file system allows, a NUL byte
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise self.error(key, f"{value!r} cannot be looked up ({reason}); "
                             "expected a path relative to the problem file") from None
        if not found:
            looked = str(p) if str(p).isprintable() else repr(str(p))
            raise self.error(key, f"{value!r} does not exist (looked for {looked}); "
                             "expected a path relative to the problem file")
        return p

    def name(self, name: str, key: str, known, what: str) -> str:
        """Return the name of ``known`` that ``name`` denotes (``name`` itself without ``known``)."""
        if known is None:
            return name
        found = name_tokens.matches(name, known)
        if not found:
            found = tuple(sorted({self.aliases[a] for a in name_tokens.matches(name, self.aliases)
                                  if self.aliases[a] in known}))
        if not found:
            wanted = f"{_article(what)} {what}"
            other = name_tokens.matches(name, self.kinds)
            if len(other) == 1:
                # a variable of the FMU in the wrong table: say what it is, and where such a variable is set
                kind = self.kinds[other[0]]
                if other[0] in self.calculated and key.startswith("plant.parameters."):
                    raise self.error(key, self.calculated[other[0]])
                home = _HOME.get(kind) if not key.startswith("analysis.") else None
                short = wanted.removesuffix(" of the FMU")
                if home is not None:
                    raise self.error(key, f"{name!r} is {_of_the_fmu(kind)}, not {short}: {home}")
                raise self.error(key, f"{name!r} is {_of_the_fmu(kind)}, not {short}; "
                                 f"{name_tokens.hint(name, known)}")
            raise self.error(key, f"{name!r} is not {wanted}; {name_tokens.hint(name, known)}")
        if len(found) > 1:
            raise self.error(key, name_tokens.ambiguous(name, found))
        return found[0]

    def others(self, names, expected: str = "a state or parameter") -> dict[str, str]:
        """Return what the FMU's variables outside ``names`` are, for the messages of expressions over ``names``."""
        if names is None:
            return {}
        return {n: f"{_of_the_fmu(kind)}, not {expected}" for n, kind in self.kinds.items() if n not in names}

    def expression(self, value, key: str, names, others=None) -> Expr:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = repr(value)
        try:
            return parse(self.string(value, key), names, others)
        except ExpressionError as exc:
            raise self.error(key, str(exc)) from None


#: Where a problem file sets a variable of each kind, for a name written in another table.
_HOME = {"a state": "give its range in [initial]", "a parameter": "set it in [plant].parameters",
         "an input": "give its value or range in [inputs], or drive it by [controller].outputs"}


def _article(noun: str) -> str:
    """Return "an" before a noun that starts with a vowel sound here (an input, an output), else "a"."""
    return "an" if noun[0] in "aeiou" else "a"


def _of_the_fmu(kind: str) -> str:
    """Return ``kind`` ("a state", "a parameter without a real start value") said of the FMU's variable."""
    noun, without, rest = kind.partition(" without ")
    return f"{noun} of the FMU{without}{rest}"


def _kind(value) -> str:
    if isinstance(value, bool):
        return "a boolean"
    return {dict: "a table", list: "an array", str: f"the string {value!r}", int: "an integer",
            float: "a float"}.get(type(value), type(value).__name__)


def _join(key: str, sub: str) -> str:
    return f"{key}.{sub}" if key else sub


def _read_toml(path: Path) -> dict:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_SIZE:
            raise ProblemFileError(f"{path}: file of {size} bytes is too large; at most {MAX_FILE_SIZE} bytes")
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot be read ({exc.strerror or exc}); "
                               "expected a TOML problem file") from None
    except UnicodeDecodeError:
        raise ProblemFileError(f"{path}: not UTF-8 text; expected a TOML problem file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: TOML syntax: {exc}; expected a TOML problem file") from None
    except RecursionError:
        # tomllib recurses once per level of nested arrays or inline tables
        raise ProblemFileError(f"{path}: arrays or inline tables nested too deeply; "
                               "expected a TOML problem file") from None


def parse_problem(path, *, model_info=None, network=None) -> Problem:
    """Return the Problem of the TOML file ``path``, every key validated (ProblemFileError otherwise).

    Names are checked against ``model_info`` and ``network`` when they are given; without them
    only their form is (``load_problem`` reads the FMU and the network the file names).
    """
    return _load(Path(path), lambda fmu, onnx: (model_info, network))


def load_problem(path) -> Problem:
    """Return the problem at ``path`` checked against its FMU's model description and network, both kept on it.

    Both are read once the file has named them (``plant.fmu``, ``controller.onnx``) and before
    any name is, so every name is checked against the FMU's own list. The network passes the
    checks of ``fmireach.nn.load`` (finite weights, supported nodes). The run uses what is read
    here (``Problem.model_info``, ``Problem.network``) instead of reading it again.
    """
    from fmireach.fmu import read_model_description
    from fmireach.nn import load as load_network

    read = {}

    def describe(fmu: Path, onnx: Path | None):
        read["info"] = read_model_description(fmu)
        read["network"] = load_network(onnx, cached=True) if onnx is not None else None
        return read["info"], read["network"]

    problem = _load(Path(path), describe)
    return dataclasses.replace(problem, network=read.get("network"), model_info=read["info"])


def _load(path: Path, describe: Callable[[Path, Path | None], tuple[Any, Any]]) -> Problem:
    """Return the Problem of ``path``, names checked against the model info and network of ``describe(fmu, onnx)``."""
    r = _Reader(path)
    doc = r.table(_read_toml(path), "", _TOP)
    name = r.string(doc["name"], "name") if "name" in doc else path.stem
    if "plant" not in doc:
        raise r.error("plant", "missing; expected a [plant] table with fmu = \"MODEL.fmu\"")
    plant = r.table(doc["plant"], "plant", _PLANT)
    if "fmu" not in plant:
        raise r.error("plant.fmu", "missing; expected the FMU path relative to the problem file")
    fmu = r.file(plant["fmu"], "plant.fmu")
    c = onnx = None
    networks = None
    if "controller" in doc and isinstance(doc["controller"], dict) and "mode" in doc["controller"]:
        for k, instead in (("onnx", "networks = [...] (one per mode)"), ("outputs", "[controller.rule] (per mode)")):
            if k in doc["controller"]:
                raise r.error(f"controller.{k}", f"a controller with mode takes {instead} instead")
        c = r.table(doc["controller"], "controller", _MODE_CONTROLLER)
        networks = _mode_networks(r, c)
        onnx = networks[0]
    elif "controller" in doc:
        c = r.table(doc["controller"], "controller", _CONTROLLER)
        for k in _CONTROLLER:
            if k not in c:
                raise r.error(f"controller.{k}", "missing; expected " + {
                    "onnx": "the ONNX path relative to the problem file",
                    "period": "the control period in seconds (> 0)",
                    "inputs": "a list of expressions, network input i in FMU names",
                    "outputs": "a table FMU input = expression of y[j]"}[k])
        onnx = r.file(c["onnx"], "controller.onnx")
    model_info, network = describe(fmu, onnx)

    states = None if model_info is None else tuple(model_info.states)
    fmu_inputs = None if model_info is None else tuple(model_info.inputs)
    fmu_parameters = None if model_info is None else dict(model_info.parameters)
    if model_info is not None:
        from fmireach.fmu.model_description import calculated_parameter_problem

        r.kinds = _kinds(model_info)
        r.aliases = _aliases(model_info)
        r.calculated = {n: calculated_parameter_problem(model_info, n)
                        for n in getattr(model_info, "calculated_parameters", {})}
    parameters = {k: r.number(v, f"plant.parameters.{k}") for k, v in
                  r.names(plant.get("parameters", {}), "plant.parameters", fmu_parameters,
                          "parameter of the FMU").items()}
    values = {**(fmu_parameters or {}), **parameters}
    expr_names = None if states is None else set(states) | set(values)
    if expr_names is not None:
        # an alias in an expression is the variable it shares its value with
        renames = {a: values[c] if c in values else var(c) for a, c in r.aliases.items() if c in expr_names}
        expr_names |= set(renames)
        values = {**values, **renames}

    if networks is not None:
        controller = _mode_controller(r, c, networks, expr_names, fmu_inputs, network, values)
    else:
        controller = None if c is None else _controller(r, c, onnx, expr_names, fmu_inputs, network, values)
    driven = set(controller.outputs) if controller else set()

    inputs = {}
    for k, v in r.names(doc.get("inputs", {}), "inputs", fmu_inputs, "input of the FMU").items():
        key = f"inputs.{k}"
        if k in driven:
            raise r.error(key, f"{k!r} is driven by [controller].outputs; expected it in one place only")
        inputs[k] = r.range(v, key, allow_number=True)
    if fmu_inputs is not None:
        for u in fmu_inputs:
            if u not in driven and u not in inputs:
                raise r.error("inputs", f"FMU input {u!r} is neither driven by [controller].outputs nor listed; "
                              f"expected e.g. {_toml_key(u)} = 0.0 or {_toml_key(u)} = [lo, hi] in [inputs]")

    initial = {k: r.range(v, f"initial.{k}", allow_number=True)
               for k, v in r.names(doc.get("initial", {}), "initial", states, "state of the FMU").items()}
    if model_info is not None:
        initial = _complete_initial(r, initial, model_info)

    analysis_table = r.table(doc.get("analysis", {}), "analysis", _ANALYSIS)
    horizon, steps = _horizon(r, analysis_table, controller)
    analysis = _analysis(r, analysis_table, states, initial)

    spec_list = doc.get("spec", [])
    if not isinstance(spec_list, list):
        raise r.error("spec", f"expected an array of tables [[spec]], got {_kind(spec_list)}")
    specs = tuple(spec for i, s in enumerate(spec_list)
                  for spec in _specs(r, s, f"spec[{i}]", expr_names, values, horizon, controller, steps))

    expect = None
    if "expect" in doc:
        expect = r.string(doc["expect"], "expect")
        if expect not in VERDICTS:
            raise r.error("expect", f"{expect!r} is not a verdict; expected one of {', '.join(VERDICTS)}")
    return Problem(name, path.resolve(), fmu, parameters, controller, inputs, initial, specs, horizon, steps,
                   analysis, expect)


_CAUSALITY = {"input": "an input", "output": "an output", "local": "a local variable", "parameter": "a parameter",
              "calculatedParameter": "a calculated parameter", "structuralParameter": "a structural parameter",
              "independent": "the independent variable"}


def _aliases(model_info) -> dict[str, str]:
    """Return each alias of a state, input or parameter: a variable of the same type and value reference.

    FMI 2 lists a variable's aliases as variables of their own sharing its value
    reference (OpenModelica's ``add1.u2`` is the state ``integrator.y``); they
    denote the same value, so a problem file may write either name.
    """
    primary = set(model_info.states) | set(model_info.inputs) | set(model_info.parameters)
    groups: dict[tuple, list[str]] = {}
    for v in getattr(model_info, "variables", ()):
        groups.setdefault((v.type, v.value_reference), []).append(v.name)
    aliases = {}
    for names in groups.values():
        canonical = [n for n in names if n in primary]
        if len(canonical) == 1:
            aliases.update({n: canonical[0] for n in names if n != canonical[0] and not n.startswith("der(")})
    return aliases


def _kinds(model_info) -> dict[str, str]:
    """Return what each variable of the model description is: a state, an input, an output, ..."""
    kinds = {v.name: "a parameter without a real start value" if v.causality == "parameter"
             else _CAUSALITY.get(v.causality, "a variable")
             for v in getattr(model_info, "variables", ()) if not v.name.startswith("der(")}
    kinds.update({s: "a state" for s in model_info.states})
    kinds.update({u: "an input" for u in model_info.inputs})
    kinds.update({p: "a parameter" for p in model_info.parameters})
    # every FMU has its independent variable, listed or not (OpenModelica's FMI 2 exports do not list it)
    kinds.setdefault("time", _CAUSALITY["independent"])
    return kinds


def _toml_key(name: str) -> str:
    """Return ``name`` as a TOML key: bare when TOML allows it, else quoted (``"x[2]"``, ``"damper.w_rel"``)."""
    if all(ch.isascii() and (ch.isalnum() or ch in "_-") for ch in name):
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _substitute(e: Expr, values: Mapping[str, float | Expr]) -> Expr:
    used = {k: values[k] for k in e.variables() if k in values}
    return e.substitute(used) if used else e


def _controller(r: _Reader, c: dict, onnx: Path, expr_names, fmu_inputs, network, values) -> Controller:
    period = r.number(c["period"], "controller.period", positive=True)
    if not isinstance(c["inputs"], list) or not c["inputs"]:
        raise r.error("controller.inputs", f"expected a non-empty array of expressions, got {_kind(c['inputs'])}")
    if network is not None and len(c["inputs"]) != network.n_inputs:
        given, wanted = len(c["inputs"]), network.n_inputs
        raise r.error("controller.inputs", f"{given} expression{'s' if given != 1 else ''} for a network with "
                      f"{wanted} input{'s' if wanted != 1 else ''}; expected one expression per network input")
    others = r.others(expr_names)
    inputs = tuple(_substitute(r.expression(v, f"controller.inputs[{i}]", expr_names, others), values)
                   for i, v in enumerate(c["inputs"]))
    y_names = None if network is None else {f"y[{j}]" for j in range(network.n_outputs)}
    outputs = {}
    table = r.names(c["outputs"], "controller.outputs", fmu_inputs, "input of the FMU")
    if not table:
        raise r.error("controller.outputs", "empty; expected at least one FMU input = expression of y[j]")
    for k, v in table.items():
        key = f"controller.outputs.{k}"
        e = r.expression(v, key, y_names, r.others(y_names, "a network output"))
        # y[j] is a network output here and only here: no FMU variable may appear
        stray = sorted(n for n in e.variables() if not _NETWORK_OUTPUT.fullmatch(n))
        if stray:
            raise r.error(key, f"{stray[0]!r} is not a network output; expected an expression of y[0], y[1], ...")
        outputs[k] = e
    return Controller(onnx, period, inputs, outputs)


def _mode_networks(r: _Reader, c: dict) -> list[Path]:
    """Return the files of ``[controller].networks`` (one per mode, checked to exist)."""
    if "networks" not in c:
        raise r.error("controller.networks", "missing; expected an array of ONNX paths, the network of mode i "
                      "at position i (relative to the problem file)")
    if not isinstance(c["networks"], list) or not c["networks"]:
        raise r.error("controller.networks", f"expected a non-empty array of ONNX paths, got {_kind(c['networks'])}")
    return [r.file(v, f"controller.networks[{i}]") for i, v in enumerate(c["networks"])]


_MODE = ("name", "values", "initial")
_RULE = ("outputs", "unchanged")
_UNCHANGED = ("where", "outputs")


def _mode_controller(r: _Reader, c: dict, networks: list[Path], expr_names, fmu_inputs, network,
                     values) -> Controller:
    """Return the Controller of a ``[controller]`` with ``mode``: a network per mode, argmax, a rule per mode."""
    from fmireach.nn import load as load_network

    _require(r, c, "controller", {"period": "the control period in seconds (> 0)",
                                  "inputs": "a list of expressions, network input i in FMU names",
                                  "rule": "a table: per mode value, outputs = { INPUT = \"expression of states\" }"})
    period = r.number(c["period"], "controller.period", positive=True)
    m = r.table(c["mode"], "controller.mode", _MODE)
    _require(r, m, "controller.mode", {"name": "the mode variable's name (a string)",
                                       "values": "an array of the mode names, mode j being network output j",
                                       "initial": "the mode of the first period, one of values"})
    name = r.string(m["name"], "controller.mode.name")
    if not isinstance(m["values"], list) or len(m["values"]) < 2:
        raise r.error("controller.mode.values", f"expected an array of at least two mode names, got {_kind(m['values'])}")
    modes = tuple(r.string(v, f"controller.mode.values[{i}]") for i, v in enumerate(m["values"]))
    if len(set(modes)) != len(modes):
        raise r.error("controller.mode.values", "a mode name is repeated; expected distinct names")
    initial = r.string(m["initial"], "controller.mode.initial")
    if initial not in modes:
        raise r.error("controller.mode.initial", f"{initial!r} is not one of controller.mode.values; "
                      f"expected one of {', '.join(modes)}")
    if len(networks) != len(modes):
        raise r.error("controller.networks", f"{len(networks)} networks for {len(modes)} modes; expected one "
                      "network per mode, in the order of controller.mode.values")
    for key, only in (("select", "mode"), ("decision", "argmax")):
        if key in c and r.string(c[key], f"controller.{key}") != only:
            raise r.error(f"controller.{key}", f"{c[key]!r} is not supported; expected {only!r}")
    if not isinstance(c["inputs"], list) or not c["inputs"]:
        raise r.error("controller.inputs", f"expected a non-empty array of expressions, got {_kind(c['inputs'])}")
    if network is not None:
        for i, path in enumerate(networks):
            net = network if i == 0 else load_network(path, cached=True)
            if net.n_inputs != len(c["inputs"]) or net.n_outputs != len(modes):
                raise r.error(f"controller.networks[{i}]", f"the network has {net.n_inputs} inputs and "
                              f"{net.n_outputs} outputs; expected {len(c['inputs'])} inputs (controller.inputs) "
                              f"and {len(modes)} outputs, one score per mode")
    others = r.others(expr_names)
    inputs = tuple(_substitute(r.expression(v, f"controller.inputs[{i}]", expr_names, others), values)
                   for i, v in enumerate(c["inputs"]))
    rules = _mode_rules(r, r.table(c["rule"], "controller.rule", modes), modes, expr_names, others, fmu_inputs,
                        values)
    start = modes.index(initial)
    switch = ModeSwitch(name, modes, start, tuple(networks), rules)
    return Controller(networks[start], period, inputs, dict(rules[start].outputs), switch)


def _mode_rules(r: _Reader, table: dict, modes: tuple[str, ...], expr_names, others, fmu_inputs,
                values) -> tuple[ModeRule, ...]:
    """Return the rule of each mode from ``[controller.rule]`` (every mode present, each driving the same inputs)."""
    rules: list[ModeRule] = []
    order: list[str] = []
    for mode in modes:
        key = f"controller.rule.{_toml_key(mode)}"
        if mode not in table:
            raise r.error(key, "missing; expected { outputs = { INPUT = \"expression of states\" } } for every mode")
        entry = r.table(table[mode], key, _RULE)
        _require(r, entry, key, {"outputs": "a table INPUT = \"expression of states\""})
        outputs = _rule_outputs(r, entry["outputs"], f"{key}.outputs", expr_names, others, fmu_inputs, values)
        order = order if rules else list(outputs)
        driven = set(order)
        where = kept = None
        if "unchanged" in entry:
            u = r.table(entry["unchanged"], f"{key}.unchanged", _UNCHANGED)
            both = "where = \"condition\" and outputs = { INPUT = \"expression\" }, the control when the mode is kept " \
                "and where holds"
            _require(r, u, f"{key}.unchanged", dict.fromkeys(_UNCHANGED, both))
            try:
                cond = parse_condition(r.string(u["where"], f"{key}.unchanged.where"), expr_names, others)
            except ExpressionError as exc:
                raise r.error(f"{key}.unchanged.where", str(exc)) from None
            where = tuple(type(q)(_substitute(q.expr, values), q.strict) for q in cond.inequalities)
            kept = _rule_outputs(r, u["outputs"], f"{key}.unchanged.outputs", expr_names, others, fmu_inputs, values)
            if set(kept) != set(outputs):
                raise r.error(f"{key}.unchanged.outputs", f"drives {sorted(kept)}, the mode's outputs "
                              f"{sorted(outputs)}; expected the same inputs")
        if set(outputs) != driven:
            raise r.error(f"{key}.outputs", f"drives {sorted(outputs)}, another mode {sorted(driven)}; expected "
                          "every mode to drive the same inputs")
        rules.append(ModeRule(tuple((k, outputs[k]) for k in order), where,
                              None if kept is None else tuple((k, kept[k]) for k in order)))
    return tuple(rules)


def _require(r: _Reader, table: dict, key: str, expected: dict[str, str]) -> None:
    """Return nothing; raise naming the first key of ``expected`` missing from ``table`` and what it expects."""
    for k, what in expected.items():
        if k not in table:
            raise r.error(_join(key, k), f"missing; expected {what}")


def _rule_outputs(r: _Reader, value, key: str, expr_names, others, fmu_inputs, values) -> dict[str, Expr]:
    """Return a rule's table INPUT = expression of the states, inputs checked against the FMU's."""
    table = r.names(value, key, fmu_inputs, "input of the FMU")
    if not table:
        raise r.error(key, "empty; expected at least one FMU input = expression of the states")
    return {k: _substitute(r.expression(v, f"{key}.{k}", expr_names, others), values) for k, v in table.items()}


def _specs(r: _Reader, s, key: str, expr_names, values, horizon: float, controller, steps) -> tuple[Spec, ...]:
    """Return the specs of one ``[[spec]]``: itself, or with ``at_steps = [k0, k1]`` one ``at`` spec per sampling
    instant k tau, k0 <= k <= k1 (the condition required at those instants only)."""
    if not isinstance(s, dict) or "at_steps" not in s:
        return (_spec(r, s, key, expr_names, values, horizon),)
    if controller is None:
        raise r.error(f"{key}.at_steps", "counts control periods but there is no [controller]; expected during")
    if s.get("kind") != "always" or "during" in s or "time" in s:
        raise r.error(key, "at_steps = [k0, k1] goes with kind = \"always\" and neither during nor time")
    v = s["at_steps"]
    if not isinstance(v, list) or len(v) != 2:
        raise r.error(f"{key}.at_steps", f"expected [k0, k1], first and last step, got {_kind(v)}")
    k0 = r.integer(v[0], f"{key}.at_steps", 0, steps)
    k1 = r.integer(v[1], f"{key}.at_steps", k0, steps)
    rest = {k: x for k, x in s.items() if k not in ("at_steps", "kind")}
    return tuple(_spec(r, {**rest, "kind": "at", "time": k * controller.period}, key, expr_names, values, horizon)
                 for k in range(k0, k1 + 1))


def _complete_initial(r: _Reader, initial: dict, model_info) -> dict:
    out = {}
    for s in model_info.states:
        if s in initial:
            out[s] = initial[s]
            continue
        start = model_info.variable(s).start if hasattr(model_info, "variable") else None
        if isinstance(start, bool) or not isinstance(start, (int, float)) or not math.isfinite(start):
            raise r.error(f"initial.{s}", f"state {s!r} has no numeric start value in the FMU; "
                          f"expected {_toml_key(s)} = [lo, hi] in [initial]")
        out[s] = (float(start), float(start))
    return out


def _horizon(r: _Reader, a: dict, controller: Controller | None) -> tuple[float, int | None]:
    if ("steps" in a) == ("horizon" in a):
        raise r.error("analysis", "give exactly one of steps (control periods) and horizon (seconds)")
    if "steps" in a:
        steps = r.integer(a["steps"], "analysis.steps", 1)
        if controller is None:
            raise r.error("analysis.steps", "counts control periods but there is no [controller]; "
                          "expected horizon = SECONDS")
        try:
            horizon = steps * controller.period
        except OverflowError:  # steps beyond float64
            horizon = math.inf
        if not math.isfinite(horizon):
            raise r.error("analysis.steps", f"{steps} periods of {controller.period:g} s overflow float64; "
                          "expected fewer steps")
        return horizon, steps
    horizon = r.number(a["horizon"], "analysis.horizon", positive=True)
    if controller is None:
        return horizon, None
    periods = horizon / controller.period
    if not math.isfinite(periods):
        raise r.error("analysis.horizon", f"{horizon:g} s is {periods} control periods of {controller.period:g} s; "
                      "expected a horizon of finitely many periods")
    steps = round(periods)
    if steps < 1 or not math.isclose(steps * controller.period, horizon, rel_tol=1e-9, abs_tol=0.0):
        raise r.error("analysis.horizon", f"{horizon:g} s is not a whole number of control periods "
                      f"({controller.period:g} s); expected a multiple of the period, or steps = N")
    return horizon, steps


def _analysis(r: _Reader, a: dict, states, initial: dict) -> AnalysisOptions:
    kw: dict[str, Any] = {}
    for k, spec in KEYS.items():
        if k not in a:
            continue
        key = f"analysis.{k}"
        if spec.kind == "integer":
            kw[k] = r.integer(a[k], key, spec.lo, spec.hi)
        elif spec.kind == "boolean":
            if not isinstance(a[k], bool):
                raise r.error(key, f"expected true or false, got {_kind(a[k])}")
            kw[k] = a[k]
        else:
            kw[k] = r.number(a[k], key, positive=True)
    if "min_step" in kw and "max_step" in kw and kw["min_step"] > kw["max_step"]:
        raise r.error("analysis.min_step", f"{kw['min_step']:g} s is above max_step = {kw['max_step']:g} s; "
                      "expected min_step <= max_step")
    known = states if states is not None else (initial or None)
    split = {k: r.integer(v, f"analysis.split.{k}", 1, 10**4)
             for k, v in r.names(a.get("split", {}), "analysis.split", known, "state").items()}
    cells = math.prod(split.values()) if split else 1
    if cells > 10**6:
        raise r.error("analysis.split", f"{cells} cells is too many; expected at most 1000000")
    kw["split"] = split
    return AnalysisOptions(**kw)


def _spec(r: _Reader, s, key: str, expr_names, values, horizon: float) -> Spec:
    s = r.table(s, key, _SPEC)
    if "kind" not in s:
        raise r.error(f"{key}.kind", f"missing; expected one of {', '.join(KINDS)}")
    kind = r.string(s["kind"], f"{key}.kind")
    if kind not in KINDS:
        close = difflib.get_close_matches(kind, KINDS, n=1)
        raise r.error(f"{key}.kind", f"{kind!r} is not a kind" + (f"; did you mean {close[0]!r}?" if close else
                                                                  f"; expected one of {', '.join(KINDS)}"))
    if kind == "at":
        if "during" in s or "time" not in s:
            raise r.error(key, "kind 'at' takes time = T (seconds), not during")
        t = r.number(s["time"], f"{key}.time", nonnegative=True)
        window = (t, t)
    else:
        if "time" in s or "during" not in s:
            raise r.error(key, f"kind {kind!r} takes during = [t0, t1] (seconds), not time")
        window = r.range(s["during"], f"{key}.during", allow_number=False)
        if window[0] < 0:
            raise r.error(f"{key}.during", "starts before t = 0; expected 0 <= t0 <= t1")
    if window[1] > horizon * (1 + WINDOW_ROUNDING):
        raise r.error(f"{key}.{'time' if kind == 'at' else 'during'}",
                      f"ends at {window[1]:g} s, after the analysis horizon {horizon:g} s; "
                      "expected a window inside the horizon")
    if "where" not in s:
        raise r.error(f"{key}.where", "missing; expected a condition such as \"x >= 0 and y < 1\"")
    try:
        cond = parse_condition(r.string(s["where"], f"{key}.where"), expr_names, r.others(expr_names))
    except ExpressionError as exc:
        raise r.error(f"{key}.where", str(exc)) from None
    conditions = tuple(type(q)(_substitute(q.expr, values), q.strict) for q in cond.inequalities)
    text = r.string(s["name"], f"{key}.name") + ": " + cond.text if "name" in s else cond.text
    return Spec(kind, window, conditions, text, r.string(s["name"], f"{key}.name") if "name" in s else "")
