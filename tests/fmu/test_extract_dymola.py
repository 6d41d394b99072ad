"""Extraction from Dymola's source-code export, on the Dymola FMUs of the corpus of real FMUs.

The DC machine (Dymola 2024x, one state ``inductor.i``) is the specification:
der(inductor.i) = (U - R (1 + alpha (T - T_ref)) i - k w) / L, with R, alpha,
T, T_ref, L, k the parameters ``resistor.*``, ``inductor.L``, ``emf.k``. Its
resistance at temperature is an auxiliary bound to the parameters at
initialisation, which the derivative call reads.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import FMUError
from fmireach.fmu import read_model_description
from fmireach.fmu.extract import builtins, cross_check, dymola, extract
from fmireach.fmu.extract.interpreter import Interpreter
from models.mpeval import mp_eval

REPO = Path(__file__).resolve().parents[2]
REAL = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
EMACHINE = REAL / "Dymola2024x_emachine_model.fmu"
STIMULI = REAL / "Dymola2024x_stimuli_model.fmu"

pytestmark = pytest.mark.skipif(not EMACHINE.is_file(), reason=f"no Dymola FMUs of the real corpus at {REAL}")


@pytest.fixture(scope="module")
def extracted():
    """Return the DC machine's extracted ODE and the program it was interpreted from (parsed once)."""
    seen = {}
    run = dymola.run

    def recording(interp, info, symbols):
        seen["program"] = interp.program
        return run(interp, info, symbols)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(dymola, "run", recording)
        ode = extract(EMACHINE)
    return ode, seen["program"]


def rerun(program, parameters=None, info=None):
    """Return the adapter's derivatives of the DC machine's parsed program, as ``extract`` would compute them."""
    info = info or read_model_description(EMACHINE)
    values = {**info.parameters, **(parameters or {})}
    interp = Interpreter(program, builtins.library(), parameters=values)
    symbols = [v for v in info.variables if v.is_real and (
        v.name in info.states or v.name in info.inputs or v.name in values)]
    return dymola.run(interp, info, symbols), interp


def closed_form(m):
    resistance = m["resistor.R"] * (1 + m["resistor.alpha"] * (m["resistor.T"] - m["resistor.T_ref"]))
    return (m["U"] - resistance * m["inductor.i"] - m["emf.k"] * m["w"]) / m["inductor.L"]


def test_value_references_decode_to_the_arrays_of_their_roles():
    info = read_model_description(EMACHINE)
    role = {"parameter": "DP_", "input": "U_", "output": "Y_"}
    for v in info.variables:
        expected = "X_" if v.name in info.states else "F_" if v.name in info.derivatives.values() else \
            role[v.causality]
        assert dymola.split(v.value_reference)[0] == expected, v.name
    assert dymola.split(info.variable("U").value_reference) == ("U_", 2)
    # bits 28-31 are the demand level the library computes before a read, not part of the category
    assert dymola.split(0x23000000) == ("F_", 0) and dymola.split(0x06000013) == ("W_", 19)
    with pytest.raises(FMUError, match="category 8"):
        dymola.split(8 << 24)


def test_layout_and_names(extracted):
    ode, _ = extracted
    assert ode.layout == "dymola" and ode.states == ("inductor.i",) and ode.inputs == ("w", "phi", "U")
    assert ode.parameters == {"resistor.R": 1.0, "resistor.T_ref": 300.15, "resistor.alpha": 0.0,
                              "resistor.T": 300.15, "inductor.L": 0.001, "emf.k": 0.01, "M_gain.k": -1.0}
    assert ode.derivatives["inductor.i"].variables() == {
        "inductor.i", "U", "w", "resistor.R", "resistor.alpha", "resistor.T", "resistor.T_ref", "inductor.L", "emf.k"}


real = st.floats(min_value=-100, max_value=100, allow_nan=False)
positive = st.floats(min_value=1e-4, max_value=10, allow_nan=False)
temperature = st.floats(min_value=200, max_value=400, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(i=real, U=real, w=real, R=positive, alpha=st.floats(min_value=-1e-3, max_value=1e-2), T=temperature,
       T_ref=temperature, L=positive, k=positive)
def test_derivative_is_the_closed_form_at_50_digits(extracted, i, U, w, R, alpha, T, T_ref, L, k):
    ode, _ = extracted
    env = {"inductor.i": i, "U": U, "w": w, "phi": 0.0, "resistor.R": R, "resistor.alpha": alpha, "resistor.T": T,
           "resistor.T_ref": T_ref, "inductor.L": L, "emf.k": k}
    expected = closed_form({name: mpmath.mpf(v) for name, v in env.items()})
    got = mp_eval(ode.derivatives["inductor.i"], env)
    assert abs(got - expected) <= mpmath.mpf(10) ** -40 * (1 + abs(expected))


def test_side_conditions_are_the_models_assertion_and_solved_coefficient(extracted):
    ode, _ = extracted
    assert ode.side_conditions == ("1 + resistor.alpha * (resistor.T - resistor.T_ref) >= 1e-15", "inductor.L != 0")
    assert all(origin.startswith("dsmodel.c:") for origin in ode.origins)


def test_cross_check_with_the_binary(extracted):
    ode, program = extracted
    result = cross_check(EMACHINE, ode)
    assert result.passed and result.jacobian_checked and not result.compiled
    # the resistance at temperature is bound at initialisation: with alpha != 0 the binary's depends on T
    warm = {"resistor.alpha": 0.0039, "resistor.T": 350.0, "inductor.L": 0.002, "emf.k": 0.05}
    (derivative,), _ = rerun(program, warm)
    assert derivative is ode.derivatives["inductor.i"]
    assert cross_check(EMACHINE, dataclasses.replace(ode, parameters={**ode.parameters, **warm})).passed


def test_a_decoding_the_binary_disagrees_with_fails_the_gate(extracted, monkeypatch):
    ode, program = extracted
    decode = dymola.split

    def inputs_exchanged(vr):
        array, index = decode(vr)
        return (array, {0: 2, 2: 0}.get(index, index)) if array == "U_" else (array, index)

    monkeypatch.setattr(dymola, "split", inputs_exchanged)
    (derivative,), _ = rerun(program)
    with pytest.raises(FMUError, match=r"cross-check failed: der\(inductor.i\)"):
        cross_check(EMACHINE, dataclasses.replace(ode, derivatives={"inductor.i": derivative}))


def test_a_value_reference_outside_its_role_is_refused(extracted):
    _, program = extracted
    info = read_model_description(EMACHINE)
    voltage = 0x06000013  # W_[19], the inductor's voltage
    moved = tuple(dataclasses.replace(v, value_reference=voltage) if v.name == "der(inductor.i)" else v
                  for v in info.variables)
    with pytest.raises(FMUError, match=r"'der\(inductor.i\)' encodes W_\[19\], not the F_ array"):
        rerun(program, info=dataclasses.replace(info, variables=moved))


@pytest.mark.parametrize("parameters, error", [
    ({"resistor.alpha": -0.01, "resistor.T": 500.0}, r"AssertModelicaF: 1\+resistor.alpha.* at dsmodel.c:\d+"),
    ({"inductor.L": 0.0}, r"SolveScalarError: der\(inductor.i\).* at dsmodel.c:\d+"),
])
def test_parameters_the_model_reports_an_error_for_are_refused(extracted, parameters, error):
    _, program = extracted
    with pytest.raises(FMUError, match="the model reports an error on this path"):
        rerun(program, parameters)
    with pytest.raises(FMUError, match=error):
        rerun(program, parameters)


def test_a_model_without_continuous_states_is_refused():
    with pytest.raises(FMUError, match="no continuous states"):
        extract(STIMULI)


def test_a_noevent_branch_of_dsmodel_is_an_ite_through_the_gate(tmp_path):
    """No Dymola FMU of the corpus branches in a derivative: the DC machine with one line of its DynamicsSection
    edited here, its resistor's voltage piecewise in the current (noEvent, as dsmodel.c writes it), compiled here."""
    import zipfile

    from fmireach.expr import nodes, parse

    edited = tmp_path / "emachine_noevent.fmu"
    old = "DynamicsSection\r\nDYNX(W_,15) = DYNX(W_,3)*DYNX(X_,0);"
    new = ("DynamicsSection\r\nDYNX(W_,15) = (noEvent(DYNX(X_,0) > 0.5) ? DYNX(W_,3)*DYNX(X_,0) : "
           "DYNX(W_,3)*(0.5 + 2*(DYNX(X_,0) - 0.5)));")
    with zipfile.ZipFile(EMACHINE) as zin, zipfile.ZipFile(edited, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "sources/dsmodel.c":
                assert data.count(old.encode()) == 1
                data = data.replace(old.encode(), new.encode())
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, data)
    ode = extract(edited)
    resistance = parse("resistor.R * (1 + resistor.alpha * (resistor.T - resistor.T_ref))")
    i = parse("inductor.i")
    drop = nodes.ite(">", i, 0.5, resistance * i, resistance * (0.5 + 2 * (i - 0.5)))
    assert ode.derivatives["inductor.i"] is (parse("U") - drop - parse("emf.k * w")) / parse("inductor.L")
    result = cross_check(edited, ode, cache_enabled=False)
    assert result.passed and result.compiled and result.surfaces == 1 and result.surface_points == 12
