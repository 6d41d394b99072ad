"""Soundness of the validated integrator: true solutions lie in the segment covering their time."""

import dataclasses
import tomllib
from pathlib import Path

import mpmath
import numpy as np
import pytest
from ode_reference import check_flowpipe, sample_box

from fmireach.arith.rounding import add_up, sub_down
from fmireach.errors import InputError
from fmireach.ode import IntegratorOptions, TMVector, VectorField, integrate, reach_ode

mpmath.mp.dps = 50

FAST = IntegratorOptions(order_t=6, order_q=4, abs_tol=1e-10, max_step=0.1)

NONLINEAR = {
    "van_der_pol": ({"x": "y", "y": "(1 - x**2)*y - x"}, {"x": (1.1, 1.4), "y": (2.35, 2.45)}, 1.0),
    "brusselator": ({"x": "1 + x**2*y - 2.5*x", "y": "1.5*x - x**2*y"}, {"x": (0.8, 1.0), "y": (0.0, 0.2)}, 1.0),
    "lotka_volterra": ({"x": "1.5*x - x*y", "y": "-3*y + x*y"}, {"x": (4.8, 5.2), "y": (1.8, 2.2)}, 1.0),
    "lorenz": ({"x": "10*(y - x)", "y": "x*(28 - z) - y", "z": "x*y - 8/3*z"},
               {"x": (14.999, 15.001), "y": (14.999, 15.001), "z": (35.999, 36.001)}, 0.2),
    "jet_engine": ({"x": "-y - 1.5*x**2 - 0.5*x**3 - 0.5", "y": "3*x - y"}, {"x": (0.8, 1.2), "y": (0.8, 1.2)}, 1.0),
}


@pytest.mark.parametrize("name", sorted(NONLINEAR))
def test_nonlinear_trajectories_lie_in_segments(name):
    equations, initial, t_end = NONLINEAR[name]
    pipe = reach_ode(equations, initial, t_end, options=FAST)
    assert pipe.status == "ok", pipe.reason
    assert pipe.segments[0].t[0] == 0.0 and pipe.segments[-1].t[1] == t_end
    assert all(a.t[1] == b.t[0] for a, b in zip(pipe.segments, pipe.segments[1:]))
    points = sample_box([v[0] for v in initial.values()], [v[1] for v in initial.values()], 100)
    assert check_flowpipe(pipe, equations, points) >= 20 * len(pipe.segments) * len(points)


def test_final_taylor_models_contain_the_trajectories_at_t_end():
    equations, initial, t_end = NONLINEAR["van_der_pol"]
    pipe = reach_ode(equations, initial, t_end, options=FAST)
    lo, hi = pipe.final.bounds()
    from scipy.integrate import solve_ivp

    for p in sample_box([1.1, 2.35], [1.4, 2.45], 30):
        z = solve_ivp(lambda t, v: [v[1], (1 - v[0] ** 2) * v[1] - v[0]], (0, t_end), p, method="DOP853",
                      rtol=1e-12, atol=1e-12).y[:, -1]
        assert np.all(z >= lo - 1e-9) and np.all(z <= hi + 1e-9)


def test_evaluation_inside_segments_contains_the_trajectories():
    equations, initial, t_end = NONLINEAR["van_der_pol"]
    pipe = reach_ode(equations, initial, t_end, options=FAST)
    from scipy.integrate import solve_ivp

    times = np.sort(np.random.default_rng(5).uniform(0, t_end, 12))
    starts = sample_box([1.1, 2.35], [1.4, 2.45], 20)
    for p in starts:
        z = solve_ivp(lambda t, v: [v[1], (1 - v[0] ** 2) * v[1] - v[0]], (0, t_end), p, method="DOP853",
                      rtol=1e-12, atol=1e-12, t_eval=times).y
        for i, t in enumerate(times):
            lo, hi = pipe.at(float(t)).bounds()
            assert np.all(z[:, i] >= lo - 1e-9) and np.all(z[:, i] <= hi + 1e-9)
    seg = pipe.segments[len(pipe.segments) // 2]
    lo, hi = seg.at(seg.t[1]).bounds()
    assert np.all(hi - lo <= (seg.hi - seg.lo) * 1.01)


def _mp_contains(lo, hi, value):
    return mpmath.mpf(float(lo)) <= value <= mpmath.mpf(float(hi))


def test_linear_decay_closed_form_zero_slack():
    k = mpmath.mpf(7) / 10
    pipe = reach_ode({"x": "-0.7*x"}, {"x": (1.0, 2.0)}, 3.0, options=FAST)
    assert pipe.status == "ok"
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 20):
            for x0 in (1.0, 1.5, 2.0, 1.2345):
                assert _mp_contains(seg.lo[0], seg.hi[0], mpmath.mpf(x0) * mpmath.exp(-k * mpmath.mpf(t)))


def test_lagrange_seeded_integration_keeps_the_closed_form_zero_slack():
    # a second integration started from the first's end, its first a-priori enclosure seeded by the first's
    # last Lagrange factors, as the closed loop seeds each period
    k = mpmath.mpf(7) / 10
    field = VectorField.from_equations({"x": "-0.7*x"})
    first = integrate(field, TMVector.from_box([1.0], [2.0], FAST.order_q), 0.0, 1.5, FAST)
    second = integrate(field, first.final, 1.5, 3.0, FAST, lagrange=first.lagrange())
    assert first.status == second.status == "ok" and first.lagrange().shape == (1,)
    for seg in second.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 20):
            for x0 in (1.0, 1.5, 2.0, 1.2345):
                assert _mp_contains(seg.lo[0], seg.hi[0], mpmath.mpf(x0) * mpmath.exp(-k * mpmath.mpf(t)))
    with pytest.raises(InputError, match="lagrange: "):
        integrate(field, first.final, 1.5, 3.0, FAST, lagrange=np.ones(2))


def test_rotation_closed_form_zero_slack():
    pipe = reach_ode({"x": "y", "y": "-x"}, {"x": (0.9, 1.1), "y": (-0.1, 0.1)}, 6.5, options=FAST)
    assert pipe.status == "ok", pipe.reason
    rng = np.random.default_rng(1)
    starts = np.vstack([sample_box([0.9, -0.1], [1.1, 0.1], 0), rng.uniform([0.9, -0.1], [1.1, 0.1], (20, 2))])
    for seg in pipe.segments[::3]:
        for t in np.linspace(seg.t[0], seg.t[1], 20):
            c, s = mpmath.cos(mpmath.mpf(t)), mpmath.sin(mpmath.mpf(t))
            for x0, y0 in starts:
                x0, y0 = mpmath.mpf(x0), mpmath.mpf(y0)
                assert _mp_contains(seg.lo[0], seg.hi[0], x0 * c + y0 * s)
                assert _mp_contains(seg.lo[1], seg.hi[1], -x0 * s + y0 * c)
    # the rotation preserves the box's size: no blow-up of the remainder over a full turn
    assert np.all(pipe.final.bounds()[1] - pipe.final.bounds()[0] < 0.35)


def test_interval_parameter_covers_every_value():
    pipe = reach_ode({"x": "-k*x + 1"}, {"x": (0.5, 0.6)}, 2.0, parameters={"k": (0.9, 1.1)}, options=FAST)
    assert pipe.status == "ok"
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 20):
            for k in (0.9, 1.0, 1.1):
                for x0 in (0.5, 0.6):
                    km, tm = mpmath.mpf(k), mpmath.mpf(t)
                    exact = 1 / km + (mpmath.mpf(x0) - 1 / km) * mpmath.exp(-km * tm)
                    assert _mp_contains(seg.lo[0], seg.hi[0], exact)


def test_finite_time_blow_up_ends_unknown_with_time_and_cause():
    pipe = reach_ode({"x": "x**2"}, {"x": (1.0, 1.0)}, 2.0, options=dataclasses.replace(FAST, abs_tol=1e-6, min_step=1e-4))
    assert pipe.status == "unknown"
    assert "at t = 0.9" in pipe.reason and "could be validated" in pipe.reason
    t_last = pipe.segments[-1].t[1]
    assert 0.9 < t_last < 1.0
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 20):
            assert _mp_contains(seg.lo[0], seg.hi[0], 1 / (1 - mpmath.mpf(t)))


def test_landing_on_requested_times():
    from fmireach.ode import TMVector, VectorField, integrate

    field = VectorField.from_equations({"x": "y", "y": "-x"})
    x0 = TMVector.from_box([0.9, -0.1], [1.1, 0.1], FAST.order_q)
    pipe = integrate(field, x0, 0.0, 1.0, FAST, land_at=[0.1 * k for k in range(1, 10)])
    ends = {s.t[1] for s in pipe.segments}
    assert all(0.1 * k in ends for k in range(1, 11))
    assert pipe.final.nvars == 2


def _plant(folder):
    """Return the equations extracted from the example's FMU, its initial box, parameters and period."""
    from fmireach.fmu.extract import extract
    from fmireach.reach.problem import load_problem

    problem = load_problem(Path(__file__).parents[2] / "examples" / folder / "problem.toml")
    ode = extract(problem.fmu)
    controls = {u: 0.25 for u in problem.controller.outputs}
    params = {**ode.parameters, **controls}
    params.update({w: tuple(b) for w, b in problem.inputs.items()})
    equations = {s: e.to_string() for s, e in ode.derivatives.items()}
    initial = {s: tuple(problem.initial[s]) for s in ode.states}
    return equations, initial, params, float(problem.controller.period)


PLANTS = ["single_pendulum", "tora", "unicycle", "acc", "spacecraft_docking",
          pytest.param("double_pendulum", marks=pytest.mark.slow),
          pytest.param("airplane", marks=pytest.mark.slow), pytest.param("quadrotor", marks=pytest.mark.slow)]


@pytest.mark.parametrize("folder", PLANTS)
def test_benchmark_plants_with_constant_controls(folder):
    equations, initial, params, period = _plant(folder)
    opt = IntegratorOptions(order_t=5, order_q=3, abs_tol=1e-9, max_step=0.1)
    pipe = reach_ode(equations, initial, 2 * period, parameters=params, options=opt)
    assert pipe.status == "ok", pipe.reason
    held = [k for k, v in params.items() if isinstance(v, tuple)]
    lo = [initial[s][0] for s in equations] + [params[k][0] for k in held]
    hi = [initial[s][1] for s in equations] + [params[k][1] for k in held]
    points = sample_box(lo, hi, 100)
    assert check_flowpipe(pipe, equations, points, params) > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["Van der Pol", "Brusselator", "Jet engine", "Lorenz", "Roessler"])
def test_flowstar_problems_over_their_full_horizons(name):
    from bench_ode import PROBLEMS

    equations, initial, t_end, options, _, _ = PROBLEMS[name]
    pipe = reach_ode(equations, initial, t_end, options=options)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([v[0] for v in initial.values()], [v[1] for v in initial.values()], 100)
    assert check_flowpipe(pipe, equations, points) > 0


def test_held_controls_keep_their_dependency_on_the_states():
    from fmireach.ode import TMVector, VectorField, integrate

    # u = -x over the same domain variable (as a controller's Taylor model would be), held over the period
    field = VectorField.from_equations({"x": "u"}, constants=("u",))
    x = TMVector.from_box([1.0], [2.0], FAST.order_q)
    c = np.vstack([x.coeffs, -x.coeffs])
    x0 = TMVector(c, np.array([x.lo[0], -x.hi[0]]), np.array([x.hi[0], -x.lo[0]]), 1, FAST.order_q)
    pipe = integrate(field, x0, 0.0, 0.5, FAST, states=["x"])
    lo, hi = pipe.final.bounds()
    # exact: x(0.5) = x0 / 2 in [0.5, 1]; boxing u would give [1 - 1, 2 - 0.5] = [0, 1.5]
    assert lo[0] <= 0.5 and hi[0] >= 1.0
    assert hi[0] - lo[0] <= 0.5 + 1e-9


def test_kept_coordinates_carry_a_closed_loop_exactly_enough():
    """A sampled loop x' = u, u = -x/2 + e_k held per period (e_k fresh in [-0.01, 0.01]) through kept coordinates.

    Every exact trajectory (Fractions) lies in the final models' hull after each period, and the hull's width is
    the exact one up to rounding: all columns lie in two directions, which the parallelepiped frame keeps exactly
    (an orthonormal frame would box them and lose the correlation of x and u: width 0.122 instead of 0.0704).
    """
    from fractions import Fraction

    from fmireach.ode import TMVector, VectorField, integrate

    opts = dataclasses.replace(FAST, keep_coordinates=True)
    field = VectorField.from_equations({"x": "u"}, constants=("u",))
    x = TMVector.from_box([1.0], [2.0], opts.order_q)
    rng = np.random.default_rng(2)
    starts = [Fraction(1), Fraction(2)] + [Fraction(int(v), 64) for v in rng.integers(64, 129, size=8)]
    runs = [(x0, [Fraction(int(v), 100 * 64) for v in rng.integers(-64, 65, size=12)]) for x0 in starts]
    values = [x0 for x0, _ in runs]
    tau = Fraction(1, 2)
    for k in range(12):
        u = (-0.5 * x.coeffs, sub_down(-0.5 * x.hi, 0.01), add_up(-0.5 * x.lo, 0.01))
        merged = TMVector(np.vstack([x.coeffs, u[0]]), np.concatenate([x.lo, u[1]]), np.concatenate([x.hi, u[2]]),
                          x.nvars, x.order, x.extra)
        pipe = integrate(field, merged, float(k * tau), float((k + 1) * tau), opts, states=["x"])
        assert pipe.status == "ok", pipe.reason
        f = pipe.final
        assert f.extra == 4  # two coordinates per variable persist
        x = TMVector(f.coeffs[:1], f.lo[:1], f.hi[:1], f.nvars, f.order, f.extra)
        values = [v + tau * (-v / 2 + e[k]) for v, (_, e) in zip(values, runs)]
        lo, hi = x.bounds()
        assert all(Fraction(float(lo[0])) <= v <= Fraction(float(hi[0])) for v in values)
    width = Fraction(1)
    for _ in range(12):  # x_{k+1} = 3/4 x_k + e_k / 2 with e_k in [-0.01, 0.01]
        width = 3 * width / 4 + Fraction(1, 100)
    assert Fraction(float(hi[0] - lo[0])) <= width * (1 + Fraction(1, 10**10))


@pytest.mark.parametrize("keep", [False, True])
def test_van_der_pol_over_its_full_horizon_is_tighter_than_flowstar(keep):
    """Flow*'s own setting ends at widths x 0.294, y 0.411 (shared/ANCHORS.md): so do the QR frames of a plain
    ODE and the closed loop's kept coordinates with their parallelepiped frames (which, chosen by volume for every
    column, drifted into long thin frames and blew up by t = 9.5)."""
    problem = tomllib.loads((Path(__file__).parents[2] / "examples" / "ode" / "van_der_pol.toml").read_text())
    a = problem["analysis"]
    opts = IntegratorOptions(order_t=a["order_t"], order_q=a["order_q"], abs_tol=a["abs_tol"], max_step=a["max_step"],
                             keep_coordinates=keep)
    pipe = reach_ode(problem["equations"], problem["initial"], a["t_end"], parameters=problem["parameters"],
                     options=opts)
    assert pipe.status == "ok", pipe.reason
    last = pipe.segments[-1]
    assert last.t[1] == a["t_end"] and np.all(last.hi - last.lo < [0.294, 0.411])


def test_divisor_bounded_by_its_interval_image_where_the_taylor_model_reaches_zero():
    # cos(y)**2 / 2 - 1 lies in [-1, -0.5], but over y in [-2, 2] its order-2 model's range reaches far beyond 0:
    # the divisor's interval evaluation keeps the step provable; x(t) = t / (cos(y)**2 / 2 - 1)
    options = IntegratorOptions(order_t=6, order_q=2, abs_tol=1e-10, max_step=0.25)
    pipe = reach_ode({"x": "1/(cos(y)**2/2 - 1)", "y": "0"}, {"x": (0.0, 0.0), "y": (-2.0, 2.0)}, 1.0, options=options)
    assert pipe.status == "ok", pipe.reason
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 9):
            for y0 in np.linspace(-2.0, 2.0, 41):
                exact = mpmath.mpf(t) / (mpmath.cos(mpmath.mpf(y0)) ** 2 / 2 - 1)
                assert _mp_contains(seg.lo[0], seg.hi[0], exact)


# -- non-autonomous fields: the time as an exact state --------------------------------------------

#: x' = f(x, time) with closed forms x(t; x0, t0) from x(t0) = x0
NON_AUTONOMOUS = {
    "-x + sin(time)": lambda x0, t0, t: ((x0 - (mpmath.sin(t0) - mpmath.cos(t0)) / 2) * mpmath.exp(t0 - t)
                                         + (mpmath.sin(t) - mpmath.cos(t)) / 2),
    "-time*x": lambda x0, t0, t: x0 * mpmath.exp((t0**2 - t**2) / 2),
    "cos(time)": lambda x0, t0, t: x0 + mpmath.sin(t) - mpmath.sin(t0),
}


@pytest.mark.parametrize("rhs", sorted(NON_AUTONOMOUS))
@pytest.mark.parametrize("t_start", [0.0, 1.3])
@pytest.mark.parametrize("keep", [False, True])
def test_non_autonomous_closed_forms_zero_slack(rhs, t_start, keep):
    opts = dataclasses.replace(FAST, keep_coordinates=keep)
    field = VectorField.from_equations({"x": rhs}, clock="time")
    assert field.names == ("x", "time") and field.clock == 1
    # the time's row of x0 is ignored: the integrator starts it at t_start
    x0 = TMVector.from_box([0.5, 99.0], [1.5, 99.0], opts.order_q)
    pipe = integrate(field, x0, t_start, t_start + 2.0, opts, states=["x"])
    assert pipe.status == "ok", pipe.reason
    assert pipe.segments[0].t[0] == t_start and pipe.segments[-1].t[1] == t_start + 2.0
    t0 = mpmath.mpf(t_start)
    for seg in pipe.segments:
        for t in np.linspace(seg.t[0], seg.t[1], 7):
            for v in np.linspace(0.5, 1.5, 5):
                exact = NON_AUTONOMOUS[rhs](mpmath.mpf(v), t0, mpmath.mpf(t))
                assert _mp_contains(seg.lo[0], seg.hi[0], exact), (rhs, t, v)


@pytest.mark.parametrize("keep", [False, True])
def test_the_time_is_exact_in_every_segment_and_takes_no_coordinate(keep):
    opts = dataclasses.replace(FAST, keep_coordinates=keep)
    field = VectorField.from_equations({"x": "y + sin(time)", "y": "-x"}, clock="time")
    x0 = TMVector.from_box([0.9, -0.1, 0.0], [1.1, 0.1, 0.0], opts.order_q)
    pipe = integrate(field, x0, 0.5, 2.0, opts, land_at=[1.0])
    assert pipe.status == "ok", pipe.reason
    assert pipe.states == ("x", "y", "time") and 1.0 in [s.t[1] for s in pipe.segments]
    for seg in pipe.segments:
        t0, t1 = seg.t
        # the hull is the step's time interval, its upper end rounded up once
        assert seg.lo[2] == t0 and t1 <= seg.hi[2] <= np.nextafter(add_up(t0, t1 - t0), np.inf)
        assert seg.lagrange_lo[2] == seg.lagrange_hi[2] == 0.0
        # the series t0 + s: no domain variable, no remainder coordinate, no remainder
        for k, x in enumerate(seg.jet):
            expected = np.zeros(x.coeffs.shape[1])
            expected[0] = {0: t0, 1: 1.0}.get(k, 0.0)
            assert x.coeffs[2].tolist() == expected.tolist() and x.lo[2] == x.hi[2] == 0.0, k
    f = pipe.final
    assert f.coeffs[2, 0] == 2.0 and not f.coeffs[2, 1:].any() and f.lo[2] == f.hi[2] == 0.0
    # the coordinates are those of the two states
    assert f.extra == (4 if keep else 0)


def test_a_clock_nothing_reads_leaves_the_other_variables_unchanged():
    plain = VectorField.from_equations({"x": "y", "y": "(1 - x**2)*y - x"})
    clocked = VectorField.from_equations({"x": "y", "y": "(1 - x**2)*y - x"}, clock="time")
    lo, hi = [1.1, 2.35], [1.4, 2.45]
    a = integrate(plain, TMVector.from_box(lo, hi, FAST.order_q), 0.0, 1.0, FAST)
    b = integrate(clocked, TMVector.from_box(lo + [0.0], hi + [0.0], FAST.order_q), 0.0, 1.0, FAST, states=["x", "y"])
    assert [s.t for s in a.segments] == [s.t for s in b.segments]
    assert all(np.array_equal(s.lo, r.lo) and np.array_equal(s.hi, r.hi) for s, r in zip(a.segments, b.segments))


def test_the_time_cannot_also_be_a_state_or_a_constant():
    with pytest.raises(InputError, match="'time' is the time"):
        VectorField.from_equations({"time": "1", "x": "time"}, clock="time")
    with pytest.raises(InputError, match="'time' is the time"):
        VectorField.from_equations({"x": "time"}, constants=("time",), clock="time")
