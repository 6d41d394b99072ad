"""Tokens of the Modelica subset: the token kinds, Modelica's keywords, string literals, file:line:col errors."""

from __future__ import annotations

import re
from dataclasses import dataclass

from fmireach.errors import InputError

KEYWORDS = {
    "algorithm", "and", "annotation", "block", "break", "class", "connect", "connector", "constant",
    "constrainedby", "der", "discrete", "each", "else", "elseif", "elsewhen", "encapsulated", "end", "enumeration",
    "equation", "expandable", "extends", "external", "false", "final", "flow", "for", "function", "if", "import",
    "impure", "in", "initial", "inner", "input", "loop", "model", "not", "operator", "or", "outer", "output",
    "package", "parameter", "partial", "protected", "public", "pure", "record", "redeclare", "replaceable",
    "return", "stream", "then", "true", "type", "when", "while", "within",
}

_TOKEN = re.compile(
    r"(?P<space>[ \t\r\n]+)|(?P<line_comment>//[^\n]*)|(?P<block_comment>/\*.*?\*/)"
    r"|(?P<number>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<quoted>'(?:[^'\\]|\\.)*')|(?P<string>\"(?:[^\"\\]|\\.)*\")"
    r"|(?P<symbol>:=|==|<>|<=|>=|\.[+\-*/^]|[(){}\[\],;.:=<>+\-*/^])",
    re.DOTALL,
)

# Modelica string escapes (\" \\ \n ...); any other escaped character stands for itself.
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}


@dataclass(frozen=True)
class Token:
    """One token: ``kind`` is a group name of ``_TOKEN`` (number, name, quoted, string, symbol) or eof."""

    kind: str
    text: str
    line: int
    col: int


def tokenize(text: str, source: str) -> list[Token]:
    """Return the tokens of ``text``, comments and spaces left out, an ``eof`` token last; errors name file:line:col."""
    tokens = []
    pos, line, line_start = 0, 1, 0
    while pos < len(text):
        if text.startswith("/*", pos) and text.find("*/", pos + 2) < 0:
            raise expected_at(source, line, pos - line_start + 1, "an end of comment '*/'", "end of file")
        match = _TOKEN.match(text, pos)
        if match is None:
            raise expected_at(source, line, pos - line_start + 1,
                              "a name, a number, a string or a Modelica operator", repr(text[pos]))
        kind = match.lastgroup
        if kind not in ("space", "line_comment", "block_comment"):
            tokens.append(Token(kind, match.group(), line, pos - line_start + 1))
        newlines = match.group().count("\n")
        if newlines:
            line += newlines
            line_start = match.start() + match.group().rindex("\n") + 1
        pos = match.end()
    tokens.append(Token("eof", "", line, pos - line_start + 1))
    return tokens


def string_value(token: Token) -> str:
    """Return the text of a string token, quotes removed and escapes decoded."""
    return _ESCAPE.sub(lambda m: _ESCAPES.get(m.group(1), m.group(1)), token.text[1:-1])


def expected_at(source: str, line: int, col: int, expected: str, found: str) -> InputError:
    """Return the error ``source:line:col: expected ..., found ...``."""
    return InputError(f"{source}:{line}:{col}: expected {expected}, found {found}")


def error_at(source: str, token: Token, message: str) -> InputError:
    """Return the error ``source:line:col: message`` at ``token``."""
    return InputError(f"{source}:{token.line}:{token.col}: {message}")
