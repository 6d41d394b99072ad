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
from fmireach.arith.interval import Interval
from fmireach.arith.taylor_model import TaylorModel

NVARS, ORDER = 6, 8
TARGET_MS = {"product": 1.0, "sin": 10.0}


def dense_models(seed: int = 0):
    """Return two dense Taylor models (3,003 terms each) with small remainders."""
    rng = np.random.default_rng(seed)
    size = poly.monomial_table(NVARS, ORDER).size
    decay = 0.5 ** poly.monomial_table(NVARS, ORDER).degrees  # coefficients shrinking with the degree
    a = TaylorModel(rng.uniform(-1, 1, size) * decay * 0.2, Interval(-1e-9, 1e-9), NVARS, ORDER)
    b = TaylorModel(rng.uniform(-1, 1, size) * decay * 0.2, Interval(-1e-9, 1e-9), NVARS, ORDER)
    return a, b


def median_ms(fn, repeats: int) -> float:
    """Return the median wall time of ``fn()`` in milliseconds (one warm-up call first)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def run(repeats: int = 50) -> dict:
    """Return and print the medians (ms) of one product and one ``sin`` of dense models."""
    a, b = dense_models()
    figures = {"product": median_ms(lambda: a * b, repeats), "sin": median_ms(a.sin, max(5, repeats // 5))}
    terms = a.coeffs.size
    for name, ms in figures.items():
        print(f"{name:8s} {NVARS} vars order {ORDER} ({terms} terms): median {ms:7.3f} ms "
              f"(target <= {TARGET_MS[name]:g} ms)")
    prod, s = a * b, a.sin()
    print(f"remainder widths: product {float(prod.remainder.hi - prod.remainder.lo):.3e}, "
          f"sin {float(s.remainder.hi - s.remainder.lo):.3e}")
    return figures


@pytest.mark.bench
def test_bench_taylor_model():
    figures = run()
    assert set(figures) == set(TARGET_MS)


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
