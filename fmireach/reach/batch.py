"""Batch runs of ``fmireach verify``: problem files under directories, expectations, JUnit XML, JSON summary.

Outcome of one problem and its exit code:

=============  ====  ==================================================
outcome        exit  meaning
=============  ====  ==================================================
``expected``   0     the verdict equals the file's ``expect``
``holds``      0     proved (no ``expect``)
``unknown``    3     neither proved nor refuted (no ``expect``)
``violated``   1     a replayed counterexample (no ``expect``)
``regressed``  6     worse than its baseline report (``fmireach compare``)
``unexpected`` 5     the verdict differs from the file's ``expect``
``bad_input``  2     the problem, FMU or network could not be used
``internal``   4     fmireach itself failed
=============  ====  ==================================================

The exit code of a batch is that of its most severe outcome, in the order
(least to most severe) expected = holds < unknown < violated < regressed <
unexpected < bad_input < internal: a broken pipeline hides nothing, a broken
expectation outranks any verdict nobody asked about, and a tube that grew is
worse than a verdict that stayed. A ``holds`` or ``expected`` outcome is a
passed JUnit test case, ``unknown``, ``violated``, ``regressed`` and
``unexpected`` are failures, ``bad_input`` and ``internal`` errors.
"""

from __future__ import annotations

import dataclasses
import json
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

from fmireach.errors import InputError
from fmireach.files import write_atomically
from fmireach.version import __version__

#: Outcomes from least to most severe, with their exit codes.
SEVERITY = ("expected", "holds", "unknown", "violated", "regressed", "unexpected", "bad_input", "internal")
EXIT_CODES = {"expected": 0, "holds": 0, "unknown": 3, "violated": 1, "regressed": 6, "unexpected": 5,
              "bad_input": 2, "internal": 4}
_PASSED = ("expected", "holds")
_ERRORS = ("bad_input", "internal")


@dataclasses.dataclass(frozen=True)
class ProblemResult:
    """One problem of a batch: its file, name, verdict (None when it could not run), expectation, outcome, reason."""

    path: str
    name: str
    verdict: str | None
    expect: str | None
    outcome: str
    reason: str
    elapsed_s: float = 0.0

    @property
    def exit_code(self) -> int:
        """Return the exit code of this outcome (module table)."""
        return EXIT_CODES[self.outcome]


def result_of(path, name: str, verdict: str, reason: str, expect: str | None = None,
              elapsed_s: float = 0.0) -> ProblemResult:
    """Return the result of a problem that ran: its outcome from the verdict and the expectation."""
    if expect is None:
        outcome = verdict
    elif verdict == expect:
        outcome = "expected"
    else:
        outcome, reason = "unexpected", f"expected {expect}, got {verdict}: {reason}"
    return ProblemResult(str(path), name, verdict, expect, outcome, reason, elapsed_s)


def failed_result(path, error: BaseException, internal: bool = False, elapsed_s: float = 0.0) -> ProblemResult:
    """Return the result of a problem that could not run: bad input, or an internal error when ``internal``."""
    reason = f"internal error: {type(error).__name__}: {error}" if internal else str(error)
    return ProblemResult(str(path), Path(path).stem, None, None, "internal" if internal else "bad_input",
                         reason, elapsed_s)


def with_baseline(result: ProblemResult, comparison) -> ProblemResult:
    """Return ``result`` marked ``regressed`` when ``comparison`` (a ``compare.Comparison``) found a regression.

    A more severe outcome stays as it is; the regression is added to the reason either way.
    """
    if not comparison.regression or result.verdict is None:
        return result
    outcome = max(result.outcome, "regressed", key=SEVERITY.index)
    reason = f"{result.reason}; against the baseline: {'; '.join(comparison.reasons)}"
    return dataclasses.replace(result, outcome=outcome, reason=reason)


def run_all(paths, verify_one) -> list[ProblemResult]:
    """Return the result of ``verify_one(path) -> ProblemResult`` for each path; errors become results.

    An ``InputError`` gives ``bad_input``, any other exception ``internal``, so
    one broken problem never hides the others. Ctrl-C stops the batch.
    """
    results = []
    for path in paths:
        start = time.perf_counter()
        try:
            results.append(verify_one(path))
        except InputError as exc:
            results.append(failed_result(path, exc, elapsed_s=time.perf_counter() - start))
        except Exception as exc:  # an internal error of one problem must not take the batch down
            results.append(failed_result(path, exc, internal=True, elapsed_s=time.perf_counter() - start))
    return results


def _is_problem_file(path: Path) -> bool:
    """Return True unless the file is valid TOML without a ``[plant]`` table (an ODE problem or other configuration)."""
    try:
        return "plant" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
        return True  # kept, so that verify reports what is wrong with it


def collect_problems(paths) -> list[Path]:
    """Return the problem files: each file as given, each directory's ``*.toml`` problem files below it, sorted.

    Below a directory, TOML files without a ``[plant]`` table are not problem
    files and are skipped; unreadable ones are kept so that verify reports them.
    """
    found: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            below = [f for f in sorted(p.rglob("*.toml")) if f.is_file() and _is_problem_file(f)]
            if not below:
                raise InputError(f"{p}: no problem files (*.toml with a [plant] table) below this directory")
            found += below
        elif p.is_file():
            found.append(p)
        else:
            raise InputError(f"{p}: no such problem file or directory")
    if not found:
        raise InputError("no problem files given; expected PROBLEM.toml files or directories holding them")
    unique = list(dict.fromkeys(f.resolve() for f in found))
    return [next(f for f in found if f.resolve() == u) for u in unique]


def outcome_exit_code(results) -> int:
    """Return the exit code of the most severe outcome of ``results`` (0 for none)."""
    results = list(results)
    if not results:
        return 0
    return EXIT_CODES[max((r.outcome for r in results), key=SEVERITY.index)]


def summary_table(results) -> str:
    """Return the terminal table: a line per problem (outcome, verdict, expectation, time, file), then the totals.

    Under each problem that did not pass, an indented line gives its reason.
    """
    results = list(results)
    width = max([len(r.name) for r in results] + [7])
    lines = [f"{'problem':<{width}}  {'outcome':<10}  {'verdict':<8}  {'expect':<8}  {'time':>8}  file"]
    for r in results:
        lines.append(f"{r.name:<{width}}  {r.outcome:<10}  {r.verdict or '-':<8}  {r.expect or '-':<8}  "
                     f"{r.elapsed_s:>7.2f}s  {r.path}")
        if r.outcome not in _PASSED:
            lines.append(f"    {r.reason}")
    counts = {o: sum(r.outcome == o for r in results) for o in SEVERITY}
    lines.append(f"{len(results)} problem{'s' if len(results) != 1 else ''}: " + ", ".join(f"{n} {o}" for o, n in counts.items() if n)
                 + f"; exit code {outcome_exit_code(results)}")
    return "\n".join(lines)


def summary(results) -> dict:
    """Return the JSON summary: version, exit code, counts per outcome and every result."""
    results = list(results)
    return {"fmireach_version": __version__, "exit_code": outcome_exit_code(results),
            "counts": {o: sum(r.outcome == o for r in results) for o in SEVERITY},
            "problems": [{**dataclasses.asdict(r), "exit_code": r.exit_code} for r in results]}


def write_summary(results, path) -> None:
    """Return nothing; write ``summary(results)`` as JSON to ``path`` atomically."""
    write_atomically(path, json.dumps(summary(results), indent=1, allow_nan=False).encode(), "--summary")


def junit_xml(results) -> ET.ElementTree:
    """Return the JUnit XML tree: one testsuite, one testcase per problem, failures and errors carrying the reason."""
    results = list(results)
    failures = sum(r.outcome not in _PASSED and r.outcome not in _ERRORS for r in results)
    errors = sum(r.outcome in _ERRORS for r in results)
    total = sum(r.elapsed_s for r in results)
    suites = ET.Element("testsuites", name="fmireach verify", tests=str(len(results)), failures=str(failures),
                        errors=str(errors), time=f"{total:.3f}")
    suite = ET.SubElement(suites, "testsuite", name="fmireach verify", tests=str(len(results)),
                          failures=str(failures), errors=str(errors), skipped="0", time=f"{total:.3f}")
    for r in results:
        case = ET.SubElement(suite, "testcase", name=r.name, classname=Path(r.path).as_posix(),
                             time=f"{r.elapsed_s:.3f}")
        if r.outcome not in _PASSED:
            tag = "error" if r.outcome in _ERRORS else "failure"
            verdict = r.verdict or "no verdict"
            element = ET.SubElement(case, tag, message=f"{r.outcome}: {verdict}", type=r.outcome)
            element.text = r.reason
        ET.SubElement(case, "system-out").text = f"verdict: {r.verdict or '-'}\n{r.reason}\n"
    ET.indent(suites)
    return ET.ElementTree(suites)


def write_junit(results, path) -> None:
    """Return nothing; write ``junit_xml(results)`` to ``path`` atomically (UTF-8, with an XML declaration)."""
    root = junit_xml(results).getroot()
    write_atomically(path, ET.tostring(root, encoding="utf-8", xml_declaration=True), "--junit")
