"""examples/pipeline runs as documented: expected verdicts, JUnit and summary files, baselines catching wider tubes."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
PIPELINE = ROOT / "examples" / "pipeline"

pytestmark = pytest.mark.skipif(not (ROOT / "fmus" / "SinglePendulum.fmu").is_file(),
                                reason="fmus/SinglePendulum.fmu is not in the tree")


def _script():
    spec = importlib.util.spec_from_file_location("pipeline_verify_all", PIPELINE / "verify_all.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """Return the output directory of one run of the script over the folder, and its exit code."""
    out = tmp_path_factory.mktemp("run")
    code = _script().main([str(PIPELINE), "--junit", str(out / "junit.xml"), "--summary", str(out / "summary.json"),
                           "--reports", str(out / "reports")])
    return out, code


def test_every_problem_gives_its_expected_verdict(first_run):
    out, code = first_run
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert {p["path"] for p in summary["problems"]} == {str(p) for p in PIPELINE.glob("problem*.toml")}
    assert {(p["verdict"], p["outcome"]) for p in summary["problems"]} == {("holds", "expected"),
                                                                         ("violated", "expected")}


def test_junit_has_one_passed_case_per_problem(first_run):
    out, _ = first_run
    suites = ET.parse(out / "junit.xml").getroot()
    assert suites.tag == "testsuites"
    (suite,) = suites.findall("testsuite")
    cases = suite.findall("testcase")
    assert suite.get("tests") == "2" and suite.get("failures") == "0" and len(cases) == 2
    assert all(c.find("failure") is None and c.find("error") is None for c in cases)


def test_an_unchanged_re_run_matches_its_baseline_exactly(first_run, capsys):
    out, _ = first_run
    assert _script().main([str(PIPELINE / "problem.toml"), "--baseline", str(out / "reports"),
                           "--tolerance", "0"]) == 0
    assert "within tolerance" in capsys.readouterr().out


def test_a_wider_initial_box_regresses_against_the_baseline(first_run, tmp_path, capsys):
    out, _ = first_run
    text = (PIPELINE / "problem.toml").read_text()
    assert 'omega = [0.0, 0.05]' in text
    text = text.replace('omega = [0.0, 0.05]', 'omega = [0.0, 0.06]')
    text = text.replace('"../../fmus/', f'"{(ROOT / "fmus").as_posix()}/')
    text = text.replace('"../single_pendulum/', f'"{(ROOT / "examples" / "single_pendulum").as_posix()}/')
    changed = tmp_path / "problem.toml"
    changed.write_text(text)
    baseline = tmp_path / "baseline"
    baseline.mkdir()
    script = _script()
    (baseline / script.report_name(changed)).write_bytes(
        (out / "reports" / script.report_name(PIPELINE / "problem.toml")).read_bytes())
    summary = tmp_path / "s.json"
    assert script.main([str(changed), "--baseline", str(baseline), "--summary", str(summary)]) == 6
    (result,) = json.loads(summary.read_text())["problems"]
    assert result["verdict"] == "holds" and result["outcome"] == "regressed"
    assert "against the baseline: tube of " in result["reason"]
    assert "REGRESSION" in capsys.readouterr().out


def _example_tests():
    spec = importlib.util.spec_from_file_location("pipeline_tests", PIPELINE / "test_plant_controller.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_example_pytest_file_passes():
    module = _example_tests()
    assert [p.name for p in module.PROBLEMS] == ["problem.toml", "problem_settling.toml"]
    for path in module.PROBLEMS:
        module.test_verdict_is_the_expected_one(path)


@pytest.mark.slow
def test_the_example_pytest_file_passes_under_pytest_with_junit(tmp_path):
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(PIPELINE / "test_plant_controller.py"), "--junit-xml", str(tmp_path / "j.xml")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    cases = ET.parse(tmp_path / "j.xml").getroot().iter("testcase")
    assert sorted(c.get("name") for c in cases) == ["test_verdict_is_the_expected_one[problem]",
                                                      "test_verdict_is_the_expected_one[problem_settling]"]
