"""The exporter and fmus/: valid FMUs (FMI 2 and 3) in the Reference FMUs' layout, binaries equal to the model,
ME against scipy, CS against ME."""

import ctypes
import math
import os
import random
import re
import shutil
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.build import build_platform_binary
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from fmpy.validation import validate_fmu
from hypothesis import given, settings
from hypothesis import strategies as st
from lxml import etree
from scipy.integrate import solve_ivp

from fmireach import expr
from fmireach.cli import main
from fmireach.fmu import archive, export, modelica, read_model_description

REPO = Path(__file__).parents[2]
FMUS = REPO / "fmus"
PLANTS = sorted(p.stem for p in FMUS.glob("*.mo"))

MODEL = """\
model Osc "a damped oscillator with an algebraic friction term"
  parameter Real k = 2.0 "stiffness";
  parameter Real d = 0.3;
  input Real u(start = 0.5) "force";
  output Real y;
  Real x(start = 1.0, unit = "m");
  Real v(start = -0.25, unit = "m/s");
  Real a;
equation
  der(x) = v;
  der(v) = -k*x + u - a;
  a = d*v*sqrt(1 + x^2) + 0.1*tanh(v);
  y = exp(-x^2) + atan(v)/cos(0.1*x) - log(2 + sin(x));
end Osc;
"""


@pytest.fixture(scope="module")
def osc_model():
    return modelica.parse(MODEL, "Osc.mo")


@pytest.fixture(scope="module")
def exported(tmp_path_factory, osc_model):
    """Export the test model through the command line, FMI 2 and FMI 3."""
    folder = tmp_path_factory.mktemp("export")
    source = folder / "Osc.mo"
    source.write_text(MODEL)
    paths = {}
    for version in ("2", "3"):
        paths[version] = folder / f"Osc{version}.fmu"
        assert main(["export", str(source), "-o", str(paths[version]), "--fmi", version]) == 0
    return paths


@pytest.mark.parametrize("version", ["2", "3"])
def test_validate_fmu_accepts_the_export(exported, version):
    assert validate_fmu(str(exported[version])) == []


@pytest.mark.parametrize("version", ["2", "3"])
def test_archive_layout(exported, osc_model, version):
    names = set(archive.member_names(exported[version]))
    platform = {"2": "linux64", "3": "x86_64-linux"}[version]
    expected = {"modelDescription.xml", f"binaries/{platform}/Osc.so", "sources/all.c", "sources/config.h",
                "sources/model.h", "sources/model.c", "sources/cosimulation.c", f"sources/fmi{version}Functions.c"}
    if version == "3":
        expected.add("sources/buildDescription.xml")
    assert names == expected
    info = read_model_description(exported[version])
    assert info.source_files == ("all.c",)
    assert info.platforms == (platform,)
    assert info.guid == export.instantiation_token(osc_model)
    config = archive.read_member(exported[version], "sources/config.h").decode()
    assert "#define MODEL_IDENTIFIER Osc\n" in config and f'"{info.guid}"' in config
    enum = dict(re.findall(r"vr_(\w+) = (\d+)", config))
    assert enum == {v.name.replace("der(", "der_").rstrip(")"): str(v.value_reference) for v in info.variables}


@pytest.mark.parametrize("version", ["2", "3"])
def test_all_c_is_the_one_listed_source_and_includes_the_others(exported, version):
    # The Reference FMUs' layout: FMI layer, model, then the instance and integrator, in one unit.
    fmu = exported[version]
    description = etree.fromstring(archive.read_member(fmu, "modelDescription.xml"))
    if version == "2":
        assert [f.get("name") for f in description.iter("File")] == ["all.c", "all.c"]  # ME and CS
    else:
        assert not list(description.iter("File"))
        build = etree.fromstring(archive.read_member(fmu, "sources/buildDescription.xml"))
        assert [f.get("name") for f in build.iter("SourceFile")] == ["all.c"]
    all_c = archive.read_member(fmu, "sources/all.c").decode()
    assert re.findall(r'^#include "([^"]+)"$', all_c, re.MULTILINE) == [f"fmi{version}Functions.c", "model.c",
                                                                         "cosimulation.c"]
    fmi_layer = archive.read_member(fmu, f"sources/fmi{version}Functions.c").decode()
    assert "createModelInstance(" in fmi_layer and "calloc" not in fmi_layer
    assert "ModelInstance *createModelInstance(" in archive.read_member(fmu, "sources/cosimulation.c").decode()


def test_model_c_is_plain_assignments(exported):
    source = archive.read_member(exported["2"], "sources/model.c").decode()
    body = source.split("void calculateValues(ModelInstance *comp) {\n")[1].split("\n}\n")[0].splitlines()
    assert [line.split(" = ")[0].strip() for line in body] == ["M(a)", "M(y)", "M(der_x)", "M(der_v)"]
    assert "M(der_v) = (((-(M(k) * M(x))) + M(u)) - M(a));" in body[3]
    assert "pow(M(x), 2.0)" in body[0]


def test_reexport_is_byte_identical(tmp_path, osc_model, exported):
    again = export.export(osc_model, tmp_path / "again.fmu", "2")
    assert again.read_bytes() == exported["2"].read_bytes()


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_c_literal_round_trips(value):
    text = export.c_literal(value)
    assert float(text) == value and math.copysign(1, float(text)) == math.copysign(1, value)
    assert any(ch in text for ch in ".e")


def _binary_derivatives(path: Path, version: str, points, inputs):
    """Return der(x) from the FMU binary (model exchange) at each state point."""
    info = read_model_description(path)
    unzipped = archive.extract(path, path.with_suffix(".d"))
    vr = {v.name: v.value_reference for v in info.variables}
    cls = FMU2Model if version == "2" else FMU3Model
    fmu = cls(guid=info.guid, unzipDirectory=str(unzipped), modelIdentifier=info.model_identifier,
              instanceName="check")
    results = []
    try:
        fmu.instantiate()
        if version == "2":
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=0.0)
        if version == "2":
            fmu.setReal([vr[n] for n in inputs], list(inputs.values()))
        else:
            fmu.setFloat64([vr[n] for n in inputs], list(inputs.values()))
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        nx = len(info.states)
        for point in points:
            fmu.setContinuousStates((ctypes.c_double * nx)(*point), nx)
            out = (ctypes.c_double * nx)()
            if version == "2":
                fmu.getDerivatives(out, nx)
            else:
                fmu.getContinuousStateDerivatives(out, nx)
            results.append(list(out))
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return results


def _model_derivatives(model: modelica.Model, points, inputs):
    env = {"k": 2.0, "d": 0.3, **inputs}
    rhs = [model.rhs(dict(zip(model.states, point)), env) for point in points]
    return [[der[x] for x in model.states] for der in rhs]


@pytest.mark.parametrize("version", ["2", "3"])
def test_binary_derivatives_equal_the_model_exactly(exported, osc_model, version):
    # Same expression tree, same libm, no contraction: the binary computes the
    # very doubles Python computes from the parsed model.
    rng = random.Random(7)
    points = [[rng.uniform(-3, 3), rng.uniform(-3, 3)] for _ in range(50)]
    inputs = {"u": 0.7}
    assert _binary_derivatives(exported[version], version, points, inputs) == _model_derivatives(
        osc_model, points, inputs)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's build needs cmake")
@pytest.mark.parametrize("version", ["2", "3"])
def test_fmpy_builds_the_binary_from_the_listed_sources(exported, osc_model, tmp_path, version):
    unzipped = archive.extract(exported[version], tmp_path / "unzipped")
    shutil.rmtree(unzipped / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipped, tmp_path / "build")
    rebuilt = tmp_path / f"Osc{version}.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for member in sorted(unzipped.rglob("*")):
            z.write(member, member.relative_to(unzipped).as_posix())
    rng = random.Random(8)
    points = [[rng.uniform(-3, 3), rng.uniform(-3, 3)] for _ in range(20)]
    got = _binary_derivatives(rebuilt, version, points, {"u": 0.7})
    # fmpy's compiler flags are its own (contraction is not ruled out), hence not bit-for-bit
    for row, want in zip(got, _model_derivatives(osc_model, points, {"u": 0.7})):
        assert row == pytest.approx(want, rel=1e-12, abs=1e-12)


def _simulate(path: Path, interface: str, inputs: dict, stop: float, states):
    kwargs = {"relative_tolerance": 1e-10} if interface == "ModelExchange" else {"output_interval": stop / 10}
    return simulate_fmu(str(path), fmi_type=interface, start_values=inputs, stop_time=stop, output=list(states),
                        **kwargs)


def _reference(model: modelica.Model, env: dict, x0: dict, times):
    states = model.states

    def f(_t, x):
        der = model.rhs(dict(zip(states, x)), env)
        return [der[s] for s in states]

    solution = solve_ivp(f, (0.0, times[-1]), [x0[s] for s in states], t_eval=times, rtol=1e-12, atol=1e-12,
                         method="DOP853")
    assert solution.success
    return solution.y.T


def _check_me_and_cs(path: Path, model: modelica.Model, inputs: dict, stop: float):
    """ME follows scipy on the model's right-hand side; CS (fixed-step RK4) follows ME."""
    env = {d.name: d.start for d in model.declarations if d.kind in ("parameter", "input")}
    env.update(inputs)
    x0 = {d.name: d.start for d in model.of_kind("state")}
    me = _simulate(path, "ModelExchange", inputs, stop, model.states)
    cs = _simulate(path, "CoSimulation", inputs, stop, model.states)
    states = list(model.states)
    me_x = np.array([[row[s] for s in states] for row in me])
    reference = _reference(model, env, x0, me["time"])
    scale = 1.0 + np.abs(reference).max(axis=0)
    assert np.all(np.abs(me_x - reference) <= 1e-6 * scale)
    cs_x = np.array([[row[s] for s in states] for row in cs])
    me_at_cs = np.array([[np.interp(t, me["time"], me_x[:, j]) for j in range(len(states))] for t in cs["time"]])
    at_cs = _reference(model, env, x0, cs["time"])
    # RK4 at step 1e-3 is far more accurate than the 1e-8 asked of it here.
    assert np.all(np.abs(cs_x - at_cs) <= 1e-8 * scale)
    assert np.all(np.abs(cs_x[-1] - me_at_cs[-1]) <= 1e-6 * scale)


@pytest.mark.parametrize("version", ["2", "3"])
def test_export_simulates_in_me_and_cs(exported, osc_model, version):
    _check_me_and_cs(exported[version], osc_model, {"u": 0.7}, 2.0)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("model M\n  Real x;\nequation\n  der(x) = (x + ;\nend M;\n", "bad.mo:4:17: expected a number"),
        ("model M\n  Real x;\nequation\n  der(x) = x*q;\nend M;\n", "bad.mo:4:3: unknown variable 'q'"),
        ("model M\n  Real x; Real a;\nequation\n  der(x) = a;\n  a = 2*a;\nend M;\n", "algebraic loop a -> a"),
        ("model M\n  Real y;\nequation\n  y = 1;\nend M;\n", "no der(x) equation"),
        ("model M\n  Real x; Real der_x;\nequation\n  der(x) = 1;\n  der_x = x;\nend M;\n", "clashes"),
    ],
)
def test_export_errors_exit_2_with_one_line(tmp_path, capsys, text, expected):
    source = tmp_path / "bad.mo"
    source.write_text(text)
    out = tmp_path / "bad.fmu"
    assert main(["export", str(source), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "\n" not in err and not out.exists()


# fmus/ ---------------------------------------------------------------------------------------


def _benchmarks() -> Path:
    return Path(os.environ.get("FMIREACH_BENCHMARKS", REPO.parent / "shared" / "benchmarks"))


def test_fmus_cover_the_ode_benchmarks():
    assert set(_SPEC) <= set(PLANTS)
    assert sorted(p.stem for p in FMUS.glob("*.fmu")) == PLANTS


@pytest.mark.parametrize("plant", PLANTS)
def test_committed_fmu_is_the_export_of_its_model(plant):
    model = modelica.read(FMUS / f"{plant}.mo")
    fmu = FMUS / f"{plant}.fmu"
    assert archive.read_member(fmu, "modelDescription.xml") == export.model_description(model, "2")
    for name, text in export.generate_sources(model, "2").items():
        assert archive.read_member(fmu, f"sources/{name}") == text.encode(), name


@pytest.mark.parametrize("plant", PLANTS)
def test_fmus_validate(plant):
    assert validate_fmu(str(FMUS / f"{plant}.fmu")) == []


# inputs of the piecewise plants that keep them off a sliding mode (FrictionCart starts at v = 0.1, off the switch):
# with |F| below its Coulomb friction the cart sticks at v = 0, where sign(v) chatters and no integrator without a
# stiction model gets through
_MOVING = {"FrictionCart": {"F": 1.2}}


@pytest.mark.parametrize("plant", PLANTS)
def test_fmus_simulate_in_me_and_cs(plant):
    model = modelica.read(FMUS / f"{plant}.mo")
    rng = random.Random(plant)
    inputs = {d.name: round(rng.uniform(-0.5, 0.5), 3) for d in model.of_kind("input")}
    inputs.update(_MOVING.get(plant, {}))
    _check_me_and_cs(FMUS / f"{plant}.fmu", model, inputs, 1.0)


# benchmark folder and state names of each plant, in the benchmark's state order
_SPEC = {
    "ACC": "acc",
    "Airplane": "airplane",
    "DoublePendulum": "double_pendulum",
    "Quadrotor": "quadrotor",
    "SinglePendulum": "single_pendulum",
    "SpacecraftDocking": "spacecraft_docking",
    "TORA": "tora",
    "Unicycle": "unicycle",
}


@pytest.mark.parametrize("plant", sorted(_SPEC))
def test_fmus_follow_the_benchmark_dynamics(plant):
    spec_path = _benchmarks() / _SPEC[plant] / "spec.toml"
    if not spec_path.is_file():
        pytest.skip(f"compares fmus/ with the ARCH-COMP benchmark definition {spec_path}, "
                    "data outside the repository (set FMIREACH_BENCHMARKS)")
    dynamics = tomllib.loads(spec_path.read_text())["dynamics"]
    model = modelica.read(FMUS / f"{plant}.mo")
    inputs = [d.name for d in model.of_kind("input")]
    assert len(model.states) == len(dynamics["states"])
    assert len(inputs) == len(dynamics["controls"]) + len(dynamics.get("disturbances", []))
    rename = dict(zip(dynamics["states"], model.states))
    rename.update(zip(dynamics["controls"] + dynamics.get("disturbances", []), inputs))
    parameters = {d.name: d.start for d in model.of_kind("parameter")}
    for name, value in parameters.items():
        assert dynamics["parameters"][name] == value
    rhs = [expr.parse(text) for text in dynamics["rhs"]]
    rng = random.Random(plant)
    for _ in range(40):
        spec_env = {name: rng.uniform(-1.2, 1.2) for name in rename}
        spec_env.update(dynamics["parameters"])
        model_env = {rename[n]: v for n, v in spec_env.items() if n in rename}
        got = model.rhs({x: model_env[x] for x in model.states}, {**parameters, **model_env})
        for state, spec_rhs in zip(model.states, rhs):
            want = float(expr.evaluate(spec_rhs, spec_env))
            assert got[state] == pytest.approx(want, rel=1e-12, abs=1e-12), state


def test_unwritable_output_is_an_input_error(tmp_path, capsys):
    source = tmp_path / "ok.mo"
    source.write_text(MODEL)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["export", str(source), "-o", str(blocker / "Osc.fmu")]) == 2
    assert "cannot write the FMU" in capsys.readouterr().err


def test_computed_variables_cannot_be_set(exported, tmp_path):
    info = read_model_description(exported["2"])
    fmu = FMU2Model(guid=info.guid, unzipDirectory=str(archive.extract(exported["2"], tmp_path / "x")),
                    modelIdentifier="Osc", instanceName="set")
    fmu.instantiate()
    try:
        fmu.setReal([info.variable("u").value_reference], [1.0])
        for name in ("der(x)", "y", "a", "time"):
            with pytest.raises(FMICallException):
                fmu.setReal([info.variable(name).value_reference], [1.0])
    finally:
        fmu.freeInstance()


BOUND = """\
model Bound
  parameter Real m(min = 0) = 0.5;
  parameter Real l = 2.0;
  parameter Real J = m*l^2;
  parameter Real Jl = J*l;
  Real w(start = 1.0);
equation
  J*der(w) = -Jl*w;
end Bound;
"""


@pytest.mark.parametrize("version", ["2", "3"])
def test_calculated_parameters_in_the_model_description(tmp_path, version):
    model = modelica.parse(BOUND, "Bound.mo")
    fmu = export.export(model, tmp_path / "Bound.fmu", version)
    assert validate_fmu(str(fmu)) == []
    root = etree.fromstring(archive.read_member(fmu, "modelDescription.xml"))
    variables = list(root.iter("ScalarVariable" if version == "2" else "Float64"))
    by_name = {v.get("name"): v for v in variables}
    for name in ("J", "Jl"):
        v = by_name[name]
        assert (v.get("causality"), v.get("variability"), v.get("initial")) == ("calculatedParameter", "fixed",
                                                                                "calculated")
        assert "start" not in (v.find("Real").attrib if version == "2" else v.attrib)
    assert (by_name["m"].find("Real") if version == "2" else by_name["m"]).get("min") == "0.0"
    if version == "2":
        initial = [variables[int(u.get("index")) - 1].get("name") for u in root.find("ModelStructure/InitialUnknowns")]
    else:
        vr = {v.get("valueReference"): v.get("name") for v in variables}
        initial = [vr[u.get("valueReference")] for u in root.iter("InitialUnknown")]
    assert initial == ["J", "Jl", "der(w)"]


def test_calculated_parameters_follow_the_parameters_they_read(tmp_path):
    fmu = export.export(modelica.parse(BOUND, "Bound.mo"), tmp_path / "Bound.fmu")
    info = read_model_description(fmu)
    vr = {v.name: v.value_reference for v in info.variables}
    instance = FMU2Model(guid=info.guid, unzipDirectory=str(archive.extract(fmu, tmp_path / "x")),
                         modelIdentifier="Bound", instanceName="bound")
    instance.instantiate()
    try:
        assert instance.getReal([vr["J"], vr["Jl"]]) == [0.5 * 2.0**2, 0.5 * 2.0**2 * 2.0]
        instance.setReal([vr["m"]], [3.0])
        assert instance.getReal([vr["J"], vr["Jl"]]) == [3.0 * 2.0**2, 3.0 * 2.0**2 * 2.0]
        instance.setReal([vr["l"]], [0.25])
        assert instance.getReal([vr["J"], vr["Jl"]]) == [3.0 * 0.25**2, 3.0 * 0.25**2 * 0.25]
        with pytest.raises(FMICallException):
            instance.setReal([vr["J"]], [1.0])
    finally:
        instance.freeInstance()


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_calculated_parameter_names_the_parameters_it_is_computed_from(tmp_path, version):
    # Jl = J*l reads the calculated J: its dependencies are the parameters J is computed from, and l
    fmu = export.export(modelica.parse(BOUND, "Bound.mo"), tmp_path / "Bound.fmu", version)
    assert validate_fmu(str(fmu)) == []
    root = etree.fromstring(archive.read_member(fmu, "modelDescription.xml"))
    variables = list(root.iter("ScalarVariable" if version == "2" else "Float64"))
    if version == "2":
        unknowns, name = root.find("ModelStructure/InitialUnknowns"), lambda i: variables[int(i) - 1].get("name")
    else:
        by_reference = {v.get("valueReference"): v.get("name") for v in variables}
        unknowns, name = root.iter("InitialUnknown"), by_reference.__getitem__
    dependencies = [None if u.get("dependencies") is None else [name(i) for i in u.get("dependencies").split()]
                    for u in unknowns]
    assert dependencies == [["m", "l"], ["m", "l"], None]  # J, Jl, der(w)
    assert read_model_description(fmu).calculated_parameters == {"J": ("m", "l"), "Jl": ("m", "l")}


def test_the_instantiation_token_follows_min_and_max():
    plain = modelica.parse("model M Real x; equation der(x) = -x; end M;")
    bounded = modelica.parse("model M Real x(max = 1); equation der(x) = -x; end M;")
    assert export.generate_sources(plain)["model.c"] == export.generate_sources(bounded)["model.c"]
    assert export.instantiation_token(plain) != export.instantiation_token(bounded)


@pytest.mark.parametrize("version", ["2", "3"])
def test_calculated_parameters_simulate_in_me_and_cs(tmp_path, version):
    model = modelica.parse(BOUND, "Bound.mo")
    _check_me_and_cs(export.export(model, tmp_path / "Bound.fmu", version), model, {}, 1.0)
