"""``extract``: the right-hand side of a source-code FMU as expressions, or a refusal naming why.

Steps: read the model description; refuse hybrid models (event indicators
whose events change something, discrete-time variables) and FMUs without sources; unpack the archive; recognise the code layout from the
sources' text (Reference FMUs, OpenModelica, Dymola; anything else is a
generic wrapper); parse the layout's translation units; run the layout's
adapter over the symbolic interpreter; check that every derivative is a real
expression over state, input and parameter names; turn the breakpoint
searches of tables with constant data into ``table`` nodes (``tables``).
"""

from __future__ import annotations

import importlib
import re
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from fmireach.errors import FMUError, HybridModelError
from fmireach.expr import Expr, const
from fmireach.fmu import archive, read_model_description
from fmireach.fmu.extract.tables import recognise_tables
from fmireach.fmu.extract.values import Opaque
from fmireach.fmu.model_description import calculated_parameter_problem

#: Names of the layout adapters (modules of this package), tried in this order on the sources' text.
LAYOUTS = ("openmodelica", "dymola", "reference")
#: Resource files that mean the model lives outside the C sources.
_WRAPPED_MODELS = (".py", ".jar", ".m", ".dll", ".so", ".fmu")
#: Text in the sources of wrappers around another runtime.
_WRAPPER_MARKERS = ("Py_Initialize", "PyObject", "JNI_CreateJavaVM", "mexCall")


@dataclass(frozen=True)
class ExtractedODE:
    """Return value of ``extract``: dx/dt = f(x, u, p) as expressions, with its side conditions.

    ``derivatives`` maps each state (model-description order) to an expression
    over ``states``, ``inputs``, the names of ``parameters`` and possibly
    ``time``; it is valid where every ``side_conditions`` entry holds
    (``origins[i]`` is the file:line that imposed condition ``i``;
    ``constraints[i] = (op, g)`` is the same condition as ``g op 0``, op in
    ``> >= != ==``, for checking over sets).
    """

    path: str
    fmi_version: str
    generation_tool: str | None
    layout: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: dict[str, float]
    derivatives: dict[str, Expr]
    side_conditions: tuple[str, ...] = ()
    origins: tuple[str, ...] = ()
    constraints: tuple[tuple[str, Expr], ...] = ()


_QUOTED_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.MULTILINE)


def _sources(path: Path, info, root: Path) -> tuple[Path, list[Path]]:
    sources = root / "sources"
    files = [sources / f for f in info.source_files if f.endswith(".c")]
    if not files and sources.is_dir():
        # no build description: every top-level .c file that no other one #includes is a translation unit
        candidates = sorted(sources.glob("*.c"))
        included = {name.rsplit("/", 1)[-1] for f in candidates
                    for name in _QUOTED_INCLUDE.findall(f.read_text(errors="replace"))}
        files = [f for f in candidates if f.name not in included]
    if not files and not info.platforms:
        raise FMUError(f"{path}: the FMU holds neither C sources nor a binary (only "
                       f"{archive.MODEL_DESCRIPTION}): export it again with source code")
    if not files:
        raise FMUError(f"{path}: binary-only FMU (binaries for {', '.join(info.platforms)}, no C sources): it "
                       "can be simulated but not verified; export it with source code")
    if not sources.is_dir() and not info.platforms:
        raise FMUError(f"{path}: the FMU holds neither C sources nor a binary (only "
                       f"{archive.MODEL_DESCRIPTION}; it lists {files[0].name} as a source): export it again "
                       "with source code")
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise FMUError(f"{path}: source file {missing[0]} is listed in the model description but not in sources/")
    return sources, files


def _source_texts(files: list[Path], sources: Path, include_dirs: tuple[str, ...]) -> dict[str, str]:
    """Return the text of every listed source and of every file it ``#include``s from ``sources``, by file name.

    Layouts are recognised on what the build compiles: a listed ``all.c`` that
    includes ``model.c`` and ``fmi2Functions.c`` is the Reference FMUs' layout,
    one that includes ``dsmodel.c`` Dymola's. Quoted includes are followed
    recursively, resolved against the including file's folder, then ``sources``
    and the build's include folders; names that leave ``sources`` are not
    followed (the preprocessor refuses them).
    """
    root = sources.resolve()
    search = [sources] + [sources / d for d in include_dirs]
    texts: dict[str, str] = {}
    seen: set[Path] = set()
    pending = [f.resolve() for f in files]
    while pending:
        path = pending.pop()
        if path in seen or not path.is_file() or not path.is_relative_to(root):
            continue
        seen.add(path)
        text = path.read_text(errors="replace")
        texts.setdefault(path.name, text)
        for name in _QUOTED_INCLUDE.findall(text):
            for folder in [path.parent, *search]:
                candidate = (folder / name).resolve()
                if candidate.is_file():
                    pending.append(candidate)
                    break
    return texts


def _refuse_wrapper(path: Path, root: Path, texts: dict[str, str]) -> None:
    resources = root / "resources"
    wrapped = [p.name for p in resources.rglob("*") if p.suffix in _WRAPPED_MODELS] if resources.is_dir() else []
    for name, text in texts.items():
        marker = next((m for m in _WRAPPER_MARKERS if m in text), None)
        if marker is not None:
            raise FMUError(f"{path}: sources are a generic wrapper ({name} calls {marker}); the model lives "
                           f"elsewhere{' (resources/' + wrapped[0] + ')' if wrapped else ''} and cannot be extracted")
    raise FMUError(f"{path}: sources are a generic wrapper or an unknown layout: no Reference-FMU "
                   "calculateValues/getDerivatives, no OpenModelica <model>_functionODE, no Dymola dsmodel.c with TranslatedEquations"
                   + (f"; the model seems to live in resources/{wrapped[0]}" if wrapped else ""))


def _parameter_values(path: Path, info, parameters: dict[str, float] | None) -> dict[str, float]:
    values = dict(info.parameters)
    for name, value in (parameters or {}).items():
        if name in info.calculated_parameters:
            raise FMUError(f"{path}: {calculated_parameter_problem(info, name)}")
        if name not in values:
            raise FMUError(f"{path}: parameter {name!r} is not a real parameter of the FMU; "
                           f"known: {', '.join(sorted(values)) or 'none'}")
        values[name] = float(value)
    return values


def _refuse_hybrid(path: Path, info, parameters: dict[str, float] | None) -> None:
    """Refuse a model with events for a layout that does not mark what events change as unknown.

    A layout whose ``EVENT_STATE_OPAQUE`` is true gives every value decided at
    events (relations, discrete-time variables) an opaque value, so a
    derivative that depends on one is refused by name and the rest of the
    model is extracted; for any other layout such a value would read as its
    start value, which the binary may leave at the next event. Event
    indicators whose events change nothing (``_events_change_nothing``: the
    relations of a piecewise right-hand side, read on the current values) do
    not make the model hybrid.
    """
    if info.event_indicator_count > 0 and not _events_change_nothing(path, parameters):
        raise HybridModelError(f"{path}: hybrid model: {info.event_indicator_count} event indicator(s) "
                               "(when-clauses or state events); only continuous ODEs can be verified")
    discrete = next((v for v in info.variables if v.variability == "discrete"
                     and v.causality not in ("input", "parameter", "calculatedParameter")), None)
    if discrete is not None:
        raise HybridModelError(f"{path}: hybrid model: {discrete.name!r} is a discrete-time variable "
                               "(time events, sampled or when-equations); only continuous ODEs can be verified")


def _events_change_nothing(path: Path, parameters: dict[str, float] | None) -> bool:
    """Return whether the FMU's events change nothing: its hybrid automaton has one right-hand side and no resets.

    Its modes then differ only in the sides of the indicators (the automaton
    keeps those apart), no transition changes a state or a discrete value
    and every crossing was extracted, so the event update has nothing to do
    and the continuous-time equations hold through every event. False where
    the automaton cannot be extracted.
    """
    from fmireach.fmu.extract.hybrid import extract_hybrid

    try:
        automaton = extract_hybrid(path, parameters)
    except FMUError:
        return False
    first = automaton.modes[automaton.initial].derivatives
    return (not automaton.discrete and not automaton.refusals
            and all(not t.resets and not t.discrete for t in automaton.transitions)
            and all(m.derivatives == first for m in automaton.modes))


def extract(path: str | Path, parameters: dict[str, float] | None = None) -> ExtractedODE:
    """Return the extracted ODE of the source-code FMU at ``path``; FMUError (exit 2) naming the cause."""
    path = Path(path)
    info = read_model_description(path)
    if not info.states:
        raise FMUError(f"{path}: the model has no continuous states")
    values = _parameter_values(path, info, parameters)
    # the C front end (pycparser, the interpreter) is imported here: a run served from the cache never needs it
    from fmireach.fmu.extract import builtins
    from fmireach.fmu.extract.interpreter import Interpreter, Program
    from fmireach.fmu.extract.preprocess import parse_files, where
    from fmireach.fmu.extract.prune import PrunedFunction

    layouts = [importlib.import_module(f"fmireach.fmu.extract.{name}") for name in LAYOUTS]
    with tempfile.TemporaryDirectory(prefix="fmireach-") as tmp:
        root = archive.extract(path, Path(tmp) / "fmu")
        sources, files = _sources(path, info, root)
        texts = _source_texts(files, sources, info.include_dirs)
        layout = next((m for m in layouts if m.detect(texts)), None)
        if layout is None or not getattr(layout, "EVENT_STATE_OPAQUE", False):
            _refuse_hybrid(path, info, parameters)
        if layout is None:
            _refuse_wrapper(path, root, texts)
        try:
            selected = layout.translation_units(files, info) if hasattr(layout, "translation_units") else files
        except FMUError as exc:
            raise FMUError(f"{path}: {exc}") from None
        symbols = [v for v in info.variables if v.is_real and (
            v.name in info.states or v.name in info.inputs or v.name in values)]
        # bodies unreachable from the adapter's entry points are left out of the parse, unless one is called after all
        for roots in ([layout.roots(info)] if hasattr(layout, "roots") else []) + [None]:
            units = parse_files(selected, sources, info.defines, info.include_dirs, roots=roots)
            interp = Interpreter(Program(units), builtins.library(), parameters=values)
            try:
                results = layout.run(interp, info, symbols)
                break
            except PrunedFunction:
                continue
            except FMUError as exc:
                raise FMUError(f"{path}: {exc}") from None
            except RecursionError:
                raise FMUError(f"{path}: the code nests expressions or statements too deeply to interpret "
                               f"(near {where(interp.node)})") from None
    derivatives = {}
    allowed = set(info.states) | set(info.inputs) | set(values) | {"time"}
    for state, value in zip(info.states, results):
        derivatives[state] = _real_expression(path, state, value, allowed)
    derivatives = dict(zip(derivatives, recognise_tables(derivatives.values())))
    conditions = interp.side_conditions
    return ExtractedODE(
        path=str(path), fmi_version=info.fmi_version, generation_tool=info.generation_tool,
        layout=layout.NAME, states=tuple(info.states),
        inputs=tuple(n for n in info.inputs if info.variable(n).is_real),
        parameters=values, derivatives=derivatives,
        side_conditions=tuple(c.to_string() for c, _ in conditions),
        origins=tuple(w for _, w in conditions),
        constraints=tuple(c.normalised() for c, _ in conditions),
    )


def _real_expression(path: Path, state: str, value: object, allowed: set[str]) -> Expr:
    if isinstance(value, Opaque):
        raise FMUError(f"{path}: an opaque value reaches der({state}): {value.reason}")
    if isinstance(value, (int, Fraction)):
        return const(value)
    if not isinstance(value, Expr):
        raise FMUError(f"{path}: der({state}) is not a real value (got {type(value).__name__})")
    stray = sorted(value.variables() - allowed)
    if stray:
        raise FMUError(f"{path}: der({state}) depends on {stray[0]!r}, which is not a state, input or parameter")
    return value
