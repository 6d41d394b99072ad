"""Name tokens: which texts are one name, how a written name finds the model description's, what a miss suggests."""

import pytest

from fmireach.expr.names import ambiguous, closest, hint, is_name, matches, normal, unquoted


@pytest.mark.parametrize("text", [
    "x", "_D_outputStateAlias_x", "damper.w_rel", "x[2]", "body.frame_a.r_0[1]", "fmi.AT[1,2]",
    "inlet[1].m_flow", "'damper.w_rel'", "'body.frame_a.r_0'[1]", "a.'b c'.d", r"'it\'s'", "y[ 0 ]", "é.x",
])
def test_one_name_token(text):
    assert is_name(text)


@pytest.mark.parametrize("text", [
    "", "2x", "a.", ".a", "a..b", "a . b", "x[]", "x[-1]", "x[1.5]", "x[1][2]", "x [1]", "''", "'a", "der(x)",
    "a b", "x[1,]",
])
def test_not_one_name_token(text):
    assert not is_name(text)


def test_indices_are_written_plainly():
    assert normal("y[ 0 ]") == "y[0]"
    assert normal("T[1 , 02]") == "T[1,2]"
    assert normal("'a[ 1 ]'[ 3 ].b") == "'a[ 1 ]'[3].b"  # inside quotes nothing is touched


def test_unquoting_reads_modelica_escapes():
    assert unquoted("'damper.w_rel'") == "damper.w_rel"
    assert unquoted("'body.frame_a.r_0'[1]") == "body.frame_a.r_0[1]"
    assert unquoted("a.'b c'.d") == "a.b c.d"
    assert unquoted(r"'it\'s \\ \n'") == "it's \\ \n"
    assert unquoted("not a name") == "not a name"


def test_exact_names_first_then_the_one_equal_unquoted():
    known = {"damper.w_rel", "x[2]", "'a.b'", "a.'b'", "'lone'"}
    assert matches("damper.w_rel", known) == ("damper.w_rel",)
    assert matches("'damper.w_rel'", known) == ("damper.w_rel",)
    assert matches("'damper'.w_rel", known) == ("damper.w_rel",)
    assert matches("x[ 2 ]", known) == ("x[2]",)
    assert matches("'x[2]'", known) == ("x[2]",)
    assert matches("lone", known) == ("'lone'",)  # the model description quotes it, the file does not
    assert matches("'a.b'", known) == ("'a.b'",)  # listed as written: no other reading
    assert matches("a.b", known) == ("'a.b'", "a.'b'")  # two readings: the caller refuses it
    assert matches("x[3]", known) == ()
    assert matches("a b", {"a b"}) == ("a b",)  # a flat-convention name is found as it is listed
    assert matches("'a b'", {"a b"}) == ("a b",)


def test_suggestions_offer_array_elements_then_whole_names_then_spellings():
    known = {"body.w_a[1]", "body.w_a[2]", "bodycylinder1.body.v", "omega", "theta"}
    assert closest("body.w_a", known) == ["body.w_a[1]", "body.w_a[2]"]
    assert closest("body.v", known) == ["bodycylinder1.body.v"]
    assert closest("thetta", known) == ["theta"]
    assert closest("x_leed", {"x_lead", "v_lead", "x_ego"}) == ["x_lead"]  # only the closest spellings
    assert closest("x[3]", {"x[1]", "x[2]", "y"}) == ["x[1]", "x[2]"]
    assert closest("'thetta'", known) == ["theta"]
    assert closest("zzz", known) == []


def test_hints_read_as_one_phrase():
    assert hint("thetta", {"theta", "omega"}) == "did you mean 'theta'?"
    assert hint("w", {"w[1]", "w[2]", "w[3]"}) == "did you mean 'w[1]', 'w[2]' or 'w[3]'?"
    assert hint("zzz", {"b", "a"}) == "expected one of a, b"
    assert hint("zzz", set()) == "expected one of (none)"
    many = {f"v{i:03d}" for i in range(30)}
    assert hint("zzz", many, "known names:") == ("known names: " + ", ".join(sorted(many)[:20]) + ", ... (30 in all)")
    assert ambiguous("a.b", ("'a.b'", "a.'b'")) == (
        "'a.b' may be any of \"'a.b'\", \"a.'b'\"; write the name exactly as the model description lists it")
