"""Benchmark of Taylor-model kernels: medians of a dense product and of ``sin`` in 6 variables, order 8.

Run with ``pytest tests/arith/bench_taylor_model.py -m bench -s`` or as a script
(``python tests/arith/bench_taylor_model.py [repeats]``). Targets on a 2-core
machine: at most 1 ms per product and 10 ms per ``sin``, remainder and rounding
bounds included.
"""

import statistics
import sys
import time

import numpy as np
import pytest

from fmireach.arith import poly
from fmireach.arith.basis import basis
from fmireach.arith.interval import Interval
from fmireach.arith.taylor_model import TaylorModel

NVARS, ORDER = 6, 8
TARGET_MS = {"product": 1.0, "sin": 10.0}


def dense_models(seed: int = 0):
    """Return two dense Taylor models (3,003 terms each) with small remainders."""
    rng = np.random.default_rng(seed)
    size = basis(NVARS, ORDER).size
    # coefficients shrinking with the degree, as in the flowpipe of a small initial set
    decay = 0.05 ** basis(NVARS, ORDER).degrees
    a = TaylorModel(rng.uniform(-1, 1, size) * decay, Interval(-1e-9, 1e-9), NVARS, ORDER)
    b = TaylorModel(rng.uniform(-1, 1, size) * decay, Interval(-1e-9, 1e-9), NVARS, ORDER)
    return a, b


def median_ms(fn, repeats: int, clock=time.perf_counter) -> float:
    """Return the median time of ``fn()`` by ``clock`` in milliseconds (one warm-up call first)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return 1e3 * statistics.median(times)


def run(repeats: int = 50) -> dict:
    """Return and print the medians (ms, wall clock) of one product and one ``sin`` of dense models.

    CPU-time medians are printed beside them: on a shared machine the wall clock
    also counts the time the process waited for a core.
    """
    a, b = dense_models()
    cases = {"product": (lambda: a * b, repeats), "sin": (a.sin, max(5, repeats // 5))}
    figures = {}
    terms = a.coeffs.size
    for name, (fn, n) in cases.items():
        figures[name] = median_ms(fn, n)
        cpu = median_ms(fn, n, time.process_time)
        print(f"{name:8s} {NVARS} vars order {ORDER} ({terms} terms): median {figures[name]:7.3f} ms wall, "
              f"{cpu:7.3f} ms CPU (target <= {TARGET_MS[name]:g} ms)")
    prod, s = a * b, a.sin()
    print(f"remainder widths: product {float(prod.remainder.width()):.3e}, sin {float(s.remainder.width()):.3e}")
    return figures


@pytest.mark.bench
def test_bench_taylor_model():
    figures = run()
    assert set(figures) == set(TARGET_MS)


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
