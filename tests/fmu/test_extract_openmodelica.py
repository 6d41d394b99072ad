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
