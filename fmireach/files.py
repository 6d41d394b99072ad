"""Writing output files atomically: a temporary file in the same directory, then a rename.

An interrupted run never leaves a half-written report, summary or JUnit file:
readers see the old file or the new one, nothing in between.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from fmireach.errors import InputError


def write_atomically(path, data: bytes | str, option: str) -> None:
    """Return nothing; write ``data`` to ``path`` through a temporary file and ``os.replace``.

    ``option`` names the command-line option that gave the path (``--report``),
    so that an unwritable path is an ``InputError`` the user can act on.
    """
    path = Path(path)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    directory = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot be written ({exc.strerror or exc}); "
                         "expected a path in an existing, writable directory") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
        os.replace(tmp, path)
    except OSError as exc:
        os.unlink(tmp)
        raise InputError(f"{option} {path}: cannot be written ({exc.strerror or exc})") from None
    except BaseException:  # Ctrl-C while writing: no temporary file left behind either
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
