"""docs/reference.md against the code: every key, option, outcome and report field it lists exists, and the reverse.

Each table of the reference is read from the file (its first column's
backticked names) and compared with what the loader accepts, what the parser
of ``verify`` defines and what a real run writes.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import re
from pathlib import Path

import pytest

from fmireach import cli
from fmireach.expr.nodes import FUNCTIONS, NON_SMOOTH
from fmireach.reach import batch, problem as problem_file, report
from fmireach.reach.falsify import Witness
from fmireach.reach.problem import AnalysisOptions
from fmireach.reach.solution import ReachOptions, load_problem, reach
from fmireach.reach.spec import KINDS

ROOT = Path(__file__).parents[1]
DOC = (ROOT / "docs" / "reference.md").read_text(encoding="utf-8")
PENDULUM = ROOT / "examples" / "single_pendulum" / "problem.toml"


def section(title: str) -> str:
    """Return the text under the heading ``title`` up to the next heading of the same or a higher level."""
    m = re.search(rf"^(#+) {re.escape(title)}\n", DOC, re.M)
    assert m, f"no heading {title!r} in docs/reference.md"
    end = re.search(rf"^#{{1,{len(m.group(1))}}} ", DOC[m.end():], re.M)
    return DOC[m.end():m.end() + end.start()] if end else DOC[m.end():]


def table(text: str, index: int = 0) -> list[list[str]]:
    """Return the body rows (cells stripped) of the ``index``-th markdown table of ``text``."""
    tables = re.findall(r"((?:^\|.*\|\n)+)", text, re.M)
    rows = [[c.strip() for c in line.strip("|").split(" | ")] for line in tables[index].splitlines()]
    return rows[2:]


def names(cell: str) -> list[str]:
    """Return the backticked names of a table cell."""
    return re.findall(r"`([^`]+)`", cell)


def keys(title: str, index: int = 0) -> set[str]:
    """Return the names in the first column of a section's table."""
    return {n for row in table(section(title), index) for n in names(row[0])}


@pytest.mark.parametrize("title, accepted", [
    ("Top level", problem_file._TOP), ("`[plant]`", problem_file._PLANT),
    ("`[controller]`", problem_file._CONTROLLER), ("`[[spec]]`", problem_file._SPEC),
    ("`[analysis]`", problem_file._ANALYSIS)])
def test_each_problem_table_lists_exactly_the_keys_the_loader_accepts(title, accepted):
    assert keys(title) == set(accepted)


def test_analysis_defaults_are_those_of_the_options():
    fields = {f.name: f for f in dataclasses.fields(AnalysisOptions)}
    rows = table(section("`[analysis]`"))
    assert {names(r[0])[0] for r in rows} - set(fields) == {"steps", "horizon"}
    for row in rows:
        key, default = names(row[0])[0], row[1]
        if key not in fields:
            assert default == "none"
            continue
        f = fields[key]
        value = f.default_factory() if f.default is dataclasses.MISSING else f.default
        if default.startswith("`"):
            text = {"true": "True", "false": "False"}.get(default.strip("`"), default.strip("`"))  # TOML booleans
            assert ast.literal_eval(text) == value, key
        else:  # a default described in words is one the loader leaves to the plant (None)
            assert value is None, key


def test_spec_kinds_and_functions_are_those_of_the_code():
    assert keys("`[[spec]]`", 1) == set(KINDS)
    rows = {r[0]: r[1] for r in table(section("Expressions"))}
    assert names(rows["functions"])[0].split() == list(FUNCTIONS)
    refused = section("Expressions").split("Refused", 1)[1]
    assert all(f in refused for f in NON_SMOOTH)


def test_verify_options_are_those_of_its_parser():
    parser = cli.build_parser()
    (verify,) = [a.choices["verify"] for a in parser._subparsers._group_actions]
    options = {s for a in verify._actions for s in a.option_strings if s not in ("-h", "--help")}
    documented = {n.split()[0] for n in keys("fmireach verify")}
    assert documented == options


def test_outcomes_are_those_of_a_batch_in_order_of_severity():
    rows = table(section("Outcomes and exit codes"))
    assert [names(r[0])[0] for r in rows] == list(batch.SEVERITY)
    assert {names(r[0])[0]: int(r[1]) for r in rows} == batch.EXIT_CODES
    result = batch.result_of("p.toml", "p", "holds", "proved")
    assert set(batch.summary([result])) == keys("Batches")
    problems = table(section("Batches"))[-1][1]
    assert set(names(problems)) == set(batch.summary([result])["problems"][0])


def _object_keys(bullet: str) -> set[str]:
    """Return the keys of the ``{"a", "b"}`` pattern a bullet of the report section starts with."""
    m = re.search(r"- \*\*`" + bullet + r"`\*\*: `\{([^}]*)\}`", section("JSON report"))
    assert m, bullet
    return set(json.loads("[" + m.group(1) + "]"))


def test_every_key_of_a_real_report_is_documented():
    solution = reach(load_problem(PENDULUM), ReachOptions(jobs=1, falsify=False))
    data = report.to_json(solution)
    assert set(data) == keys("JSON report")
    assert data["segments"] and data["control_sets"] and data["cell_boxes"]
    for key in ("segments", "control_sets", "cell_boxes"):
        assert all(set(entry) == _object_keys(key) for entry in data[key]), key
    bullets = section("JSON report")
    settings = bullets.split("- **`settings`**", 1)[1].split("\n\n", 1)[0]
    assert set(data["settings"]) == {n for n in names(settings) if not n.startswith("[")}
    witness = bullets.split("- **`witness`**", 1)[1].split("- **", 1)[0]
    fields = Witness(*(None for _ in dataclasses.fields(Witness))).to_json()
    assert set(fields) == set(names(witness))


_ERRORS = {  # the key of each example error line -> the change of the example problem that causes it
    "analysis.max_cels": ("max_cells = 64", "max_cels = 64"),
    "initial.thetta": ("omega = [0.0, 0.2]", "omega = [0.0, 0.2]\nthetta = 1"),
    "initial.g": ("omega = [0.0, 0.2]", "omega = [0.0, 0.2]\ng = 1"),
    "analysis": ("steps = 20", "steps = 20\nhorizon = 1.0"),
    "spec[0].where": ("0.0 <= theta and", "0.0 <= theta or"),
}


def test_the_example_errors_are_what_verify_prints(tmp_path, monkeypatch, capsys):
    block = section("Errors").split("```text\n", 1)[1].split("```", 1)[0]
    lines = block.splitlines()
    assert {line.split(": ")[2] for line in lines} == set(_ERRORS)
    monkeypatch.chdir(tmp_path)
    source = PENDULUM.read_text().replace('"../../fmus/', f'"{(ROOT / "fmus").as_posix()}/')
    source = source.replace('onnx = "', f'onnx = "{PENDULUM.parent.as_posix()}/')
    for line in lines:
        old, new = _ERRORS[line.split(": ")[2]]
        assert old in source
        Path("q.toml").write_text(source.replace(old, new))
        assert cli.main(["verify", "q.toml", "--jobs", "1"]) == 2
        assert capsys.readouterr().err == line + "\n"


def test_every_citation_of_the_reference_names_one_of_its_sections():
    anchors = {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in re.findall(r"^#+ (.+)$", DOC, re.M)}
    cited = {m for folder in ("fmireach", "tests") for f in (ROOT / folder).rglob("*.py")
             for m in re.findall(r"docs/reference\.md#([\w-]+)", f.read_text(encoding="utf-8"))}
    cited |= set(re.findall(r"\]\(#([\w-]+)\)", DOC))  # the reference's own links
    assert cited and cited <= anchors, cited - anchors


def test_the_keys_of_simulate_out_are_those_documented(tmp_path, capsys):
    violated = ROOT / "examples" / "single_pendulum" / "problem_2021-2023.toml"
    out = tmp_path / "s.json"
    assert cli.main(["simulate", str(violated), "--samples", "1", "--out", str(out)]) == 1
    capsys.readouterr()
    data = json.loads(out.read_text())
    text = section("Simulations (`simulate --out`)")
    assert set(data) == {n for row in table(text) for n in names(row[0])}
    m = re.search(r"- \*\*`trajectories`\*\*: `\{([^}]*)\}`", text)
    documented = set(json.loads("[" + m.group(1) + "]"))
    assert data["trajectories"] and all(set(t) == documented for t in data["trajectories"])
    violations = [t["violation"] for t in data["trajectories"] if t["violation"] is not None]
    assert violations and all(set(v) == {"time", "spec"} and '`{"time", "spec"}`' in text for v in violations)
    assert set(data["witness"]) == set(Witness(*(None for _ in dataclasses.fields(Witness))).to_json())
    assert data["mode"] in names(table(text)[1][2]) and all(isinstance(s, str) for s in data["specs"])
