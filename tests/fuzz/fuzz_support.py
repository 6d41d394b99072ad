"""Shared pieces of the fuzz suites: data locations, a per-input time guard, the clean-error check, counts."""

from __future__ import annotations

import collections
import contextlib
import json
import math
import signal
from pathlib import Path

import pytest

from fmireach.errors import InputError

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
FMUS = REPO / "fmus"

#: Inputs tried per suite in this process, printed at the end of the run (conftest).
TRIED: collections.Counter = collections.Counter()

#: Seconds one fuzz input may take before it counts as a hang.
INPUT_SECONDS = 10


class Hang(AssertionError):
    """One fuzz input ran longer than its time guard."""


@contextlib.contextmanager
def guard(suite: str, seconds: int = INPUT_SECONDS):
    """Count one input of ``suite`` and fail it with ``Hang`` when it runs longer than ``seconds``."""
    TRIED[suite] += 1

    def alarm(signum, frame):
        raise Hang(f"{suite}: one input ran longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def check_clean(exc: BaseException, expected: type[InputError], *fragments: str) -> str:
    """Return the message of ``exc`` after asserting it is one clean ``expected`` error naming ``fragments``."""
    if not isinstance(exc, expected):
        raise exc
    message = str(exc)
    assert message.strip(), f"{type(exc).__name__} without a message"
    assert "\n" not in message, f"message of several lines: {message!r}"
    assert "Traceback" not in message, message
    for f in fragments:
        assert f in message, f"{f!r} not named in {message!r}"
    return message


def need(path: Path) -> Path:
    """Return ``path``, skipping the test cleanly when the data it names is absent."""
    if not path.exists():
        pytest.skip(f"{path.name} not found")
    return path


class Raw(str):
    """TOML text put into a document as it is (e.g. nesting deeper than a recursive writer goes)."""


def toml_value(v) -> str:
    """Return ``v`` (str, bool, int, float, list, dict, ``Raw``) as an inline TOML value."""
    if isinstance(v, Raw):
        return str(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_value(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def toml_document(doc: dict) -> str:
    """Return the TOML text of ``doc``: one ``key = inline value`` line per top-level key."""
    return "".join(f"{toml_value(str(k))} = {toml_value(v)}\n" for k, v in doc.items())
