"""A store of results that depend only on a file's bytes, in the user's cache directory.

Each entry is a pickle of the tuple ``(key, *parts)`` named by its key, written through a
temporary file and a rename (never half written); an entry that cannot be read
back, or that holds another key, is treated as absent. The directory is the
user's own (``$FMIREACH_CACHE_DIR``, else ``$XDG_CACHE_HOME/fmireach``, else
``~/.cache/fmireach``): entries are trusted as much as the user's own files. A
store that cannot be written never fails an analysis; the value is then simply
not kept. Callers hash the file's bytes on every call (:func:`file_digest`), so
a changed file never matches an old entry.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import tempfile
from pathlib import Path

#: Environment variable naming the cache directory.
ENV_CACHE_DIR = "FMIREACH_CACHE_DIR"
#: Environment variable that, when set to anything but "" or "0", disables the cache.
ENV_NO_CACHE = "FMIREACH_NO_CACHE"


def default_cache_dir() -> Path:
    """Return the user cache directory: $FMIREACH_CACHE_DIR, else $XDG_CACHE_HOME/fmireach, else ~/.cache/fmireach."""
    if os.environ.get(ENV_CACHE_DIR):
        return Path(os.environ[ENV_CACHE_DIR])
    if os.environ.get("XDG_CACHE_HOME"):
        return Path(os.environ["XDG_CACHE_HOME"]) / "fmireach"
    return Path.home() / ".cache" / "fmireach"


def enabled_by_environment() -> bool:
    """Return False when ``$FMIREACH_NO_CACHE`` disables the cache."""
    return os.environ.get(ENV_NO_CACHE, "") in ("", "0")


def file_digest(path) -> str:
    """Return the SHA-256 hex digest of the file's bytes; OSError when it cannot be read."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def source_digest(names: tuple[str, ...]) -> str:
    """Return the SHA-256 of fmireach's own files ``names`` (paths under the package; a folder: every file in it but
    bytecode), names and bytes: the code whose output an entry holds, so that changed code never reads an old entry."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in names:
        path = root / name
        files = sorted(f for f in path.rglob("*") if f.is_file() and f.suffix != ".pyc") if path.is_dir() else [path]
        for f in files:
            digest.update(f.relative_to(root).as_posix().encode() + b"\0")
            digest.update(f.read_bytes())
    return digest.hexdigest()


def entry_path(cache_dir, kind: str, key: str) -> Path:
    """Return the file of entry ``key`` among the entries of ``kind`` (``cache_dir`` None: the default directory)."""
    return Path(cache_dir if cache_dir is not None else default_cache_dir()) / kind / f"{key}.pickle"


def read_entry(entry: Path, key: str, n_parts: int) -> tuple | None:
    """Return the ``n_parts`` parts stored in ``entry`` under ``key``, or None when absent, unreadable or of another key."""
    try:
        with open(entry, "rb") as fh:
            stored = pickle.load(fh)
    except Exception:  # any damage (truncation, garbage, an old layout) means: recompute
        return None
    if not isinstance(stored, tuple) or len(stored) != n_parts + 1 or stored[0] != key:
        return None
    return stored[1:]


def write_entry(entry: Path, key: str, *parts) -> None:
    """Return nothing; write ``(key, *parts)`` to ``entry`` atomically, or nothing when the directory is not writable."""
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{entry.name}.", suffix=".tmp", dir=entry.parent)
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump((key, *parts), fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, entry)
    except OSError:
        os.unlink(tmp)
