"""Extraction from OpenModelica-style sources: eqFunction tables, bound parameters, torn linear loops."""

from __future__ import annotations

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import FMUError
from fmireach.fmu.extract import cross_check, extract
from models.builders import two_mass
from models.mpeval import mp_eval

@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return two_mass(tmp_path_factory.mktemp(f"om{request.param}"), request.param)


@pytest.fixture(scope="module")
def ode(fmu):
    return extract(fmu)


def closed_form(env):
    k, k3, m1, m2, zeta = (mpmath.mpf(env[n]) for n in ("k", "k3", "m1", "m2", "zeta"))
    x, v, u = (mpmath.mpf(env[n]) for n in ("x", "v", "u"))
    c = 2 * zeta * mpmath.sqrt(k * (m1 + m2))
    return {"x": v, "v": (u - k * x - k3 * x**3 - c * v) / (m1 + m2)}


def test_layout_names_and_bound_parameter(ode):
    assert ode.layout == "openmodelica" and ode.fmi_version[0] in "23"
    assert ode.states == ("x", "v") and ode.inputs == ("u",)
    assert set(ode.parameters) == {"k", "k3", "m1", "m2", "zeta"}
    assert ode.derivatives["v"].variables() == {"u", "k", "x", "k3", "zeta", "m1", "m2", "v"}


real = st.floats(min_value=-5, max_value=5, allow_nan=False)
mass = st.floats(min_value=0.1, max_value=10, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(x=real, v=real, u=real, k=mass, k3=real, m1=mass, m2=mass, zeta=mass)
def test_linear_loop_solution_equals_closed_form(ode, x, v, u, k, k3, m1, m2, zeta):
    env = dict(x=x, v=v, u=u, k=k, k3=k3, m1=m1, m2=m2, zeta=zeta)
    expected = closed_form(env)
    for state in ode.states:
        got = mp_eval(ode.derivatives[state], env)
        assert abs(got - expected[state]) <= mpmath.mpf(10) ** -40 * (1 + abs(expected[state]))


def test_side_conditions_of_pivots_and_sqrt(ode):
    assert "k * (m1 + m2) >= 0" in ode.side_conditions
    assert "m1 != 0" in ode.side_conditions
    assert ode.origins[ode.side_conditions.index("k * (m1 + m2) >= 0")] == "TwoMass_06inz.c:10"


def test_cross_check_with_parameters(fmu):
    ode = extract(fmu, parameters={"m2": 0.5, "zeta": 1.5})
    assert cross_check(fmu, ode).passed


@pytest.mark.parametrize("fmi", [2, 3])
def test_guarded_division_records_side_condition(tmp_path, fmi):
    fmu = two_mass(tmp_path, fmi, main="TwoMass_division.c")
    ode = extract(fmu)
    assert "m1 + m2 != 0" in ode.side_conditions
    assert cross_check(fmu, ode).passed


def test_nonlinear_loop_is_refused(tmp_path):
    fmu = two_mass(tmp_path, 3, main="TwoMass_nonlinear.c", binary=False)
    with pytest.raises(FMUError, match=r"nonlinear algebraic loop \(system 0, solve_nonlinear_system\).*"
                                       r"TwoMass_nonlinear.c:17"):
        extract(fmu)


def test_library_tables_with_literal_data_are_table_nodes_through_the_gate(tmp_path):
    """OpenModelica-style CombiTable1Ds (the corpus's tables are read from files, in a model without states)."""
    from fmireach.expr import nodes, var
    from models.builders import heater

    fmu = heater(tmp_path)
    ode = extract(fmu)
    power = nodes.table(var("u"), nodes.make_table([0, 0.5, 1], [0, 0.8, 1.2], "hold"))
    loss = nodes.table(var("T"), nodes.make_table([0, 20, 40, 60], [0, 0.5, 1.5, 3]))
    assert ode.derivatives["T"] is (power - loss) / var("C")
    result = cross_check(fmu, ode)
    assert result.passed and result.surfaces == 3 + 2 and result.surface_points == 5 * 4 * 3


def test_a_library_table_read_from_a_file_is_refused_naming_the_function(tmp_path):
    from pathlib import Path

    from models.builders import heater

    text = (Path(__file__).parent / "models" / "openmodelica" / "Heater.c").read_text()
    fmu = heater(tmp_path, binary=False, generated={"Heater.c": text.replace(
        '(threadData, "NoName", "NoName", _OMC_LIT1', '(threadData, "loss", "loss.mat", _OMC_LIT1')})
    with pytest.raises(FMUError, match=r"omc_Modelica_Blocks_Types_ExternalCombiTable1D_constructor: the table is "
                                       r"read from the file 'loss\.mat' at run time; only tables with literal data "
                                       r"are extracted at Heater\.c:\d+"):
        extract(fmu)
