"""``fmireach inspect``: JSON fields, human output, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fmireach.cli import main
from fmireach.expr import parse
from fmireach.fmu.export import export_file
from fmireach.fmu.extract import extract
from models.builders import two_mass
from models.pendulum import pendulum


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return pendulum(tmp_path_factory.mktemp(f"in{request.param}"), request.param)


def test_json_fields_and_exit_code(fmu, capsys):
    assert main(["inspect", "--json", str(fmu)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {"fmi_version", "generation_tool", "states", "inputs", "parameters", "derivatives",
            "side_conditions", "binary", "cross_check"} <= set(report)
    assert report["states"] == ["theta", "omega"] and report["inputs"] == ["u"]
    assert report["parameters"] == {"g": 9.81, "L": 1.25, "m": 0.5, "d": 0.1}
    assert report["cross_check"]["passed"] is True and report["cross_check"]["points"] == 100
    ode = extract(fmu)
    for state, text in report["derivatives"].items():
        assert parse(text) is ode.derivatives[state]
    assert "L > 0" in report["side_conditions"]
    assert report["binary"] == "shipped" and report["cross_check"]["compiled"] is False


def test_a_binary_compiled_here_is_reported(tmp_path, capsys):
    fmu = pendulum(tmp_path, 2, binary=False)
    assert main(["inspect", "--json", str(fmu)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["binary"] == "compiled here" and report["cross_check"]["compiled"] is True
    assert main(["inspect", str(fmu)]) == 0
    assert "passed at 100 points against the binary compiled here from the sources" in capsys.readouterr().out


def test_human_output(fmu, capsys):
    assert main(["inspect", str(fmu), "--points", "120"]) == 0
    out = capsys.readouterr().out
    assert "der(theta) = omega" in out
    assert "cross-check: passed at 120 points against the shipped binary" in out
    assert "parameters: g = 9.81" in out


SPIN = """model Spin
  parameter Real m = 2.0;
  parameter Real l = 0.5;
  parameter Real J = m*l^2;
  input Real u;
  output Real y;
  Real x(start = 1.0);
equation
  J*der(x) = -x + u;
  y = x;
end Spin;
"""


def test_variable_columns_are_as_wide_as_their_widest_entry(tmp_path, capsys):
    # a calculated parameter's causality, calculatedParameter (19 characters), is the widest there is
    (tmp_path / "Spin.mo").write_text(SPIN)
    fmu = export_file(tmp_path / "Spin.mo", tmp_path / "Spin.fmu")
    assert main(["inspect", str(fmu)]) == 0
    out = capsys.readouterr().out
    assert out.split("variables:\n")[1].split("parameters:")[0].splitlines() == [
        "  time   independent         continuous Real",
        "  m      parameter           fixed      Real = 2.0",
        "  l      parameter           fixed      Real = 0.5",
        "  J      calculatedParameter fixed      Real",
        "  u      input               continuous Real = 0.0",
        "  y      output              continuous Real",
        "  x      local               continuous Real = 1.0",
        "  der(x) local               continuous Real",
    ]


def test_too_few_points_is_exit_2(fmu, capsys):
    assert main(["inspect", str(fmu), "--points", "10"]) == 2
    assert "at least 100 points" in capsys.readouterr().err


def test_missing_file_is_exit_2(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "none.fmu")]) == 2
    assert capsys.readouterr().err.startswith("fmireach: ")


def _all_test_fmus(dest):
    for fmi in (2, 3):
        yield f"reference-fmi{fmi}", pendulum(dest / f"ref{fmi}", fmi)
        yield f"openmodelica-fmi{fmi}", two_mass(dest / f"om{fmi}", fmi)
        yield f"source-only-fmi{fmi}", pendulum(dest / f"src{fmi}", fmi, binary=False)


def test_every_test_fmu_of_every_layout_passes(tmp_path, capsys):
    layouts = set()
    for label, path in _all_test_fmus(tmp_path):
        assert main(["inspect", "--json", str(path)]) == 0, label
        report = json.loads(capsys.readouterr().out)
        assert report["cross_check"]["passed"] is True, label
        assert report["fmi_version"][0] == label[-1], label
        layouts.add(report["layout"])
    # the Dymola layout is tested on a real export (tests/fmu/test_extract_dymola.py), too slow to inspect here
    assert layouts == {"reference", "openmodelica"}


FMUS = sorted((Path(__file__).parents[2] / "fmus").glob("*.fmu"))


@pytest.mark.skipif(not FMUS, reason="no exported plants in fmus/")
@pytest.mark.parametrize("path", FMUS, ids=[p.stem for p in FMUS])
def test_every_plant_in_fmus_passes(path, capsys):
    assert main(["inspect", "--json", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["cross_check"]["passed"] is True


def test_a_piecewise_model_with_event_indicators_shows_its_switching_surfaces_not_an_automaton(tmp_path, capsys,
                                                                                               monkeypatch):
    """The OpenModelica-style Slider: its four event indicators come from relations of u and v alone."""
    from models.builders import slider

    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))
    fmu = slider(tmp_path)
    assert main(["inspect", "--json", str(fmu)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert "hybrid" not in report and "refusal" not in report
    assert report["switching_surfaces"] == {"count": 4, "relations": ["u < -Fmax", "Fmax < u", "v < 0", "0 < v"],
                                            "event_indicators": 4}
    assert report["cross_check"]["event_updated"] is True and report["cross_check"]["surface_points"] == 48
    assert report["cross_check"]["surfaces_met"] == 4
    assert parse(report["derivatives"]["v"]) is extract(fmu).derivatives["v"]
    assert main(["inspect", str(fmu)]) == 0
    text = capsys.readouterr().out
    assert "switching surfaces: 4 (a piecewise right-hand side, not a hybrid model; the FMU's 4 event " \
           "indicator(s) locate them)\n  u < -Fmax\n  Fmax < u\n  v < 0\n  0 < v\n" in text
    assert ("cross-check: passed at 100 points, and at 48 points on and beside 4 of the 4 switching surfaces (those "
            "the sampling box meets), each after the binary's event update against the shipped binary") in text


def test_a_smooth_model_reports_no_switching_surfaces(fmu, capsys):
    assert main(["inspect", "--json", str(fmu)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert "switching_surfaces" not in report and "surface_points" not in report["cross_check"]
