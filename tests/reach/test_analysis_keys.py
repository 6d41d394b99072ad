"""The ``[analysis]`` keys: one table (``fmireach.reach.problem.KEYS``) for the loader, the options and the docs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from fmireach.errors import ProblemFileError
from fmireach.nn import PropagationOptions
from fmireach.ode import IntegratorOptions
from fmireach.ode.options import ORDER_Q_RANGE, ORDER_T_RANGE
from fmireach.reach.problem import KEYS, AnalysisOptions, _ANALYSIS, load_problem, parse_problem

ROOT = Path(__file__).parents[2]
PROBLEM = """
[plant]
fmu = "p.fmu"
[initial]
x = [0, 1]
[analysis]
horizon = 1.0
"""


def _documented() -> dict[str, str]:
    """Return key -> row text of docs/reference.md's [analysis] table."""
    text = (ROOT / "docs" / "reference.md").read_text(encoding="utf-8")
    section = text.split("### `[analysis]`", 1)[1].split("\n### ", 1)[0]
    return {m.group(1): line for line in section.splitlines() if (m := re.match(r"\| `(\w+)` \|", line))}


def test_the_documented_keys_are_the_table_and_say_its_defaults_and_ranges():
    rows = _documented()
    assert set(rows) == set(_ANALYSIS)
    for name, key in KEYS.items():
        default, meaning = rows[name].split(" | ")[1:3]
        if key.kind == "integer" and key.hi is not None and key.hi < 2**63 - 1:
            assert f"[{key.lo}, {key.hi}]" in meaning, name
        if key.default is not None and key.kind != "boolean":
            assert float(default.strip("`")) == key.default, name
        assert getattr(AnalysisOptions(), name) == key.default


def test_keys_that_set_an_option_share_its_range_and_name_it():
    assert (KEYS["taylor_order"].lo, KEYS["taylor_order"].hi) == ORDER_T_RANGE
    assert (KEYS["space_order"].lo, KEYS["space_order"].hi) == ORDER_Q_RANGE
    integrator, propagation = set(IntegratorOptions.__dataclass_fields__), set(PropagationOptions.__dataclass_fields__)
    for name, key in KEYS.items():
        if key.sets is not None:
            assert key.sets in integrator | propagation, name
    assert {k.sets for k in KEYS.values()} >= propagation


def _write(tmp_path, extra: str) -> Path:
    path = tmp_path / "q.toml"
    path.write_text(PROBLEM + extra)
    (tmp_path / "p.fmu").write_bytes(b"")
    return path


@pytest.mark.parametrize("extra, message", [
    ("space_order = 25", "q.toml: analysis.space_order: 25 is out of range; expected an integer in [1, 20]"),
    ("taylor_order = 31", "q.toml: analysis.taylor_order: 31 is out of range; expected an integer in [1, 30]"),
    ("network_tighten = 1", "q.toml: analysis.network_tighten: expected true or false, got an integer"),
    ("network_max_generators = 0", "q.toml: analysis.network_max_generators: 0 is out of range; "
                                   "expected an integer >= 1"),
    ("max_step = 0.1\nmin_step = 0.5", "q.toml: analysis.min_step: 0.5 s is above max_step = 0.1 s; "
                                       "expected min_step <= max_step"),
])
def test_a_bad_value_names_the_file_and_the_key(tmp_path, extra, message):
    with pytest.raises(ProblemFileError) as info:
        parse_problem(_write(tmp_path, extra))
    assert str(info.value).endswith(message)


def test_the_network_propagation_is_set_from_the_file(tmp_path):
    problem = parse_problem(_write(tmp_path, "network_tighten = false\nnetwork_max_generators = 40"))
    assert (problem.analysis.network_tighten, problem.analysis.network_max_generators) == (False, 40)


def test_the_plant_propagates_the_network_with_the_files_settings():
    import dataclasses

    from fmireach.reach.engine import Plant

    problem = load_problem(ROOT / "examples" / "tora_heterogeneous" / "problem.toml")
    analysis = dataclasses.replace(problem.analysis, network_tighten=False, network_max_generators=12)
    plant = Plant(dataclasses.replace(problem, analysis=analysis))
    assert plant.propagation == PropagationOptions(tighten=False, max_generators=12)
    assert Plant(problem).propagation == PropagationOptions()
