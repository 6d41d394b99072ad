"""Extraction cache: served only for the same FMU bytes, parameters, region, points and version; damage is repaired."""

from __future__ import annotations

import pickle
import shutil
import statistics
import time
import zipfile
from pathlib import Path

import pytest

import fmireach
from fmireach.fmu import cache
from fmireach.fmu.export import export_file
from fmireach.fmu.extract import cross_check, extract

FMUS = Path(__file__).parents[2] / "fmus"
PENDULUM = FMUS / "SinglePendulum.fmu"

pytestmark = pytest.mark.skipif(not PENDULUM.is_file(), reason="fmus/SinglePendulum.fmu is not in the tree")


@pytest.fixture
def counted(monkeypatch):
    """Return a list that grows by one FMU path per real extraction done through the cache."""
    calls = []

    def counting(path, parameters=None):
        calls.append(Path(path))
        return extract(path, parameters)

    monkeypatch.setattr(cache, "extract", counting)
    return calls


def _same(a, b) -> None:
    assert a.states == b.states and a.inputs == b.inputs and a.parameters == b.parameters
    assert {s: e.to_string() for s, e in a.derivatives.items()} == {s: e.to_string() for s, e in b.derivatives.items()}
    assert a.side_conditions == b.side_conditions and a.constraints == b.constraints


def test_second_call_is_served_from_the_cache_and_equals_a_fresh_extraction(tmp_path, counted):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    first, check1 = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    second, check2 = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert counted == [fmu]
    assert check1 == check2 and check2.passed
    _same(first, second)
    _same(second, extract(fmu))
    assert all(second.derivatives[s] is first.derivatives[s] for s in first.states)  # hash-consed on load


def test_an_identical_copy_elsewhere_hits_and_reports_its_own_path(tmp_path, counted):
    a, b = tmp_path / "a.fmu", tmp_path / "b" / "P.fmu"
    b.parent.mkdir()
    shutil.copy(PENDULUM, a)
    shutil.copy(PENDULUM, b)
    cache.extract_cached(a, cache_dir=tmp_path / "c")
    ode, _ = cache.extract_cached(b, cache_dir=tmp_path / "c")
    assert counted == [a] and ode.path == str(b)


def test_a_re_exported_fmu_with_a_changed_parameter_misses_the_cache(tmp_path, counted):
    source = (FMUS / "SinglePendulum.mo").read_text()
    assert "parameter Real g = 1.0" in source
    fmu = tmp_path / "SinglePendulum.fmu"
    shutil.copy(PENDULUM, fmu)
    old, _ = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    changed = tmp_path / "SinglePendulum.mo"
    changed.write_text(source.replace("parameter Real g = 1.0", "parameter Real g = 3.0"))
    export_file(changed, fmu)
    new, check = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert counted == [fmu, fmu]
    assert old.parameters["g"] == 1.0 and new.parameters["g"] == 3.0 and check.passed
    _same(new, extract(fmu))


def test_the_same_model_in_different_bytes_misses_the_cache(tmp_path, counted):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    with zipfile.ZipFile(fmu, "a") as z:
        z.comment = b"re-packed"  # the archive's bytes change, its members do not
    assert cache.content_hash(fmu) != cache.content_hash(PENDULUM)
    ode, check = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert counted == [fmu, fmu] and check.passed
    _same(ode, extract(PENDULUM))


@pytest.mark.parametrize("change", ["parameters", "region", "points", "version", "sources"])
def test_the_key_covers_parameters_region_points_and_version(tmp_path, counted, monkeypatch, change):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    base = {"parameters": None, "region": None, "points": 100}
    cache.extract_cached(fmu, cache_dir=tmp_path / "c", **base)
    if change == "version":
        monkeypatch.setattr(cache, "__version__", fmireach.__version__ + ".post1")  # the version the key reads
    elif change == "sources":  # changed extraction code: an older entry is not served
        monkeypatch.setattr(cache, "source_digest", lambda names: "another extractor")
    else:
        base[change] = {"parameters": {"g": 2.0}, "region": {"theta": (-0.5, 0.5)}, "points": 101}[change]
    ode, check = cache.extract_cached(fmu, cache_dir=tmp_path / "c", **base)
    assert len(counted) == 2
    assert check.points == base["points"]
    if change == "parameters":
        assert ode.parameters["g"] == 2.0
    cache.extract_cached(fmu, cache_dir=tmp_path / "c", **base)
    assert len(counted) == 2


@pytest.mark.parametrize("damage", [b"", b"not a pickle", None])
def test_a_corrupt_entry_is_ignored_and_rewritten(tmp_path, counted, damage):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    (entry,) = (tmp_path / "c" / "extract").iterdir()
    good = entry.read_bytes()
    entry.write_bytes(good[: len(good) // 2] if damage is None else damage)
    ode, check = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert len(counted) == 2 and check.passed
    _same(ode, extract(fmu))
    key, stored, stored_check = pickle.loads(entry.read_bytes())  # rewritten whole (pickles need not be byte-equal)
    assert entry.name == f"{key}.pickle" and stored_check == check
    _same(stored, ode)
    cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert len(counted) == 2


def test_an_entry_stored_under_another_key_is_not_served(tmp_path, counted):
    a, b = tmp_path / "a.fmu", tmp_path / "b.fmu"
    shutil.copy(PENDULUM, a)
    shutil.copy(FMUS / "TORA.fmu", b)
    cache.extract_cached(a, cache_dir=tmp_path / "c")
    cache.extract_cached(b, cache_dir=tmp_path / "c")
    entry_a, entry_b = (cache.cache_key(cache.content_hash(p), None, None, 100) for p in (a, b))
    directory = tmp_path / "c" / "extract"
    shutil.copy(directory / f"{entry_a}.pickle", directory / f"{entry_b}.pickle")
    ode, _ = cache.extract_cached(b, cache_dir=tmp_path / "c")
    assert len(counted) == 3 and ode.states == ("x1", "x2", "x3", "x4")


def test_disabled_cache_neither_reads_nor_writes(tmp_path, counted):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    cache.extract_cached(fmu, cache_dir=tmp_path / "c", enabled=False)
    assert not (tmp_path / "c").exists()
    cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    cache.extract_cached(fmu, cache_dir=tmp_path / "c", enabled=False)
    assert len(counted) == 3


def test_an_unwritable_cache_directory_does_not_fail_the_extraction(tmp_path, counted):
    fmu = tmp_path / "P.fmu"
    shutil.copy(PENDULUM, fmu)
    blocker = tmp_path / "c"
    blocker.write_text("a file where the cache directory should be")
    ode, check = cache.extract_cached(fmu, cache_dir=blocker)
    assert check.passed and ode.states == ("theta", "omega")


def test_a_missing_fmu_names_the_file(tmp_path):
    with pytest.raises(fmireach.errors.FMUError, match="missing.fmu: cannot be read"):
        cache.extract_cached(tmp_path / "missing.fmu", cache_dir=tmp_path / "c")


def test_default_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "own"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.default_cache_dir() == tmp_path / "own"
    monkeypatch.delenv("FMIREACH_CACHE_DIR")
    assert cache.default_cache_dir() == tmp_path / "xdg" / "fmireach"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.default_cache_dir() == tmp_path / "home" / ".cache" / "fmireach"


@pytest.mark.bench
@pytest.mark.parametrize("name", ["SinglePendulum", "ACC", "Quadrotor"])
def test_bench_cached_versus_first_extraction(tmp_path, name):
    fmu = FMUS / f"{name}.fmu"
    first, second = [], []
    for run in range(5):
        directory = tmp_path / f"c{run}"
        t = time.perf_counter()
        cache.extract_cached(fmu, cache_dir=directory)
        first.append(time.perf_counter() - t)
        t = time.perf_counter()
        cache.extract_cached(fmu, cache_dir=directory)
        second.append(time.perf_counter() - t)
    uncached = statistics.median(first)
    t = time.perf_counter()
    cross_check(fmu, extract(fmu))
    print(f"\n{name}: first (extract + cross-check) median {uncached:.3f} s, "
          f"cached median {statistics.median(second) * 1e3:.2f} ms, "
          f"speed-up x{uncached / statistics.median(second):.0f} (one uncached run {time.perf_counter() - t:.3f} s)")


def test_verify_and_inspect_use_the_cache_and_no_cache_skips_it(tmp_path, monkeypatch):
    import shutil

    from fmireach import cli
    from fmireach.fmu import cache as cache_module

    root = Path(__file__).parents[2]
    monkeypatch.delenv(cache_module.ENV_NO_CACHE, raising=False)
    monkeypatch.delenv(cache_module.ENV_CACHE_DIR, raising=False)
    fmu = tmp_path / "SinglePendulum.fmu"
    shutil.copy(root / "fmus" / "SinglePendulum.fmu", fmu)
    store = tmp_path / "store"
    assert cli.main(["inspect", str(fmu), "--cache-dir", str(store)]) == 0
    entries = list((store / "extract").glob("*.pickle"))
    assert len(entries) == 1
    monkeypatch.setenv(cache_module.ENV_NO_CACHE, "1")
    assert not cache_module.enabled_by_environment()
    other = tmp_path / "other"
    assert cli.main(["inspect", str(fmu), "--cache-dir", str(other)]) == 0
    assert not (other / "extract").exists()


def test_a_hit_does_not_import_the_c_front_end(tmp_path):
    import os
    import subprocess
    import sys

    script = ("import sys; from fmireach.fmu.cache import extract_cached; ode, _ = extract_cached(sys.argv[1]); "
              "print('pycparser' in sys.modules, sorted(ode.derivatives))")
    env = {**os.environ, "FMIREACH_CACHE_DIR": str(tmp_path / "c"), "PYTHONPATH": str(Path(__file__).parents[2])}
    env.pop("FMIREACH_NO_CACHE", None)
    runs = [subprocess.run([sys.executable, "-c", script, str(PENDULUM)], env=env, capture_output=True, text=True,
                           check=True).stdout.split(" ", 1) for _ in range(2)]
    assert [r[0] for r in runs] == ["True", "False"] and runs[0][1] == runs[1][1]


def test_a_binary_compiled_here_is_served_from_the_cache_without_compiling(tmp_path, monkeypatch):
    from fmireach.fmu import archive, build, read_model_description
    from models.pendulum import pendulum

    fmu = pendulum(tmp_path / "src", 2, binary=False)
    info = read_model_description(fmu)
    compiles = []
    real = build.compile_binary
    monkeypatch.setattr(build, "compile_binary", lambda *args: compiles.append(args[0]) or real(*args))
    store = tmp_path / "c"
    first, second, third = (archive.extract(fmu, tmp_path / f"unpacked{i}") for i in range(3))
    assert build.provide_binary(fmu, info, first, cache_dir=store)
    start = time.perf_counter()
    assert build.provide_binary(fmu, info, second, cache_dir=store)
    assert time.perf_counter() - start < 0.5 and compiles == [fmu]
    library = Path("binaries") / build.platform(info) / (info.model_identifiers["ModelExchange"] + build.SUFFIX)
    assert (first / library).read_bytes() == (second / library).read_bytes()
    assert len(list((store / "binary").glob("*.pickle"))) == 1
    with zipfile.ZipFile(fmu, "a") as z:
        z.comment = b"re-packed"  # other bytes: compiled again
    build.provide_binary(fmu, info, third, cache_dir=store)
    build.provide_binary(fmu, info, third, cache_dir=store, enabled=False)
    assert len(compiles) == 3 and len(list((store / "binary").glob("*.pickle"))) == 2


def test_extract_cached_keeps_the_binary_its_cross_check_compiled(tmp_path):
    from models.pendulum import pendulum

    fmu = pendulum(tmp_path, 3, binary=False)
    _, check = cache.extract_cached(fmu, cache_dir=tmp_path / "c")
    assert check.compiled and check.passed
    assert len(list((tmp_path / "c" / "binary").glob("*.pickle"))) == 1


def test_the_key_covers_every_module_extraction_imports_from_fmireach():
    """The extractor's sources are closed under the imports of extraction, the gate and the build."""
    from source_closure import uncovered

    assert uncovered(cache.EXTRACTOR_SOURCES, ["fmu/cache.py", "fmu/extract/__init__.py"]) == []
