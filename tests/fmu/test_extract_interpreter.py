"""The symbolic C interpreter on small programs: C integer semantics, memory, control flow, refusals."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from fmireach.errors import FMUError
from fmireach.expr import const, parse, var
from fmireach.fmu.extract import builtins
from fmireach.fmu.extract.interpreter import Interpreter, Program
from fmireach.fmu.extract.preprocess import parse_file
from fmireach.fmu.extract.values import SymCond
from models.mpeval import mp_eval

PROGRAM = r"""
#include <math.h>
#include <string.h>

typedef struct { double a; double b[2]; } Pair;
enum { A, B = 5, C };
static double zeros[3];
void report_error(const char *message);

int integers(void) { return -7 / 2 * 10 + (-7 % 3) + (1 << 4) + (0x10 | 3) + 010 + 'A'; }
double halves(double x) { return 1 / 2 * x + 0.5 * x; }
double loops(double x) {
    double a[4];
    for (int i = 0; i < 4; i++) a[i] = i * x;
    double s = 0;
    int k = 0;
    while (k < 4) { s += a[k]; k++; }
    do { s -= 1; } while (0);
    return s;
}
int fallthrough(int v) {
    int r = 0;
    switch (v) { case 1: r += 1; case 2: r += 10; break; default: r = 100; }
    return r;
}
double structs(double x) {
    Pair s, t;
    s.a = x; s.b[0] = 2 * x; s.b[1] = 3;
    t = s;
    double *q = &t.b[0];
    q[1] = q[0] + 1;
    return t.a + t.b[1];
}
static double square(double v) { return v * v; }
static double (*const table[2])(double) = {square, 0};
double pointers(double x) { return table[0](x) + (*table)(2.0); }
float single(void) { return 0.1f; }
int enums(void) { return A + B + C + (int)sizeof(Pair); }
double statics(void) { return zeros[2]; }
double memory(double x) {
    double a[2] = {x, 2};
    double b[2];
    memcpy(b, a, sizeof(a));
    memset(a, 0, sizeof(a));
    return b[0] + b[1] + a[0];
}
double domains(double x) { return 1 / x + sqrt(x) + log(x) + pow(x, 2) + pow(x, 0.5); }
double guarded(double x) {
    if (x < 0) { report_error("negative"); }
    return sqrt(x);
}
double branch(double x) { if (x > 1) return x; return 2 * x; }
double index(double x) { double a[2] = {1, 2}; return a[(int)x]; }
double spin(void) { while (1) { } return 0; }
int recurse(int n) { return recurse(n + 1); }
double ternary(double x, int flag) { return flag ? x : -x; }
double partial(void) { double a[4] = {1.5}; Pair p = {2.0}; return a[0] + a[3] + p.a + p.b[1]; }
extern int later;
int later = 4;
int tentative;
int externs(void) { return later + tentative; }
int strings(void) { char name[8]; strcpy(name, "abc"); return (int)strlen("ab\n"); }
"""


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    folder = tmp_path_factory.mktemp("c")
    (folder / "prog.c").write_text(PROGRAM)
    return Program([parse_file(folder / "prog.c", folder, {})])


def run(program, name, *args, budget=None):
    interp = Interpreter(program, builtins.library(), **({"budget": budget} if budget else {}))
    return interp.call(name, list(args)), interp


def value(e, x):
    return float(mp_eval(e, {"x": x}))


def test_integer_semantics(program):
    assert run(program, "integers")[0] == -30 + -1 + 16 + 19 + 8 + 65


def test_integer_division_inside_real_expression(program):
    result, _ = run(program, "halves", var("x"))
    assert value(result, 3.0) == 1.5


def test_loops_and_arrays_unroll(program):
    assert value(run(program, "loops", var("x"))[0], 2.0) == 12.0 - 1


def test_switch_fallthrough(program):
    assert [run(program, "fallthrough", v)[0] for v in (1, 2, 5)] == [11, 10, 100]


def test_struct_copy_and_pointer_into_member(program):
    assert value(run(program, "structs", var("x"))[0], 5.0) == 16.0


def test_function_pointer_table(program):
    result, _ = run(program, "pointers", var("x"))
    assert value(result, 3.0) == 13.0


def test_float_literal_is_rounded_to_single(program):
    assert run(program, "single")[0] == Fraction(float(np.float32(0.1)))


def test_enums_and_sizeof(program):
    assert run(program, "enums")[0] == 0 + 5 + 6 + 24


def test_static_storage_is_zero(program):
    assert run(program, "statics")[0] == 0


def test_memcpy_and_memset(program):
    assert value(run(program, "memory", var("x"))[0], 4.0) == 6.0


def test_domains_become_side_conditions(program):
    result, interp = run(program, "domains", var("x"))
    conditions = [c.to_string() for c, _ in interp.side_conditions]
    assert conditions == ["x != 0", "x >= 0", "x > 0"]
    assert all(w.startswith("prog.c:") for _, w in interp.side_conditions)
    assert result is parse("1 / x + sqrt(x) + log(x) + x ** 2 + x ** 0.5")


def test_assertion_guard_is_a_side_condition(program):
    result, interp = run(program, "guarded", var("x"))
    assert result is parse("sqrt(x)")
    assert [c.to_string() for c, _ in interp.side_conditions] == ["x >= 0"]


def test_a_return_from_one_side_of_a_symbolic_branch_merges_with_the_rest(program):
    from fmireach.expr import nodes

    assert run(program, "branch", var("x"))[0] is nodes.ite(">", var("x"), 1, var("x"), 2 * var("x"))


def test_parameter_branch_is_decided(program):
    interp = Interpreter(program, builtins.library(), parameters={"x": 3.0})
    assert interp.call("branch", [var("x")]) is var("x")
    assert [c.to_string() for c, _ in interp.side_conditions] == ["x > 1"]


def test_symbolic_index_is_refused(program):
    with pytest.raises(FMUError, match="array index is not a concrete integer"):
        run(program, "index", var("x"))


def test_runaway_loop_and_recursion_are_refused(program):
    with pytest.raises(FMUError, match="budget exhausted"):
        run(program, "spin", budget=10_000)
    with pytest.raises(FMUError, match="nested deeper than 200"):
        run(program, "recurse", 0)


def test_concrete_ternary(program):
    assert run(program, "ternary", var("x"), 1)[0] is var("x")
    assert run(program, "ternary", var("x"), 0)[0] is parse("-x")


def test_parameter_branch_at_its_boundary_is_refused(program):
    interp = Interpreter(program, builtins.library(), parameters={"x": 1 / 3})
    with pytest.raises(FMUError, match="too close to its boundary"):
        interp.call("branch", [var("x") * 3])
    exact = Interpreter(program, builtins.library(), parameters={"x": 1.0})
    assert exact.call("branch", [var("x")]) is parse("2 * x")
    assert [c.to_string() for c, _ in exact.side_conditions] == ["x <= 1"]


def test_static_names_stay_in_their_translation_unit(tmp_path):
    (tmp_path / "a.c").write_text("static double scale(double x) { return 2 * x; }\n"
                                  "static const int n = 3;\n"
                                  "double from_a(double x) { return scale(x) + n; }\n")
    (tmp_path / "b.c").write_text("static double scale(double x) { return 10 * x; }\n"
                                  "static const int n = 7;\n"
                                  "static double (*const op)(double) = scale;\n"
                                  "double from_b(double x) { return op(x) + n; }\n")
    program = Program([parse_file(tmp_path / f, tmp_path, {}) for f in ("a.c", "b.c")])
    interp = Interpreter(program, builtins.library())
    assert value(interp.call("from_a", [var("x")]), 1.0) == 5.0
    assert value(interp.call("from_b", [var("x")]), 1.0) == 17.0


def test_partial_initialisers_and_extern_declarations(program):
    assert run(program, "partial")[0] == Fraction(7, 2)
    assert run(program, "externs")[0] == 4


def test_string_functions_touch_no_model_data(program):
    assert run(program, "strings")[0] == 3


def test_side_conditions_normalise_to_sign_conditions():
    assert SymCond("<", var("x"), const(1)).normalised() == (">", parse("1 - x"))
    assert SymCond(">=", var("x"), const(2)).normalised() == (">=", parse("x - 2"))
    assert SymCond("!=", var("x"), const(0)).normalised() == ("!=", var("x"))


def test_goto_resumes_at_a_label_of_an_enclosing_block(tmp_path):
    (tmp_path / "g.c").write_text("double jumps(double x, int n) {\n"
                                  "    double s = 0;\n"
                                  "again:\n"
                                  "    s += x;\n"
                                  "    if (--n > 0) { if (1) goto again; }\n"
                                  "    if (n == 0) goto done;\n"
                                  "    s = -1;\n"
                                  "finish: done: ;\n"
                                  "    return s;\n"
                                  "}\n"
                                  "double into(int n) { if (n) goto inner; { inner: ; } return 0; }\n")
    program = Program([parse_file(tmp_path / "g.c", tmp_path, {})])
    assert value(run(program, "jumps", var("x"), 3)[0], 2.0) == 6.0
    with pytest.raises(FMUError, match=r"goto inner into a nested statement .* at g.c:11"):
        run(program, "into", 1)


def test_an_expression_compared_with_itself_is_decided(tmp_path):
    (tmp_path / "s.c").write_text("double same(double x) { double kept = x; if (kept != x) return 0; "
                                  "return kept <= x ? x : 0; }\n")
    program = Program([parse_file(tmp_path / "s.c", tmp_path, {})])
    result, interp = run(program, "same", var("x"))
    assert result is var("x") and interp.side_conditions == []
