"""The model description of an FMU (FMI 2.0 and 3.0) as plain, frozen data.

Read through fmpy after ``fmireach.fmu.archive`` has checked the archive and
its XML; nothing here runs the FMU.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

import fmpy

from fmireach.errors import FMUError
from fmireach.fmu import archive

#: FMI types that carry a real (floating-point) value.
REAL_TYPES = ("Real", "Float64", "Float32")

_SHARED_LIBRARY_SUFFIXES = (".so", ".dll", ".dylib")


@dataclass(frozen=True)
class Variable:
    """One model variable, its attributes as the model description states them."""

    name: str
    value_reference: int
    causality: str
    variability: str
    type: str
    start: float | int | bool | str | None = None
    unit: str | None = None
    description: str | None = None
    initial: str | None = None

    @property
    def is_real(self) -> bool:
        """Return whether the variable holds a floating-point value."""
        return self.type in REAL_TYPES


@dataclass(frozen=True)
class ModelInfo:
    """Return value of ``read_model_description``: what fmireach needs to know of an FMU.

    ``states`` are in ModelStructure derivative order; ``derivatives`` maps each
    state to the name of its derivative variable. ``source_files`` are relative
    to the archive's ``sources/`` folder; ``defines`` and ``include_dirs`` are
    those of the build description (FMI 3) and empty for FMI 2.
    ``calculated_parameters`` maps each calculated parameter to the variables
    that its InitialUnknown says it depends on, None where it does not say.
    """

    path: str
    fmi_version: str
    model_name: str
    model_identifiers: dict[str, str]
    generation_tool: str | None
    guid: str | None
    variables: tuple[Variable, ...]
    states: tuple[str, ...]
    derivatives: dict[str, str]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: dict[str, float]
    event_indicator_count: int
    source_files: tuple[str, ...]
    defines: dict[str, str | None]
    include_dirs: tuple[str, ...]
    has_model_exchange: bool
    has_co_simulation: bool
    platforms: tuple[str, ...]
    provides_directional_derivative: bool
    calculated_parameters: dict[str, tuple[str, ...] | None] = field(default_factory=dict)
    _by_name: dict[str, Variable] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_name", {v.name: v for v in self.variables})

    @property
    def model_identifier(self) -> str:
        """Return the model-exchange identifier, or the co-simulation one when there is no ME."""
        return self.model_identifiers.get("ModelExchange") or self.model_identifiers["CoSimulation"]

    @property
    def instantiation_token(self) -> str | None:
        """Return the FMI 3 name of ``guid``."""
        return self.guid

    def variable(self, name: str) -> Variable:
        """Return the variable called ``name``; FMUError naming the FMU when there is none."""
        try:
            return self._by_name[name]
        except KeyError:
            raise FMUError(f"{self.path}: no variable {name!r} in the model description") from None


def _start_value(type_: str, start: str | None) -> float | int | bool | str | None:
    """Return the start attribute converted to the variable's type."""
    if start is None:
        return None
    text = str(start).strip()
    try:
        if type_ in REAL_TYPES:
            return float(text)
        if type_ == "Boolean":
            return text in ("true", "1")
        if type_ == "Integer" or type_.startswith(("Int", "UInt")) or type_ == "Enumeration":
            return int(text)
    except ValueError:
        # FMI 3 arrays carry space-separated start lists; keep them as text.
        return text
    return text


def _variable(mv: object) -> Variable:
    """Return a ``Variable`` from an fmpy ModelVariable."""
    type_ = mv.type
    unit = mv.unit
    if unit is None and mv.declaredType is not None:
        unit = mv.declaredType.unit
    return Variable(
        name=mv.name,
        value_reference=int(mv.valueReference),
        causality=mv.causality or "local",
        variability=mv.variability or ("continuous" if type_ in REAL_TYPES else "discrete"),
        type=type_,
        start=_start_value(type_, mv.start),
        unit=unit,
        description=mv.description,
        initial=mv.initial,
    )


def _platforms(names: tuple[str, ...]) -> tuple[str, ...]:
    """Return the platform folders under ``binaries/`` that hold a shared library."""
    found = []
    for name in names:
        parts = PurePosixPath(name).parts
        if len(parts) == 3 and parts[0] == "binaries" and parts[2].endswith(_SHARED_LIBRARY_SUFFIXES):
            if parts[1] not in found:
                found.append(parts[1])
    return tuple(found)


def _build(md: object) -> tuple[tuple[str, ...], dict[str, str | None], tuple[str, ...]]:
    """Return source files, preprocessor definitions and include directories of the build."""
    files: list[str] = []
    defines: dict[str, str | None] = {}
    include_dirs: list[str] = []
    for configuration in md.buildConfigurations:
        for file_set in configuration.sourceFileSets:
            files += [f for f in file_set.sourceFiles if f not in files]
            for definition in file_set.preprocessorDefinitions:
                defines[definition.name] = definition.value
            include_dirs += [d for d in file_set.includeDirectories if d not in include_dirs]
    return tuple(files), defines, tuple(include_dirs)


#: fmpy validation problems that concern metadata fmireach never reads: exporting tools write them
#: (OpenModelica leaves units undeclared, Simulink gives enumerations a continuous variability).
_METADATA_PROBLEMS = re.compile(r'^The (display )?unit "[^"]*" of (the )?variable|is of type Enumeration and must have '
                                r'variability != "continuous"')


def _read(path: Path) -> object:
    """Return fmpy's model description; FMUError with the first problem that is not about metadata only."""
    try:
        return fmpy.read_model_description(str(path), validate=True)
    except Exception as exc:  # fmpy raises bare Exception as well as its ValidationError
        problems = [str(p) for p in getattr(exc, "problems", None) or [str(exc)]]
        serious = [p for p in problems if not _METADATA_PROBLEMS.search(p)]
        if serious or not getattr(exc, "problems", None):
            # schema messages quote the offending value, newlines included; an error is one line
            first = (serious or problems)[0]
            raise FMUError(f"{path}: invalid {archive.MODEL_DESCRIPTION}: {' '.join(first.split())}") from exc
    return fmpy.read_model_description(str(path), validate=False)


def read_model_description(path: str | Path) -> ModelInfo:
    """Return the model description of the FMU at ``path``, after checking the archive.

    Raises ``FMUError`` naming the file and the cause when the archive is unsafe
    or the model description is missing, invalid or not FMI 2.0 / 3.0.
    """
    path = Path(path)
    root = archive.check_fmu(path)
    version = root.get("fmiVersion", "")
    if version != "2.0" and not version.startswith("3."):
        raise FMUError(f"{path}: fmiVersion {version!r} is not supported (FMI 2.0 or 3.0 expected)")
    md = _read(path)

    variables = tuple(_variable(mv) for mv in md.modelVariables)
    states: list[str] = []
    derivatives: dict[str, str] = {}
    for unknown in md.derivatives:
        state = unknown.variable.derivative
        if state is None:
            raise FMUError(f"{path}: derivative {unknown.variable.name!r} names no state")
        if state.name in derivatives:
            raise FMUError(f"{path}: state {state.name!r} has two derivatives in ModelStructure/Derivatives "
                           f"({derivatives[state.name]!r} and {unknown.variable.name!r}); expected one per state")
        states.append(state.name)
        derivatives[state.name] = unknown.variable.name
    parameters = {
        v.name: float(v.start)
        for v in variables
        if v.causality == "parameter"
        and v.variability in ("fixed", "tunable")
        and v.is_real
        and isinstance(v.start, float)
    }
    identifiers = {}
    if md.modelExchange is not None:
        identifiers["ModelExchange"] = md.modelExchange.modelIdentifier
    if md.coSimulation is not None:
        identifiers["CoSimulation"] = md.coSimulation.modelIdentifier
    if not identifiers:
        raise FMUError(f"{path}: the model description declares neither model exchange nor co-simulation")
    source_files, defines, include_dirs = _build(md)
    interfaces = [i for i in (md.modelExchange, md.coSimulation) if i is not None]
    return ModelInfo(
        path=str(path),
        fmi_version=md.fmiVersion,
        model_name=md.modelName,
        model_identifiers=identifiers,
        generation_tool=md.generationTool,
        guid=md.guid,
        variables=variables,
        states=tuple(states),
        derivatives=derivatives,
        inputs=tuple(v.name for v in variables if v.causality == "input"),
        outputs=tuple(u.variable.name for u in md.outputs),
        parameters=parameters,
        event_indicator_count=max(int(md.numberOfEventIndicators or 0), len(md.eventIndicators)),
        source_files=source_files,
        defines=defines,
        include_dirs=include_dirs,
        has_model_exchange=md.modelExchange is not None,
        has_co_simulation=md.coSimulation is not None,
        platforms=_platforms(archive.member_names(path)),
        provides_directional_derivative=any(i.providesDirectionalDerivative for i in interfaces),
        calculated_parameters=_calculated_parameters(variables, md),
    )


def _calculated_parameters(variables: tuple[Variable, ...], md: object) -> dict[str, tuple[str, ...] | None]:
    """Return each calculated parameter with the dependencies of its InitialUnknown (None where none are listed)."""
    listed = {u.variable.name: u.dependencies for u in md.initialUnknowns}
    return {v.name: None if listed.get(v.name) is None else tuple(d.name for d in listed[v.name])
            for v in variables if v.causality == "calculatedParameter"}


def calculated_parameter_problem(info: ModelInfo, name: str) -> str:
    """Return what is wrong with setting the calculated parameter ``name``, and which parameters to set instead."""
    sources = [p for p in info.calculated_parameters.get(name) or () if p in info.parameters]
    if sources:
        noun, pronoun = ("parameter", "it") if len(sources) == 1 else ("parameters", "them")
        return (f"{name!r} is a calculated parameter of the FMU, computed from the {noun} {', '.join(sources)}: "
                f"set {pronoun} instead")
    return (f"{name!r} is a calculated parameter of the FMU, computed from other parameters (its model description "
            f"does not name them): set the parameters it is computed from instead; the FMU's parameters: "
            f"{', '.join(sorted(info.parameters)) or 'none'}")
