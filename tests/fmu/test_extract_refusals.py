"""Every refusal of the extractor: exit 2 through the CLI, one line naming the cause and file:line."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from fmireach.cli import main
from fmireach.errors import FMUError
from fmireach.fmu.extract import extract
from models.pendulum import pendulum


def _refusal(fmu: Path, capsys) -> str:
    assert main(["inspect", str(fmu)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    return err


def test_binary_only(tmp_path, capsys):
    full = pendulum(tmp_path / "full")
    stripped = tmp_path / "BinaryOnly.fmu"
    with zipfile.ZipFile(full) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("sources/"):
                text = src.read(item)
                if item.filename == "modelDescription.xml":
                    text = text.replace(b'<SourceFiles>\n      <File name="all.c"/>\n    </SourceFiles>', b"")
                dst.writestr(item, text)
    err = _refusal(stripped, capsys)
    assert "binary-only FMU" in err and "linux64" in err


def test_generic_wrapper(tmp_path, capsys):
    folder = tmp_path / "wrapper"
    fmu = pendulum(folder, binary=False, equations="equations.c")
    wrapped = tmp_path / "Wrapper.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(wrapped, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'<File name="all.c"/>', b'<File name="pyfmu.c"/>')
            if not item.filename.startswith("sources/"):
                dst.writestr(item, data)
        dst.writestr("sources/pyfmu.c", '#include "Python.h"\nvoid *start(void) { Py_Initialize(); return 0; }\n')
        dst.writestr("resources/model.py", "class Model: pass\n")
    err = _refusal(wrapped, capsys)
    assert "generic wrapper" in err and "Py_Initialize" in err and "resources/model.py" in err


def test_unknown_layout_is_a_generic_wrapper(tmp_path):
    fmu = pendulum(tmp_path, binary=False)
    odd = tmp_path / "Odd.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(odd, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename.startswith("sources/"):
                data = data.replace(b"setStartValues", b"initialValues")
            dst.writestr(item, data)
    with pytest.raises(FMUError, match="generic wrapper or an unknown layout"):
        extract(odd)


def test_event_indicators(tmp_path, capsys):
    fmu = pendulum(tmp_path, replace={'numberOfEventIndicators="0"': 'numberOfEventIndicators="2"'})
    err = _refusal(fmu, capsys)
    assert "hybrid model: 2 event indicator(s)" in err


def test_discrete_time_variable(tmp_path, capsys):
    fmu = pendulum(tmp_path, replace={'name="energy" valueReference="10" causality="output" variability="continuous"':
                                      'name="energy" valueReference="10" causality="output" variability="discrete"'})
    err = _refusal(fmu, capsys)
    assert "hybrid model: 'energy' is a discrete-time variable" in err


def test_nonlinear_algebraic_loop(tmp_path, capsys):
    err = _refusal(pendulum(tmp_path, binary=False, equations="equations_newton.c"), capsys)
    assert "nonlinear algebraic loop" in err and "equations_newton.c:9" in err


def test_external_function(tmp_path, capsys):
    err = _refusal(pendulum(tmp_path, binary=False, equations="equations_external.c"), capsys)
    assert "opaque value reaches der(omega)" in err
    assert "external function friction (no source) at equations_external.c:9" in err


def test_external_table(tmp_path, capsys):
    err = _refusal(pendulum(tmp_path, binary=False, equations="equations_table.c"), capsys)
    assert "table lookup ModelicaStandardTables_CombiTable1D_getValue" in err and "equations_table.c:9" in err


def test_unsupported_construct(tmp_path, capsys):
    err = _refusal(pendulum(tmp_path, binary=False, equations="equations_goto.c"), capsys)
    assert "unsupported C construct: goto damped" in err and "equations_goto.c:7" in err


def test_opaque_value_reaches_derivative(tmp_path, capsys):
    err = _refusal(pendulum(tmp_path, binary=False, equations="equations_uninitialised.c"), capsys)
    assert "opaque value reaches der(omega)" in err and "damping is read before it is written" in err


def test_gnu_syntax_pycparser_cannot_parse(tmp_path):
    fmu = pendulum(tmp_path, binary=False)
    bad = tmp_path / "Bad.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "sources/equations.c":
                data += b"\nint ranged(int a) { switch (a) { case 1 ... 3: return 1; } return 0; }\n"
            dst.writestr(item, data)
    with pytest.raises(FMUError, match=r"unsupported C construct: equations.c:25:\d+: before: \.\.\."):
        extract(bad)
