"""Extraction from Reference-FMUs-layout sources: the hand-written pendulum and the exported plants.

The pendulum is laid out as the Reference FMUs are: ``all.c`` includes the FMI layer, the model
and ``cosimulation.c`` (``createModelInstance``); its setters read the instance's interface type
and state, which only the FMU's own instantiate sets.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import FMUError
from fmireach.expr import Expr, parse
from fmireach.fmu import export, modelica, read_model_description
from fmireach.fmu.extract import cross_check, extract, reference
from models.fmubuild import build_fmu
from models.mpeval import mp_eval
from models.pendulum import all_c, closed_form, pendulum

REPO = Path(__file__).parents[2]
FMUS = sorted((REPO / "fmus").glob("*.fmu"))
MODELS = sorted((REPO / "fmus").glob("*.mo"))


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory) -> Path:
    return pendulum(tmp_path_factory.mktemp(f"fmi{request.param}"), request.param)


@pytest.fixture(scope="module")
def ode(fmu):
    return extract(fmu)


def test_names_and_metadata(fmu, ode):
    info = read_model_description(fmu)
    assert info.source_files == (("all.c",) if info.fmi_version.startswith("2") else ("all.c", "fmi3Unsupported.c"))
    assert ode.layout == "reference"
    assert ode.fmi_version[0] in "23"
    assert ode.states == ("theta", "omega")
    assert ode.inputs == ("u",)
    assert ode.parameters == {"g": 9.81, "L": 1.25, "m": 0.5, "d": 0.1}
    for e in ode.derivatives.values():
        assert isinstance(e, Expr)
        assert e.variables() <= {"theta", "omega", "u", "g", "L", "m", "d"}


finite = st.floats(min_value=-10, max_value=10, allow_nan=False)
positive = st.floats(min_value=0.1, max_value=10, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(theta=finite, omega=finite, u=finite, g=positive, L=positive, m=positive, d=finite)
def test_equals_closed_form_at_50_digits(ode, theta, omega, u, g, L, m, d):
    env = dict(theta=theta, omega=omega, u=u, g=g, L=L, m=m, d=d)
    expected = closed_form(env)
    for state in ode.states:
        got = mp_eval(ode.derivatives[state], env)
        assert abs(got - expected[state]) <= mpmath.mpf(10) ** -40 * (1 + abs(expected[state]))


def test_guards_and_divisions_are_side_conditions(ode):
    assert "L > 0" in ode.side_conditions
    assert "m * L * L != 0" in ode.side_conditions
    i = ode.side_conditions.index("L > 0")
    assert ode.origins[i] == "equations.c:14"
    assert ode.constraints[i] == (">", parse("L"))
    assert len(ode.constraints) == len(ode.side_conditions) == len(ode.origins)


def test_the_fmus_own_instantiate_creates_the_instance(fmu, tmp_path):
    # createModelInstance compares the token of config.h with the one it is given, the model description's
    fmi = 2 if read_model_description(fmu).fmi_version.startswith("2") else 3
    token = "{6d2f0a60-5c1e-4d4b-9a43-7c1f3b0b2a11}"
    other = pendulum(tmp_path, fmi, binary=False, replace={token: token.replace("6d2f", "0000")})
    instantiate = "fmi2Instantiate" if fmi == 2 else "fmi3InstantiateModelExchange"
    with pytest.raises(FMUError, match=f"{instantiate} created no instance"):
        extract(other)


def test_sources_without_the_fmi_layer_get_the_fields_instantiate_sets(tmp_path, ode):
    # model.c's setFloat64 reads comp->type and comp->state: the lazy instance is given them
    sources = ["model.c", "equations.c", "cosimulation.c"]
    files = "".join(f'<File name="{name}"/>' for name in sources)
    fmu = build_fmu("reference", "modelDescription2.xml", sources, tmp_path, identifier="Pendulum",
                    headers=("config.h", "model.h"), binary=False, replace={'<File name="all.c"/>': files})
    assert extract(fmu).derivatives == ode.derivatives


def test_translation_units_are_the_files_nothing_else_includes(tmp_path):
    (tmp_path / "all.c").write_text(all_c(2))
    for name in ("model.c", "extra.c"):
        (tmp_path / name).write_text("int x;\n")
    files = [tmp_path / name for name in ("all.c", "model.c", "extra.c")]
    assert reference.translation_units(files, None) == [tmp_path / "all.c", tmp_path / "extra.c"]


def test_parameter_override_and_unknown_parameter(fmu):
    ode = extract(fmu, parameters={"d": 0.3, "L": 2.0})
    assert ode.parameters["d"] == 0.3 and ode.parameters["L"] == 2.0
    assert cross_check(fmu, ode).passed
    with pytest.raises(FMUError, match="'mass' is not a real parameter"):
        extract(fmu, parameters={"mass": 1.0})


SPIN = """\
model Spin
  parameter Real m = 2.0;
  parameter Real l = 0.5;
  parameter Real J = m*l^2;
  Real w(start = 1.0);
equation
  J*der(w) = -w;
end Spin;
"""


def _without_dependencies(fmu: Path, dest: Path) -> Path:
    """Copy ``fmu`` with the dependencies of its InitialUnknowns left out (as a tool that does not list them)."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for member in source.infolist():
            data = source.read(member)
            if member.filename == "modelDescription.xml":
                data = re.sub(rb' dependencies="[^"]*"', b"", data)
            out.writestr(member, data)
    return dest


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_calculated_parameter_is_refused_naming_the_parameters_to_set(tmp_path, version):
    fmu = export.export(modelica.parse(SPIN, "Spin.mo"), tmp_path / "Spin.fmu", version)
    with pytest.raises(FMUError) as told:
        extract(fmu, parameters={"J": 1.0})
    assert str(told.value) == (f"{fmu}: 'J' is a calculated parameter of the FMU, computed from the parameters "
                               "m, l: set them instead")
    silent = _without_dependencies(fmu, tmp_path / "Silent.fmu")
    with pytest.raises(FMUError) as told:
        extract(silent, parameters={"J": 1.0})
    assert str(told.value) == (f"{silent}: 'J' is a calculated parameter of the FMU, computed from other "
                               "parameters (its model description does not name them): set the parameters it is "
                               "computed from instead; the FMU's parameters: l, m")


def test_parameter_only_branch_taking_the_error_path_is_refused(fmu):
    with pytest.raises(FMUError, match=r"reports an error on this path \(logError: L must be positive.*equations.c:15"):
        extract(fmu, parameters={"L": -1.0})


@pytest.mark.skipif(not FMUS, reason="no exported plants in fmus/")
@pytest.mark.parametrize("path", FMUS, ids=[p.stem for p in FMUS])
def test_exported_plants_extract_and_match(path):
    assert read_model_description(path).source_files == ("all.c",)
    ode = extract(path)
    assert ode.layout == "reference"
    assert set(ode.derivatives) == set(ode.states)
    result = cross_check(path, ode)
    assert result.passed and result.points == 100


@pytest.mark.skipif(not MODELS, reason="no Modelica plants in fmus/")
def test_exporter_fmi3_output_extracts_and_matches(tmp_path):
    from fmireach.fmu.export import export_file

    source = next(m for m in MODELS if m.stem == "TORA") if any(m.stem == "TORA" for m in MODELS) else MODELS[0]
    fmu3 = export_file(source, tmp_path / f"{source.stem}.fmu", fmi_version="3")
    ode3 = extract(fmu3)
    assert ode3.fmi_version.startswith("3")
    assert cross_check(fmu3, ode3).passed
    committed = REPO / "fmus" / f"{source.stem}.fmu"
    if committed.exists():
        ode2 = extract(committed)
        assert ode2.derivatives == ode3.derivatives
