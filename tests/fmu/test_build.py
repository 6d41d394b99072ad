"""A binary compiled here for FMUs that ship none for this platform: it simulates like a shipped one, or is refused."""

from __future__ import annotations

import math
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmireach.errors import FMUError
from fmireach.fmu import archive, build, read_model_description
from fmireach.fmu.simulate import ClosedLoop, Simulator
from models.pendulum import pendulum

REPO = Path(__file__).parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
DRIVER = "OpenModelica1.18.0_VehProp.SimulationModel.Driver_2.fmu"
PULSE = "OpenModelica1.26.0_Modelica.Blocks.Sources.Pulse.fmu"
ATTRIBUTES = "OpenModelica1.19.0-dev-501_fmi_attributes_01.fmu"
ENGINE = "OpenModelica1.18.0_VehProp.SimulationModel.Vehicle.Engine.fmu"


def corpus(name: str) -> Path:
    path = CORPUS / name
    if not path.is_file():
        pytest.skip(f"{name} of the real-FMU corpus not found in {CORPUS}, data outside the repository "
                    "(set FMIREACH_FMUS_REAL)")
    return path


def variant(tmp_path: Path, fmi: int = 2, append: str = "", members: dict[str, str] | None = None) -> Path:
    """Return a source-only pendulum whose first listed source ends with ``append``, with extra ``members``."""
    base = pendulum(tmp_path / "base", fmi, binary=False)
    first = "sources/" + next(f for f in read_model_description(base).source_files if f.endswith(".c"))
    out = tmp_path / "Variant.fmu"
    with zipfile.ZipFile(base) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, data + append.encode() if info.filename == first else data)
        for name, text in (members or {}).items():
            zout.writestr(name, text)
    return out


def provide(path: Path, tmp_path: Path) -> Path:
    """Return the folder of the unpacked FMU after providing its binary (compiled, never from a cache)."""
    root = archive.extract(path, tmp_path / "unpacked")
    assert build.provide_binary(path, read_model_description(path), root, enabled=False)
    return root


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_source_only_fmu_simulates_on_its_compiled_binary_as_on_the_shipped_one(tmp_path, fmi):
    shipped, source_only = pendulum(tmp_path / "a", fmi), pendulum(tmp_path / "b", fmi, binary=False)
    x0 = np.array([[0.3, -0.2], [1.0, 0.5]])
    runs = []
    for fmu in (shipped, source_only):
        with Simulator(ClosedLoop(fmu, 0.1, 5), points_per_period=4) as sim:
            runs.append((sim.compiled, sim.run(x0, {"u": 0.25})))
    (compiled_a, a), (compiled_b, b) = runs
    assert not compiled_a and compiled_b
    assert a.errors == b.errors == (None, None)
    np.testing.assert_allclose(b.x, a.x, rtol=1e-12, atol=1e-14)


def test_the_binary_is_installed_under_every_model_identifier(tmp_path):
    fmu = pendulum(tmp_path, 2, binary=False)
    info = read_model_description(fmu)
    root = provide(fmu, tmp_path)
    for identifier in info.model_identifiers.values():
        assert (root / "binaries" / build.platform(info) / (identifier + build.SUFFIX)).is_file()


def test_a_compile_error_is_refused_quoting_the_compiler(tmp_path):
    fmu = variant(tmp_path, append="\nint broken = ;\n")
    with pytest.raises(FMUError, match=r"Variant\.fmu: no linux64 binary, and its sources do not compile: "
                                       r"sources/\S+\.c:\d+:\d+: error: expected expression before ';' token$"):
        provide(fmu, tmp_path)


def test_an_unlisted_solver_source_is_named_when_its_symbol_is_undefined(tmp_path):
    probe = "\ndouble fmireach_unlisted_solver_(double x);\ndouble fmireach_probe(double x) " \
            "{ return fmireach_unlisted_solver_(x); }\n"
    solver = "/* Subroutine */ double fmireach_unlisted_solver_(double x)\n{\n    return 2 * x;\n}\n"
    fmu = variant(tmp_path, append=probe, members={"sources/solvers/unlisted.c": solver})
    with pytest.raises(FMUError, match=r"Variant\.fmu: no linux64 binary, and the one compiled from its sources does "
                                       r"not load: undefined symbol: fmireach_unlisted_solver_ \(sources/solvers/"
                                       r"unlisted\.c defines it but is not listed in the model description's "
                                       r"<SourceFiles>\); export the FMU with a linux64 binary"):
        provide(fmu, tmp_path)


def test_a_symbol_no_shipped_source_defines_is_refused_as_a_missing_library(tmp_path):
    probe = "\ndouble fmireach_table_(double x);\ndouble fmireach_probe(double x) { return fmireach_table_(x); }\n"
    with pytest.raises(FMUError, match=r"undefined symbol: fmireach_table_ \(no source the FMU ships defines it: it "
                                       r"comes from a library the FMU does not ship\)"):
        provide(variant(tmp_path, append=probe), tmp_path)


def test_includes_out_of_the_sources_are_refused_before_and_after_compiling(tmp_path):
    (tmp_path / "literal").mkdir()
    with pytest.raises(FMUError, match=r'Variant\.fmu: sources/\S+\.c:\d+: #include "/etc/passwd" refused: the name '
                                       r"is an absolute path"):
        provide(variant(tmp_path / "literal", append='\n#include "/etc/passwd"\n'), tmp_path / "literal")
    with pytest.raises(FMUError, match=r"Variant\.fmu: sources/\S+\.c: an #include read /etc/passwd, a file outside "
                                       r"the FMU's sources \(its name comes from a macro\)"):
        provide(variant(tmp_path, append='\n#define SECRET "/etc/passwd"\n#include SECRET\n'), tmp_path)


def test_no_binary_and_no_sources_is_refused(tmp_path):
    base = pendulum(tmp_path / "base", 2, binary=False)
    bare = tmp_path / "Bare.fmu"
    with zipfile.ZipFile(base) as zin, zipfile.ZipFile(bare, "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith("sources/"):
                zout.writestr(info, zin.read(info))
    with pytest.raises(FMUError, match=r"Bare\.fmu: no linux64 binary and no C sources to compile one from"):
        provide(bare, tmp_path)


# ---- real FMUs that ship a win64 binary only (compiling each takes tens of seconds) -------------------------------

@pytest.mark.slow
def test_driver_compiles_and_its_derivative_block_follows_its_closed_form(tmp_path, monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("FMIREACH_NO_CACHE", raising=False)
    gain, lag = 3.0, 0.02
    loop = ClosedLoop(corpus(DRIVER), 0.01, 8, parameters={"Td.k": gain, "derivative.T": lag})
    with Simulator(loop, points_per_period=5) as sim:
        assert sim.compiled and sim.mode == "model exchange"
        tr = sim.run(np.array([[0.0, 0.0]]), {"v_is": 10.0, "v_set": 12.5})
    assert tr.errors == (None,)
    t = tr.times()
    # derivative.x' = (Td.k * (v_set - v_is) - derivative.x) / T from 0; the integrator's gain is 0
    np.testing.assert_allclose(tr.samples()[0, :, 0], gain * 2.5 * -np.expm1(-t / lag), rtol=1e-7, atol=1e-9)
    assert np.all(tr.samples()[0, :, 1] == 0.0)
    with Simulator(loop, points_per_period=5) as sim:  # the second one is served from the cache
        assert sim.compiled


@pytest.mark.slow
def test_pulse_compiles_and_its_output_is_the_pulse_its_parameters_say(tmp_path):
    import fmpy

    fmu = corpus(PULSE)
    root = provide(fmu, tmp_path)
    p = {"amplitude": 2.5, "offset": 0.5, "period": 0.4, "width": 30.0, "startTime": 0.105}
    result = fmpy.simulate_fmu(str(root), fmi_type="ModelExchange", start_values=p, stop_time=1.5,
                               output_interval=0.01, output=["y"])
    t, y = result["time"], result["y"]
    on = p["width"] / 100 * p["period"]
    phase = np.mod(t - p["startTime"], p["period"])
    want = p["offset"] + np.where((t >= p["startTime"]) & (phase < on), p["amplitude"], 0.0)
    # at an edge fmpy records the values before and after the event; everywhere else the pulse is exact
    edge = np.minimum(np.abs(phase), np.minimum(np.abs(phase - on), np.abs(phase - p["period"]))) < 1e-9
    assert (~edge).sum() > 140 and np.array_equal(y[~edge], want[~edge])
    assert math.isclose(t[-1], 1.5)


@pytest.mark.slow
@pytest.mark.parametrize("name, match", [
    (ATTRIBUTES, r"does not load: undefined symbol: dgesv_ \(sources/external_solvers/dgesv\.c defines it but is not "
                 r"listed in the model description's <SourceFiles>\)"),
    (ENGINE, r"does not load: undefined symbol: ModelicaStandardTables_CombiTable1D_getValue \(no source the FMU "
             r"ships defines it: it comes from a library the FMU does not ship; its own build links "
             r"-lModelicaExternalC -lModelicaStandardTables"),
])
def test_binaries_that_compile_but_do_not_load_are_refused_with_the_loader_message(tmp_path, name, match):
    with pytest.raises(FMUError, match=rf"{name.replace('.', '[.]')}: no linux64 binary, and the one compiled from "
                                       rf"its sources {match}"):
        provide(corpus(name), tmp_path)
