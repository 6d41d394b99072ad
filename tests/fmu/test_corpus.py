"""Every real exported FMU of the corpus: extracted and through the cross-check gate, or refused for its true reason.

The corpus (``../shared/fmus-real`` beside the repository, or ``$FMIREACH_FMUS_REAL``)
holds FMUs written by OpenModelica, Dymola, JModelica, Simulink, FMU SDK and
others, as their tools exported them. The test is parametrised over the folder,
so a file added there is picked up: an FMU not listed in ``REFUSED`` must extract
and match its binary (at least ``MIN_POINTS`` points, relative error at most
``TOLERANCE``); one listed must be refused with the message the table expects,
on one line, through ``fmireach inspect`` (exit 2).
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import numpy as np
import pytest

from fmireach.cli import main
from fmireach.errors import FMUError
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu.extract.crosscheck import MIN_POINTS, TOLERANCE

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
FMUS = sorted(CORPUS.glob("*.fmu")) if CORPUS.is_dir() else []

#: FMUs that must be refused, with the reason the refusal must give (a regular expression) and why it is right.
REFUSED = {
    # binary-only: nothing to extract from
    "Dymola2025x_FS_OPSC_cs.fmu": r"binary-only FMU \(binaries for linux64, no C sources\)",
    "JModelica.org-r10394_DualMassOscillator.System1.fmu": r"binary-only FMU",
    "JModelica.org-r11942_Description_fmi1.fmu": r"fmiVersion '1\.0' is not supported",
    "OpenModelica1.20.0-dev-132_replaceA.fmu": r"neither C sources nor a binary .*lists replaceA\.c",
    # no continuous state: algebraic blocks, sources, discrete-time code
    "Dymola2024x_stimuli_model.fmu": r"no continuous states",
    "JModelica.org-r10394_Modelica.Blocks.Nonlinear.Limiter_cs.fmu": r"no continuous states",
    "OpenModelica1.18.0_VehProp.SimulationModel.Vehicle.Engine.fmu": r"no continuous states",
    "OpenModelica1.24.2_Modelica.Blocks.Math.Add.fmu": r"no continuous states",
    "OpenModelica1.26.0_Modelica.Blocks.Sources.Pulse.fmu": r"no continuous states",
    "ParkerHannifin_L90LS_UD_OS_OS.fmu": r"no continuous states",
    "Simulink8.11-FMIKit2.7_OpenSW_cs.fmu": r"no continuous states",
    # hand-written FMU SDK code with a state event (h < 0 reinitialises v)
    "FMUSDK_bouncingBall.fmu": r"hybrid model: 1 event indicator",
    # a derivative is the solution of a nonlinear algebraic system the runtime solves by iteration
    # (a quadratic in der(x); MultiBody's quaternion constraint): not a function the code states
    "OpenModelica1.19.0-dev-501_fmi_attributes_01.fmu": r"nonlinear algebraic loop .* at fmi_attributes_01\.c:\d+",
    "OpenModelica1.13.0-dev-917_UpperPendulum_cs.fmu": r"nonlinear algebraic loop .* at UpperPendulum\.c:\d+",
}

pytestmark = pytest.mark.skipif(not FMUS, reason=f"the corpus of real FMUs is not at {CORPUS}")


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))


@pytest.mark.parametrize("fmu", [f for f in FMUS if f.name not in REFUSED], ids=lambda f: f.name)
def test_extracts_and_passes_the_gate(fmu):
    started = time.perf_counter()
    ode = extract(fmu)
    seconds = time.perf_counter() - started
    check = cross_check(fmu, ode, points=MIN_POINTS)
    assert check.passed and check.points >= MIN_POINTS and check.max_rel_err <= TOLERANCE
    assert set(ode.derivatives) == set(ode.states) and ode.states
    print(f"{fmu.name}: {ode.layout} layout, {len(ode.states)} states, extracted in {seconds:.1f} s, "
          f"max rel. err {check.max_rel_err:.3g} ({'compiled here' if check.compiled else 'shipped binary'})")


@pytest.mark.parametrize("fmu", [f for f in FMUS if f.name in REFUSED], ids=lambda f: f.name)
def test_refused_for_its_reason(fmu, capsys):
    with pytest.raises(FMUError) as refusal:
        cross_check(fmu, extract(fmu), points=MIN_POINTS)
    assert re.search(REFUSED[fmu.name], str(refusal.value)), str(refusal.value)
    assert main(["inspect", str(fmu)]) == 2  # the cache is private to the test; --no-cache would leak to the process
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and re.search(REFUSED[fmu.name], err), err


def test_every_expectation_names_a_corpus_file():
    missing = sorted(set(REFUSED) - {f.name for f in FMUS})
    assert not missing, f"REFUSED lists files the corpus does not hold: {missing}"


def test_model_exchange_without_co_simulation_is_simulated_through_its_events():
    """OpenModelica's Mass (model exchange only) steps its force from fstep1 = 0 to fstep2 = 100 at t = tstep."""
    from fmireach.fmu.simulate import ClosedLoop, Simulator

    fmu = CORPUS / "OpenModelica1.13.0-dev.867_Mass.fmu"
    if not fmu.is_file():
        pytest.skip(f"needs {fmu.name} of the corpus")
    x0 = np.array([[0.5, 0.0], [0.2, 0.1]])
    # before the step: x' = v, v' = -(B / M) v with f = fstep1 = 0, a closed form
    with Simulator(ClosedLoop(fmu, 0.05, 4, parameters={"tstep": 0.5}), 10) as sim:
        assert sim.mode == "model exchange"
        run = sim.run(x0, {"f": 0.0})
    assert run.errors == (None, None)
    t = run.t[-1, -1]
    v, x = run.x[:, -1, -1, 0], run.x[:, -1, -1, 1]
    np.testing.assert_allclose(v, x0[:, 0] * np.exp(-t), rtol=1e-8)
    np.testing.assert_allclose(x, x0[:, 1] + x0[:, 0] * (1 - np.exp(-t)), rtol=1e-8)
    # through the step at 0.12: from there v' = (fstep2 - B v) / M = 10 - v
    with Simulator(ClosedLoop(fmu, 0.05, 4, parameters={"tstep": 0.12}), 10) as sim:
        run = sim.run(x0, {"f": 0.0})
    assert run.errors == (None, None)
    step, tau = 0.12, run.t[-1, -1] - 0.12
    v_step, x_step = x0[:, 0] * np.exp(-step), x0[:, 1] + x0[:, 0] * (1 - np.exp(-step))
    np.testing.assert_allclose(run.x[:, -1, -1, 0], 10 + (v_step - 10) * np.exp(-tau), rtol=1e-8)
    np.testing.assert_allclose(run.x[:, -1, -1, 1], x_step + 10 * tau + (v_step - 10) * (1 - np.exp(-tau)), rtol=1e-8)
