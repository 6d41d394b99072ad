"""Membership: constructed inside/outside points, agreement with an exact oracle, both decision procedures."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.sets import Zonotope
from fmireach.sets import membership as mem
from sets_exact import exact_inside_2d3d, exact_slack, floats, fr, zonotopes


def _integer_zonotope(rng, n, p):
    return Zonotope(rng.integers(-5, 6, size=n).astype(float), rng.integers(-4, 5, size=(n, p)).astype(float))


def _constructed(rng, z, count):
    """Return points inside with margin (xi in eighths, |xi| <= 7/8) and outside (a vertex pushed out), exact floats."""
    xi = rng.integers(-7, 8, size=(count, z.ngens)) / 8.0
    inside = z.center + xi @ z.generators.T
    d = rng.integers(-3, 4, size=(count, z.dim)).astype(float)
    d[np.all(d == 0, axis=1), 0] = 1.0
    vertex = z.center + np.sign(d @ z.generators) @ z.generators.T
    outside = vertex + d / 8.0
    return inside, outside


@pytest.fixture(params=["facets", "coefficients"])
def procedure(request, monkeypatch):
    if request.param == "coefficients":
        monkeypatch.setattr(mem, "MAX_FACETS", -1)
    return request.param


@pytest.mark.parametrize("n,p", [(1, 3), (2, 2), (2, 6), (3, 3), (3, 7), (4, 6), (5, 9)])
def test_constructed_points(n, p, procedure):
    rng = np.random.default_rng(10 * n + p)
    z = _integer_zonotope(rng, n, p)
    while np.linalg.matrix_rank(z.generators) < n:
        z = _integer_zonotope(rng, n, p)
    inside, outside = _constructed(rng, z, 60)
    assert np.all(z.membership(inside) == 1)
    assert np.all(z.membership(outside) == -1)
    assert np.all(z.contains(inside)) and not np.any(z.contains(outside))


@settings(max_examples=40, deadline=None)
@given(zonotopes(dims=(2, 3), gens=(1, 5), elements=floats(-20, 20)), st.integers(0, 2**32 - 1))
def test_decisions_agree_with_exact_oracle(z, seed):
    rng = np.random.default_rng(seed)
    hull = z.interval_hull()
    # points spread around the set, and points on its boundary (vertices, rounded)
    pts = rng.uniform(hull.lo - 0.1 * (hull.hi - hull.lo), hull.hi + 0.1 * (hull.hi - hull.lo), size=(30, z.dim))
    pts = np.vstack([pts, z.center + rng.choice([-1.0, 1.0], size=(10, z.ngens)) @ z.generators.T])
    for decided in (z.membership(pts), mem._by_coefficients(z.center, z.generators, pts)):
        for x, m in zip(pts, decided):
            truth = exact_inside_2d3d(z.center, z.generators, fr(x))
            if m != 0 and truth is not None:
                assert (m == 1) == truth
            if truth is None:
                assert m != 1


@settings(max_examples=40, deadline=None)
@given(zonotopes(dims=(2, 2), gens=(2, 5), elements=floats(-10, 10)), st.integers(0, 2**32 - 1))
def test_undecided_only_near_the_boundary(z, seed):
    if abs(np.linalg.det(z.generators[:, :2])) < 1e-3 * np.prod(np.abs(z.generators[:, :2]).max(axis=0)):
        return
    rng = np.random.default_rng(seed)
    hull = z.interval_hull()
    pts = rng.uniform(hull.lo, hull.hi, size=(50, 2))
    for x, m in zip(pts, z.membership(pts)):
        if m == 0:
            assert abs(exact_slack(z.center, z.generators, fr(x))) < 2.0**-40


def test_flat_zonotopes():
    segment = Zonotope([0.0, 0.0], [[1.0], [0.0]])
    assert segment.membership([0.5, 0.0]) == 1
    assert segment.membership([0.5, 2.0**-1074]) == -1
    assert segment.membership([5.0, 0.0]) == -1
    diagonal = Zonotope([0.0, 0.0], [[1.0], [1.0]])
    assert diagonal.membership([0.5, 0.5]) == 0  # no interior: never proved inside
    assert diagonal.membership([0.5, 0.6]) == -1
    assert diagonal.membership([2.0, 2.0]) == -1
    point = Zonotope([1.0, 2.0], np.zeros((2, 3)))
    assert list(point.membership([[1.0, 2.0], [1.0, 2.0000000000000004]])) == [1, -1]
    plane = Zonotope([0.0, 0.0, 0.0], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    assert plane.membership([0.5, 0.25, 0.75]) == 0
    assert plane.membership([0.5, 0.25, 0.8]) == -1


def test_facet_normals_are_exact_for_nearly_parallel_generators():
    # g1 and g2 nearly parallel: a thin slab whose facet normal g1 x g2 is small but must not be lost
    g1 = np.array([1.0, 1.0, 1.0])
    g2 = np.array([1.0, 1.0, 1.0 + 2.0**-20])
    z = Zonotope([0.0, 0.0, 0.0], np.column_stack([g1, g2, [1.0, 0.0, 0.0]]))
    normals, _ = mem._exact_normals(z.generators)
    assert normals.shape[0] == 3
    assert list(z.membership([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.5, 0.5]])) == [1, 1, 1]
    assert z.membership([0.5, 0.5, 0.5 + 2.0**-18]) == -1
    assert exact_inside_2d3d(z.center, z.generators, fr([0.5, 0.5, 0.5 + 2.0**-18])) is False


def test_single_point_returns_a_scalar_and_bad_shapes_raise():
    z = Zonotope([0.0, 0.0], np.eye(2))
    assert z.membership([0.0, 0.0]) == 1
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        z.membership([[0.0, 0.0, 0.0]])


def test_non_finite_points_are_undecided():
    z = Zonotope([0.0], [[1.0]])
    assert list(z.membership([[np.nan], [np.inf], [0.5]])) == [0, 0, 1]


@settings(max_examples=25, deadline=None)
@given(zonotopes(dims=(4, 5), gens=(4, 7), elements=floats(-6, 6)), st.integers(0, 2**32 - 1))
def test_both_procedures_never_contradict_in_higher_dimension(z, seed):
    rng = np.random.default_rng(seed)
    hull = z.interval_hull()
    pts = rng.uniform(hull.lo, hull.hi, size=(40, z.dim))
    by_facets = mem._by_facets(z.center, z.generators, pts)
    by_coefficients = mem._by_coefficients(z.center, z.generators, pts)
    assert not np.any(by_facets * by_coefficients == -1)


def test_exact_determinants():
    rng = np.random.default_rng(3)
    for size in range(1, 6):
        for _ in range(20):
            m = rng.integers(-9, 10, size=(size, size))
            assert mem._det(m.tolist()) == round(np.linalg.det(m))


@pytest.mark.bench
@pytest.mark.parametrize("n,p", [(1, 20), (2, 20), (3, 20), (4, 10), (6, 12), (6, 30)])
def test_bench_membership_of_ten_thousand_points(n, p):
    import time

    rng = np.random.default_rng(n * p)
    z = Zonotope(rng.normal(size=n), rng.normal(size=(n, p)))
    hull = z.interval_hull()
    pts = np.vstack([z.sample(5000, rng), rng.uniform(hull.lo, hull.hi, size=(5000, n))])
    times = []
    for _ in range(3):
        start = time.perf_counter()
        decided = z.membership(pts)
        times.append(time.perf_counter() - start)
    undecided = int(np.sum(decided == 0))
    print(f"membership n={n} p={p}: 10,000 points, median {np.median(times):.3f} s, {undecided} undecided")
