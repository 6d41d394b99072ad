"""Cache of equation extraction, cross-check and compiled binaries keyed by the FMU's content: unchanged FMUs skip them.

The key is the SHA-256 of the FMU file's bytes, the parameter overrides, the
cross-check region and number of points, the fmireach version and the digest
of the extractor's own sources (``EXTRACTOR_SOURCES``: changed extraction code
never reads an entry an older one wrote). It is computed from the bytes on every call,
so a changed FMU never matches an old entry; the bytes are hashed again after
a computation and the result is stored only if they did not change meanwhile.
Entries live in the ``extract`` folder of the store :mod:`fmireach.cache`
(atomic writes, the user's own directory, an unwritable directory never fails
an analysis); an entry that cannot be read back as the expected pair is ignored
and rewritten. The binary compiled here for an FMU that ships none for this
platform (:mod:`fmireach.fmu.build`) is kept the same way, in the ``binary``
folder, keyed by the FMU's bytes, the compiler flags, the fmireach version and the same sources.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path
from typing import Callable

from fmireach.cache import (ENV_CACHE_DIR, ENV_NO_CACHE, default_cache_dir, enabled_by_environment, entry_path,
                            file_digest, read_entry, source_digest, write_entry)
from fmireach.errors import FMUError
from fmireach.fmu.extract import CrossCheckResult, ExtractedODE, cross_check, extract
from fmireach.fmu.extract.crosscheck import MIN_POINTS
from fmireach.version import __version__

__all__ = ["ENV_CACHE_DIR", "ENV_NO_CACHE", "cache_key", "compiled_binary", "content_hash", "default_cache_dir",
           "enabled_by_environment", "extract_cached"]

#: Bumped when the layout of an entry changes.
_FORMAT = 2
#: The code an entry's extraction, cross-check and compiled binary come from (``fmireach.cache.source_digest``):
#: the FMU readers, extraction with its C headers and gate, the build, the expressions they build and evaluate
#: (with the arithmetic of their evaluation)
#: (tests/fmu/test_cache.py checks that the list is closed under their imports from fmireach).
EXTRACTOR_SOURCES = ("fmu/extract", "fmu/__init__.py", "fmu/archive.py", "fmu/model_description.py", "fmu/build.py",
                     "fmu/sandbox.py", "fmu/cache.py", "expr", "arith", "cache.py", "errors.py", "version.py")


def content_hash(path) -> str:
    """Return the SHA-256 hex digest of the file's bytes; FMUError naming the file when it cannot be read."""
    try:
        return file_digest(path)
    except OSError as exc:
        raise FMUError(f"{path}: cannot be read ({exc.strerror or exc}); expected an FMU file") from None


def cache_key(fmu_hash: str, parameters: dict | None, region: dict | None, points: int) -> str:
    """Return the entry key of an FMU content hash with these parameter overrides, region and points (hex SHA-256)."""
    params = sorted((str(k), float(v).hex()) for k, v in (parameters or {}).items())
    box = sorted((str(k), float(lo).hex(), float(hi).hex()) for k, (lo, hi) in (region or {}).items())
    text = repr((_FORMAT, __version__, source_digest(EXTRACTOR_SOURCES), fmu_hash, params, box, int(points)))
    return hashlib.sha256(text.encode()).hexdigest()


def _load(entry: Path, key: str):
    """Return the cached (ode, check) pair of ``entry``, or None when absent, unreadable or not such a pair."""
    parts = read_entry(entry, key, 2)
    if parts is None or not isinstance(parts[0], ExtractedODE) or not isinstance(parts[1], CrossCheckResult):
        return None
    return parts


def extract_cached(path, parameters: dict | None = None, region: dict | None = None, cache_dir=None,
                   enabled: bool | None = None, points: int = MIN_POINTS) -> tuple[ExtractedODE, CrossCheckResult]:
    """Return ``extract(path, parameters)`` and its ``cross_check``, from the cache when the FMU is unchanged.

    The check is ``cross_check(path, ode, region, points=points)`` (a binary it
    compiles is cached alike); ``cache_dir``
    None means ``default_cache_dir()``; ``enabled=False`` computes without
    reading or writing the cache (None: as ``$FMIREACH_NO_CACHE`` says). Errors
    (FMUError) are not cached.
    """
    if enabled is None:
        enabled = enabled_by_environment()
    if not enabled:
        ode = extract(path, parameters)
        return ode, cross_check(path, ode, region, points=points, cache_dir=cache_dir, cache_enabled=False)
    fmu_hash = content_hash(path)
    key = cache_key(fmu_hash, parameters, region, points)
    entry = entry_path(cache_dir, "extract", key)
    cached = _load(entry, key)
    if cached is not None:
        ode, check = cached
        return dataclasses.replace(ode, path=str(path)), check
    ode = extract(path, parameters)
    check = cross_check(path, ode, region, points=points, cache_dir=cache_dir, cache_enabled=True)
    if content_hash(path) == fmu_hash:
        write_entry(entry, key, ode, check)
    return ode, check


def compiled_binary(path, build: Callable[[], bytes], variant: str, cache_dir=None,
                    enabled: bool | None = None) -> bytes:
    """Return the binary ``build()`` compiles from the FMU's sources (bytes), from the cache when the FMU is unchanged.

    ``variant`` names how ``build`` compiles (its flags): another variant is
    another entry. ``cache_dir`` and ``enabled`` as in ``extract_cached``;
    errors (FMUError) are not cached.
    """
    if enabled is None:
        enabled = enabled_by_environment()
    if not enabled:
        return build()
    fmu_hash = content_hash(path)
    key = hashlib.sha256(repr((_FORMAT, __version__, source_digest(EXTRACTOR_SOURCES), "binary", fmu_hash,
                               variant)).encode()).hexdigest()
    entry = entry_path(cache_dir, "binary", key)
    parts = read_entry(entry, key, 1)
    if parts is not None and isinstance(parts[0], bytes):
        return parts[0]
    data = build()
    if content_hash(path) == fmu_hash:
        write_entry(entry, key, data)
    return data
