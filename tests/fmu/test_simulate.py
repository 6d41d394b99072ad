"""Closed-loop FMU simulation: closed forms, controller equal to onnxruntime, co-simulation and binary-only FMUs."""

import zipfile
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import onnxruntime
import pytest

from fmireach.errors import FMUError, ONNXError
from fmireach.expr import parse
from fmireach.fmu.simulate import RTOL, ClosedLoop, Simulator

REPO = Path(__file__).parents[2]
FMUS = REPO / "fmus"
ACC_STATES = ("x_lead", "v_lead", "gamma_lead", "x_ego", "v_ego", "gamma_ego")
ACC_PRE = ("30", "1.4", "v_ego", "x_lead - x_ego", "v_lead - v_ego")


def acc_controller() -> Path:
    return REPO / "examples" / "acc" / "controller_relu.onnx"


def acc_loop(fmu=FMUS / "ACC.fmu", steps=5) -> ClosedLoop:
    return ClosedLoop(fmu, 0.1, steps, acc_controller(), tuple(parse(e, set(ACC_STATES)) for e in ACC_PRE),
                      {"a_ego": parse("y[0]", {"y[0]"})})


def rewrite_fmu(source: Path, target: Path, keep=lambda name: True, edit=lambda xml: xml) -> Path:
    """Copy an FMU, dropping members ``keep`` rejects and editing its model description."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if not keep(info.filename):
                continue
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(info, data)
    return target


def _drop(xml: str, tag: str) -> str:
    start = xml.index(f"<{tag}")
    head = xml.index(">", start)
    end = head + 1 if xml[head - 1] == "/" else xml.index(f"</{tag}>", start) + len(f"</{tag}>")
    return xml[:start] + xml[end:]


def _drop_sources(xml: str) -> str:
    while "<SourceFiles>" in xml:
        xml = _drop(xml, "SourceFiles")
    return xml


def acc_closed_form(x0, a, t):
    """Return the ACC states at time t (mu = 0: linear), lead commanded a_lead = -2, ego commanded a, at 50 digits."""
    mpmath.mp.dps = 50
    t = mpmath.mpf(t)
    e = mpmath.exp(-2 * t)

    def car(x, v, g, c):
        c = mpmath.mpf(c)
        return (x + v * t + c * t ** 2 / 2 + (g - c) * (t / 2 - (1 - e) / 4),
                v + c * t + (g - c) * (1 - e) / 2,
                c + (g - c) * e)

    x0 = [mpmath.mpf(v) for v in x0]
    return [float(v) for v in car(*x0[:3], -2) + car(*x0[3:], a)]


def test_open_loop_matches_the_closed_form():
    loop = ClosedLoop(FMUS / "ACC.fmu", 0.25, 8, parameters={"mu": 0.0})
    x0 = np.array([[100.0, 32.0, 0.0, 10.0, 30.0, 0.0], [95.0, 32.2, 0.5, 10.5, 30.1, -0.25]])
    a = np.array([0.75, -1.5])
    with Simulator(loop, points_per_period=4) as sim:
        assert sim.mode == "model exchange"
        tr = sim.run(x0, {"a_ego": a})
    assert tr.errors == (None, None)
    for j in range(2):
        for i, t in enumerate(tr.times()):
            exact = acc_closed_form(x0[j], a[j], t)
            np.testing.assert_allclose(tr.samples()[j, i], exact, rtol=1e3 * RTOL, atol=1e3 * RTOL)


def test_a_stacked_batch_keeps_every_trajectory_on_its_closed_form():
    # 24 trajectories share one CVode system; each must stay as close to its closed form as one alone
    loop = ClosedLoop(FMUS / "ACC.fmu", 0.25, 4, parameters={"mu": 0.0})
    rng = np.random.default_rng(7)
    x0 = np.array([100.0, 32.0, 0.0, 10.0, 30.0, 0.0]) + rng.uniform(-5, 5, (24, 6))
    a = rng.uniform(-2, 2, 24)
    with Simulator(loop, points_per_period=2) as sim:
        tr = sim.run(x0, {"a_ego": a})
        alone = sim.run(x0[:1], {"a_ego": a[:1]})
    assert tr.errors == (None,) * 24
    np.testing.assert_allclose(tr.x[0], alone.x[0], rtol=1e3 * RTOL, atol=1e3 * RTOL)
    for j in range(24):
        for i, t in enumerate(tr.times()):
            exact = acc_closed_form(x0[j], a[j], t)
            np.testing.assert_allclose(tr.samples()[j, i], exact, rtol=1e3 * RTOL, atol=1e3 * RTOL)


def test_inputs_held_per_period_follow_the_exact_piecewise_linear_solution():
    # Unicycle open loop: psi' = u2 and v' = u1 + w are integrals of piecewise constants
    loop = ClosedLoop(FMUS / "Unicycle.fmu", 0.2, 5)
    rng = np.random.default_rng(3)
    u1, u2, w = rng.uniform(-1, 1, (3, 2, 5))
    x0 = np.array([[9.5, -4.5, 2.1, 1.5], [9.55, -4.45, 2.11, 1.51]])
    with Simulator(loop, points_per_period=3) as sim:
        tr = sim.run(x0, {"u1": u1, "u2": u2, "w": w})
    np.testing.assert_array_equal(tr.u[:, :, tr.inputs.index("w")], w)
    for j in range(2):
        for k in range(5):
            for i, t in enumerate(tr.t[k]):
                dt = Fraction(float(t)) - Fraction(k) * Fraction(0.2)
                psi = Fraction(x0[j, 2]) + sum(Fraction(0.2) * Fraction(u2[j, q]) for q in range(k)) + dt * Fraction(u2[j, k])
                v = Fraction(x0[j, 3]) + sum(Fraction(0.2) * (Fraction(u1[j, q]) + Fraction(w[j, q])) for q in range(k)) \
                    + dt * (Fraction(u1[j, k]) + Fraction(w[j, k]))
                assert abs(tr.x[j, k, i, 2] - float(psi)) <= 1e-8
                assert abs(tr.x[j, k, i, 3] - float(v)) <= 1e-8


def test_a_non_finite_input_stops_only_its_trajectory():
    loop = ClosedLoop(FMUS / "Unicycle.fmu", 0.2, 4)
    w = np.zeros((2, 4))
    w[0, 2] = np.nan
    x0 = np.array([[9.5, -4.5, 2.1, 1.5], [9.55, -4.45, 2.11, 1.51]])
    with Simulator(loop, points_per_period=2) as sim:
        tr = sim.run(x0, {"u1": 0.5, "u2": -0.25, "w": w})
        alone = sim.run(x0[1:], {"u1": 0.5, "u2": -0.25, "w": w[1:]})
    assert tr.errors == ("input w = nan at t = 0.4", None)
    assert np.all(np.isfinite(tr.x[0, :2])) and np.all(np.isnan(tr.x[0, 2, 1:])) and np.all(np.isnan(tr.x[0, 3]))
    np.testing.assert_allclose(tr.x[1], alone.x[0], rtol=1e3 * RTOL, atol=1e3 * RTOL)


def test_controls_equal_onnxruntime_on_the_sampled_states():
    loop = acc_loop()
    x0 = np.array([[100.0, 32.0, 0.0, 10.0, 30.0, 0.0], [90.0, 32.2, 0.0, 11.0, 30.2, 0.0]])
    with Simulator(loop) as sim:
        tr = sim.run(x0)
    session = onnxruntime.InferenceSession(str(loop.onnx), providers=["CPUExecutionProvider"])
    for j in range(2):
        for k in range(loop.steps):
            s = dict(zip(ACC_STATES, tr.x[j, k, 0]))
            net_in = np.array([[30.0, 1.4, s["v_ego"], s["x_lead"] - s["x_ego"], s["v_lead"] - s["v_ego"]]])
            assert tr.u[j, k, 0] == session.run(None, {"input": net_in})[0][0, 0]


def test_layout_period_ends_coincide_and_flatten_once():
    with Simulator(acc_loop(steps=3), points_per_period=5) as sim:
        tr = sim.run(np.array([100.0, 32.0, 0.0, 10.0, 30.0, 0.0]))
    assert tr.t.shape == (3, 6) and tr.x.shape == (1, 3, 6, 6) and tr.u.shape == (1, 3, 1)
    np.testing.assert_array_equal(tr.t[:-1, -1], tr.t[1:, 0])
    np.testing.assert_array_equal(tr.x[:, :-1, -1], tr.x[:, 1:, 0])
    assert tr.times().shape == (16,) and np.all(np.diff(tr.times()) > 0)
    assert tr.times()[-1] == tr.t[-1, -1] and tr.values()["v_ego"].shape == (16, 1)
    both = tr.join(tr)
    assert both.count == 2 and both.errors == (None, None)
    np.testing.assert_array_equal(both.x[1], tr.x[0])
    np.testing.assert_array_equal(both.values()["x_ego"][:, 1], tr.values()["x_ego"][:, 0])


def test_a_stopped_run_equals_the_first_periods_of_the_full_run():
    x0 = np.array([[100.0, 32.0, 0.0, 10.0, 30.0, 0.0], [90.0, 32.2, 0.0, 11.0, 30.2, 0.0]])
    seen = []

    def stop(so_far):
        seen.append(so_far.t.shape[0])
        return so_far.t.shape[0] == 3

    with Simulator(acc_loop(steps=6), points_per_period=4) as sim:
        full = sim.run(x0)
        part = sim.run(x0, stop=stop)
        never = sim.run(x0, stop=lambda so_far: False)
    assert seen == [1, 2, 3] and part.t.shape == (3, 5) and part.x.shape == (2, 3, 5, 6)
    for a, b in ((part, full.first(3)), (never, full)):
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.x, b.x)
        np.testing.assert_array_equal(a.u, b.u)


def test_co_simulation_only_fmu_agrees_with_model_exchange(tmp_path):
    cs = rewrite_fmu(FMUS / "ACC.fmu", tmp_path / "ACC.fmu", edit=lambda xml: _drop(xml, "ModelExchange"))
    x0 = np.array([[100.0, 32.0, 0.0, 10.0, 30.0, 0.0], [92.0, 32.1, 0.0, 10.2, 30.1, 0.0]])
    with Simulator(acc_loop(cs)) as sim:
        assert sim.mode == "co-simulation"
        got = sim.run(x0)
    with Simulator(acc_loop()) as sim:
        ref = sim.run(x0)
    assert got.errors == (None, None)
    np.testing.assert_allclose(got.x, ref.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got.u, ref.u, rtol=1e-9, atol=1e-9)


def test_binary_only_fmu_simulates(tmp_path):
    bare = rewrite_fmu(FMUS / "ACC.fmu", tmp_path / "ACC.fmu", keep=lambda n: not n.startswith("sources/"),
                       edit=_drop_sources)
    x0 = np.array([100.0, 32.0, 0.0, 10.0, 30.0, 0.0])
    with Simulator(acc_loop(bare)) as sim:
        got = sim.run(x0)
    with Simulator(acc_loop()) as sim:
        ref = sim.run(x0)
    np.testing.assert_array_equal(got.x, ref.x)


def test_refusals_name_the_cause(tmp_path):
    no_binary = rewrite_fmu(FMUS / "ACC.fmu", tmp_path / "ACC.fmu",
                            keep=lambda n: not n.startswith(("binaries/", "sources/")))
    with pytest.raises(FMUError, match="no linux64 binary and no C sources to compile one from"):
        Simulator(acc_loop(no_binary))
    with pytest.raises(FMUError, match="'nu' is not a real parameter"):
        Simulator(ClosedLoop(FMUS / "ACC.fmu", 0.1, 1, parameters={"nu": 1.0}))
    with Simulator(ClosedLoop(FMUS / "ACC.fmu", 0.1, 1)) as sim:
        with pytest.raises(FMUError, match="'a_ego' is neither driven"):
            sim.run(np.zeros(6))
        with pytest.raises(FMUError, match="'brake' is not an input"):
            sim.run(np.zeros(6), {"a_ego": 0.0, "brake": 1.0})
    bad = ClosedLoop(FMUS / "ACC.fmu", 0.1, 1, acc_controller(), (parse("v_ego", set(ACC_STATES)),),
                     {"a_ego": parse("y[0]", {"y[0]"})})
    with pytest.raises(ONNXError, match="takes 5 inputs"):
        Simulator(bad)
    garbage = tmp_path / "net.onnx"
    garbage.write_bytes(b"not a network")
    with pytest.raises(ONNXError, match="net.onnx"):
        Simulator(ClosedLoop(FMUS / "ACC.fmu", 0.1, 1, garbage))


def test_a_failing_integration_stops_only_its_trajectory(tmp_path, capfd):
    from fmireach.cli import main

    (tmp_path / "Blow.mo").write_text('model Blow "x\' = x^2 + u"\n  input Real u(start = 0.0) "input";\n'
                                      '  Real x(start = 1.0) "state";\nequation\n  der(x) = x^2 + u;\nend Blow;\n')
    assert main(["export", str(tmp_path / "Blow.mo"), "-o", str(tmp_path / "Blow.fmu")]) == 0
    capfd.readouterr()
    # x(0) = 1 blows up at t = 1; x(0) = -1 gives x = -1 / (1 + t)
    with Simulator(ClosedLoop(tmp_path / "Blow.fmu", 0.5, 4), points_per_period=5) as sim:
        tr = sim.run(np.array([[1.0], [-1.0]]), {"u": 0.0})
    assert tr.errors[0].startswith("CVode failed at t = 1") and tr.errors[1] is None
    assert np.all(np.isfinite(tr.x[0, :2, :-1])) and np.all(np.isnan(tr.x[0, 2:]))
    np.testing.assert_allclose(tr.samples()[1, :, 0], -1 / (1 + tr.times()), rtol=1e-8)
    assert capfd.readouterr().err == ""


def test_fmi3_export_simulates_like_fmi2(tmp_path):
    from fmireach.cli import main

    assert main(["export", str(FMUS / "ACC.mo"), "-o", str(tmp_path / "ACC3.fmu"), "--fmi", "3"]) == 0
    cs = rewrite_fmu(tmp_path / "ACC3.fmu", tmp_path / "ACC3cs.fmu", edit=lambda xml: _drop(xml, "ModelExchange"))
    x0 = np.array([[100.0, 32.0, 0.0, 10.0, 30.0, 0.0]])
    runs = {}
    for name in ("ACC.fmu", "ACC3.fmu", "ACC3cs.fmu"):
        fmu = FMUS / name if name == "ACC.fmu" else tmp_path / name
        with Simulator(ClosedLoop(fmu, 0.25, 4, parameters={"mu": 0.0}), points_per_period=4) as sim:
            runs[sim.mode, name] = sim.run(x0, {"a_ego": 0.75})
    assert set(runs) == {("model exchange", "ACC.fmu"), ("model exchange", "ACC3.fmu"), ("co-simulation", "ACC3cs.fmu")}
    np.testing.assert_array_equal(runs["model exchange", "ACC3.fmu"].x, runs["model exchange", "ACC.fmu"].x)
    np.testing.assert_allclose(runs["co-simulation", "ACC3cs.fmu"].x, runs["model exchange", "ACC.fmu"].x,
                               rtol=1e-9, atol=1e-9)


@pytest.mark.bench
def test_bench_trajectory_cost():
    import time

    loop = acc_loop(steps=50)
    rng = np.random.default_rng(0)
    lo, hi = np.array([90, 32, 0, 10, 30, 0.0]), np.array([110, 32.2, 0, 11, 30.2, 0])
    with Simulator(loop) as sim:
        for m in (1, 20):
            times = []
            for _ in range(5):
                x0 = lo + (hi - lo) * rng.random((m, 6))
                start = time.perf_counter()
                sim.run(x0)
                times.append((time.perf_counter() - start) / m)
            print(f"ACC relu, 50 periods x 20 points, batch {m}: median {1e3 * np.median(times):.1f} ms per trajectory")
