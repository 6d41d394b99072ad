"""read_model_description: FMI 2 and 3 fields against what the exporter wrote and hand-edited descriptions."""

import zipfile
from pathlib import Path

import pytest

from fmireach.errors import FMUError
from fmireach.fmu import ModelInfo, archive, export, modelica, read_model_description

REPO = Path(__file__).parents[2]

MODEL = """\
model Plant "a plant"
  parameter Real k = 2.0 "stiffness";
  parameter Real mu = 1e-4;
  input Real u(start = 0.5, unit = "N") "force";
  input Real w;
  output Real y "measured position";
  Real v(start = -0.25, unit = "m/s");
  Real x(start = 1.0, unit = "m") "position";
equation
  der(x) = v;
  der(v) = -k*x - mu*v + u + w;
  y = x;
end Plant;
"""


@pytest.fixture(scope="module")
def model():
    return modelica.parse(MODEL, "Plant.mo")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, model):
    folder = tmp_path_factory.mktemp("md")
    return {v: export.export(model, folder / f"Plant{v}.fmu", v) for v in ("2", "3")}


def _rewrite(source: Path, target: Path, replace: dict[str, bytes]) -> Path:
    """Copy an FMU, replacing (or adding) the given members."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as new:
        for info in old.infolist():
            if info.filename not in replace:
                new.writestr(info, old.read(info))
        for name, data in replace.items():
            new.writestr(name, data)
    return target


@pytest.mark.parametrize("version", ["2", "3"])
def test_fields(fmus, model, version):
    info = read_model_description(fmus[version])
    assert isinstance(info, ModelInfo)
    assert info.fmi_version == {"2": "2.0", "3": "3.0"}[version]
    assert info.model_name == "Plant"
    assert info.model_identifiers == {"ModelExchange": "Plant", "CoSimulation": "Plant"}
    assert info.model_identifier == "Plant"
    assert info.generation_tool.startswith("fmireach ")
    assert info.guid == info.instantiation_token == export.instantiation_token(model)
    # states in declaration order (v before x), which is the ModelStructure order
    assert info.states == ("v", "x")
    assert info.derivatives == {"v": "der(v)", "x": "der(x)"}
    assert info.inputs == ("u", "w") and info.outputs == ("y",)
    assert info.parameters == {"k": 2.0, "mu": 1e-4}
    assert info.event_indicator_count == 0
    assert info.has_model_exchange and info.has_co_simulation
    assert not info.provides_directional_derivative
    assert info.source_files == ("all.c",)
    assert info.defines == {} and info.include_dirs == ()
    assert info.platforms == ({"2": "linux64", "3": "x86_64-linux"}[version],)


@pytest.mark.parametrize("version", ["2", "3"])
def test_variables(fmus, version):
    info = read_model_description(fmus[version])
    names = [v.name for v in info.variables]
    assert names == ["time", "k", "mu", "u", "w", "y", "v", "der(v)", "x", "der(x)"]
    assert [v.value_reference for v in info.variables] == list(range(10))
    u = info.variable("u")
    assert (u.causality, u.variability, u.start, u.unit, u.description) == ("input", "continuous", 0.5, "N", "force")
    assert u.is_real and u.type in ("Real", "Float64")
    assert info.variable("w").start == 0.0
    k = info.variable("k")
    assert (k.causality, k.variability, k.initial, k.start) == ("parameter", "fixed", "exact", 2.0)
    x = info.variable("x")
    assert (x.causality, x.variability, x.start, x.unit) == ("local", "continuous", 1.0, "m")
    assert info.variable("der(x)").start is None and info.variable("time").causality == "independent"
    assert info.variable("y").description == "measured position"
    with pytest.raises(FMUError, match="no variable 'nope'"):
        info.variable("nope")


def test_committed_acc_fmu():
    info = read_model_description(REPO / "fmus" / "ACC.fmu")
    assert info.states == ("x_lead", "v_lead", "gamma_lead", "x_ego", "v_ego", "gamma_ego")
    assert info.inputs == ("a_ego",) and info.parameters == {"a_lead": -2.0, "mu": 0.0001}
    assert info.fmi_version == "2.0" and info.platforms == ("linux64",)


def test_fmi3_build_description_defines_and_include_dirs(fmus, tmp_path):
    build = b"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="Plant">
    <SourceFileSet language="C99">
      <SourceFile name="model.c"/>
      <SourceFile name="extra/more.c"/>
      <PreprocessorDefinition name="FOO" value="1"/>
      <PreprocessorDefinition name="BAR"/>
      <IncludeDirectory name="include"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""
    path = _rewrite(fmus["3"], tmp_path / "build.fmu", {"sources/buildDescription.xml": build})
    info = read_model_description(path)
    assert info.source_files == ("model.c", "extra/more.c")
    assert info.defines == {"FOO": "1", "BAR": None}
    assert info.include_dirs == ("include",)


def test_event_indicators_and_directional_derivatives_are_read(fmus, tmp_path):
    xml = archive.read_member(fmus["2"], "modelDescription.xml")
    xml = xml.replace(b'numberOfEventIndicators="0"', b'numberOfEventIndicators="3"')
    xml = xml.replace(b'<ModelExchange modelIdentifier="Plant"',
                      b'<ModelExchange modelIdentifier="Plant" providesDirectionalDerivative="true"')
    path = _rewrite(fmus["2"], tmp_path / "events.fmu", {"modelDescription.xml": xml})
    info = read_model_description(path)
    assert info.event_indicator_count == 3 and info.provides_directional_derivative


def test_binary_only_fmu_has_no_sources(fmus, tmp_path):
    xml = archive.read_member(fmus["2"], "modelDescription.xml")
    start = xml.index(b"<SourceFiles>")
    while start >= 0:
        xml = xml[:start] + xml[xml.index(b"</SourceFiles>", start) + len(b"</SourceFiles>"):]
        start = xml.find(b"<SourceFiles>")
    with zipfile.ZipFile(fmus["2"]) as zf:
        binary = zf.read("binaries/linux64/Plant.so")
    path = tmp_path / "binary.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml)
        zf.writestr("binaries/linux64/Plant.so", binary)
    info = read_model_description(path)
    assert info.source_files == () and info.platforms == ("linux64",)


def test_unsupported_version_is_refused(tmp_path):
    path = tmp_path / "fmi1.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", '<?xml version="1.0"?>\n<fmiModelDescription fmiVersion="1.0"/>\n')
    with pytest.raises(FMUError, match=r"fmi1.fmu: fmiVersion '1.0' is not supported"):
        read_model_description(path)


def test_schema_invalid_description_is_refused(fmus, tmp_path):
    xml = archive.read_member(fmus["2"], "modelDescription.xml").replace(b' modelName="Plant"', b"")
    path = _rewrite(fmus["2"], tmp_path / "invalid.fmu", {"modelDescription.xml": xml})
    with pytest.raises(FMUError, match=r"invalid.fmu: invalid modelDescription.xml: .*modelName"):
        read_model_description(path)


def test_states_follow_the_model_structure_order(fmus, tmp_path):
    xml = archive.read_member(fmus["2"], "modelDescription.xml")
    # der(v) is variable 8 and der(x) variable 10 (1-based): list der(x) first
    derivatives = b'<Derivatives>\n      <Unknown index="8"/>\n      <Unknown index="10"/>\n    </Derivatives>'
    assert derivatives in xml
    xml = xml.replace(derivatives, derivatives.replace(b'"8"', b'"@"').replace(b'"10"', b'"8"').replace(b'"@"', b'"10"'))
    info = read_model_description(_rewrite(fmus["2"], tmp_path / "order.fmu", {"modelDescription.xml": xml}))
    assert info.states == ("x", "v") and info.derivatives == {"x": "der(x)", "v": "der(v)"}
