"""The Modelica-subset exporter: a ``.mo`` model into a source-code FMU (FMI 2.0 or 3.0).

The FMU offers model exchange and co-simulation and carries:

- ``sources/``, in the layout of the Modelica Association's Reference FMUs:
  ``all.c``, the one source file the model description lists (FMI 2
  ``<SourceFiles>``, FMI 3 ``buildDescription.xml``) and the one translation
  unit of the binary, which includes the FMI layer ``fmi2Functions.c`` or
  ``fmi3Functions.c``, the model ``model.c`` and ``cosimulation.c`` (the
  instance, ``createModelInstance``, and the fixed-step integrator);
  ``config.h`` (``MODEL_IDENTIFIER``, ``INSTANTIATION_TOKEN``, ``NX``,
  ``FIXED_SOLVER_STEP``, the ``ValueReference`` enum, the ``ModelData``
  struct) and ``model.c`` (``setStartValues``, ``calculateValues``,
  ``getFloat64``/``setFloat64`` by value reference, ``getContinuousStates``,
  ``setContinuousStates``, ``getDerivatives``, and the events: ``getEventIndicators``,
  ``initializeEvents``, ``eventUpdate``) are generated per model; the
  framework ``model.h`` (instance, ``M(v)`` accessor), ``cosimulation.c`` and
  the FMI layer are package data (``templates/``);
- a linux64 binary compiled from ``all.c`` with ``gcc -shared -fPIC -O2 -ffp-contract=off``
  (no fused multiply-add, so the binary computes exactly the C expressions);
- ``modelDescription.xml``.

Every value of ``calculateValues`` is one plain C assignment ``M(v) = expr;``
whose expression is fully parenthesised, reads ``M(name)`` accesses (and
``comp->time``, the instance's time, for the model's ``time``), writes
literals with ``%.17g`` (round-trip exact) and calls ``<math.h>`` functions
(``^`` becomes ``pow``). Calculated parameters (FMI ``causality="calculatedParameter"``,
``initial="calculated"``) are assigned the same way in ``calculateParameters``, which
``setStartValues`` and the setter of every parameter call, so they follow the parameters they
read; their ``InitialUnknown`` lists those parameters as ``dependencies``. Co-simulation
integrates with classic RK4 at a fixed internal step of at most ``solver_step`` (see
``templates/cosimulation.c``).

Events, as a modelling tool writes them: each when-equation ``when a < b`` (``<=``) has
the event indicator ``z = a - b`` (``b - a`` for ``>``, ``>=``), a local continuous
variable ``_z1, _z2, ...`` of the model description (FMI 2 ``numberOfEventIndicators``,
FMI 3 ``<EventIndicator>``), so the relation holds where z <= 0 and the when fires when z
falls to 0, FMI's crossing from z > 0 to z <= 0. The relation's value is kept between
events (``_c1, ...``, set at the end of the initialisation); ``eventUpdate``, which
``fmi2NewDiscreteStates``/``fmi3UpdateDiscreteStates`` run, recomputes it: a relation
that was false becomes true where z <= 0, one that was true becomes false where z >= 0,
so an event located on the surface z = 0 counts from the side it came from. Where a
relation becomes true, the new values of the reinitialised states and the assigned
discrete variables are computed from the pre-event values and then stored, and
``valuesOfContinuousStatesChanged`` says whether a state was reinitialised. Where those
new values move a relation off the surface to its other side (``when x > 1 then
reinit(x, 0)``), ``relationsChanged`` says so and ``newDiscreteStatesNeeded`` asks for
another pass, which updates the relation (and fires a when it makes true); otherwise one
pass ends the event. Discrete variables are locals of ``variability="discrete"``.
Co-simulation handles an event at the end of the internal step in which its relation
changes, as the Reference FMUs do.

Piecewise equations (docs/modelica.md, "Branches, saturation and tables"): a relation is a C
comparison feeding a ternary, ``min max abs`` are ``fmin fmax fabs``, ``sign`` and
``semiLinear`` the ternaries of their Modelica definitions, a table a call of one static C
function per table (the breakpoint search unrolled into ternaries, then the segment's formula
``y0 + (y1 - y0) * (u - x0) / (x1 - x0)`` in that order). Each relation of ``Model.relations``
(not inside noEvent/smooth, not over parameters alone) has an event indicator after the
when-equations' ones, the difference of its sides as for a when-condition; the equations read
every relation on the current values, so the event update has nothing to do for them: the
indicators only let an integrator locate the switch.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import fmpy
from lxml import etree

from fmireach.errors import FMUError, InputError
from fmireach.fmu import modelica
from fmireach.fmu.modelica import (Builtin, Call, Expr, If, Logical, Model, Name, Neg, Not, Number, Relation,
                                   Table)
from fmireach.version import __version__

#: Default largest internal step of the co-simulation RK4 integrator (seconds).
SOLVER_STEP = 1e-3

_TEMPLATES = Path(__file__).with_name("templates")
_FMI_HEADERS = Path(fmpy.__file__).with_name("c-code")
_PLATFORM_FOLDER = {"2": "linux64", "3": "x86_64-linux"}
_CFLAGS = ["-shared", "-fPIC", "-O2", "-ffp-contract=off", "-std=c99"]
# Fixed member timestamp: re-exporting a model gives the same archive.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def c_literal(value: float) -> str:
    """Return ``value`` as a C double literal that reads back exactly (``%.17g``)."""
    text = "%.17g" % value
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text


_C_LOGICAL = {"and": "&&", "or": "||"}


def c_expression(expr: Expr, tables: dict[Table, str] | None = None) -> str:
    """Return the fully parenthesised C expression of a model expression over ``M(name)`` and ``comp->time``.

    A relation is a C comparison, an if-expression a ternary ``(c ? a : b)``,
    ``min max abs`` are ``fmin fmax fabs``, ``sign`` and ``semiLinear`` the
    ternaries of their Modelica definitions; a table is a call of the C
    function ``tables`` names for it (``_tables_c``).
    """
    def c(e: Expr) -> str:
        return c_expression(e, tables)

    if isinstance(expr, Number):
        return c_literal(expr.value)
    if isinstance(expr, Name):
        return "comp->time" if expr.name == modelica.TIME else f"M({expr.name})"
    if isinstance(expr, Neg):
        return f"(-{c(expr.arg)})"
    if isinstance(expr, Call):
        return f"{expr.func}({c(expr.arg)})"
    if isinstance(expr, Relation):
        return f"({c(expr.left)} {expr.op} {c(expr.right)})"
    if isinstance(expr, Logical):
        return f"({c(expr.left)} {_C_LOGICAL[expr.op]} {c(expr.right)})"
    if isinstance(expr, Not):
        return f"(!{c(expr.arg)})"
    if isinstance(expr, If):
        return f"({c(expr.condition)} ? {c(expr.then)} : {c(expr.otherwise)})"
    if isinstance(expr, Builtin):
        args = [c(a) for a in expr.args]
        if expr.func == "sign":
            return f"(({args[0]} > 0.0) ? 1.0 : (({args[0]} < 0.0) ? -1.0 : 0.0))"
        if expr.func == "semiLinear":
            x, positive, negative = args
            return f"(({x} >= 0.0) ? ({positive} * {x}) : ({negative} * {x}))"
        return f"f{expr.func}({', '.join(args)})"
    if isinstance(expr, Table):
        return f"{tables[expr]}({c(expr.arg)})"
    if expr.op == "^":
        return f"pow({c(expr.left)}, {c(expr.right)})"
    return f"({c(expr.left)} {expr.op} {c(expr.right)})"


def _model_tables(model: Model) -> dict[Table, str]:
    """Return the C function name of each table the model calls (``_t1``, ...), in the order of the equations."""
    found: dict[Table, str] = {}
    rhs = [eq.rhs for eq in model.bound + model.algebraic] + list(model.derivatives.values())
    rhs += [e for when in model.whens for e in (when.left, when.right)]
    rhs += [e for when in model.whens for _, e in when.reinits + when.assignments]
    for e in rhs:
        for table in modelica.table_calls(e):
            found.setdefault(table, f"_t{len(found) + 1}")
    return found


def _tables_c(functions: dict[Table, str]) -> str:
    """Return the C function of each table (``_t1(u)``, ...): the breakpoint search unrolled, then the formula.

    The search compares ``u`` with the inner breakpoints in turn (the first
    segment below ``x[1]``, the last above ``x[n - 2]``; a hold table returns
    its end values outside ``[x[0], x[n - 1]]`` first), one ternary per
    breakpoint; the segment's value is ``y[i] + (y[i + 1] - y[i])*(u - x[i])/(x[i
    + 1] - x[i])`` over the literal data, in that order. Empty without tables.
    """
    text = ""
    for table, name in functions.items():
        xs, ys = [c_literal(v) for v in table.xs], [c_literal(v) for v in table.ys]
        pieces = [f"(u > {xs[-1]}) ? {ys[-1]}"] if table.hold else []
        if table.hold:
            pieces.insert(0, f"(u < {xs[0]}) ? {ys[0]}")
        segments = [f"({ys[i]} + ({ys[i + 1]} - {ys[i]}) * (u - {xs[i]}) / ({xs[i + 1]} - {xs[i]}))"
                    for i in range(len(xs) - 1)]
        pieces += [f"(u < {xs[i + 1]}) ? {segment}" for i, segment in enumerate(segments[:-1])]
        search = "\n        : ".join(pieces + [segments[-1]])
        text += (f"/* {table.func}(u, {{{', '.join(xs)}}}, {{{', '.join(ys)}}}) */\n"
                 f"static double {name}(double u) {{\n    return {search};\n}}\n\n")
    return text


class _Layout:
    """Value references and C members of a model: time first, each state followed by its derivative, indicators last.

    ``indicators`` names the event-indicator variables (``_z1``, ...), one
    per when-equation, then one per relation of ``Model.relations``
    (``switches``, the indicators of the relations among them), and
    ``relations`` the C members that keep each when-condition's value between
    events (``_c1``, ..., no variables); ``tables`` names the C arrays of each
    table.
    """

    def __init__(self, model: Model) -> None:
        if not model.states:
            raise InputError(f"model {model.name}: no der(x) equation; the exporter needs at least one state")
        # (FMI name, C member, declaration or None for time and derivatives)
        declared = {d.name for d in model.declarations}
        self.indicators = [f"_z{i + 1}" for i in range(len(model.whens) + len(model.relations))]
        self.switches = self.indicators[len(model.whens):]
        self.relations = [f"_c{i + 1}" for i in range(len(model.whens))]
        self.tables = _model_tables(model)
        generated = [(f"der_{x}", "a derivative") for x in model.states]
        generated += [(z, "an event indicator") for z in self.indicators]
        generated += [(c, "a when-condition's value") for c in self.relations]
        clashes = sorted((name, what) for name, what in generated if name in declared)
        if clashes:
            raise InputError(f"model {model.name}: {clashes[0][0]!r} clashes with the C name of {clashes[0][1]}; "
                             "rename it")
        self.entries: list[tuple[str, str, modelica.Declaration | None]] = [("time", "time", None)]
        for d in model.declarations:
            self.entries.append((d.name, d.name, d))
            if d.kind == "state":
                self.entries.append((f"der({d.name})", f"der_{d.name}", None))
        self.entries += [(z, z, None) for z in self.indicators]
        self.vr = {name: i for i, (name, _, _) in enumerate(self.entries)}
        self.member = {name: member for name, member, _ in self.entries}


def _config_h(model: Model, layout: _Layout, guid: str, solver_step: float) -> str:
    enum = ",\n".join(f"    vr_{member} = {i}" for i, (_, member, _) in enumerate(layout.entries))
    members = "\n".join([f"    double {member};" for _, member, _ in layout.entries[1:]]
                        + [f"    int {member};" for member in layout.relations])
    return (
        "#ifndef config_h\n#define config_h\n\n"
        f"#define MODEL_IDENTIFIER {model.name}\n"
        f'#define INSTANTIATION_TOKEN "{guid}"\n\n'
        "#define CO_SIMULATION\n#define MODEL_EXCHANGE\n\n"
        f"#define NX {len(model.states)}\n#define NZ {len(layout.indicators)}\n\n"
        "#define GET_FLOAT64\n#define SET_FLOAT64\n\n"
        f"#define FIXED_SOLVER_STEP {c_literal(solver_step)}\n\n"
        f"typedef enum {{\n{enum}\n}} ValueReference;\n\n"
        f"typedef struct {{\n{members}\n}} ModelData;\n\n"
        "#endif /* config_h */\n"
    )


def _model_c(model: Model, layout: _Layout) -> str:
    starts = "\n".join(
        f"    M({d.name}) = {c_literal(0.0 if d.start is None else d.start)};"
        for d in model.declarations
        if d.kind in ("parameter", "input", "state", "discrete")
    )
    # calculated parameters: computed from the others at the start and again whenever one of those is set
    bound, recompute = "", ""
    if model.bound:
        bound = ("static void calculateParameters(ModelInstance *comp) {\n"
                 + "\n".join(f"    M({eq.target}) = {c_expression(eq.rhs, layout.tables)};" for eq in model.bound)
                 + "\n}\n\n")
        starts += "\n    calculateParameters(comp);"
        recompute = "\n            calculateParameters(comp);"
    values = [f"    M({eq.target}) = {c_expression(eq.rhs, layout.tables)};" for eq in model.algebraic]
    values += [f"    M(der_{x}) = {c_expression(rhs, layout.tables)};" for x, rhs in model.derivatives.items()]
    values += [f"    M({z}) = {c_expression(when.indicator, layout.tables)};"
               for z, when in zip(layout.indicators, model.whens)]
    values += [f"    M({z}) = {c_expression(modelica.indicator(r.op, r.left, r.right), layout.tables)};"
               for z, r in zip(layout.switches, model.relations)]
    get_cases = "\n".join(
        f"        case vr_{member}:\n            *value = {'comp->time' if member == 'time' else f'M({member})'};\n"
        "            return OK;"
        for _, member, _ in layout.entries
    )
    # derivatives, outputs and locals are computed, never set
    settable = [d.name for d in model.declarations if d.kind in ("parameter", "input", "state")]
    parameters = {d.name for d in model.of_kind("parameter")}
    set_cases = "\n".join(f"        case vr_{m}:\n            M({m}) = value;{recompute if m in parameters else ''}\n"
                          "            return OK;" for m in settable)
    states = model.states
    get_x = "\n".join(f"    x[{i}] = M({x});" for i, x in enumerate(states))
    set_x = "\n".join(f"    M({x}) = x[{i}];" for i, x in enumerate(states))
    get_dx = "\n".join(f"    dx[{i}] = M(der_{x});" for i, x in enumerate(states))
    return (
        f"/* {model.name}: generated by fmireach {__version__} from the Modelica model. */\n"
        "#include <math.h>\n\n#include \"config.h\"\n#include \"model.h\"\n\n"
        f"{_tables_c(layout.tables)}{bound}void setStartValues(ModelInstance *comp) {{\n{starts}\n}}\n\n"
        "void calculateValues(ModelInstance *comp) {\n" + "\n".join(values) + "\n}\n\n"
        "Status getFloat64(ModelInstance *comp, ValueReference vr, double *value) {\n"
        f"    switch (vr) {{\n{get_cases}\n        default:\n            return Error;\n    }}\n}}\n\n"
        "Status setFloat64(ModelInstance *comp, ValueReference vr, double value) {\n"
        f"    switch (vr) {{\n{set_cases}\n        default:\n            return Error;\n    }}\n}}\n\n"
        "void getContinuousStates(ModelInstance *comp, double x[], size_t nx) {\n"
        f"    (void)nx;\n{get_x}\n}}\n\n"
        "void setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {\n"
        f"    (void)nx;\n{set_x}\n}}\n\n"
        "void getDerivatives(ModelInstance *comp, double dx[], size_t nx) {\n"
        f"    (void)nx;\n    calculateValues(comp);\n{get_dx}\n}}\n\n"
        + _events_c(model, layout)
    )


def _events_c(model: Model, layout: _Layout) -> str:
    """Return the event functions of ``model.c``: indicators, the relations' first values, the event update.

    The indicators of if-conditions' relations only let an integrator locate
    where a relation changes: the equations evaluate every relation on the
    current values, so the event update has nothing to do for them.
    """
    get_z = "\n".join(f"    z[{i}] = M({z});" for i, z in enumerate(layout.indicators))
    if not model.whens and model.relations:
        return (
            "/* The indicators of the if-conditions' relations: the equations read every relation on the current\n"
            "   values, so an event only tells the integrator where one changes; its update has nothing to do. */\n"
            "void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {\n"
            f"    (void)nz;\n    calculateValues(comp);\n{get_z}\n}}\n\n"
            "void initializeEvents(ModelInstance *comp) {\n    (void)comp;\n}\n\n"
            "bool eventUpdate(ModelInstance *comp) {\n    (void)comp;\n    return false;\n}\n\n"
            "bool relationsChanged(ModelInstance *comp) {\n    (void)comp;\n    return false;\n}\n"
        )
    if not model.whens:
        return (
            "void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {\n"
            "    (void)comp;\n    (void)z;\n    (void)nz;\n}\n\n"
            "void initializeEvents(ModelInstance *comp) {\n    (void)comp;\n}\n\n"
            "bool eventUpdate(ModelInstance *comp) {\n    (void)comp;\n    return false;\n}\n\n"
            "bool relationsChanged(ModelInstance *comp) {\n    (void)comp;\n    return false;\n}\n"
        )
    first = "\n".join(f"    if (M({z}) <= 0.0) {{\n        M({c}) = 1;\n    }} else {{\n        M({c}) = 0;\n    }}"
                      for z, c in zip(layout.indicators, layout.relations))
    changed = [name for when in model.whens for name, _ in when.reinits + when.assignments]
    update = [f"    double next_{name} = M({name});" for name in changed]
    update += ["    bool reinitialised = false;", "    calculateValues(comp);"]
    for when, z, c in zip(model.whens, layout.indicators, layout.relations):
        body = [f"            next_{name} = {c_expression(e)};" for name, e in when.reinits + when.assignments]
        if when.reinits:
            body.append("            reinitialised = true;")
        update += [
            f"    /* the when-equation of line {when.line} */",
            f"    if (M({c}) == 0) {{",
            f"        if (M({z}) <= 0.0) {{",
            f"            M({c}) = 1;",
            *body,
            "        }",
            f"    }} else if (M({z}) >= 0.0) {{",
            f"        M({c}) = 0;",
            "    }",
        ]
    update += [f"    M({name}) = next_{name};" for name in changed]
    changes = "\n".join(f"    if (M({c}) == 0) {{\n        if (M({z}) < 0.0) return true;\n    }} else if (M({z}) > 0.0) {{\n"
                        "        return true;\n    }" for z, c in zip(layout.indicators, layout.relations))
    return (
        "void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {\n"
        f"    (void)nz;\n    calculateValues(comp);\n{get_z}\n}}\n\n"
        "/* A when-condition's relation holds where its indicator is <= 0; the first values, at the end of the\n"
        "   initialisation (a when fires only when its relation becomes true after it). */\n"
        "void initializeEvents(ModelInstance *comp) {\n"
        f"    calculateValues(comp);\n{first}\n}}\n\n"
        "/* The relations at the event: a false one becomes true where z <= 0, a true one false where z >= 0 (an\n"
        "   event located on the surface z = 0 counts from the side it came from); a when whose relation becomes\n"
        "   true computes its new values from the pre-event ones, stored once all are computed. Returns whether\n"
        "   a state was reinitialised. */\n"
        "bool eventUpdate(ModelInstance *comp) {\n" + "\n".join(update) + "\n    return reinitialised;\n}\n\n"
        "/* Whether the values the event update stored put a relation strictly on its other side (a reinit of a\n"
        "   state it reads): then the update needs another pass. */\n"
        "bool relationsChanged(ModelInstance *comp) {\n    calculateValues(comp);\n" + changes
        + "\n    return false;\n}\n"
    )


#: The one source file listed in the model or build description; it includes every other ``.c`` file.
ALL_C = "all.c"


def _all_c(model: Model, fmi_version: str) -> str:
    """Return ``all.c``: includes of the FMI layer, the model and the instance with its integrator, in that order."""
    names = (f"fmi{fmi_version}Functions.c", "model.c", "cosimulation.c")
    return (f"/* {model.name}: the one translation unit of the FMU, as in the Reference FMUs. */\n"
            + "".join(f'#include "{name}"\n' for name in names))


def generate_sources(model: Model, fmi_version: str = "2", solver_step: float = SOLVER_STEP) -> dict[str, str]:
    """Return the ``sources/`` files of the FMU (name -> text), exact and deterministic."""
    _check_version(fmi_version)
    layout = _Layout(model)
    guid = instantiation_token(model)
    files = {
        ALL_C: _all_c(model, fmi_version),
        "config.h": _config_h(model, layout, guid, solver_step),
        "model.c": _model_c(model, layout),
    }
    for name in ("model.h", "cosimulation.c", f"fmi{fmi_version}Functions.c"):
        files[name] = (_TEMPLATES / name).read_text(encoding="utf-8")
    return files


def instantiation_token(model: Model) -> str:
    """Return the GUID of a model: a name-based UUID of its variables and equations, so re-exports agree."""
    content = json.dumps([
        model.name,
        model.description,
        [[d.kind, d.name, d.start, d.unit, d.description]
         + ([d.minimum, d.maximum] if (d.minimum, d.maximum) != (None, None) else []) for d in model.declarations],
        _model_c(model, _Layout(model)),
    ])
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_OID, hashlib.sha256(content.encode()).hexdigest())) + "}"


def _check_version(fmi_version: str) -> None:
    if fmi_version not in ("2", "3"):
        raise InputError(f"FMI version {fmi_version!r} is not supported; use 2 or 3")


def _xml_number(value: float) -> str:
    return repr(float(value))


def _units(model: Model) -> list[str]:
    return sorted({d.unit for d in model.declarations if d.unit})


def model_description(model: Model, fmi_version: str = "2") -> bytes:
    """Return the ``modelDescription.xml`` of the exported FMU (UTF-8 bytes)."""
    _check_version(fmi_version)
    layout = _Layout(model)
    root = etree.Element("fmiModelDescription")
    root.set("fmiVersion", "2.0" if fmi_version == "2" else "3.0")
    root.set("modelName", model.name)
    root.set("guid" if fmi_version == "2" else "instantiationToken", instantiation_token(model))
    if model.description:
        root.set("description", model.description)
    root.set("generationTool", f"fmireach {__version__}")
    root.set("variableNamingConvention", "flat")
    if fmi_version == "2":
        root.set("numberOfEventIndicators", str(len(layout.indicators)))
    for tag in ("ModelExchange", "CoSimulation"):
        interface = etree.SubElement(root, tag, modelIdentifier=model.name)
        if tag == "CoSimulation":
            interface.set("canHandleVariableCommunicationStepSize", "true")
        if fmi_version == "2":
            etree.SubElement(etree.SubElement(interface, "SourceFiles"), "File", name=ALL_C)
    if _units(model):
        units = etree.SubElement(root, "UnitDefinitions")
        for unit in _units(model):
            etree.SubElement(units, "Unit", name=unit)
    etree.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="1.0")
    variables = etree.SubElement(root, "ModelVariables")
    for name, _, d in layout.entries:
        attributes = _variable_attributes(name, d, layout, model)
        if fmi_version == "2":
            real = {k: attributes.pop(k) for k in ("start", "derivative", "unit", "min", "max") if k in attributes}
            if "derivative" in real:
                real["derivative"] = str(layout.vr[real["derivative"]] + 1)
            element = etree.SubElement(variables, "ScalarVariable", **attributes)
            etree.SubElement(element, "Real", **real)
        else:
            if "derivative" in attributes:
                attributes["derivative"] = str(layout.vr[attributes["derivative"]])
            etree.SubElement(variables, "Float64", **attributes)
    _model_structure(etree.SubElement(root, "ModelStructure"), model, layout, fmi_version)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _variable_attributes(name: str, d: modelica.Declaration | None, layout: _Layout,
                         model: Model) -> dict[str, str]:
    """Return the FMI attributes of one variable; ``derivative`` still names the state."""
    attributes = {"name": name, "valueReference": str(layout.vr[name])}
    if d is None and name == "time":
        attributes.update(causality="independent", variability="continuous")
        return attributes
    if name in layout.switches:
        relation = model.relations[layout.switches.index(name)]
        holds = "<= 0" if relation.op.endswith("=") else "< 0"
        attributes.update(description=f"event indicator of the relation '{relation.op}' of an if-condition on line "
                                      f"{relation.line}: the relation holds where this is {holds}",
                          causality="local", variability="continuous", initial="calculated")
        return attributes
    if name in layout.indicators:
        when = model.whens[layout.indicators.index(name)]
        attributes.update(description=f"event indicator of the when-equation on line {when.line}: its relation "
                                      "holds where this is <= 0",
                          causality="local", variability="continuous", initial="calculated")
        return attributes
    if d is None:
        attributes.update(causality="local", variability="continuous", initial="calculated")
        attributes["derivative"] = name[4:-1]
        return attributes
    if d.description:
        attributes["description"] = d.description
    start = _xml_number(0.0 if d.start is None else d.start)
    if d.kind == "parameter":
        attributes.update(causality="parameter", variability="fixed", initial="exact", start=start)
    elif d.kind == "calculatedParameter":
        attributes.update(causality="calculatedParameter", variability="fixed", initial="calculated")
    elif d.kind == "input":
        attributes.update(causality="input", variability="continuous", start=start)
    elif d.kind == "state":
        attributes.update(causality="local", variability="continuous", initial="exact", start=start)
    elif d.kind == "discrete":
        attributes.update(causality="local", variability="discrete", initial="exact", start=start)
    else:
        attributes.update(causality=d.kind, variability="continuous", initial="calculated")
    if d.unit:
        attributes["unit"] = d.unit
    for key, value in (("min", d.minimum), ("max", d.maximum)):
        if value is not None:
            attributes[key] = _xml_number(value)
    return attributes


def _model_structure(structure: etree._Element, model: Model, layout: _Layout, fmi_version: str) -> None:
    outputs = [d.name for d in model.of_kind("output")]
    derivatives = [f"der({x})" for x in model.states]
    calculated = [d.name for d in model.of_kind("calculatedParameter")]
    initial = sorted(outputs + derivatives + calculated, key=layout.vr.__getitem__)
    # a calculated parameter's InitialUnknown names the parameters it is computed from (through other calculated
    # ones too), so that whoever would set it learns which to set instead
    sources: dict[str, set[str]] = {}
    for equation in model.bound:
        sources[equation.target] = set().union(*(sources.get(n, {n}) for n in modelica.names(equation.rhs)))
    key, offset = ("index", 1) if fmi_version == "2" else ("valueReference", 0)

    def unknown(parent: etree._Element, tag: str, name: str) -> None:
        attributes = {key: str(layout.vr[name] + offset)}
        if name in sources:
            attributes["dependencies"] = " ".join(str(layout.vr[p] + offset)
                                                  for p in sorted(sources[name], key=layout.vr.__getitem__))
        etree.SubElement(parent, tag, **attributes)

    if fmi_version == "2":
        for tag, names in (("Outputs", outputs), ("Derivatives", derivatives), ("InitialUnknowns", initial)):
            if names:
                group = etree.SubElement(structure, tag)
                for name in names:
                    unknown(group, "Unknown", name)
        return
    for tag, names in (("Output", outputs), ("ContinuousStateDerivative", derivatives), ("InitialUnknown", initial),
                       ("EventIndicator", layout.indicators)):
        for name in names:
            unknown(structure, tag, name)


def build_description(model: Model) -> bytes:
    """Return the FMI 3 ``sources/buildDescription.xml`` (UTF-8 bytes)."""
    root = etree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = etree.SubElement(root, "BuildConfiguration", modelIdentifier=model.name)
    file_set = etree.SubElement(configuration, "SourceFileSet", language="C99")
    etree.SubElement(file_set, "SourceFile", name=ALL_C)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _compile(sources: Path, target: Path) -> None:
    """Compile ``all.c`` of ``sources`` into the shared library ``target``; FMUError with gcc's message on failure."""
    compiler = shutil.which("gcc")
    if compiler is None:
        raise FMUError("gcc not found on PATH; the exporter compiles the FMU's linux64 binary with it")
    command = [compiler, *_CFLAGS, "-I", str(sources), "-I", str(_FMI_HEADERS), "-o", str(target)]
    command += [str(sources / ALL_C), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        first = (result.stderr.strip().splitlines() or ["(no message)"])[0]
        raise FMUError(f"compiling the FMU binary failed: {first}")


def export(model: Model, out: str | Path, fmi_version: str = "2", solver_step: float = SOLVER_STEP) -> Path:
    """Return ``out`` after writing the model as a source-code FMU with a compiled linux64 binary."""
    _check_version(fmi_version)
    if not solver_step > 0:
        raise InputError(f"co-simulation step {solver_step!r} must be positive")
    out = Path(out)
    members: dict[str, bytes] = {"modelDescription.xml": model_description(model, fmi_version)}
    sources = generate_sources(model, fmi_version, solver_step)
    members.update({f"sources/{name}": text.encode() for name, text in sources.items()})
    if fmi_version == "3":
        members["sources/buildDescription.xml"] = build_description(model)
    with tempfile.TemporaryDirectory(prefix="fmireach-export-") as work:
        work_path = Path(work)
        for name, text in sources.items():
            (work_path / name).write_text(text, encoding="utf-8")
        library = work_path / f"{model.name}.so"
        _compile(work_path, library)
        members[f"binaries/{_PLATFORM_FOLDER[fmi_version]}/{model.name}.so"] = library.read_bytes()
    _write_zip(out, members)
    return out


def _write_zip(out: Path, members: dict[str, bytes]) -> None:
    """Write the archive next to ``out`` and move it in place, so a failed export leaves no FMU."""
    partial = out.with_name(out.name + ".partial")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            for name in sorted(members):
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                archive.writestr(info, members[name])
        os.replace(partial, out)
    except OSError as exc:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise InputError(f"{out}: cannot write the FMU ({exc.strerror or exc}); choose a writable path") from exc


def export_file(source: str | Path, out: str | Path, fmi_version: str = "2", solver_step: float = SOLVER_STEP) -> Path:
    """Return ``out`` after exporting the ``.mo`` file ``source`` (see ``export``)."""
    return export(modelica.read(source), out, fmi_version, solver_step)
