"""Extraction from Dymola-style sources: equations_ over X_ F_ U_ DP_ W_, value references encoding arrays."""

from __future__ import annotations

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import FMUError
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu.extract.dymola import split
from models.builders import rlc
from models.mpeval import mp_eval

@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return rlc(tmp_path_factory.mktemp(f"dymola{request.param}"), request.param)


@pytest.fixture(scope="module")
def ode(fmu):
    return extract(fmu)


def test_value_reference_encoding():
    assert split(33554433) == ("X_", 1)
    assert split(587202560) == ("F_", 0)
    assert split(16777219) == ("DP_", 3)
    with pytest.raises(FMUError, match="unknown category 99"):
        split(99 << 24)


def test_layout_and_names(ode):
    assert ode.layout == "dymola"
    assert ode.states == ("i", "vC") and ode.inputs == ("vS",)
    assert ode.parameters == {"L": 0.5, "C": 0.2, "R0": 1.5, "alpha": 0.1}


real = st.floats(min_value=-5, max_value=5, allow_nan=False)
positive = st.floats(min_value=0.05, max_value=5, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(i=real, vC=real, vS=real, L=positive, C=positive, R0=positive, alpha=real)
def test_equals_closed_form_at_50_digits(ode, i, vC, vS, L, C, R0, alpha):
    env = dict(i=i, vC=vC, vS=vS, L=L, C=C, R0=R0, alpha=alpha)
    m = {k: mpmath.mpf(v) for k, v in env.items()}
    expected = {"i": (m["vS"] - m["R0"] * (1 + m["alpha"] * m["i"] ** 2) * m["i"] - m["vC"]) / m["L"],
                "vC": m["i"] / m["C"]}
    for state in ode.states:
        got = mp_eval(ode.derivatives[state], env)
        assert abs(got - expected[state]) <= mpmath.mpf(10) ** -40 * (1 + abs(expected[state]))


def test_guarded_divisions_are_side_conditions(ode):
    assert ode.side_conditions == ("L != 0", "C != 0")
    assert ode.origins == ("dsmodel.c:18", "dsmodel.c:19")


def test_cross_check(fmu, ode):
    assert cross_check(fmu, ode).passed
    changed = extract(fmu, parameters={"alpha": 2.0, "L": 3.0})
    assert cross_check(fmu, changed, region={"i": (-3.0, 3.0)}).passed


def test_misencoded_value_reference_is_caught(tmp_path):
    # der(i) declared at W_[0] (the resistance): the extraction reads R, the binary's derivative is F_[0].
    swapped = rlc(tmp_path, replace={'name="der(i)" valueReference="587202560"': 'name="der(i)" valueReference="905969664"',
                                     'name="R" valueReference="905969664"': 'name="R" valueReference="905969665"'})
    ode = extract(swapped)
    assert ode.derivatives["i"].to_string() == "R0 * (1 + alpha * i * i)"
    with pytest.raises(FMUError, match="cross-check failed"):
        cross_check(swapped, ode)
