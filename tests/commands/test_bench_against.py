"""``fmireach bench``: the peer table's format, its errors, the columns of the whole-process table, the tube factor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fmireach.cli import main
from fmireach.commands.bench import (AGAINST_COLUMNS, PeerInstance, Timing, against_row, child_environment,
                                     read_peers)
from fmireach.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

GOOD = """\
[peer]
name = "POLAR"
source = "a test"
date = "2026-12-18"

[[instance]]
problem = "p.toml"
label = "P"
seconds = 0.5
verdict = "unsafe"
"""


def _table(tmp_path: Path, text: str) -> Path:
    (tmp_path / "p.toml").write_text("expect = 'holds'\n", encoding="utf-8")
    path = tmp_path / "peers.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_shipped_table_reads_and_names_existing_problems():
    table = read_peers(EXAMPLES / "peers.toml")
    assert table.peer == "POLAR" and table.date == "2026-12-18" and "taskset" in table.how
    assert {i.label: i.seconds for i in table.instances}["Airplane"] == 0.17
    assert all(i.problem.is_file() for i in table.instances)
    assert len(table.instances) == 8


def test_good_table(tmp_path):
    table = read_peers(_table(tmp_path, GOOD))
    assert table.instances == (PeerInstance(tmp_path / "p.toml", "P", 0.5, "unsafe"),)


@pytest.mark.parametrize("text, key", [
    (GOOD.replace("seconds = 0.5", "seconds = 'fast'"), "instance[0].seconds"),
    (GOOD.replace("seconds = 0.5", "seconds = -1.0"), "instance[0].seconds"),
    (GOOD.replace("seconds = 0.5\n", ""), "instance[0].seconds: missing"),
    (GOOD.replace('label = "P"', 'label = "P"\nlabl = "Q"'), "instance[0].labl: unknown key"),
    (GOOD.replace('"p.toml"', '"absent.toml"'), "instance[0].problem"),
    (GOOD.replace('name = "POLAR"\n', ""), "peer.name: missing"),
    (GOOD.replace('date = "2026-12-18"', "date = 2026"), "peer.date"),
    (GOOD.split("[[instance]]")[0], "(top level).instance: missing"),
    (GOOD + "[oops\n", "not valid TOML"),
])
def test_bad_table_gives_one_error_naming_file_and_key(tmp_path, text, key):
    path = _table(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_peers(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and key in message and "\n" not in message


def test_missing_table_names_the_file(tmp_path):
    with pytest.raises(InputError, match="absent.toml: cannot be read"):
        read_peers(tmp_path / "absent.toml")


def test_row_has_every_column_and_the_ratio_of_whole_processes(tmp_path):
    instance = PeerInstance(tmp_path / "acc" / "problem.toml", "ACC", 0.5, None)
    row = against_row(instance, Timing("holds", 0.75, 0.25, 0.5, 5, True), tmp_path)
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert len(cells) == len(AGAINST_COLUMNS)
    assert cells == ["ACC", "acc/problem.toml", "holds", "0.75", "0.25", "0.50", "-", "0.50", "1.50"]


def test_runs_cache_bytecode_where_the_environment_forbids_writing_it(monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", "/c")
    env = child_environment({"PYTHONDONTWRITEBYTECODE": "1"})
    assert "PYTHONDONTWRITEBYTECODE" not in env and env["PYTHONPYCACHEPREFIX"] == "/c/pycache"
    kept = child_environment({"PYTHONDONTWRITEBYTECODE": "1", "PYTHONPYCACHEPREFIX": "/p"})
    assert kept["PYTHONPYCACHEPREFIX"] == "/p"
    assert "PYTHONPYCACHEPREFIX" not in child_environment({})


def test_one_tiny_instance_one_run(tmp_path, capsys):
    problem = EXAMPLES / "single_pendulum" / "problem_2021-2023.toml"
    peers = tmp_path / "peers.toml"
    peers.write_text(GOOD.replace('"p.toml"', f'"{problem}"'), encoding="utf-8")
    out = tmp_path / "table.md"
    assert main(["bench", "--against", str(peers), "--runs", "1", "--out", str(out)]) == 0
    lines = out.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "| " + " | ".join(c.replace("peer", "POLAR") for c in AGAINST_COLUMNS) + " |"
    cells = [c.strip() for c in lines[2].strip("|").split("|")]
    assert cells[:3] == ["P", str(problem), "violated"]
    wall, analysis, fixed = float(cells[3]), float(cells[4]), float(cells[5])
    assert wall > analysis > 0 and fixed == pytest.approx(wall - analysis, abs=0.011)  # one run: no median shift
    assert float(cells[8]) == pytest.approx(wall / 0.5, abs=0.011)
    assert "median of 1 whole processes" in lines[-1] and "POLAR: a test, 2026-12-18" in lines[-1]
    assert capsys.readouterr().out.splitlines()[1] == lines[2]


def test_the_tube_factor_compares_the_segments_ending_at_a_period_with_the_simulations_over_them():
    from types import SimpleNamespace

    from fmireach.commands.bench import tube_factors
    from fmireach.fmu.simulate import Trajectories
    from fmireach.sets.tube import Tube

    # two periods of 1 s, 3 samples each; x spreads over [0, 1] at the start and [0, 0.5] over the second period
    t = np.array([[0.0, 0.5, 1.0], [1.0, 1.5, 2.0]])
    x = np.zeros((2, 2, 3, 1))
    x[1, 0, :, 0] = [1.0, 0.75, 0.5]
    x[1, 1, :, 0] = [0.5, 0.5, 0.5]
    sims = Trajectories(("x",), (), t, x, np.zeros((2, 2, 0)), (None, None))
    # one cell: [0, 1] over the first period (1x the spread), [0, 2] over the second (4x its spread 0.5)
    tube = Tube(np.array([0, 0]), np.array([[0.0, 1.0], [1.0, 2.0]]), np.array([[0.0], [0.0]]),
                np.array([[1.0], [2.0]]))
    assert tube_factors(SimpleNamespace(simulations=sims, tube=tube)) == (4.0, 4.0)
    short = Tube(np.array([0]), np.array([[0.0, 1.0]]), np.array([[0.0]]), np.array([[2.0]]))
    assert tube_factors(SimpleNamespace(simulations=sims, tube=short)) == (2.0, 2.0)  # the tube stops after 1 s
    assert tube_factors(SimpleNamespace(simulations=None, tube=tube)) is None
