"""``fmireach verify`` end to end on FMUs exported by the modelling tools themselves.

The problem files in ``corpus/`` name FMUs of the real corpus (``../shared/fmus-real``
beside the repository, or ``$FMIREACH_FMUS_REAL``): OpenModelica 1.13 (open loop),
Dymola 2024x and OpenModelica 1.18 (whose only binary is win64: compiled here), the
last two closed by small tanh networks this test writes. Each is verified as its
``expect`` says, and the run's segments enclose at least 200 closed-loop simulations
of the FMU binary with the controller in onnxruntime, and as many of the extracted
equations (``test_soundness``: zero slack but the simulations' own error).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

from fmireach import cli
from test_soundness import _run

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
PROBLEMS = Path(__file__).with_name("corpus")

#: The networks of the closed loops: (W1, b1, W2, b2) of y = W2 tanh(W1 x + b1) + b2.
NETWORKS = {
    "current_controller.onnx": ([[-2.0], [-1.0], [1.0], [0.5]], [2.0, 1.0, -1.0, 0.0],
                                [[0.3, 0.2, -0.1, 0.05]], [1.0]),
    "force.onnx": ([[1.0], [-2.0], [0.5], [3.0]], [0.0, 0.5, -0.2, 0.0], [[1.0, -0.5, 0.3, 0.2]], [0.0]),
    "speed_demand.onnx": ([[2.0, 0.0], [0.0, 1.0], [1.0, 1.0], [-1.0, 0.5]], [0.0, 0.0, 0.1, 0.0],
                          [[-0.5, -0.2, -0.1, 0.1]], [10.0]),
}


def write_network(path: Path, w1, b1, w2, b2) -> None:
    """Write the float64 Gemm-Tanh-Gemm network ``y = W2 tanh(W1 x + b1) + b2`` as ONNX."""
    w1, b1, w2, b2 = (np.asarray(a, dtype=np.float64) for a in (w1, b1, w2, b2))
    inits = [numpy_helper.from_array(a, n) for a, n in ((w1, "W1"), (b1, "b1"), (w2, "W2"), (b2, "b2"))]
    nodes = [helper.make_node("Gemm", ["x", "W1", "b1"], ["h"], transB=1),
             helper.make_node("Tanh", ["h"], ["t"]),
             helper.make_node("Gemm", ["t", "W2", "b2"], ["y"], transB=1)]
    graph = helper.make_graph(nodes, "controller",
                              [helper.make_tensor_value_info("x", TensorProto.DOUBLE, [1, w1.shape[1]])],
                              [helper.make_tensor_value_info("y", TensorProto.DOUBLE, [1, w2.shape[0]])], inits)
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), path)


def problem_copy(name: str, folder: Path) -> Path:
    """Return the corpus problem ``name`` copied into ``folder`` with its networks, naming the corpus FMU."""
    text = (PROBLEMS / name).read_text()
    relative = "../../../../shared/fmus-real/"
    assert relative in text
    text = text.replace(relative, CORPUS.as_posix() + "/")
    for network, weights in NETWORKS.items():
        write_network(folder / network, *weights)
    path = folder / name
    path.write_text(text)
    return path


CASES = sorted(p.name for p in PROBLEMS.glob("*.toml"))
pytestmark = pytest.mark.skipif(not CORPUS.is_dir(), reason=f"the corpus of real FMUs is not at {CORPUS}")


def test_the_problem_files_name_corpus_fmus():
    for name in CASES:
        fmu = next(line for line in (PROBLEMS / name).read_text().splitlines() if line.startswith("fmu = "))
        assert (PROBLEMS / fmu.split('"')[1]).resolve().name in {f.name for f in CORPUS.glob("*.fmu")}, name


@pytest.mark.parametrize("name", CASES)
def test_verified_as_expected_and_enclosing_the_binary(name, tmp_path, monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))
    path = problem_copy(name, tmp_path)
    report = tmp_path / "report.json"
    assert cli.main(["verify", str(path), "--jobs", "1", "--report", str(report)]) == 0
    r = json.loads(report.read_text())
    assert r["verdict"] == "holds" and r["segments"]
    solution = _run(path)
    assert solution.verdict == "holds"


def test_a_time_event_inside_the_horizon_is_refused(tmp_path, monkeypatch, capsys):
    """Mass's equations hold while time < tstep: a step inside the analysis makes it hybrid there."""
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))
    path = problem_copy("mass.toml", tmp_path)
    path.write_text(path.read_text().replace("tstep = 2.5", "tstep = 1.5"))
    assert cli.main(["verify", str(path), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert "hold while time < tstep (Mass.c:" in err and "not over the whole horizon [0, 2] s" in err
