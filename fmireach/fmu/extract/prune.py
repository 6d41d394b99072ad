"""Function bodies the interpreter cannot reach, emptied in preprocessed C before it is parsed.

An exported model's translation unit carries its whole runtime (Dymola's
``dsmodel.c``: some 1,450 function bodies, of which the model reaches about
150), and parsing dominates extraction. The interpreter only runs a function
it reaches by name: a call, a function pointer taken in code or in a global
initialiser, an entry point the layout adapter calls. So the body of every
definition whose name occurs in no kept text is emptied (``{...}`` becomes
``{"name";}``), to a fixed point from the roots: the adapter's entry points and
the identifiers of file-scope text that can reach a function (initialisers,
array sizes, enumerators, anything in braces not known to be a struct body).
Prototypes, typedefs, struct members and the declarators of definitions reach
nothing.

Only bodies change: every declaration, definition and type is parsed as
written, so the program's name tables are those of the full text. Each emptied
body names its function, so the parse confirms the name the scan took; the
interpreter refuses to run an emptied body (``PrunedFunction``), upon which
``extract`` parses the full text. A missing root costs time, never a result.

The scan is conservative: a file-scope brace that is not certainly a function
body (K&R parameter declarations, attributes left in, a declarator whose name
is not the identifier right before its parameter list) is kept, its
identifiers roots; a text whose braces or parentheses do not balance is kept
whole. An emptied body keeps the newlines and line markers of the body and the
length of its last line, so every other node has the coordinates (line and
column) it has in the full text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from pycparser import c_ast

from fmireach.errors import FmireachError

#: What the file-scope scan stops at: literals and directive lines (skipped whole), compound assignment
#: and comparison operators (not an initialiser's ``=``), and the punctuation that delimits declarations.
_TOKEN = re.compile(r'"(?:[^"\\\n]|\\.)*"|\'(?:[^\'\\\n]|\\.)*\'|^[ \t]*#[^\n]*|[=!<>+\-*/%&|^]=|[{}()\[\];=]',
                    re.MULTILINE)
#: Identifiers, with literals, numbers (``1e5`` holds no identifier) and directive lines matched to be skipped.
_IDENTIFIER = re.compile(r'"(?:[^"\\\n]|\\.)*"|\'(?:[^\'\\\n]|\\.)*\'|^[ \t]*#[^\n]*|\.?\d[\w.]*|([A-Za-z_$][\w$]*)',
                         re.MULTILINE)
#: What matters inside braces: literals and directive lines (skipped whole) and the braces themselves.
_INNER = re.compile(r'"(?:[^"\\\n]|\\.)*"|\'(?:[^\'\\\n]|\\.)*\'|^[ \t]*#[^\n]*|[{}]', re.MULTILINE)
_BRACKETS = re.compile(r"\[[^\]]*\]")
_DIRECTIVE = re.compile(r"^[ \t]*#[^\n]*", re.MULTILINE)
_LINE_MARKER = re.compile(r'# \d+ "')
_TAG = re.compile(r"\b(?:struct|union)(?:\s+[A-Za-z_$][\w$]*)?\s*$")
_DECLARATOR_NAME = re.compile(r"(?<![\w$])([A-Za-z_$][\w$]*)\s*$")
#: Words that can stand before a parenthesis at file scope without naming a function.
_NOT_NAMES = frozenset("""
    auto break case char const continue default do double else enum extern float for goto if inline int long
    register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while
    _Alignas _Alignof _Atomic _Bool _Complex _Generic _Imaginary _Noreturn _Pragma _Static_assert _Thread_local
    __attribute __attribute__ __declspec __asm __asm__ asm __extension__ __inline __inline__ __typeof__ typeof
    """.split())


class PrunedFunction(FmireachError):
    """A function whose body was left out as unreachable is called after all: the full text must be parsed.

    Not an ``FMUError``, so that no handler of refusals takes it for one;
    ``extract`` catches it and interprets the full parse instead.
    """

    def __init__(self, name: str, where: str):
        super().__init__(f"{name} is called at {where}, but its body was left out of the parse as unreachable; "
                         "parse the sources without pruning")
        self.name = name


@dataclass
class _Scan:
    """File-scope structure of one preprocessed text: its function bodies and what its other text names."""

    #: (name, start of the body's ``{``, end after its ``}``) of every certain file-scope function definition.
    definitions: list[tuple[str, int, int]] = field(default_factory=list)
    #: Identifiers of file-scope text outside those bodies that can reach a function (``scan``).
    names: set[str] = field(default_factory=set)


def identifiers(text: str) -> set[str]:
    """Return the identifiers of C ``text``, outside string and character literals and directive lines."""
    return {m for m in _IDENTIFIER.findall(text) if m}


def _function_name(text: str, start: int, open_paren: int, close_paren: int, brace: int) -> str | None:
    """Return the name of the definition whose parameter list spans the parentheses before ``brace``, or None."""
    if _DIRECTIVE.sub("", text[close_paren + 1:brace]).strip():
        return None
    head = _DIRECTIVE.sub("", text[start:open_paren])
    match = _DECLARATOR_NAME.search(head)
    if match is None or match.group(1) in _NOT_NAMES:
        return None
    return match.group(1)


def scan(text: str) -> _Scan | None:
    """Return the file-scope function definitions of preprocessed ``text`` and its other names; None if unbalanced.

    Names of file-scope text are those that can reach a function: initialisers
    (from the first ``=`` of a declaration to its ``;``), array sizes, and the
    content of braces that are neither a function body, nor a struct or union
    body, nor an initialiser (enumerators, K&R function bodies, anything unknown).
    """
    result = _Scan()
    parens: list[int] = []
    last_open = last_close = -1
    start = 0  # of the current file-scope declaration
    initialiser = -1  # where its first '=' is, if any
    braced = False  # whether it has had a brace before
    at = 0
    while (m := _TOKEN.search(text, at)) is not None:
        token, at = m.group(), m.end()
        if token == ";":
            result.names |= _bracketed(text[start:m.start()])
            if initialiser >= 0:
                result.names |= identifiers(text[initialiser:m.start()])
            start, initialiser, braced, parens = at, -1, False, []
        elif token == "=":
            initialiser = m.start() if initialiser < 0 else initialiser
        elif token == "(":
            parens.append(m.start())
        elif token == ")":
            if not parens:
                return None
            last_open, last_close = parens.pop(), m.start()
        elif token == "{":
            brace = m.start()
            at = _closing(text, brace)
            if at < 0:
                return None
            head = _DIRECTIVE.sub("", text[start:brace])
            name = None
            if initialiser < 0 and not braced and not parens and last_close > start:
                name = _function_name(text, start, last_open, last_close, brace)
            if name is not None:
                result.definitions.append((name, brace, at))
                result.names |= _bracketed(text[start:brace])
            elif initialiser < 0 and not _TAG.search(head):
                # enumerators, a K&R function body, anything unknown (a struct body reaches nothing)
                result.names |= identifiers(text[brace:at])
            braced = True
            # a body ends its declaration: after a ')' (a definition whose name is not certain) or right
            # after a ';' (a K&R definition)
            if name is not None or (initialiser < 0 and (not head.strip() or head.rstrip().endswith(")"))):
                start, initialiser, braced = at, -1, False
        elif token == "}":
            return None
    if parens:
        return None
    result.names |= identifiers(text[start:])
    return result


def _closing(text: str, brace: int) -> int:
    """Return the position after the ``}`` that closes the brace at ``brace``, or -1."""
    depth = 0
    for m in _INNER.finditer(text, brace):
        token = m.group()
        if token == "{":
            depth += 1
        elif token == "}":
            depth -= 1
            if not depth:
                return m.end()
    return -1


def _bracketed(text: str) -> set[str]:
    """Return the identifiers inside the brackets of ``text`` (array sizes, which the interpreter evaluates)."""
    return set().union(*(identifiers(b) for b in _BRACKETS.findall(text)))


def stub(name: str) -> str:
    """Return the body an emptied definition of ``name`` is parsed with: one statement, the string ``"name"``.

    The parse then tells which function each emptied body belongs to (``stubbed``).
    """
    return '{"%s";}' % name


def _stub(name: str, body: str) -> str | None:
    """Return ``stub(name)`` laid out as ``body`` (its newlines, line markers and last line's length); None if longer.

    Every token after it then has the line and column it has after ``body``.
    """
    lines = body.split("\n")
    if len(lines) == 1:
        return None if len(body) < len(stub(name)) else stub(name)[:-1] + " " * (len(body) - len(stub(name))) + "}"
    middle = [line if _LINE_MARKER.match(line) else "" for line in lines[1:-1]]
    return "\n".join([stub(name)[:-1], *middle, " " * (len(lines[-1]) - 1) + "}"])


def stubbed(body: c_ast.Compound) -> str | None:
    """Return the name an emptied body was written for, or None if it is not one."""
    items = body.block_items or []
    if len(items) != 1 or not isinstance(items[0], c_ast.Constant) or items[0].type != "string":
        return None
    return items[0].value[1:-1]


def prune(texts: list[str], roots: set[str]) -> tuple[list[str], list[set[str]]]:
    """Return ``texts`` with the bodies of functions unreachable from ``roots`` emptied, and the names emptied per text.

    Reachability is over all texts at once (the units are linked: a call in one
    reaches a definition in another); a definition is kept when its name is
    reached, wherever it is. An emptied body is ``stub(name)``; a name with a
    one-line body too short for it is kept.
    """
    scans = [scan(t) for t in texts]
    bodies: dict[str, list[tuple[int, int, int]]] = {}
    reached = set(roots)
    for i, (text, s) in enumerate(zip(texts, scans)):
        if s is None:
            reached |= identifiers(text)
            continue
        reached |= s.names
        for name, begin, end in s.definitions:
            bodies.setdefault(name, []).append((i, begin, end))
            if _stub(name, text[begin:end]) is None:
                reached.add(name)
    pending = [n for n in reached if n in bodies]
    while pending:
        for i, begin, end in bodies[pending.pop()]:
            new = identifiers(texts[i][begin:end]) - reached
            reached |= new
            pending += [n for n in new if n in bodies]
    cuts: list[list[tuple[int, int, str]]] = [[] for _ in texts]
    left_out: list[set[str]] = [set() for _ in texts]
    for name, places in bodies.items():
        if name not in reached:
            for i, begin, end in places:
                cuts[i].append((begin, end, name))
                left_out[i].add(name)
    pruned = []
    for text, spans in zip(texts, cuts):
        out, at = [], 0
        for begin, end, name in sorted(spans):
            out += [text[at:begin], _stub(name, text[begin:end])]
            at = end
        out.append(text[at:])
        pruned.append("".join(out))
    return pruned, left_out
