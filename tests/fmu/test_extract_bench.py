"""Extraction time on large exported models (run with -m bench; prints medians)."""

from __future__ import annotations

import statistics
import time

import pytest

from fmireach.fmu.extract import cross_check, extract


def _chain(n: int) -> str:
    """Return a flat Modelica model of ``n`` nonlinearly coupled pendulums (2n states)."""
    lines = [f"model Chain{n}", "  parameter Real k = 0.5;", "  parameter Real g = 9.81;", "  input Real u(start = 0.0);"]
    for i in range(n):
        lines += [f"  Real q{i}(start = {0.01 * i});", f"  Real w{i}(start = 0.0);"]
    lines.append("equation")
    for i in range(n):
        left = f"q{i - 1}" if i > 0 else "0"
        right = f"q{i + 1}" if i < n - 1 else "0"
        force = "u" if i == 0 else "0"
        lines += [f"  der(q{i}) = w{i};",
                  f"  der(w{i}) = -g*sin(q{i}) + k*({left} - 2*q{i} + {right}) + k*sin({left} - q{i})*w{i} + {force};"]
    lines.append(f"end Chain{n};")
    return "\n".join(lines) + "\n"


@pytest.mark.bench
@pytest.mark.parametrize("n", [10, 50])
def test_extraction_time_of_large_models(tmp_path, n):
    from fmireach.fmu.export import export_file

    source = tmp_path / f"Chain{n}.mo"
    source.write_text(_chain(n))
    fmu = export_file(source, tmp_path / f"Chain{n}.fmu")
    times = []
    for _ in range(5):
        start = time.perf_counter()
        ode = extract(fmu)
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    result = cross_check(fmu, ode)
    check = time.perf_counter() - start
    assert result.passed and len(ode.states) == 2 * n
    print(f"\nChain{n}: {2 * n} states, extraction median {statistics.median(times):.3f} s "
          f"(min {min(times):.3f}), cross-check {check:.3f} s, max rel err {result.max_rel_err:.3g}")
