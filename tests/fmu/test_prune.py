"""Pruning unreachable function bodies before the parse: what is a definition, what reaches, what stays identical."""

from __future__ import annotations

import pytest
from pycparser import c_ast, c_generator, c_parser

from fmireach.fmu.extract import builtins, extract, openmodelica, preprocess
from fmireach.fmu.extract import prune as pruning
from fmireach.fmu.extract.interpreter import Interpreter, Program
from fmireach.fmu.extract.preprocess import parse_file, parse_files
from fmireach.fmu.extract.prune import PrunedFunction, prune, scan, stubbed
from models.builders import two_mass

PROGRAM = """\
# 1 "prog.c"
typedef struct { double (*unused_member)(double); int n[SIZE_OF_TABLE]; } Table;
enum { SIZE_OF_TABLE = 2 };
double prototype_only(double);
static double helper(double x) { return x + '}'; }
double *pointer_returning(void) { static double cell; return &cell; }
double from_table(double x) { return 2 * x; }
double (*const table[])(double) = { from_table };
double unused_member(double x) { return x * x * x; }
double unreached(double x) { return prototype_only(x); }
double prototype_only(double x)
{
  return x;
}
double step(double x)
# 15 "prog.c"
{
  const char *text = "{ unreached( }";
  return helper(x) + table[0](x) + *pointer_returning();
}
"""


def test_definitions_are_the_file_scope_bodies_after_a_declarator():
    found = {name for name, _, _ in scan(PROGRAM).definitions}
    assert found == {"helper", "pointer_returning", "from_table", "unused_member", "unreached",
                     "prototype_only", "step"}


def test_reached_by_calls_pointers_and_initialisers_not_by_prototypes_members_or_strings():
    [text], [left_out] = prune([PROGRAM], {"step"})
    assert left_out == {"unused_member", "unreached", "prototype_only"}
    assert text.count("\n") == PROGRAM.count("\n")
    assert "return x + '}'" in text and "table[0](x)" in text


def test_pruned_parse_is_the_full_parse_but_for_the_emptied_bodies():
    [text], [left_out] = prune([PROGRAM], {"step"})
    full, pruned = (c_parser.CParser().parse(t, filename="prog.c") for t in (PROGRAM, text))
    show = c_generator.CGenerator().visit
    assert len(full.ext) == len(pruned.ext)
    for a, b in zip(full.ext, pruned.ext):
        assert str(a.coord) == str(b.coord)
        if isinstance(a, c_ast.FuncDef) and a.decl.name in left_out:
            assert show(a.decl) == show(b.decl) and stubbed(b.body) == a.decl.name
        else:
            assert show(a) == show(b)


def test_columns_after_an_emptied_body_on_the_same_line_are_kept():
    text = "int dead(void) { return 1 + 2; } int live(void) { return 2; }\n"
    [pruned], [left_out] = prune([text], {"live"})
    full, cut = (c_parser.CParser().parse(t, filename="x.c").ext[1] for t in (text, pruned))
    assert left_out == {"dead"} and str(full.coord) == str(cut.coord) and str(full.body.coord) == str(cut.body.coord)


def test_a_one_line_body_shorter_than_its_stub_is_kept_with_what_it_reaches():
    text = "int g(void) { return 1 + 2; }\nint a_long_name(void) { return g(); }\n"
    assert prune([text], set()) == ([text], [set()])


@pytest.mark.parametrize("text", [
    "int f(a) int a; { return g(a); }\n",  # K&R parameter declarations
    "int (*f(void))(int) { return g; }\n",  # the name is not right before the parameter list
    "int f(void) __attribute__((cold)) { return g(); }\n",  # an attribute the prelude did not define away
])
def test_a_brace_that_is_not_certainly_a_body_is_kept_and_reaches(text):
    s = scan(text + "int g(void) { return 0; }\n")
    assert [name for name, _, _ in s.definitions] == ["g"] and "g" in s.names


def test_unbalanced_text_is_kept_whole():
    text = "int f(void) { return 0; }\nint g(void) { if (1) { return 1; }\n"
    assert scan(text) is None
    assert prune([text], set()) == ([text], [set()])


def test_reachability_crosses_units():
    texts = ["double b(double);\ndouble a(double x) { return b(x); }\n",
             "double b(double x) { return x; }\ndouble c(double x) { return x; }\n"]
    _, left_out = prune(texts, {"a"})
    assert left_out == [set(), {"c"}]


def test_a_pruned_function_is_defined_as_written_but_refuses_to_run(tmp_path):
    (tmp_path / "prog.c").write_text("double dead(double x) { return x; }\n"
                                     "double live(double x) { return 3 * x; }\n")
    unit = parse_file(tmp_path / "prog.c", tmp_path, {}, roots={"live"})
    assert unit.pruned == {"dead"} and set(unit.functions) == {"dead", "live"}
    interp = Interpreter(Program([unit]), builtins.library())
    assert interp.call("live", [2]) == 6
    with pytest.raises(PrunedFunction, match="dead is called at .*its body was left out"):
        interp.call("dead", [2])


def test_a_pruned_text_that_does_not_parse_gives_way_to_the_full_text(tmp_path, monkeypatch):
    (tmp_path / "a.c").write_text("double f(double x) { return x; }\n")
    (tmp_path / "b.c").write_text("double g(double x) { return x; }\n")
    monkeypatch.setattr(pruning, "prune", lambda texts, roots: (["int }"] * len(texts), [{"f"}] * len(texts)))
    units = parse_files([tmp_path / "a.c", tmp_path / "b.c"], tmp_path, {}, roots=set())
    assert [u.pruned for u in units] == [set(), set()] and units[0].functions["f"].body.block_items


def test_a_stub_the_parse_gives_to_another_function_gives_way_to_the_full_text(tmp_path):
    # the scan takes the typedef name T for the name of f: the parse tells, and the full text is used
    (tmp_path / "a.c").write_text("typedef int T;\nT (f(int x)) { return 2 * x; }\n")
    unit = parse_file(tmp_path / "a.c", tmp_path, {}, roots=set())
    assert unit.pruned == set() and stubbed(unit.functions["f"].body) is None


def test_extract_parses_everything_when_a_pruned_function_is_called(tmp_path, monkeypatch):
    fmu = two_mass(tmp_path, 3, binary=False)
    parses = []
    original = preprocess.parse_files

    def counting(*args, **kwargs):
        parses.append(kwargs.get("roots"))
        return original(*args, **kwargs)

    monkeypatch.setattr(preprocess, "parse_files", counting)
    pruned = extract(fmu)
    assert len(parses) == 1 and parses[0]
    monkeypatch.setattr(openmodelica, "roots", lambda info: set())
    retried = extract(fmu)
    assert parses[1:] == [set(), None]
    monkeypatch.delattr(openmodelica, "roots")
    full = extract(fmu)
    assert parses[3:] == [None]
    assert pruned == retried == full
