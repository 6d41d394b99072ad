"""Batch runs: problem files below directories, outcomes and severity, JUnit XML against a schema, summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st
from lxml import etree

from fmireach.errors import InputError, ProblemFileError, SoundnessAlarm
from fmireach.reach import batch
from fmireach.reach.compare import compare_reports

ROOT = Path(__file__).parents[2]

# The shape CI systems read (Jenkins, GitLab, GitHub reporters): testsuites > testsuite > testcase,
# a test case carrying at most one failure, error or skipped element and its captured output.
JUNIT_XSD = b"""<?xml version="1.0"?>
<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema" elementFormDefault="qualified">
  <xs:simpleType name="count"><xs:restriction base="xs:nonNegativeInteger"/></xs:simpleType>
  <xs:simpleType name="seconds"><xs:restriction base="xs:decimal"><xs:minInclusive value="0"/></xs:restriction>
  </xs:simpleType>
  <xs:complexType name="problem" mixed="true">
    <xs:attribute name="message" type="xs:string"/>
    <xs:attribute name="type" type="xs:string" use="required"/>
  </xs:complexType>
  <xs:element name="testsuites">
    <xs:complexType>
      <xs:sequence><xs:element ref="testsuite" maxOccurs="unbounded"/></xs:sequence>
      <xs:attribute name="name" type="xs:string"/>
      <xs:attribute name="tests" type="count"/>
      <xs:attribute name="failures" type="count"/>
      <xs:attribute name="errors" type="count"/>
      <xs:attribute name="time" type="seconds"/>
    </xs:complexType>
  </xs:element>
  <xs:element name="testsuite">
    <xs:complexType>
      <xs:sequence><xs:element ref="testcase" minOccurs="0" maxOccurs="unbounded"/></xs:sequence>
      <xs:attribute name="name" type="xs:string" use="required"/>
      <xs:attribute name="tests" type="count" use="required"/>
      <xs:attribute name="failures" type="count" use="required"/>
      <xs:attribute name="errors" type="count" use="required"/>
      <xs:attribute name="skipped" type="count"/>
      <xs:attribute name="time" type="seconds"/>
    </xs:complexType>
  </xs:element>
  <xs:element name="testcase">
    <xs:complexType>
      <xs:sequence>
        <xs:choice minOccurs="0">
          <xs:element name="failure" type="problem"/>
          <xs:element name="error" type="problem"/>
          <xs:element name="skipped" type="problem"/>
        </xs:choice>
        <xs:element name="system-out" type="xs:string" minOccurs="0"/>
        <xs:element name="system-err" type="xs:string" minOccurs="0"/>
      </xs:sequence>
      <xs:attribute name="name" type="xs:string" use="required"/>
      <xs:attribute name="classname" type="xs:string" use="required"/>
      <xs:attribute name="time" type="seconds" use="required"/>
    </xs:complexType>
  </xs:element>
</xs:schema>
"""

PLANT = '[plant]\nfmu = "P.fmu"\n'


def _results() -> list[batch.ProblemResult]:
    return [
        batch.result_of("a/holds.toml", "A", "holds", "proved", elapsed_s=1.5),
        batch.result_of("a/exp.toml", "B", "violated", "witness at t = 1", expect="violated", elapsed_s=0.25),
        batch.result_of("b/unexp.toml", "C <&> \"quoted\"", "unknown", "cell 0 at t = 2", expect="holds"),
        batch.result_of("b/unknown.toml", "D", "unknown", "3 of 4 cells not proved"),
        batch.failed_result("c/bad.toml", ProblemFileError("c/bad.toml: plant.fmu: expected a string")),
        batch.failed_result("c/crash.toml", ZeroDivisionError("division by zero"), internal=True),
    ]


def test_outcomes_of_verdicts_and_expectations():
    r = _results()
    assert [x.outcome for x in r] == ["holds", "expected", "unexpected", "unknown", "bad_input", "internal"]
    assert [x.exit_code for x in r] == [0, 0, 5, 3, 2, 4]
    assert r[2].reason == "expected holds, got unknown: cell 0 at t = 2"
    assert r[5].reason == "internal error: ZeroDivisionError: division by zero"
    assert batch.result_of("v.toml", "V", "violated", "w").exit_code == 1
    assert batch.result_of("v.toml", "V", "holds", "p", expect="violated").outcome == "unexpected"


@pytest.mark.parametrize("outcomes, code", [
    ((), 0), (("holds", "expected"), 0), (("holds", "unknown"), 3), (("unknown", "violated"), 1),
    (("violated", "unexpected"), 5), (("unexpected", "bad_input"), 2), (("bad_input", "internal", "holds"), 4),
])
def test_batch_exit_code_is_the_most_severe(outcomes, code):
    results = [batch.ProblemResult(f"{i}.toml", str(i), None, None, o, "") for i, o in enumerate(outcomes)]
    assert batch.outcome_exit_code(results) == code


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(batch.SEVERITY), max_size=8))
def test_batch_exit_code_ignores_order_and_is_monotone(outcomes):
    results = [batch.ProblemResult(f"{i}.toml", str(i), None, None, o, "") for i, o in enumerate(outcomes)]
    code = batch.outcome_exit_code(results)
    assert code == batch.outcome_exit_code(results[::-1])
    worst = max(outcomes, key=batch.SEVERITY.index) if outcomes else "holds"
    assert code == batch.EXIT_CODES[worst]
    assert batch.outcome_exit_code(results + [batch.ProblemResult("x", "x", None, None, "internal", "")]) == 4


def test_junit_validates_and_carries_every_reason(tmp_path):
    out = tmp_path / "j.xml"
    batch.write_junit(_results(), out)
    schema = etree.XMLSchema(etree.fromstring(JUNIT_XSD))
    doc = etree.parse(str(out))
    schema.assertValid(doc)
    suite = doc.getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("6", "2", "2")
    cases = suite.findall("testcase")
    assert [c.get("name") for c in cases] == ["A", "B", 'C <&> "quoted"', "D", "bad", "crash"]
    assert [c.get("classname") for c in cases][:2] == ["a/holds.toml", "a/exp.toml"]
    kinds = [next((e.tag for e in c if e.tag in ("failure", "error")), None) for c in cases]
    assert kinds == [None, None, "failure", "failure", "error", "error"]
    for case, result in zip(cases, _results()):
        problem = case.find(kinds[cases.index(case)] or "missing")
        if problem is not None:
            assert problem.text == result.reason and problem.get("type") == result.outcome
        assert result.reason in case.find("system-out").text
    assert float(cases[0].get("time")) == 1.5


def test_summary_json_round_trips(tmp_path):
    out = tmp_path / "s.json"
    batch.write_summary(_results(), out)
    s = json.loads(out.read_text())
    assert s["exit_code"] == 4 and s["counts"]["unknown"] == 1 and s["counts"]["expected"] == 1
    assert [p["outcome"] for p in s["problems"]] == [r.outcome for r in _results()]
    assert [p["exit_code"] for p in s["problems"]] == [0, 0, 5, 3, 2, 4]
    assert s["problems"][1] == {"path": "a/exp.toml", "name": "B", "verdict": "violated", "expect": "violated",
                                "outcome": "expected", "reason": "witness at t = 1", "elapsed_s": 0.25,
                                "exit_code": 0}


@pytest.mark.parametrize("writer, option", [(batch.write_junit, "--junit"), (batch.write_summary, "--summary")])
def test_unwritable_outputs_name_the_option(tmp_path, writer, option):
    with pytest.raises(InputError, match=f"{option} .*missing"):
        writer(_results(), tmp_path / "missing" / "out")
    assert not (tmp_path / "missing").exists()


def test_summary_table_lists_every_problem_and_the_exit_code():
    table = batch.summary_table(_results())
    lines = table.splitlines()
    assert len(lines) == 1 + 6 + 4 + 1
    rows = [line for line in lines[1:-1] if not line.startswith("    ")]
    for line, r in zip(rows, _results()):
        assert r.name in line and r.outcome in line and r.path in line
    assert [line.strip() for line in lines[1:-1] if line.startswith("    ")] == [r.reason for r in _results()[2:]]
    assert lines[-1] == ("6 problems: 1 expected, 1 holds, 1 unknown, 1 unexpected, 1 bad_input, 1 internal; "
                         "exit code 4")


def test_collect_problems_expands_directories_and_skips_other_toml(tmp_path):
    (tmp_path / "d" / "sub").mkdir(parents=True)
    (tmp_path / "d" / "b.toml").write_text(PLANT)
    (tmp_path / "d" / "sub" / "a.toml").write_text(PLANT)
    (tmp_path / "d" / "ode.toml").write_text('[equations]\nx = "-x"\n')
    (tmp_path / "d" / "broken.toml").write_text("[plant\n")
    (tmp_path / "d" / "notes.txt").write_text(PLANT)
    single = tmp_path / "single.toml"
    single.write_text('[equations]\nx = "-x"\n')
    found = batch.collect_problems([tmp_path / "d", single, tmp_path / "d" / "b.toml"])
    d = tmp_path / "d"
    assert found == [d / "b.toml", d / "broken.toml", d / "sub" / "a.toml", single]


def test_collect_problems_refuses_missing_paths_and_empty_directories(tmp_path):
    with pytest.raises(InputError, match="nope.toml: no such problem file or directory"):
        batch.collect_problems([tmp_path / "nope.toml"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="empty: no problem files"):
        batch.collect_problems([tmp_path / "empty"])
    with pytest.raises(InputError, match="no problem files given"):
        batch.collect_problems([])


def test_collect_problems_over_the_examples():
    examples = ROOT / "examples"
    if not examples.is_dir():
        pytest.skip("examples/ is not in the tree")
    found = batch.collect_problems([examples])
    expected = sorted(p for p in examples.rglob("*.toml") if "plant" in p.read_text())
    assert sorted(found) == expected
    assert examples / "acc" / "problem.toml" in found
    assert all(p.parent.name != "ode" for p in found)


def test_run_all_turns_errors_into_results_and_goes_on():
    def verify_one(path):
        if path == "bad":
            raise ProblemFileError("bad: [initial]: expected a table")
        if path == "alarm":
            raise SoundnessAlarm("a sample left the flowpipe")
        return batch.result_of(path, path.upper(), "holds", "proved")

    results = batch.run_all(["ok", "bad", "alarm", "ok2"], verify_one)
    assert [r.outcome for r in results] == ["holds", "bad_input", "internal", "holds"]
    assert results[1].reason == "bad: [initial]: expected a table"
    assert results[2].reason == "internal error: SoundnessAlarm: a sample left the flowpipe"
    assert batch.outcome_exit_code(results) == 4


@pytest.mark.parametrize("outcome_before, outcome_after", [("holds", "regressed"), ("expected", "regressed"),
                                                           ("unknown", "regressed"), ("unexpected", "unexpected")])
def test_a_baseline_regression_marks_the_result(outcome_before, outcome_after):
    segs_old = {"problem": "p", "verdict": "holds", "states": ["x"],
                "segments": [{"cell": 0, "t": [0.0, 1.0], "lo": [0.0], "hi": [1.0]}]}
    segs_new = {**segs_old, "segments": [{"cell": 0, "t": [0.0, 1.0], "lo": [0.0], "hi": [1.5]}]}
    comparison = compare_reports(segs_old, segs_new)
    result = batch.ProblemResult("p.toml", "p", "holds", None, outcome_before, "proved")
    marked = batch.with_baseline(result, comparison)
    assert marked.outcome == outcome_after
    assert marked.reason == "proved; against the baseline: tube of x 1.5 times as wide at t = 0 (tolerance 0.05)"
    assert batch.with_baseline(result, compare_reports(segs_old, segs_old)) == result
    assert batch.with_baseline(batch.failed_result("p.toml", InputError("bad")), comparison).outcome == "bad_input"
    assert batch.EXIT_CODES["regressed"] == 6
