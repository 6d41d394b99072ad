"""The symbolic C interpreter on branches over states: ternaries and merged ``if``s as ``ite`` nodes, fabs/fmin/fmax.

Each C function is checked against the C semantics it denotes: the extracted
expression, evaluated exactly (mpmath, 50 digits), equals the function
computed in Python at points on both sides of every switching point and on it.
"""

from __future__ import annotations

import pytest

from fmireach.errors import FMUError
from fmireach.expr import nodes, var
from fmireach.fmu.extract import builtins
from fmireach.fmu.extract.interpreter import Interpreter, Program
from fmireach.fmu.extract.preprocess import parse_file
from models.mpeval import mp_eval

PROGRAM = r"""
#include <math.h>
void report_error(const char *message);

double ternary(double x) { return x > 1 ? x : 2 * x; }
double conjunction(double x, double y) { return x > 0 && y <= 1 ? x - y : x + y; }
double disjunction(double x, double y) { return x < -1 || !(y < 2) ? 1.0 : y; }
double saturate(double x, double lo, double hi) { return fmin(fmax(x, lo), hi); }
double friction(double v, double c) { return -c * fabs(v) - (v > 0 ? 1 : v < 0 ? -1 : 0); }
double stores(double x) {
    double a = 1, b = 2, c;
    if (x >= 0.5) { a = x; c = 3; } else { b = -x; c = 4; }
    return a + b * c;
}
double nested(double x) {
    double y;
    if (x < 0) y = -1; else if (x < 1) y = x; else y = 1;
    return y;
}
double both_return(double x) { if (x <= 2) return x * x; else return 4; }
double flag(double x) { int on = x > 3; double k = on; return k * x + (on ? 1 : 0); }
double root(double x) { return x > 0 ? sqrt(x) : 0; }
double guard(double x) { if (x < -5) { report_error("too small"); } return x > 0 ? x : 0; }
double equality(double x) { return x == 1 ? 0 : x; }
double early(double x) { if (x > 1) return x; x = 3 * x; return 2 * x; }
static const double xs[4] = {0, 0.5, 1, 2}, ys[4] = {0, 0.3, 0.5, 1.1};
double lookup(double u) {
    int i = 0;
    while (i < 2 && u >= xs[i + 1]) i++;
    return ys[i] + (ys[i + 1] - ys[i]) * (u - xs[i]) / (xs[i + 1] - xs[i]);
}
double lookup_break(double u) {
    int i;
    for (i = 0; i < 2; i++) { if (u < xs[i + 1]) break; }
    return ys[i] + (ys[i + 1] - ys[i]) * (u - xs[i]) / (xs[i + 1] - xs[i]);
}
double newton(double u) {
    double z = u;
    for (int k = 0; k < 50; k++) { double r = z * z * z + z - u; if (fabs(r) < 1e-12) break; z -= r / (3 * z * z + 1); }
    return z;
}
static int inside(double u) { int i; for (i = 0; i < 3; i++) { if (u < xs[i + 1]) break; } return !(i == 3); }
double pick(double u) { return inside(u) ? 1.0 : 2.0; }
double skip(double x) { double s = 0; for (int i = 0; i < 3; i++) { if (x > i) continue; s += 1; } return s; }
double iterate(double x) { double y = x; while (y > 1) y = y / 2; return y; }
double parameter(double x, double p) { return p > 0 ? x : -x; }
"""


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    folder = tmp_path_factory.mktemp("c")
    (folder / "prog.c").write_text(PROGRAM)
    return Program([parse_file(folder / "prog.c", folder, {})])


def run(program, name, *args, parameters=None):
    interp = Interpreter(program, builtins.library(), parameters=parameters)
    return interp.call(name, list(args)), interp


def check(expr, reference, points):
    """Assert ``expr`` equals ``reference`` (a Python function of the same names) at every point, exactly."""
    for env in points:
        assert float(mp_eval(expr, env)) == pytest.approx(reference(**env), rel=1e-15, abs=1e-300), env


def around(*switches, spread=(-0.5, -1e-9, 0.0, 1e-9, 0.5)):
    """Return points on, just beside and away from each switching value."""
    return sorted({s + d for s in switches for d in spread})


X, Y = var("x"), var("y")


def test_ternary_is_an_ite(program):
    result, _ = run(program, "ternary", X)
    assert result is nodes.ite(">", X, 1, X, 2 * X)
    check(result, lambda x: x if x > 1 else 2 * x, [{"x": x} for x in around(1)])


def test_and_or_not_are_nested_ites(program):
    result, _ = run(program, "conjunction", X, Y)
    assert result.kind == "ite" and result.variables() == {"x", "y"}
    check(result, lambda x, y: x - y if x > 0 and y <= 1 else x + y,
          [{"x": x, "y": y} for x in around(0) for y in around(1)])
    result, _ = run(program, "disjunction", X, Y)
    check(result, lambda x, y: 1.0 if x < -1 or not y < 2 else y,
          [{"x": x, "y": y} for x in around(-1) for y in around(2)])


def test_fmin_fmax_fabs_are_min_max_abs(program):
    lo, hi = var("lo"), var("hi")
    result, _ = run(program, "saturate", X, lo, hi)
    assert result is nodes.minimum(nodes.maximum(X, lo), hi)
    result, _ = run(program, "friction", var("v"), var("c"))
    assert nodes.absolute(var("v")) in set(nodes.postorder([result]))
    check(result, lambda v, c: -c * abs(v) - (1 if v > 0 else -1 if v < 0 else 0),
          [{"v": v, "c": 0.3} for v in around(0)])


def test_concrete_fabs_fmin_fmax_fold(program):
    assert run(program, "saturate", 5, 0, 2)[0] == 2
    assert run(program, "friction", -2, 1)[0] == -1


def test_if_merges_every_cell_either_side_stores(program):
    result, _ = run(program, "stores", X)
    check(result, lambda x: x + 2 * 3 if x >= 0.5 else 1 + -x * 4, [{"x": x} for x in around(0.5)])
    result, _ = run(program, "nested", X)
    check(result, lambda x: -1 if x < 0 else x if x < 1 else 1, [{"x": x} for x in around(0, 1)])


def test_a_return_both_sides_take_is_merged(program):
    result, _ = run(program, "both_return", X)
    assert result is nodes.ite("<=", X, 2, X * X, 4)


def test_a_condition_stored_and_converted_to_double(program):
    result, _ = run(program, "flag", X)
    check(result, lambda x: (1.0 if x > 3 else 0.0) * x + (1 if x > 3 else 0), [{"x": x} for x in around(3)])


def test_side_condition_implied_by_its_side_is_dropped(program):
    result, interp = run(program, "root", X)
    assert result is nodes.ite(">", X, 0, nodes.call("sqrt", X), 0)
    assert interp.side_conditions == []


def test_assertion_guard_stays_a_side_condition(program):
    result, interp = run(program, "guard", X)
    assert [c.to_string() for c, _ in interp.side_conditions] == ["x >= (-5)"]
    assert result is nodes.ite(">", X, 0, X, 0)


def test_parameter_condition_is_still_decided(program):
    result, interp = run(program, "parameter", X, var("p"), parameters={"p": 2.0})
    assert result is X and [c.to_string() for c, _ in interp.side_conditions] == ["p > 0"]


def test_equality_of_symbolic_reals_is_refused_where_it_is_used(program):
    result, _ = run(program, "equality", X)
    assert not isinstance(result, nodes.Expr)
    assert "equality test x == 1 of symbolic reals" in result.reason and "prog.c:" in result.reason


def test_a_return_from_one_side_rejoins_the_other_path_at_the_end_of_the_call(program):
    result, _ = run(program, "early", X)
    check(result, lambda x: x if x > 1 else 6 * x, [{"x": x} for x in around(1)])


@pytest.mark.parametrize("name", ["lookup", "lookup_break"])
def test_a_breakpoint_search_over_constant_arrays_is_a_table(program, name):
    """Plain C (no corpus FMU has one): the segment searched by a loop, its formula read at the index found."""
    from fractions import Fraction

    from fmireach.fmu.extract.tables import recognise_tables

    result, _ = run(program, name, var("u"))
    check(result, lambda u: _lookup(u), [{"u": u} for u in around(0, 0.5, 1, 2)])
    table, = recognise_tables([result])
    assert table.kind == "table" and table.args[0] is var("u")
    written = nodes.make_table([0, 0.5, 1, 2], [0, 0.3, 0.5, 1.1])
    assert table.value.xs[1:3] == written.xs[1:3] and table.value.extrapolation == "linear"
    assert all(table.value.at(Fraction(k, 8)) == written.at(Fraction(k, 8)) for k in range(-16, 33))


def test_an_index_a_search_ends_at_is_compared_and_negated_as_c_does(program):
    result, _ = run(program, "pick", var("u"))
    check(result, lambda u: 1.0 if u < 2 else 2.0, [{"u": u} for u in around(0.5, 1, 2)])


def _lookup(u):
    xs, ys = [0, 0.5, 1, 2], [0, 0.3, 0.5, 1.1]
    i = 0
    while i < 2 and u >= xs[i + 1]:
        i += 1
    return ys[i] + (ys[i + 1] - ys[i]) * (u - xs[i]) / (xs[i + 1] - xs[i])


def test_an_iteration_whose_exits_compare_changing_values_is_refused(program):
    with pytest.raises(FMUError, match=r"iteration on the symbolic condition x / 2 > 1 \(a nonlinear algebraic "
                                       r"loop solved numerically; a search compares one value with constants\) "
                                       r"at prog\.c:\d+"):
        run(program, "iterate", X)
    with pytest.raises(FMUError, match=r"nonlinear algebraic loop solved numerically.* at prog\.c:\d+"):
        run(program, "newton", X)


def test_continue_from_one_side_is_refused(program):
    with pytest.raises(FMUError, match=r"a continue in one side of the symbolic condition x > 0 and no jump in the "
                                       r"other: the two paths cannot be merged \(a loop left on .*\) at prog\.c:\d+"):
        run(program, "skip", X)


def test_state_dependent_branch_of_a_reference_fmu_is_an_ite_the_gate_checks(tmp_path):
    """Hand-written Reference-layout C (no corpus FMU has one): damping where theta <= 0 only.

    The binary's hand-written Jacobian (fmi2Functions.c) has the damping on
    both sides, so the gate's Jacobian comparison refuses the model: it
    compares on the side theta > 0 too.
    """
    from fmireach.fmu.extract import cross_check, extract
    from models.pendulum import pendulum

    fmu = pendulum(tmp_path, equations="equations_event.c")
    ode = extract(fmu)
    der = ode.derivatives["omega"]
    assert der.kind == "ite" and der.value == "<" and der.args[0] is nodes.const(0) and der.args[1] is var("theta")
    with pytest.raises(FMUError, match=r"directional derivatives differ from the extracted Jacobian: "
                                       r"d der\(omega\) / d omega"):
        cross_check(fmu, ode)


FRICTION = """model Friction "a mass with Coulomb and viscous friction, its force saturated"
  parameter Real m = 2.0;
  parameter Real d = 0.4;
  parameter Real fc = 0.6;
  parameter Real fmax = 1.5;
  input Real u(start = 0.0, min = -3, max = 3);
  Real x(start = 0.0);
  Real v(start = 0.2);
  Real f;
equation
  f = if u > fmax then fmax elseif u < -fmax then -fmax else u;
  der(x) = v;
  m*der(v) = f - d*v - (if v > 0 then fc elseif v < 0 then -fc else 0);
end Friction;
"""

BALL = """model Ball
  parameter Real g = 9.81;
  Real h(start = 1.0);
  Real v(start = 0.0);
equation
  der(h) = v;
  der(v) = -g;
  when h < 0 then
    reinit(v, -0.8*pre(v));
  end when;
end Ball;
"""


def test_an_exported_model_whose_events_only_locate_relations_is_an_ode(tmp_path):
    """fmireach's exporter gives each relation an event indicator whose event update changes nothing.

    FMI 2 only: that the events change nothing is shown by the hybrid
    extraction, which drives FMI 2 model exchange.
    """
    from fmireach.fmu import read_model_description
    from fmireach.fmu.export import export_file
    from fmireach.fmu.extract import cross_check, extract

    (tmp_path / "Friction.mo").write_text(FRICTION)
    fmu = export_file(tmp_path / "Friction.mo", tmp_path / "Friction.fmu")
    assert read_model_description(fmu).event_indicator_count == 4
    ode = extract(fmu)
    m, d, fc, fmax, u, v = (var(n) for n in ("m", "d", "fc", "fmax", "u", "v"))
    force = nodes.ite(">", u, fmax, fmax, nodes.ite("<", u, -fmax, -fmax, u))
    friction = nodes.ite(">", v, 0, fc, nodes.ite("<", v, 0, -fc, 0))
    assert ode.derivatives["v"] is (force - d * v - friction) / m
    result = cross_check(fmu, ode)
    assert result.passed and result.event_updated and result.surfaces == 4 and result.surface_points == 48


def test_an_exported_model_whose_events_reset_a_state_stays_hybrid(tmp_path):
    from fmireach.errors import HybridModelError
    from fmireach.fmu.export import export_file
    from fmireach.fmu.extract import extract

    (tmp_path / "Ball.mo").write_text(BALL)
    fmu = export_file(tmp_path / "Ball.mo", tmp_path / "Ball.fmu")
    with pytest.raises(HybridModelError, match=r"hybrid model: 1 event indicator"):
        extract(fmu)


def test_exported_tables_with_constant_data_are_table_nodes(tmp_path):
    """The exporter's tables: a breakpoint search unrolled into ternaries, then the segment's formula, in C."""
    from fractions import Fraction

    from fmireach.fmu.export import export_file
    from fmireach.fmu.extract import cross_check, extract
    from fmireach.fmu.modelica.tables import DEFINITIONS

    source = ("model Valve\n" + "".join(DEFINITIONS.values())
              + "  input Real u(start = 0.0, min = -2, max = 2);\n  Real h(start = 1.0);\nequation\n"
              "  der(h) = fmireach_table1d_hold(u, {-1, 0, 1}, {-2, 0, 1})"
              " - fmireach_table1d(h, {0, 0.5, 1, 2}, {0, 0.3, 0.5, 1.1});\nend Valve;\n")
    (tmp_path / "Valve.mo").write_text(source)
    fmu = export_file(tmp_path / "Valve.mo", tmp_path / "Valve.fmu")
    ode = extract(fmu)
    tables = {n.args[0].value: n.value for n in nodes.postorder([ode.derivatives["h"]]) if n.kind == "table"}
    assert set(tables) == {"u", "h"} and not any(n.kind == "ite" for n in nodes.postorder([ode.derivatives["h"]]))
    assert tables["u"] == nodes.make_table([-1, 0, 1], [-2, 0, 1], "hold")
    # the level's table is the same real function as the one written (its outer breakpoints may differ)
    written = nodes.make_table([0, 0.5, 1, 2], [0, 0.3, 0.5, 1.1])
    grid = [Fraction(k, 8) for k in range(-16, 33)] + [Fraction(x) for x in written.xs]
    assert all(tables["h"].at(x) == written.at(x) for x in grid)
    assert tables["h"].xs[1:3] == written.xs[1:3]
    result = cross_check(fmu, ode)
    assert result.passed and result.surfaces == 5 and result.surface_points == 5 * 4 * 3


@pytest.mark.parametrize(("plant", "surfaces", "met"), [("FrictionCart", 4, 2), ("TankValve", 10, 7)])
def test_the_piecewise_plants_of_fmus_pass_the_gate_beside_their_surfaces(plant, surfaces, met):
    """fmus/FrictionCart (saturation and Coulomb friction) and fmus/TankValve (two 6-breakpoint valve tables).

    ``met``: the surfaces that cross the default sampling box (the force's saturation lies outside it).
    """
    from pathlib import Path

    from fmireach.fmu.extract import cross_check, extract
    from fmireach.fmu.extract.surfaces import switching_surfaces

    fmu = Path(__file__).resolve().parents[2] / "fmus" / f"{plant}.fmu"
    ode = extract(fmu)
    assert len(switching_surfaces(ode.derivatives.values())) == surfaces
    result = cross_check(fmu, ode)
    assert result.passed and result.max_rel_err == 0.0
    assert result.surfaces == surfaces and result.surfaces_met == met and result.surface_points == met * 4 * 3
