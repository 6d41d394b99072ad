"""The table functions of the subset: 1-D tables with literal data, as Modelica functions a model declares.

A ``Modelica.Blocks.Tables.CombiTable1Ds`` component is a library block, too
much for a flat subset; a model instead declares one of the functions below
(copied in as written, among its declarations) and calls it in an equation,
``fmireach_table1d(h, {0, 0.5, 1}, {0, 0.4, 0.6})``. Any Modelica tool runs the
function's algorithm; the exporter checks the declaration token for token (doc
strings and comments aside) and writes the same breakpoint search and formula
in C, so both compute the same doubles: the segment ``i`` is the last one with
``x[i] <= u`` (the first below ``x[1]``, the last above ``x[end]``), the value
``y[i] + (y[i + 1] - y[i])*(u - x[i])/(x[i + 1] - x[i])`` in that order;
``fmireach_table1d_hold`` gives the end values outside ``[x[1], x[end]]``.
"""

from __future__ import annotations

from fmireach.fmu.modelica.lexer import Token, error_at, tokenize

#: The table function with linear extrapolation from the end segments.
LINEAR = "fmireach_table1d"
#: The table function that holds the end values outside the breakpoints.
HOLD = "fmireach_table1d_hold"

_SEARCH = """\
    while i < size(x, 1) - 1 and u >= x[i + 1] loop
      i := i + 1;
    end while;
    v := y[i] + (y[i + 1] - y[i])*(u - x[i])/(x[i + 1] - x[i]);"""

_HEAD = """\
    input Real u "where the table is read";
    input Real x[:] "breakpoints, strictly increasing";
    input Real y[size(x, 1)] "values at the breakpoints";
    output Real v "the interpolated value";
  protected
    Integer i = 1 "the segment, from x[i] to x[i + 1]";
  algorithm"""

#: The declarations a model copies in, by function name (docs/modelica.md shows them).
DEFINITIONS = {
    LINEAR: f"""\
  function {LINEAR} "1-D table: linear interpolation, linear extrapolation from the end segments"
{_HEAD}
{_SEARCH}
  end {LINEAR};
""",
    HOLD: f"""\
  function {HOLD} "1-D table: linear interpolation, the end values held outside the breakpoints"
{_HEAD}
    if u < x[1] then
      v := y[1];
    elseif u > x[size(x, 1)] then
      v := y[size(x, 1)];
    else
  {_SEARCH.replace(chr(10), chr(10) + '  ')}
    end if;
  end {HOLD};
""",
}

_OTHER = (f"functions are not in the subset, except the table functions {LINEAR} and {HOLD} of docs/modelica.md, "
          "copied in as written: write the function's body into the equations")


def _significant(tokens: list[Token]) -> list[Token]:
    return [t for t in tokens if t.kind != "string"]


_CANONICAL = {name: _significant(tokenize(text, name))[:-1] for name, text in DEFINITIONS.items()}


def read_definition(tokens: list[Token], pos: int, source: str) -> tuple[str, int]:
    """Return the table function declared at ``tokens[pos]`` (``function``) and the position after it.

    InputError, at the first token that differs from ``DEFINITIONS``, when it
    is another function or not written as there.
    """
    name = tokens[pos + 1] if pos + 1 < len(tokens) else tokens[pos]
    canonical = _CANONICAL.get(name.text)
    if canonical is None:
        raise error_at(source, tokens[pos], _OTHER)
    for want in canonical:
        while tokens[pos].kind == "string":
            pos += 1
        got = tokens[pos]
        if (got.kind, got.text) != (want.kind, want.text):
            found = "end of file" if got.kind == "eof" else repr(got.text)
            raise error_at(source, got, f"function {name.text} differs from its definition in docs/modelica.md: "
                                        f"expected {want.text!r}, found {found}; copy the definition in as written")
        pos += 1
    return name.text, pos
