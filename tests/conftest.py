"""Isolation every test gets: the cache settings a command writes into the environment are undone after the test."""

import os

import pytest


@pytest.fixture(autouse=True)
def _cache_environment(monkeypatch):
    # ``--cache-dir`` and ``--no-cache`` set these for the run's worker processes (fmireach.fmu.cache);
    # a test that calls the CLI with them must not change the cache of the tests after it
    for name in ("FMIREACH_NO_CACHE", "FMIREACH_CACHE_DIR"):
        value = os.environ.get(name)
        monkeypatch.setenv(name, value if value is not None else "")
        if value is None:
            monkeypatch.delenv(name)
