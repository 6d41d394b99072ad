"""Cache of equation extraction and cross-check keyed by the FMU's content: unchanged FMUs skip both.

The key is the SHA-256 of the FMU file's bytes, the parameter overrides, the
cross-check region and number of points, and the fmireach version (a new
version may extract differently). It is computed from the bytes on every call,
so a changed FMU never matches an old entry; the bytes are hashed again after
a computation and the result is stored only if they did not change meanwhile.
Entries are pickles written through a temporary file and a rename (never half
written); an entry that cannot be read back as the expected pair is ignored and
rewritten. The cache directory is the user's own (``$FMIREACH_CACHE_DIR``, else
``$XDG_CACHE_HOME/fmireach``, else ``~/.cache/fmireach``): entries are trusted as
much as the user's own files. A cache that cannot be written never fails an
analysis; the result is then simply not stored.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
import tempfile
from pathlib import Path

import fmireach
from fmireach.errors import FMUError
from fmireach.fmu.extract import CrossCheckResult, ExtractedODE, cross_check, extract
from fmireach.fmu.extract.crosscheck import MIN_POINTS

#: Environment variable naming the cache directory.
ENV_CACHE_DIR = "FMIREACH_CACHE_DIR"
#: Environment variable that, when set to anything but "" or "0", disables the cache.
ENV_NO_CACHE = "FMIREACH_NO_CACHE"
#: Bumped when the layout of an entry changes.
_FORMAT = 1


def default_cache_dir() -> Path:
    """Return the user cache directory: $FMIREACH_CACHE_DIR, else $XDG_CACHE_HOME/fmireach, else ~/.cache/fmireach."""
    if os.environ.get(ENV_CACHE_DIR):
        return Path(os.environ[ENV_CACHE_DIR])
    if os.environ.get("XDG_CACHE_HOME"):
        return Path(os.environ["XDG_CACHE_HOME"]) / "fmireach"
    return Path.home() / ".cache" / "fmireach"


def content_hash(path) -> str:
    """Return the SHA-256 hex digest of the file's bytes; FMUError naming the file when it cannot be read."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise FMUError(f"{path}: cannot be read ({exc.strerror or exc}); expected an FMU file") from None
    return digest.hexdigest()


def cache_key(fmu_hash: str, parameters: dict | None, region: dict | None, points: int) -> str:
    """Return the entry key of an FMU content hash with these parameter overrides, region and points (hex SHA-256)."""
    params = sorted((str(k), float(v).hex()) for k, v in (parameters or {}).items())
    box = sorted((str(k), float(lo).hex(), float(hi).hex()) for k, (lo, hi) in (region or {}).items())
    text = repr((_FORMAT, fmireach.__version__, fmu_hash, params, box, int(points)))
    return hashlib.sha256(text.encode()).hexdigest()


def _load(entry: Path, key: str):
    """Return the cached (ode, check) pair of ``entry``, or None when absent or unreadable."""
    try:
        with open(entry, "rb") as fh:
            stored_key, ode, check = pickle.load(fh)
    except Exception:  # any damage (truncation, garbage, an old layout) means: recompute
        return None
    if stored_key != key or not isinstance(ode, ExtractedODE) or not isinstance(check, CrossCheckResult):
        return None
    return ode, check


def _store(entry: Path, key: str, ode: ExtractedODE, check: CrossCheckResult) -> None:
    """Return nothing; write the entry atomically, or nothing at all when the directory is not writable."""
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{entry.name}.", suffix=".tmp", dir=entry.parent)
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump((key, ode, check), fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, entry)
    except OSError:
        os.unlink(tmp)


def enabled_by_environment() -> bool:
    """Return False when ``$FMIREACH_NO_CACHE`` disables the cache."""
    return os.environ.get(ENV_NO_CACHE, "") in ("", "0")


def add_cache_arguments(parser) -> None:
    """Return nothing; add ``--cache-dir DIR`` and ``--no-cache`` to a command's parser."""
    parser.add_argument("--cache-dir", metavar="DIR", default=None,
                        help=f"cache of extracted equations (default: ${ENV_CACHE_DIR}, else the user cache directory)")
    parser.add_argument("--no-cache", action="store_true", dest="no_cache",
                        help="extract and cross-check again, without reading or writing the cache")


def apply_cache_arguments(args) -> None:
    """Return nothing; pass ``--cache-dir`` / ``--no-cache`` on through the environment.

    The environment reaches the worker processes that load the plant, so every
    process of a run uses the same cache setting.
    """
    if args.cache_dir is not None:
        os.environ[ENV_CACHE_DIR] = str(Path(args.cache_dir).resolve())
    if args.no_cache:
        os.environ[ENV_NO_CACHE] = "1"


def extract_cached(path, parameters: dict | None = None, region: dict | None = None, cache_dir=None,
                   enabled: bool | None = None, points: int = MIN_POINTS) -> tuple[ExtractedODE, CrossCheckResult]:
    """Return ``extract(path, parameters)`` and its ``cross_check``, from the cache when the FMU is unchanged.

    The check is ``cross_check(path, ode, region, points=points)``; ``cache_dir``
    None means ``default_cache_dir()``; ``enabled=False`` computes without
    reading or writing the cache (None: as ``$FMIREACH_NO_CACHE`` says). Errors
    (FMUError) are not cached.
    """
    if enabled is None:
        enabled = enabled_by_environment()
    if not enabled:
        ode = extract(path, parameters)
        return ode, cross_check(path, ode, region, points=points)
    fmu_hash = content_hash(path)
    key = cache_key(fmu_hash, parameters, region, points)
    entry = Path(cache_dir if cache_dir is not None else default_cache_dir()) / "extract" / f"{key}.pickle"
    cached = _load(entry, key)
    if cached is not None:
        ode, check = cached
        return dataclasses.replace(ode, path=str(path)), check
    ode = extract(path, parameters)
    check = cross_check(path, ode, region, points=points)
    if content_hash(path) == fmu_hash:
        _store(entry, key, ode, check)
    return ode, check
