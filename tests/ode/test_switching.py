"""Right-hand sides with piecewise nodes: true solutions, through switching surfaces and sliding modes, lie in the
segment covering their time (closed forms with zero slack; elsewhere a reference solve whose error is measured)."""

import dataclasses
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from ode_reference import sample_box
from scipy.integrate import solve_ivp

from fmireach.errors import ExpressionError
from fmireach.expr import var
from fmireach.expr.nodes import absolute, clamp, make_table, sign, table
from fmireach.ode import IntegratorOptions, TMVector, VectorField, integrate, reach_ode

mpmath.mp.dps = 50

OPTS = IntegratorOptions(order_t=6, order_q=4, abs_tol=1e-10, max_step=0.25)

x, y, v, u = var("x"), var("y"), var("v"), var("u")

#: The drift of the sliding mode (exact in binary): x' = -sign(x) + 1/8 slides on x = 0.
DRIFT = 0.125


def _sign_closed_form(x0: float, t: float) -> Fraction:
    """Return the Filippov solution of x' = -sign(x) + DRIFT at t: to 0 at speed 1 -+ DRIFT, then sliding at 0."""
    x0, t, d = Fraction(x0), Fraction(t), Fraction(DRIFT)
    if x0 > 0:
        return max(x0 - (1 - d) * t, Fraction(0))
    return min(x0 + (1 + d) * t, Fraction(0))


def _abs_closed_form(x0: float, t: float):
    """Return the solution of x' = 1 - |x| at t: x' = 1 + x below 0 (up to 0 at t* = -log(1 + x0)), then 1 - x."""
    x0, t = mpmath.mpf(x0), mpmath.mpf(t)
    if x0 >= 0:
        return 1 - (1 - x0) * mpmath.exp(-t)
    hit = -mpmath.log(1 + x0)
    if t <= hit:
        return -1 + (1 + x0) * mpmath.exp(t)
    return 1 - mpmath.exp(-(t - hit))


# Coulomb and viscous friction with a constant force u below the static limit: v' = u - C sign(v) - B v, x' = v
C, B = 1.0, 0.5


def _friction_closed_form(x0: float, v0: float, force: float, t: float):
    """Return (x, v) at t: v relaxes towards (u -+ C) / B until it stops at 0, where it sticks (|u| < C)."""
    x0, v0, uu, t = (mpmath.mpf(a) for a in (x0, v0, force, t))
    if v0 == 0:
        return x0, mpmath.mpf(0)
    limit = (uu - C) / B if v0 > 0 else (uu + C) / B  # of the opposite sign: v stops
    stop = mpmath.log((v0 - limit) / (-limit)) / B
    s = min(t, stop)
    vs = limit + (v0 - limit) * mpmath.exp(-B * s)
    xs = x0 + limit * s + (v0 - limit) * (1 - mpmath.exp(-B * s)) / B
    return xs, (vs if t < stop else mpmath.mpf(0))


def _contains(lo, hi, value) -> bool:
    if isinstance(value, Fraction):
        return Fraction(float(lo)) <= value <= Fraction(float(hi))
    return mpmath.mpf(float(lo)) <= value <= mpmath.mpf(float(hi))


def _times(seg, n=3):
    t0, t1 = seg.t
    return [t0, t1] + [float(t) for t in np.linspace(t0, t1, n + 2)[1:-1] if t0 < t < t1]


def _check_closed_form(pipe, points, solution):
    """Return the number of checks; assert every ``solution(point, t)`` (a tuple per state) lies in the hull of
    the segment covering t and in the segment's Taylor models at t (at both ends and inside), zero slack."""
    assert pipe.segments
    checked = 0
    for seg in pipe.segments:
        for t in _times(seg):
            lo, hi = seg.at(t).bounds()
            for p in points:
                exact = solution(p, t)
                for i, value in enumerate(exact):
                    assert _contains(seg.lo[i], seg.hi[i], value), (seg.t, t, p, i, float(value), seg.lo, seg.hi)
                    assert _contains(lo[i], hi[i], value), (seg.t, t, p, i, float(value), lo, hi)
                    checked += 1
    return checked


SIGN_BOXES = {"straddling": (-0.3, 0.2), "positive": (0.3, 0.5), "negative": (-0.6, -0.45), "on the surface": (0, 0)}


@pytest.mark.parametrize("name", sorted(SIGN_BOXES))
def test_sliding_mode_of_a_sign_closed_form_zero_slack(name):
    lo, hi = SIGN_BOXES[name]
    pipe = reach_ode({"x": -sign(x) + DRIFT}, {"x": (lo, hi)}, 1.5, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([lo], [hi], 30, seed=1)[:, 0]
    assert _check_closed_form(pipe, points, lambda p, t: (_sign_closed_form(p, t),)) > 0


@pytest.mark.parametrize("box", [(-0.5, 0.5), (-0.6, -0.3), (0.2, 0.4)])
def test_abs_closed_form_zero_slack(box):
    pipe = reach_ode({"x": 1 - absolute(x)}, {"x": box}, 2.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([box[0]], [box[1]], 20, seed=2)[:, 0]
    assert _check_closed_form(pipe, points, lambda p, t: (_abs_closed_form(p, t),)) > 0


@pytest.mark.parametrize("box", [((0.0, 0.3), (0.5, 1.0)), ((-0.2, 0.2), (-0.1, 0.1)), ((1.0, 1.0), (2.0, 2.0))])
def test_coulomb_friction_closed_form_zero_slack(box):
    force = 0.5
    eqs = {"x": v, "v": force - C * sign(v) - B * v}
    pipe = reach_ode(eqs, {"x": box[0], "v": box[1]}, 3.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([box[0][0], box[1][0]], [box[0][1], box[1][1]], 20, seed=3)
    assert _check_closed_form(pipe, points, lambda p, t: _friction_closed_form(p[0], p[1], force, t)) > 0


def test_a_time_switch_and_a_semilinear_field_closed_forms_zero_slack():
    """x' = 1 until time 0.5, then -x (the switch is in the time, which the steps keep exact); and
    x' = semiLinear(-x, 2, 1/2), x' = -2x below 0 and -x/2 above, from a box across its switching surface."""
    from fmireach.expr.nodes import ite, semilinear

    half = mpmath.mpf(1) / 2

    def switched(p, t):
        p, t = mpmath.mpf(p), mpmath.mpf(t)
        return (p + t,) if t < half else ((p + half) * mpmath.exp(-(t - half)),)

    pipe = reach_ode({"x": ite("<", var("time"), 0.5, 1, -x)}, {"x": (0.0, 0.2)}, 1.5, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    assert _check_closed_form(pipe, sample_box([0.0], [0.2], 10, seed=7)[:, 0], switched) > 0

    def relaxing(p, t):
        p, t = mpmath.mpf(p), mpmath.mpf(t)
        return (p * mpmath.exp(-(2 if p <= 0 else half) * t),)

    pipe = reach_ode({"x": semilinear(-x, 2, 0.5)}, {"x": (-0.3, 0.4)}, 2.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    assert _check_closed_form(pipe, sample_box([-0.3], [0.4], 20, seed=8)[:, 0], relaxing) > 0


def test_a_branch_undefined_over_the_set_is_left_out_where_it_is_not_taken():
    """x' = sqrt(-x) where x < 0, else -x, from x > 0: the square root of a negative range is never taken (a guard,
    as models write it), the flowpipe is x0 exp(-t); from a box reaching x < 0 it ends "unknown" naming the node."""
    from fmireach.expr import call
    from fmireach.expr.nodes import ite

    eqs = {"x": ite("<", x, 0, call("sqrt", -x), -x)}
    pipe = reach_ode(eqs, {"x": (0.5, 1.0)}, 2.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    exact = lambda p, t: (mpmath.mpf(p) * mpmath.exp(-mpmath.mpf(t)),)  # noqa: E731
    assert _check_closed_form(pipe, sample_box([0.5], [1.0], 10, seed=9)[:, 0], exact) > 0
    pipe = reach_ode(eqs, {"x": (-0.5, 1.0)}, 2.0, options=OPTS)
    assert pipe.status == "unknown"
    assert "equation for 'x', node ite(x < 0, sqrt(-x), -x)" in pipe.reason and "sqrt" in pipe.reason, pipe.reason


#: Slack beyond the hulls for the reference solves of continuous piecewise fields (DOP853, rtol = atol = 1e-13):
#: each test measures the solve's error as its distance from a solve at rtol = atol = 1e-12 (which errs more) and
#: asserts that distance below a tenth of this.
SLACK = 1e-8


def _reference(rhs, points, times):
    """Return the trajectories (states x points x times) and the measured distance between two tolerances."""
    n = points.shape[1]
    out = []
    for tol in (1e-13, 1e-12):
        traj = np.empty((n, len(points), len(times)))
        for j, p in enumerate(points):
            sol = solve_ivp(rhs, (times[0], times[-1]), p, method="DOP853", rtol=tol, atol=tol, t_eval=times)
            assert sol.success, sol.message
            traj[:, j] = sol.y
        out.append(traj)
    return out[0], float(np.max(np.abs(out[0] - out[1])))


def _check_reference(pipe, points, rhs):
    times = np.unique(np.concatenate([_times(s) for s in pipe.segments]))
    traj, error = _reference(rhs, points, times)
    assert error < SLACK / 10, f"the reference solve's error estimate {error} is not below the slack"
    checked = 0
    for seg in pipe.segments:
        idx = np.flatnonzero((times >= seg.t[0]) & (times <= seg.t[1]))
        z = traj[:, :, idx]
        assert np.all(z >= seg.lo[:, None, None] - SLACK) and np.all(z <= seg.hi[:, None, None] + SLACK), seg.t
        for k in (idx[0], idx[-1]):  # the Taylor models at the step's ends
            lo, hi = seg.at(float(times[k])).bounds()
            assert np.all(traj[:, :, k] >= lo[:, None] - SLACK) and np.all(traj[:, :, k] <= hi[:, None] + SLACK)
        checked += z.size
    return checked


SATURATION_BOXES = {"saturated": ((0.8, 1.0), (-0.1, 0.1)), "across": ((0.2, 0.5), (-0.2, 0.0)),
                    "linear": ((0.05, 0.1), (-0.05, 0.05))}


@pytest.mark.parametrize("name", sorted(SATURATION_BOXES))
def test_saturated_feedback_contains_the_reference(name):
    bx, by = SATURATION_BOXES[name]
    pipe = reach_ode({"x": y, "y": clamp(-2 * x - 3 * y, -1, 1)}, {"x": bx, "y": by}, 4.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([bx[0], by[0]], [bx[1], by[1]], 12, seed=4)
    assert _check_reference(pipe, points, lambda t, z: [z[1], min(max(-2 * z[0] - 3 * z[1], -1.0), 1.0)]) > 0


XS, YS = (-2, -1, 0, 0.5, 2), (-1.5, -0.75, 0, 0.5, 0.75)


@pytest.mark.parametrize("extrapolation", ["linear", "hold"])
@pytest.mark.parametrize("box", [(-2.5, -1.5), (-0.3, 0.8), (1.0, 1.2)])
def test_table_field_contains_the_reference(extrapolation, box):
    data = make_table(XS, YS, extrapolation)
    pipe = reach_ode({"x": -table(x, data)}, {"x": box}, 3.0, options=OPTS)
    assert pipe.status == "ok", pipe.reason
    points = sample_box([box[0]], [box[1]], 12, seed=5)

    def rhs(t, z):
        return [-float(data.at(Fraction(float(z[0]))))]

    assert _check_reference(pipe, points, rhs) > 0


def _steps_and_width(eqs, boxes, t_end):
    pipe = reach_ode(eqs, boxes, t_end)
    assert pipe.status == "ok", pipe.reason
    return len(pipe.segments), (pipe.segments[-1].hi - pipe.segments[-1].lo).round(4).tolist()


def test_steps_across_a_switching_surface_stay_few():
    """Boxes crossing a switching surface take about the steps of a smooth field (default options): x' = 1 - |x|
    from below 0 against each side's linear field alone, saturated feedback entering its linear zone against
    the feedback without saturation (measured: 20 against 23 and 16; 33 and 49 against 31 and 35)."""
    crossing = _steps_and_width({"x": 1 - absolute(x)}, {"x": (-0.3, -0.2)}, 3.0)
    below = _steps_and_width({"x": 1 + x}, {"x": (-0.3, -0.2)}, 3.0)
    above = _steps_and_width({"x": 1 - x}, {"x": (0.2, 0.3)}, 3.0)
    print(f"\nsteps, final widths: 1 - |x| across 0 {crossing}; 1 + x {below}; 1 - x {above}")
    assert crossing[0] <= 2 * min(below[0], above[0])
    for bx, by in (((0.2, 0.5), (-0.2, 0.0)), ((0.8, 1.0), (-0.1, 0.1))):
        saturated = _steps_and_width({"x": y, "y": clamp(-2 * x - 3 * y, -1, 1)}, {"x": bx, "y": by}, 4.0)
        linear = _steps_and_width({"x": y, "y": -2 * x - 3 * y}, {"x": bx, "y": by}, 4.0)
        print(f"steps, final widths from {bx} x {by}: saturated {saturated}; linear {linear}")
        assert saturated[0] <= 2 * linear[0]


def test_a_piecewise_node_never_reaches_a_jet_of_higher_order():
    """The set-valued plan is order 0 only: a jet of order 2 on it stops naming the equation and the node."""
    field = VectorField.from_equations({"x": y, "y": clamp(-2 * x - 3 * y, -1, 1)})
    assert field.switching is not None
    state = TMVector.from_box([0.0, 0.0], [1.0, 1.0], 2)
    from fmireach.ode.jet import run_jet

    with pytest.raises(ExpressionError, match=r"equation for 'y', node .*max.*reached order 1"):
        run_jet(field.plan, state.basis, state.coeffs, state.lo, state.hi, field.dynamic, field.outputs, 2)
    assert VectorField.from_equations({"x": "y", "y": "-x"}).switching is None


def test_a_held_input_through_kept_coordinates_across_periods():
    """The closed loop's way: periods of 0.5 with the force held (a constant of the field, its own domain variable),
    the final Taylor models and their remainder coordinates handed to the next period; closed forms inside."""
    opts = dataclasses.replace(OPTS, keep_coordinates=True)
    field = VectorField.from_equations({"x": v, "v": u - C * sign(v) - B * v}, constants=("u",))
    lo, hi = [0.0, 0.6, 0.3], [0.2, 0.9, 0.5]
    state = TMVector.from_box(lo, hi, opts.order_q)
    points = sample_box(lo, hi, 12, seed=6)
    for k in range(6):
        pipe = integrate(field, state, 0.5 * k, 0.5 * (k + 1), opts, states=["x", "v"])
        assert pipe.status == "ok", pipe.reason
        assert pipe.final.extra == 6  # two coordinates per framed variable persist
        _check_closed_form(pipe, points, lambda p, t: _friction_closed_form(p[0], p[1], p[2], t))
        state = pipe.final
