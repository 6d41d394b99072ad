"""Problem files in the names of real FMUs: dotted, indexed, quoted and escaped names, each checked against the model description.

The loader under test is ``load_problem``, the one ``verify`` and ``simulate`` use: it reads the
FMU's model description itself. The FMUs are real exports (``FMIREACH_FMUS_REAL``), used in place;
the tests skip when the corpus is absent.
"""

import os
import re
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

import fmireach
from fmireach.cli import main
from fmireach.errors import FmireachError, ProblemFileError
from fmireach.expr import parse, var
from fmireach.expr.names import is_name
from fmireach.fmu import export, modelica, read_model_description
from fmireach.reach.problem import load_problem, parse_problem

REPO = Path(__file__).parents[2]
FMUS_REAL = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
EMACHINE = FMUS_REAL / "Dymola2024x_emachine_model.fmu"  # state inductor.i, inputs w, phi, U
PENDULUM = FMUS_REAL / "OpenModelica1.13.0-dev-917_UpperPendulum_cs.fmu"  # states _D_STATESET1.x[1], body.w_a[1], ...


def real(path: Path) -> Path:
    if not path.is_file():
        pytest.skip(f"needs {path.name} of the real-FMU corpus (FMIREACH_FMUS_REAL)")
    return path


def network(path: Path, n_in: int, n_out: int) -> Path:
    """Write a linear network y = x W (float64) with ``n_in`` inputs and ``n_out`` outputs."""
    weights = numpy_helper.from_array(np.full((n_in, n_out), -0.1), "W")
    graph = helper.make_graph([helper.make_node("MatMul", ["x", "W"], ["y"])], "gain",
                              [helper.make_tensor_value_info("x", TensorProto.DOUBLE, [1, n_in])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, [1, n_out])], [weights])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], ir_version=7)
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


def emachine_problem(tmp_path: Path, initial: str = "inductor.i = [0, 1]", **replace: str) -> Path:
    """Write a closed-loop problem of the Dymola DC machine; ``replace`` swaps texts of it."""
    network(tmp_path / "net.onnx", 2, 1)
    text = f"""\
[plant]
fmu = "{real(EMACHINE).as_posix()}"
parameters = {{ inductor.L = 0.002 }}
[controller]
onnx = "net.onnx"
period = 0.1
inputs = ["inductor.i", "inductor.L * inductor.i"]
outputs = {{ U = "y[0]" }}
[inputs]
w = 0.0
phi = [-0.1, 0.1]
[initial]
{initial}
[[spec]]
kind = "always"
during = [0, 1]
where = "inductor.i <= 10 + resistor.R"
[analysis]
steps = 10
"""
    for old, new in replace.values():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "problem.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_dotted_component_names_of_a_dymola_fmu(tmp_path):
    problem = load_problem(emachine_problem(tmp_path))
    info = problem.model_info
    assert info.states == ("inductor.i",)
    assert problem.initial == {"inductor.i": (0.0, 1.0)}
    assert problem.parameters == {"inductor.L": 0.002}  # a dotted key of an inline table
    assert problem.controller.inputs == (var("inductor.i"), parse("0.002 * inductor.i"))
    assert problem.controller.outputs == {"U": var("y[0]")}
    assert problem.inputs == {"w": (0.0, 0.0), "phi": (-0.1, 0.1)}
    # resistor.R is the FMU's parameter, substituted exactly
    assert problem.specs[0].conditions[0].expr is parse("11 - inductor.i")
    # the API, verify and simulate load with this one loader
    assert fmireach.load_problem is load_problem and fmireach.reach.load_problem is load_problem


@pytest.mark.parametrize("initial", [
    "inductor.i = [0, 1]",            # a dotted TOML key: the table {inductor = {i = ...}}
    '"inductor.i" = [0, 1]',          # the name as one quoted key
    "inductor = { i = [0, 1] }",      # an inline sub-table
    "'inductor.i' = [0, 1]",          # TOML's literal string key holding the name
    "\"'inductor.i'\" = [0, 1]",      # the quoted Modelica identifier of a flat model
])
def test_every_toml_spelling_of_a_dotted_key_is_the_same_state(tmp_path, initial):
    problem = load_problem(emachine_problem(tmp_path, initial))
    assert problem.initial == {"inductor.i": (0.0, 1.0)}


def test_a_sub_table_is_joined_into_dotted_names(tmp_path):
    path = emachine_problem(tmp_path, "", table=("[analysis]", "[initial.inductor]\ni = [0, 1]\n[analysis]"))
    assert load_problem(path).initial == {"inductor.i": (0.0, 1.0)}


@pytest.mark.parametrize("initial, message", [
    ('inductor.i = [0, 1]\n"inductor.i" = [0, 2]',
     "initial.inductor.i: given twice (as a dotted key and as a quoted one)"),
    ("inductor.i = [0, 1]\n\"'inductor.i'\" = [0, 2]",
     "initial.'inductor.i': 'inductor.i' is given twice (also as 'inductor.i')"),
])
def test_one_state_written_twice_is_an_error(tmp_path, initial, message):
    path = emachine_problem(tmp_path, initial)
    with pytest.raises(ProblemFileError, match=re.escape(f"{path}: {message}")):
        load_problem(path)


@pytest.mark.parametrize("edit, key, name", [
    (("inductor.i = [0, 1]", "inductor.j = [0, 1]"), "initial.inductor.j", "'inductor.j' is not a state of the FMU"),
    (("inductor.L = 0.002", "inductor.LL = 0.002"), "plant.parameters.inductor.LL",
     "'inductor.LL' is not a parameter of the FMU"),
    (("phi = [-0.1, 0.1]", "phii = [-0.1, 0.1]"), "inputs.phii", "'phii' is not an input of the FMU"),
    (('U = "y[0]"', 'UU = "y[0]"'), "controller.outputs.UU", "'UU' is not an input of the FMU"),
    (('inputs = ["inductor.i"', 'inputs = ["inductor.j"'), "controller.inputs[0]", "unknown name 'inductor.j'"),
    (('where = "inductor.i', 'where = "inductor.j'), "spec[0].where", "unknown name 'inductor.j'"),
])
def test_a_name_the_fmu_does_not_list_is_one_error_with_the_closest_names(tmp_path, edit, key, name):
    path = emachine_problem(tmp_path, edit=edit)
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}: ") and name in message, message
    assert "did you mean '" in message and "\n" not in message, message


@pytest.mark.parametrize("edit, message", [
    (("inductor.i = [0, 1]", "resistor.R = [0, 1]"),
     "initial.resistor.R: 'resistor.R' is a parameter of the FMU, not a state: set it in [plant].parameters"),
    (("inductor.L = 0.002", "inductor.i = 0.002"),
     "plant.parameters.inductor.i: 'inductor.i' is a state of the FMU, not a parameter: give its range in [initial]"),
    (("phi = [-0.1, 0.1]", "inductor.L = [-0.1, 0.1]"),
     "inputs.inductor.L: 'inductor.L' is a parameter of the FMU, not an input: set it in [plant].parameters"),
    (("inductor.i = [0, 1]", "w = [0, 1]"),
     "initial.w: 'w' is an input of the FMU, not a state: give its value or range in [inputs], "
     "or drive it by [controller].outputs"),
    (('where = "inductor.i', 'where = "I'),
     "spec[0].where: condition 'I <= 10 + resistor.R' at column 1: 'I' is an output of the FMU, "
     "not a state or parameter; "),
])
def test_a_variable_of_the_fmu_in_the_wrong_place_is_named_for_what_it_is(tmp_path, edit, message):
    path = emachine_problem(tmp_path, edit=edit)
    with pytest.raises(ProblemFileError, match=re.escape(f"{path}: {message}")):
        load_problem(path)


def pendulum_problem(tmp_path: Path, initial: str, where: str) -> Path:
    """Write an open-loop problem of the OpenModelica MultiBody pendulum (states and inputs are array elements)."""
    text = f"""\
[plant]
fmu = "{real(PENDULUM).as_posix()}"
parameters = {{ "bodycylinder1.angles_start[2]" = 0.5 }}
[inputs]
"f[1]" = 0
"f[2]" = 0
"f[3]" = 0
"t[1]" = 0
"t[2]" = [-0.1, 0.1]
"t[3]" = 0
[initial]
{initial}
[[spec]]
kind = "always"
during = [0, 1]
where = "{where}"
[analysis]
horizon = 1
"""
    path = tmp_path / "problem.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_array_elements_of_an_openmodelica_fmu(tmp_path):
    path = pendulum_problem(tmp_path, '"bodycylinder1.body.w_a[1]" = [0, 0.1]\nbodycylinder1.body."w_a[2]" = 0.2',
                            "bodycylinder1.body.w_a[1] + bodycylinder1.body.w_a[ 2 ] <= bodycylinder1.angles_start[2]")
    problem = load_problem(path)
    info = problem.model_info
    assert set(problem.initial) == set(info.states)
    assert problem.initial["bodycylinder1.body.w_a[1]"] == (0.0, 0.1)
    assert problem.initial["bodycylinder1.body.w_a[2]"] == (0.2, 0.2)
    assert problem.parameters == {"bodycylinder1.angles_start[2]": 0.5}
    assert problem.inputs["t[1]"] == (0.0, 0.0) and problem.inputs["t[2]"] == (-0.1, 0.1)


def test_an_index_belongs_to_the_name(tmp_path):
    condition = "bodycylinder1.body.w_a[1] + bodycylinder1.body.w_a[ 2 ] <= bodycylinder1.angles_start[2]"
    path = pendulum_problem(tmp_path, '"bodycylinder1.body.w_a[1]" = [0, 0.1]', condition)
    text = path.read_text()
    (q,) = load_problem(path).specs[0].conditions
    assert q.expr is parse("0.5 - (bodycylinder1.body.w_a[1] + bodycylinder1.body.w_a[2])")
    # an array written without its index is no variable; the message offers its elements
    condition = condition.replace("angles_start[2]", "body.w_a")
    path.write_text(text.replace("<= bodycylinder1.angles_start[2]\"", "<= bodycylinder1.body.w_a\""))
    with pytest.raises(ProblemFileError, match=re.escape(
            f"at column {condition.rindex('bodycylinder1') + 1}: unknown name 'bodycylinder1.body.w_a'; did you mean "
            "'bodycylinder1.body.w_a[1]', 'bodycylinder1.body.w_a[2]' or 'bodycylinder1.body.w_a[3]'?")) as info:
        load_problem(path)
    assert str(info.value).startswith(f"{path}: spec[0].where: condition {condition[:77]!r}"[:-1])
    # the tail of a hierarchical name leads to the whole one
    path.write_text(text.replace('"bodycylinder1.body.w_a[1]" = [0, 0.1]', '"body.w_a[1]" = [0, 0.1]'))
    with pytest.raises(ProblemFileError, match=re.escape(
            "initial.body.w_a[1]: 'body.w_a[1]' is not a state of the FMU; did you mean 'bodycylinder1.body.w_a[1]'")):
        load_problem(path)


def test_quoted_modelica_identifiers_denote_the_fmu_variable(tmp_path):
    # a flat Modelica model spells the component variable body.w_a[1] as 'body.w_a[1]' or 'body.w_a'[1]
    path = pendulum_problem(tmp_path, "\"'bodycylinder1.body.w_a[1]'\" = [0, 0.1]",
                            "'bodycylinder1.body.w_a[1]' - 'bodycylinder1.body.w_a'[2] >= -1")
    path.write_text(path.read_text().replace('"t[1]" = 0', '"\'t[1]\'" = 0'))
    problem = load_problem(path)
    assert problem.initial["bodycylinder1.body.w_a[1]"] == (0.0, 0.1)
    assert problem.inputs["t[1]"] == (0.0, 0.0)
    assert problem.specs[0].conditions[0].expr is parse("bodycylinder1.body.w_a[1] - bodycylinder1.body.w_a[2] - (-1)")


def test_escaped_openmodelica_names_are_plain_identifiers(tmp_path):
    # OpenModelica writes $STATESET1 as _D_STATESET1: an identifier like any other
    path = pendulum_problem(tmp_path, '_D_STATESET1 = { "x[1]" = [0, 0.1] }',
                            "_D_STATESET1.x[1] + 2 * _D_STATESET1.x[3] <= 1")
    problem = load_problem(path)
    assert problem.initial["_D_STATESET1.x[1]"] == (0.0, 0.1)
    assert problem.specs[0].conditions[0].expr.variables() == {"_D_STATESET1.x[1]", "_D_STATESET1.x[3]"}


def corpus():
    """Yield (file name, model description) of every FMU of the corpus that fmireach reads."""
    for path in sorted(FMUS_REAL.glob("*.fmu")):
        try:
            yield path.name, read_model_description(path)
        except FmireachError:  # FMI 1.0 and the like: refused before any name matters
            continue


def test_every_name_of_the_corpus_is_one_token_that_denotes_itself():
    found = list(corpus()) if FMUS_REAL.is_dir() else []
    if not found:
        pytest.skip("needs the real-FMU corpus (FMIREACH_FMUS_REAL)")
    for fmu, info in found:
        names = {v.name for v in info.variables if not v.name.startswith("der(")}
        for name in names:
            assert is_name(name), (fmu, name)
            assert parse(f"2 * {name}", names=names) is 2 * var(name), (fmu, name)
            assert parse(name) is var(name), (fmu, name)
            if "'" not in name and "\\" not in name:  # the whole name quoted, as a flat model writes it
                assert parse(f"'{name}'", names=names) is var(name), (fmu, name)


def test_y_j_is_a_network_output_only_in_controller_outputs(tmp_path):
    """A state named y[1] is the state in controller inputs and conditions, y[1] of the network in outputs."""
    info = SimpleNamespace(states=("y[1]", "x"), inputs=("u",), parameters={},
                           variable=lambda name: SimpleNamespace(start=0.0))
    two_outputs = SimpleNamespace(n_inputs=2, n_outputs=2)
    (tmp_path / "plant.fmu").write_bytes(b"")
    (tmp_path / "net.onnx").write_bytes(b"")
    text = """\
[plant]
fmu = "plant.fmu"
[controller]
onnx = "net.onnx"
period = 0.5
inputs = ["y[1]", "x"]
outputs = { u = "y[1] - y[0]" }
[[spec]]
kind = "always"
during = [0, 1]
where = "y[1] <= 1"
[analysis]
steps = 2
"""
    path = tmp_path / "problem.toml"
    path.write_text(text)
    problem = parse_problem(path, model_info=info, network=two_outputs)
    assert problem.controller.inputs == (var("y[1]"), var("x"))
    assert problem.controller.outputs == {"u": var("y[1]") - var("y[0]")}
    assert problem.specs[0].conditions[0].expr is 1 - var("y[1]")
    path.write_text(text.replace('u = "y[1] - y[0]"', 'u = "y[1] - x"'))
    with pytest.raises(ProblemFileError, match=r"controller.outputs.u: .* 'x' is a state of the FMU, not a network "
                                                 r"output; known names: y\[0\], y\[1\]$"):
        parse_problem(path, model_info=info, network=two_outputs)
    path.write_text(text.replace('where = "y[1] <= 1"', 'where = "y[0] <= 1"'))
    with pytest.raises(ProblemFileError, match=r"spec\[0\].where: .* unknown name 'y\[0\]'; did you mean 'y\[1\]'\?$"):
        parse_problem(path, model_info=info, network=two_outputs)


DAMPER = """\
model Damper "a rotational spring-damper driven by a torque"
  parameter Real c = 4.0 "stiffness";
  parameter Real d = 0.5 "damping";
  input Real tau(start = 0.0);
  Real phi_rel(start = 1.0);
  Real w_rel(start = 0.0);
  Real x1(start = 0.0);
equation
  der(phi_rel) = w_rel;
  der(w_rel) = -c*phi_rel - d*w_rel + tau;
  der(x1) = phi_rel;
end Damper;
"""
#: The hierarchical names a tool exporting the component model would list.
HIERARCHICAL = {"phi_rel": "damper.phi_rel", "w_rel": "damper.w_rel", "x1": "x[1]", "c": "damper.c",
                "d": "damper.d", "tau": "motor.tau"}


def hierarchical_fmu(flat: Path, dest: Path) -> Path:
    """Copy the FMU ``flat`` with its model description's names made hierarchical (value references kept)."""
    with zipfile.ZipFile(flat) as source, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for member in source.infolist():
            data = source.read(member)
            if member.filename == "modelDescription.xml":
                text = data.decode().replace('variableNamingConvention="flat"', 'variableNamingConvention="structured"')
                for old, new in HIERARCHICAL.items():
                    text = text.replace(f'name="{old}"', f'name="{new}"').replace(f'name="der({old})"',
                                                                                   f'name="der({new})"')
                data = text.encode()
            out.writestr(member, data)
    return dest


def test_verify_and_simulate_in_hierarchical_names(tmp_path, capsys):
    """End to end on an exported FMU whose model description lists damper.w_rel, x[1], motor.tau.

    The exporter's Modelica subset has plain identifiers only, so the exported FMU's names are made
    hierarchical afterwards, as a tool exporting the component model would list them.
    """
    (tmp_path / "Damper.mo").write_text(DAMPER)
    assert main(["export", str(tmp_path / "Damper.mo"), "-o", str(tmp_path / "flat.fmu")]) == 0
    hierarchical_fmu(tmp_path / "flat.fmu", tmp_path / "Damper.fmu")
    network(tmp_path / "net.onnx", 2, 1)
    text = """\
name = "damper"
expect = "holds"
[plant]
fmu = "Damper.fmu"
parameters = { damper.c = 4.0, "'damper.d'" = 0.5 }
[controller]
onnx = "net.onnx"
period = 0.1
inputs = ["damper.phi_rel", "'damper.w_rel'"]
outputs = { motor.tau = "y[0]" }
[initial]
damper.phi_rel = [0.9, 1.0]
"x[1]" = 0
[[spec]]
kind = "always"
during = [0, 1]
where = "damper.w_rel >= -45 and 'damper'.phi_rel <= 1.1 and x[1] >= -1"
[analysis]
steps = 10
"""
    path = tmp_path / "problem.toml"
    path.write_text(text)
    capsys.readouterr()
    assert main(["verify", str(path), "--jobs", "1", "--no-cache"]) == 0
    assert capsys.readouterr().out.startswith("damper: holds")
    assert main(["simulate", str(path), "--samples", "3"]) == 0
    capsys.readouterr()
    path.write_text(text.replace('"x[1]" = 0', '"x[2]" = 0'))
    assert main(["verify", str(path), "--jobs", "1", "--no-cache"]) == 2
    assert capsys.readouterr().err == (f"fmireach: {path}: initial.x[2]: 'x[2]' is not a state of the FMU; "
                                       "did you mean 'x[1]'?\n")


def test_a_missing_array_element_input_is_asked_for_as_a_quoted_key(tmp_path):
    path = pendulum_problem(tmp_path, "", "bodycylinder1.body.w_a[1] <= 1")
    path.write_text(path.read_text().replace('"f[2]" = 0\n', ""))
    with pytest.raises(ProblemFileError, match=re.escape(
            "inputs: FMU input 'f[2]' is neither driven by [controller].outputs nor listed; "
            'expected e.g. "f[2]" = 0.0 or "f[2]" = [lo, hi] in [inputs]')):
        load_problem(path)


DRIVER = FMUS_REAL / "OpenModelica1.18.0_VehProp.SimulationModel.Driver_2.fmu"  # add1.u2 shares integrator.y's vr


def test_an_alias_sharing_a_value_reference_is_the_variable_it_shares(tmp_path):
    """OpenModelica lists add1.u2 beside the state integrator.y with one value reference: either name works."""
    network(tmp_path / "net.onnx", 1, 1)
    path = tmp_path / "driver.toml"
    path.write_text(f"""\
[plant]
fmu = "{real(DRIVER).as_posix()}"
[controller]
onnx = "net.onnx"
period = 0.1
inputs = ["add1.u2 + 2 * integrator.k"]
outputs = {{ v_set = "y[0]" }}
[inputs]
"add.u2" = [9.9, 10.1]
[initial]
add1.u2 = [-0.1, 0.1]
"derivative.x" = 0
[[spec]]
kind = "always"
during = [0, 1]
where = "add1.u2 <= 1"
[analysis]
steps = 10
""")
    problem = load_problem(path)
    assert problem.initial["integrator.y"] == (-0.1, 0.1)
    assert problem.inputs == {"v_is": (9.9, 10.1)}
    # integrator.k is a parameter (0.0): substituted; the alias is the state
    assert problem.controller.inputs[0] is var("integrator.y")
    assert problem.specs[0].conditions[0].expr.variables() == {"integrator.y"}
    path.write_text(path.read_text().replace('add1.u2 = [-0.1, 0.1]', '"integrator.y" = [0, 1]\nadd1.u2 = [0, 1]'))
    with pytest.raises(ProblemFileError, match="'integrator.y' is given twice"):
        load_problem(path)


CALCULATED = """\
model Spin
  parameter Real m = 2.0;
  parameter Real l = 0.5;
  parameter Real J = m*l^2;
  parameter Real K = 2*l;
  input Real u;
  Real w(start = 1.0);
equation
  J*der(w) = -K*w + u;
end Spin;
"""


@pytest.mark.parametrize("name, message", [
    ("J", "'J' is a calculated parameter of the FMU, computed from the parameters m, l: set them instead"),
    ("K", "'K' is a calculated parameter of the FMU, computed from the parameter l: set it instead"),
])
def test_a_calculated_parameter_in_plant_parameters_names_the_parameters_to_set(tmp_path, name, message):
    export.export(modelica.parse(CALCULATED, "Spin.mo"), tmp_path / "Spin.fmu")
    path = tmp_path / "problem.toml"
    path.write_text(f"""\
[plant]
fmu = "Spin.fmu"
parameters = {{ {name} = 1.0 }}
[inputs]
u = 0.0
[initial]
w = [0.9, 1.0]
[[spec]]
kind = "always"
during = [0.0, 1.0]
where = "w <= 2"
""")
    with pytest.raises(ProblemFileError) as told:
        load_problem(path)
    assert str(told.value) == f"{path}: plant.parameters.{name}: {message}"
