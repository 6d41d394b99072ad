"""Order reduction and structured zonotopes: result ⊇ input by exact witnesses, kept columns untouched."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.sets import StructuredZonotope, Zonotope
from sets_exact import coefficient_samples, exact_point, fr, zonotopes

SETTINGS = settings(max_examples=60, deadline=None)


def _boxed_witness_ok(z, out, keep, survivors, xi):
    """Return whether c + G xi lies in ``out`` with the natural witness: kept/surviving columns reuse xi."""
    n = z.dim
    boxed = [j for j in range(keep, z.ngens) if j not in survivors]
    g = fr(z.generators)
    x = exact_point(z, xi)
    head = list(range(keep)) + survivors
    assert np.array_equal(out.generators[:, : len(head)], z.generators[:, head])
    diag = out.generators[:, len(head) :]
    assert diag.shape == (n, n) and np.all(diag == np.diag(np.diag(diag)))
    for i in range(n):
        part = sum((g[i][j] * Fraction(float(xi[j])) for j in boxed), Fraction(0))
        rest = x[i] - Fraction(float(out.center[i])) - sum(
            (g[i][j] * Fraction(float(xi[j])) for j in head), Fraction(0)
        )
        assert rest == part
        if abs(part) > Fraction(float(diag[i, i])):
            return False
    return True


def _survivors(z, out, keep):
    """Return the original indices of the columns ``out`` kept after the first ``keep``, in order."""
    found, j = [], keep
    for col in out.generators[:, keep : out.ngens - z.dim].T:
        while not np.array_equal(z.generators[:, j], col):
            j += 1
        found.append(j)
        j += 1
    return found


@SETTINGS
@given(zonotopes(dims=(1, 3), gens=(0, 10)), st.integers(0, 12), st.integers(0, 4), st.integers(0, 2**32 - 1))
def test_girard_reduction_contains_input(z, limit, keep, seed):
    keep = min(keep, z.ngens)
    out = z.reduce(max_generators=limit, keep=keep)
    if z.ngens <= limit:
        assert out is z
        return
    assert out.ngens <= max(limit, keep + z.dim)
    assert np.array_equal(out.center, z.center)
    survivors = _survivors(z, out, keep)
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 6):
        assert _boxed_witness_ok(z, out, keep, survivors, xi)


def test_girard_boxes_the_most_box_like_generators():
    z = Zonotope([0.0, 0.0], [[1.0, 1.0, 0.5, 3.0, 0.0], [1.0, -1.0, 0.0, 0.0, 0.5]])
    out = z.reduce(max_generators=4)
    # scores |g|_1 - |g|_inf: 1, 1, 0, 0, 0 -> the last three are boxed, the first two survive in order
    assert np.array_equal(out.generators[:, :2], z.generators[:, :2])
    assert out.generators[1, 3] == 0.5  # a single boxed entry in a row is exact
    assert out.generators[0, 2] == 3.5  # exact sums stay exact
    assert out.generators[0, 3] == out.generators[1, 2] == 0.0
    assert z.reduce(order=2).ngens == 4


@SETTINGS
@given(zonotopes(dims=(1, 3), gens=(0, 8)), st.integers(0, 8), st.integers(0, 2**32 - 1))
def test_structured_contains_input_and_keeps_tracked_columns(z, q, seed):
    q = min(q, z.ngens)
    s = z.structured(q)
    assert isinstance(s, StructuredZonotope) and s.q == q
    assert np.array_equal(s.tracked, z.generators[:, :q])
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 6):
        assert _boxed_witness_ok(z, s, q, [], xi)


def test_structured_of_structured_is_bitwise_identical():
    z = Zonotope([2.0, 1.5], [[-0.5, 0.4, 0.3, 0.0], [0.3, 0.8, 0.0, 0.3]])
    s = z.structured(2)
    assert np.array_equal(s.generators, z.generators) and np.array_equal(s.box_radius, [0.3, 0.3])


def test_reduce_needs_one_target():
    z = Zonotope([0.0], [[1.0, 2.0]])
    with pytest.raises(ValueError, match="exactly one"):
        z.reduce()
    with pytest.raises(ValueError, match="q = 3"):
        z.structured(3)
