"""Arguments that several commands share: the cache of extractions and networks, the Rerun recording."""

from __future__ import annotations

import os
from pathlib import Path

from fmireach.cache import ENV_CACHE_DIR, ENV_NO_CACHE
from fmireach.record import add_rerun_argument

__all__ = ["add_cache_arguments", "add_rerun_argument", "apply_cache_arguments"]


def add_cache_arguments(parser) -> None:
    """Return nothing; add ``--cache-dir DIR`` and ``--no-cache`` to a command's parser."""
    parser.add_argument("--cache-dir", metavar="DIR", default=None,
                        help=f"cache of extracted equations and read networks (default: ${ENV_CACHE_DIR}, "
                             "else the user cache directory)")
    parser.add_argument("--no-cache", action="store_true", dest="no_cache",
                        help="recompute what the cache would serve (extraction and cross-check, the read network) "
                             "without reading or writing it")


def apply_cache_arguments(args) -> None:
    """Return nothing; pass ``--cache-dir`` / ``--no-cache`` on through the environment.

    The environment reaches the worker processes that load the plant, so every
    process of a run uses the same cache setting.
    """
    if args.cache_dir is not None:
        os.environ[ENV_CACHE_DIR] = str(Path(args.cache_dir).resolve())
    if args.no_cache:
        os.environ[ENV_NO_CACHE] = "1"
