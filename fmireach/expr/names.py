"""Variable names as problem files write them, and which variable of an FMU a written name denotes.

A name is one token (docs/reference.md#names): segments joined by dots, without spaces, each an
identifier (``damper``, ``_D_outputAlias_v``) or a quoted Modelica identifier (``'damper.w_rel'``,
escapes as in Modelica), each optionally followed by integer indices (``r_0[1]``, ``T[1,2]``). This
is the FMI structured naming convention, so every name a model description lists in it is one
token: ``damper.w_rel``, ``body.frame_a.r_0[1]``, ``inlet[1].m_flow``. There is no indexing
operator: ``x[2]`` is the name of an array element, never an operation on ``x``.

A written name denotes the variable the model description lists under exactly that name, else the
one whose name is the same once every quoted segment is unquoted (``'damper.w_rel'`` and
``damper.w_rel``, ``'r_0'[1]`` and ``r_0[1]``: a flat Modelica model spells a component's
variables that way), when exactly one is.
"""

from __future__ import annotations

import difflib
import re
from typing import Collection

_QUOTED = r"'(?:[^'\\\r\n]|\\.)+'"
_SEGMENT = rf"(?:[^\W\d]\w*|{_QUOTED})(?:\[[ \t]*\d+(?:[ \t]*,[ \t]*\d+)*[ \t]*\])?"
#: One name token; matched where a token may start (``_scan`` keeps numbers and strings out of it).
NAME = re.compile(rf"{_SEGMENT}(?:\.{_SEGMENT})*")
_PART = re.compile(rf"(?P<ident>[^\W\d]\w*|{_QUOTED})(?:\[(?P<index>[^\]]*)\])?\.?")
# Modelica's string escapes; any other escaped character stands for itself (\' \" \? \\).
_ESCAPES = {"a": "\a", "b": "\b", "f": "\f", "n": "\n", "r": "\r", "t": "\t", "v": "\v"}
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
#: Names listed in a message when no known name is close to the one written.
_LISTED = 20


def is_name(text: str) -> bool:
    """Return whether ``text`` is one name token (exact)."""
    return NAME.fullmatch(text) is not None


def _parts(token: str) -> list[tuple[str, str | None]]:
    """Return the (identifier, index text or None) segments of the name token ``token``."""
    parts, pos = [], 0
    while pos < len(token):
        m = _PART.match(token, pos)
        parts.append((m.group("ident"), m.group("index")))
        pos = m.end()
    return parts


def _join(parts: list[tuple[str, str | None]]) -> str:
    return ".".join(ident + ("" if index is None else "[" + ",".join(str(int(i)) for i in index.split(",")) + "]")
                    for ident, index in parts)


def normal(token: str) -> str:
    """Return the name token ``token`` with its indices written plainly (``x[ 1, 2 ]`` is ``x[1,2]``)."""
    return _join(_parts(token))


def unquoted(name: str) -> str:
    """Return ``name`` with every quoted segment replaced by its text (escapes read); other texts unchanged."""
    if not is_name(name):
        return name
    return _join([(_ESCAPE.sub(lambda m: _ESCAPES.get(m.group(1), m.group(1)), ident[1:-1])
                   if ident.startswith("'") else ident, index) for ident, index in _parts(name)])


def matches(written: str, known: Collection[str]) -> tuple[str, ...]:
    """Return the names of ``known`` that ``written`` denotes: itself when listed, else those equal unquoted."""
    if written in known:
        return (written,)
    if not is_name(written):
        return ()
    plain = unquoted(normal(written))
    # a name without quotes is its own unquoted form: only the quoted ones need reading
    found = {plain} if plain in known else set()
    found.update(k for k in known if "'" in k and unquoted(k) == plain)
    return tuple(sorted(found))


def closest(written: str, known: Collection[str], n: int = 3) -> list[str]:
    """Return up to ``n`` names of ``known`` a user writing ``written`` may have meant, best first.

    The elements of an array written without index (``w_a`` for ``w_a[1]``), the names ending in
    the one written (``body.v`` for ``bodycylinder1.body.v``), then the closest by spelling (those
    equally close: ``x[1]`` and ``x[2]`` for ``x[3]``).
    """
    plain = unquoted(written)
    by_plain = {unquoted(k): k for k in sorted(known)}
    found = [k for p, k in by_plain.items() if p.startswith(plain + "[")]
    found += [k for p, k in by_plain.items() if p.endswith("." + plain)]
    spelled = difflib.get_close_matches(plain, list(by_plain), n=n)
    ratios = [difflib.SequenceMatcher(None, p, plain).ratio() for p in spelled]
    found += sorted(by_plain[p] for p, r in zip(spelled, ratios) if r == ratios[0])
    return list(dict.fromkeys(found))[:n]


def hint(written: str, known: Collection[str], listing: str = "expected one of") -> str:
    """Return the end of a message about the unknown name ``written``: the closest names, or the known ones."""
    close = closest(written, known)
    if close:
        quoted = [repr(c) for c in close]
        return f"did you mean {quoted[0] if len(quoted) == 1 else ', '.join(quoted[:-1]) + ' or ' + quoted[-1]}?"
    ordered = sorted(known)
    if not ordered:
        return f"{listing} (none)"
    more = f", ... ({len(ordered)} in all)" if len(ordered) > _LISTED else ""
    return f"{listing} {', '.join(ordered[:_LISTED])}{more}"


def ambiguous(written: str, found: tuple[str, ...]) -> str:
    """Return the message for a name that denotes several variables."""
    return (f"{written!r} may be any of {', '.join(repr(f) for f in found)}; "
            "write the name exactly as the model description lists it")
