"""Network cache: an entry is served only for the same ONNX bytes and loader sources, and equals a fresh load."""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from nn_nets import GENERATED, generated

from fmireach.errors import ONNXError
from fmireach.nn import loader, network
from fmireach.sets import Zonotope

REPO = Path(__file__).parents[2]


@pytest.fixture
def counted(monkeypatch):
    """Return a list that grows by one path per real parse done through the cache."""
    calls = []
    real = loader.parse

    def counting(path):
        calls.append(Path(path))
        return real(path)

    monkeypatch.setattr(loader, "parse", counting)
    return calls


def _assert_same(a: network.Network, b: network.Network) -> None:
    """Assert equal points and bit-equal propagated zonotopes of two loads of one file."""
    rng = np.random.default_rng(3)
    x = rng.uniform(-2, 2, (64, a.n_inputs))
    assert np.array_equal(a.evaluate(x), b.evaluate(x))
    z = Zonotope(rng.uniform(-1, 1, a.n_inputs), rng.uniform(-0.3, 0.3, (a.n_inputs, 4)))
    za, zb = a.propagate(z), b.propagate(z)
    assert np.array_equal(za.center, zb.center) and np.array_equal(za.generators, zb.generators)


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_second_load_is_served_from_the_cache_and_equals_a_fresh_parse(tmp_path, counted, name):
    path = generated(tmp_path, name, "float32")
    first = network.load(path, cached=True, cache_dir=tmp_path / "c")
    second = network.load(path, cached=True, cache_dir=tmp_path / "c")
    assert counted == [path]
    assert (first.in_shape, first.out_shape, first.precision) == (second.in_shape, second.out_shape, second.precision)
    fresh = network.load(path)
    _assert_same(second, fresh)
    _assert_same(first, second)


def test_changed_bytes_or_loader_sources_miss(tmp_path, counted, monkeypatch):
    path = tmp_path / "net.onnx"
    shutil.copy(generated(tmp_path, "affine_relu", "float32"), path)
    network.load(path, cached=True, cache_dir=tmp_path / "c")
    shutil.copy(generated(tmp_path, "normalised_tanh_sigmoid", "float64"), path)
    net = network.load(path, cached=True, cache_dir=tmp_path / "c")
    assert len(counted) == 2 and net.precision == "float64" and net.n_inputs == 4
    monkeypatch.setattr(network, "_loader_digest", lambda: "another loader")
    network.load(path, cached=True, cache_dir=tmp_path / "c")
    assert len(counted) == 3


@pytest.mark.parametrize("damage", [b"", b"not a pickle", None])
def test_a_corrupt_entry_is_ignored_and_rewritten(tmp_path, counted, damage):
    path = generated(tmp_path, "affine_relu", "float64")
    network.load(path, cached=True, cache_dir=tmp_path / "c")
    (entry,) = (tmp_path / "c" / "onnx").iterdir()
    good = entry.read_bytes()
    entry.write_bytes(good[: len(good) // 2] if damage is None else damage)
    net = network.load(path, cached=True, cache_dir=tmp_path / "c")
    assert len(counted) == 2
    key, ops, info = pickle.loads(entry.read_bytes())
    assert entry.name == f"{key}.pickle" and len(ops) == len(net.layers)
    network.load(path, cached=True, cache_dir=tmp_path / "c")
    assert len(counted) == 2


def test_errors_are_not_cached_and_a_disabled_cache_writes_nothing(tmp_path, counted, monkeypatch):
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not an onnx model")
    for _ in range(2):
        with pytest.raises(ONNXError, match="bad.onnx: not a readable ONNX model"):
            network.load(bad, cached=True, cache_dir=tmp_path / "c")
    with pytest.raises(ONNXError, match="missing.onnx: no such ONNX file"):
        network.load(tmp_path / "missing.onnx", cached=True, cache_dir=tmp_path / "c")
    assert len(counted) == 3 and not list((tmp_path / "c").rglob("*.pickle"))
    path = generated(tmp_path, "affine_relu", "float32")
    network.load(path, cache_dir=tmp_path / "d")
    monkeypatch.setenv("FMIREACH_NO_CACHE", "1")
    network.load(path, cached=True, cache_dir=tmp_path / "d")
    assert len(counted) == 5 and not (tmp_path / "d").exists()


def test_a_hit_does_not_import_onnx(tmp_path):
    path = generated(tmp_path, "affine_relu", "float32")
    script = ("import sys; from fmireach.nn import load; n = load(sys.argv[1], cached=True); "
              "print('onnx' in sys.modules, n.evaluate([[0.5, -1.0, 2.0]]).tolist())")
    env = {**os.environ, "FMIREACH_CACHE_DIR": str(tmp_path / "c"), "PYTHONPATH": str(REPO)}
    env.pop("FMIREACH_NO_CACHE", None)
    runs = [subprocess.run([sys.executable, "-c", script, str(path)], env=env, capture_output=True, text=True,
                           check=True).stdout.split(" ", 1) for _ in range(2)]
    assert [r[0] for r in runs] == ["True", "False"] and runs[0][1] == runs[1][1]


def test_the_key_covers_every_module_the_loader_imports_from_fmireach():
    """The digest's sources are closed under the imports of the code that parses (a new import must join them)."""
    from source_closure import uncovered

    assert uncovered(network.LOADER_SOURCES, ["nn/loader.py", "nn/ops/__init__.py"]) == []
