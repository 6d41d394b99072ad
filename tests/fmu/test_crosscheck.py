"""The cross-check gate: passes on faithful extractions, refuses any perturbed right-hand side."""

from __future__ import annotations

import dataclasses

import pytest

from fmireach.errors import FMUError
from fmireach.expr import const, nodes, parse, var
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu.extract.crosscheck import TOLERANCE
from models.pendulum import pendulum


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return pendulum(tmp_path_factory.mktemp(f"cc{request.param}"), request.param)


@pytest.fixture(scope="module")
def ode(fmu):
    return extract(fmu)


def test_shipped_binary_passes(fmu, ode):
    result = cross_check(fmu, ode, points=150)
    assert result.passed and result.points == 150 and not result.compiled
    assert 0.0 <= result.max_rel_err <= TOLERANCE


def test_binary_compiled_from_sources_passes(tmp_path, fmu, ode):
    fmi = 3 if ode.fmi_version.startswith("3") else 2
    source_only = pendulum(tmp_path, fmi, binary=False)
    result = cross_check(source_only, ode, cache_enabled=False)
    assert result.passed and result.compiled


def test_a_binary_that_does_not_compile_is_refused_with_the_compiler_error(tmp_path, ode):
    import zipfile

    fmi = 3 if ode.fmi_version.startswith("3") else 2
    source_only = pendulum(tmp_path / "a", fmi, binary=False)
    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(source_only) as zin, zipfile.ZipFile(broken, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, data + b"\nint broken = ;\n" if info.filename.endswith(".c") else data)
    with pytest.raises(FMUError, match=r"Broken\.fmu: no (linux64|x86_64-linux) binary, and its sources do not "
                                       r"compile: sources/.*error: expected expression"):
        cross_check(broken, ode, cache_enabled=False)


def test_small_perturbation_is_refused_with_the_worst_point(fmu, ode):
    bad = dataclasses.replace(ode, derivatives={**ode.derivatives,
                                                "omega": ode.derivatives["omega"] + var("theta") * 1e-7})
    with pytest.raises(FMUError, match=r"cross-check failed: der\(omega\) extracted .* but the binary gives .* "
                                       r"at theta=.*, omega=.*, u="):
        cross_check(fmu, bad)


def test_parameters_reach_the_binary(fmu, ode):
    # The binary gets d = 0.3; an ODE with d frozen at its start value 0.1 must then fail.
    frozen = ode.derivatives["omega"].substitute({"d": const(0.1)})
    bad = dataclasses.replace(ode, parameters={**ode.parameters, "d": 0.3},
                              derivatives={**ode.derivatives, "omega": frozen})
    with pytest.raises(FMUError, match="der\\(omega\\)"):
        cross_check(fmu, bad)
    good = dataclasses.replace(ode, parameters={**ode.parameters, "d": 0.3})
    assert cross_check(fmu, good).passed


def test_inputs_reach_the_binary(fmu, ode):
    bad = dataclasses.replace(ode, derivatives={**ode.derivatives,
                                                "omega": ode.derivatives["omega"].substitute({"u": const(0)})})
    with pytest.raises(FMUError, match="der\\(omega\\)"):
        cross_check(fmu, bad, region={"u": (1.0, 2.0)})


def test_swapped_states_are_refused(fmu, ode):
    swapped = dataclasses.replace(ode, derivatives={"theta": ode.derivatives["omega"],
                                                    "omega": ode.derivatives["theta"]})
    with pytest.raises(FMUError, match="cross-check failed"):
        cross_check(fmu, swapped)


def test_region_is_used(fmu, ode):
    # Far outside the default region the ODE still matches: the gate samples where it is told to.
    result = cross_check(fmu, ode, region={"theta": (100.0, 101.0), "omega": (-50.0, -40.0)}, points=100)
    assert result.passed
    assert parse("omega") is ode.derivatives["theta"]


def test_directional_derivatives_are_compared(tmp_path):
    fmu = pendulum(tmp_path / "good", 2)
    result = cross_check(fmu, extract(fmu))
    assert result.passed and result.jacobian_checked


def test_wrong_directional_derivative_is_refused(tmp_path):
    fmu = pendulum(tmp_path / "bad", 2, defines=("WRONG_JACOBIAN",))
    ode = extract(fmu)
    with pytest.raises(FMUError, match="directional derivatives differ from the extracted Jacobian"):
        cross_check(fmu, ode)


def test_declared_input_range_is_sampled(tmp_path):
    fmu = pendulum(tmp_path, 2, replace={'<Real start="0"/></ScalarVariable>\n    <ScalarVariable name="g"':
                                         '<Real start="0" min="50" max="60"/></ScalarVariable>\n    <ScalarVariable name="g"'})
    ode = extract(fmu)
    bad = dataclasses.replace(ode, derivatives={**ode.derivatives,
                                                "omega": ode.derivatives["omega"].substitute({"u": const(55)})})
    # Inputs are drawn from the declared [50, 60] widened by 10 % of its width on each side.
    with pytest.raises(FMUError, match=r"der\(omega\).* u=(49|5\d|60)\."):
        cross_check(fmu, bad)
    assert cross_check(fmu, ode).passed


def test_time_is_sampled_over_the_region_s_time_interval(fmu, ode, monkeypatch):
    """A plant that reads time is compared with its binary over the analysed times, not only [0, 1]."""
    import fmireach.fmu.extract.crosscheck as crosscheck

    seen = []
    real = crosscheck._evaluate

    def spy(ode, samples, times):
        seen.append(times.copy())
        return real(ode, samples, times)

    monkeypatch.setattr(crosscheck, "_evaluate", spy)
    cross_check(fmu, ode, region={"time": (3.0, 7.0)})
    assert seen and 3.0 <= seen[0].min() and seen[0].max() <= 7.0 and seen[0].max() - seen[0].min() > 3.0


def test_a_co_simulation_only_fmu_is_checked_through_the_model_exchange_functions_it_exports(tmp_path, monkeypatch):
    """A model description declaring co-simulation only; its binary still exports the model-exchange functions."""
    import fmireach.fmu.extract.crosscheck as crosscheck

    cs = pendulum(tmp_path, 2, replace={'<ModelExchange modelIdentifier="Pendulum"': '<CoSimulation modelIdentifier="Pendulum"',
                                        "</ModelExchange>": "</CoSimulation>"})
    cs_ode = extract(cs)
    result = cross_check(cs, cs_ode)
    assert result.passed and result.max_rel_err <= TOLERANCE

    def refuses(*args):
        raise Exception("fmi2Instantiate failed")

    monkeypatch.setattr(crosscheck, "_Binary", refuses)
    with pytest.raises(FMUError, match="no model-exchange interface, and its co-simulation binary does not give its "
                                       "derivatives through the model-exchange functions .fmi2Instantiate failed."):
        cross_check(cs, cs_ode)


# -- piecewise right-hand sides: both sides of every switching surface ---------------------------------

@pytest.fixture(scope="module")
def slider(tmp_path_factory):
    """OpenModelica-style Slider (no corpus FMU has relations of states in a derivative): saturation and Coulomb friction."""
    from models.builders import slider as build

    fmu = build(tmp_path_factory.mktemp("slider"))
    return fmu, extract(fmu)


def test_relations_of_states_and_inputs_are_compared_after_the_binarys_event_update(slider):
    fmu, ode = slider
    result = cross_check(fmu, ode)
    assert result.passed and result.event_updated and result.surfaces == 4
    assert result.surface_points == 4 * 4 * 3 and result.max_rel_err <= TOLERANCE


def test_without_the_event_update_the_binary_keeps_the_relations_of_its_start(slider, monkeypatch):
    from fmireach.fmu.extract import crosscheck

    fmu, ode = slider
    monkeypatch.setattr(crosscheck._Binary, "_event_update", lambda self: None)
    with pytest.raises(FMUError, match=r"cross-check failed: der\(v\)"):
        cross_check(fmu, ode)


def test_a_surface_moved_by_less_than_random_points_resolve_is_refused(slider):
    """The saturation's switch moved from u = Fmax to Fmax + 1e-4: a random point falls there once in 50,000."""
    fmu, ode = slider

    def shift(node, args):
        if node.kind == "ite" and node.args[0] is var("Fmax"):
            return nodes.ite(node.value, parse("Fmax + 0.0001"), *args[1:])
        return node if node.kind in ("const", "var") else nodes.rebuild(node, args)

    moved = nodes.transform([ode.derivatives["v"]], shift)[0]
    assert moved is not ode.derivatives["v"]
    bad = dataclasses.replace(ode, derivatives={**ode.derivatives, "v": moved})
    with pytest.raises(FMUError, match=r"cross-check failed: der\(v\) .* u=1\.000"):
        cross_check(fmu, bad)


def test_a_reference_fmu_with_friction_and_saturation_passes_on_both_sides(tmp_path):
    """Reference-layout C written by hand (the corpus has none): a ternary, fmin/fmax, fabs and an if on states."""
    fmu = pendulum(tmp_path, equations="equations_piecewise.c",
                   replace={'providesDirectionalDerivative="true"': 'providesDirectionalDerivative="false"'})
    ode = extract(fmu)
    kinds = {n.kind for n in nodes.postorder([ode.derivatives["omega"]])}
    assert {"ite", "min", "max", "abs"} <= kinds
    result = cross_check(fmu, ode, region={"omega": (-0.2, 0.2), "u": (-1, 1)})
    assert result.passed and not result.event_updated and result.surfaces >= 5 and result.surface_points > 0


def test_a_relation_of_time_decided_at_the_start_is_compared_where_it_holds(tmp_path, monkeypatch):
    """The Slider's friction doubled until t = 0.1 (a time relation): the equations hold while time < 0.1."""
    from pathlib import Path

    from fmireach.fmu.extract import crosscheck
    from models.builders import slider as build

    folder = Path(__file__).parent / "models" / "openmodelica"
    code = (folder / "Slider.c").read_text().replace(
        "  data->localData[0]->realVars[5] /* Ff variable */ = (data->simulationInfo->realParameter[1]",
        "  modelica_boolean tmp6;\n"
        "  RELATIONHYSTERESIS(tmp6, data->localData[0]->timeValue, 0.1, 4, Less);\n"
        "  data->localData[0]->realVars[5] /* Ff variable */ = (tmp6 ? 2.0 : 1.0) * (data->simulationInfo->realParameter[1]")
    header = (folder / "Slider_model.h").read_text().replace("#define Slider_NRELATIONS 4", "#define Slider_NRELATIONS 5")
    fmu = build(tmp_path, generated={"Slider.c": code, "Slider_model.h": header})
    ode = extract(fmu)
    assert "time < 0.1" in ode.side_conditions
    assert cross_check(fmu, ode).passed
    monkeypatch.setattr(crosscheck, "_within_time_conditions", lambda ode, times: times)
    with pytest.raises(FMUError, match=r"cross-check failed: der\(v\)"):
        cross_check(fmu, ode)


def test_on_a_surface_the_binarys_hysteresis_may_keep_either_piece(slider, monkeypatch):
    """At v = -4e-27 the Slider's binary keeps v > 0 from the point before (its hysteresis): both pieces count there."""
    from fmireach.fmu.extract import crosscheck

    fmu, ode = slider
    monkeypatch.setattr(crosscheck, "SURFACE_BAND", 0.0)
    with pytest.raises(FMUError, match=r"cross-check failed: der\(v\) .* v=-?\d(\.\d+)?e-\d\d"):
        cross_check(fmu, ode)
