"""Zonotope operations: exact witnesses of containment with zero slack, column order, exact operations."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.errors import DomainError
from fmireach.sets import Box, StructuredZonotope, Zonotope
from sets_exact import (
    coefficient_samples,
    diag_witness_ok,
    exact_inside_2d3d,
    exact_point,
    floats,
    fr,
    matvec,
    vadd,
    zonotopes,
)

SETTINGS = settings(max_examples=60, deadline=None)


def _matrix(draw, rows, cols, elements=None):
    vals = draw(st.lists(floats() if elements is None else elements, min_size=rows * cols, max_size=rows * cols))
    return np.array(vals, dtype=np.float64).reshape(rows, cols)


@SETTINGS
@given(st.data(), zonotopes(), st.integers(1, 4), st.integers(0, 2**32 - 1))
def test_affine_map_contains_exact_image(data, z, m, seed):
    w = _matrix(data.draw, m, z.dim)
    b = np.array(data.draw(st.lists(floats(), min_size=m, max_size=m)))
    out = z.affine_map(w, b)
    assert out.ngens == z.ngens + m
    assert np.array_equal(out.generators[:, : z.ngens], w @ z.generators)  # columns keep their order
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 5):
        image = vadd(matvec(fr(w), exact_point(z, xi)), fr(b))
        assert diag_witness_ok(out, image, xi)


@SETTINGS
@given(st.data(), zonotopes(), st.integers(0, 2**32 - 1))
def test_linear_map_and_translate_contain_exact_images(data, z, seed):
    w = _matrix(data.draw, z.dim, z.dim)
    v = np.array(data.draw(st.lists(floats(), min_size=z.dim, max_size=z.dim)))
    mapped, moved = z.linear_map(w), z.translate(v)
    assert np.array_equal(moved.generators[:, : z.ngens], z.generators)
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 5):
        x = exact_point(z, xi)
        assert diag_witness_ok(mapped, matvec(fr(w), x), xi)
        assert diag_witness_ok(moved, vadd(x, fr(v)), xi)


@SETTINGS
@given(st.data(), zonotopes(dims=(2, 2)), st.integers(0, 2**32 - 1))
def test_minkowski_sum_contains_sums_of_points(data, z1, seed):
    z2 = data.draw(zonotopes(dims=(2, 2)))
    out = z1.minkowski_sum(z2)
    assert np.array_equal(out.generators[:, : z1.ngens + z2.ngens], np.hstack([z1.generators, z2.generators]))
    rng = np.random.default_rng(seed)
    for xi1, xi2 in zip(coefficient_samples(rng, z1.ngens, 4), coefficient_samples(rng, z2.ngens, 4)):
        total = vadd(exact_point(z1, xi1), exact_point(z2, xi2))
        assert diag_witness_ok(out, total, np.concatenate([xi1, xi2]))


def test_exact_operations_are_bitwise():
    z1 = Zonotope([1.0, 2.0], [[1.0, 0.5], [0.0, 0.25]])
    z2 = Zonotope([3.0], [[0.1, 0.2, 0.3]])
    prod = z1.cartesian_product(z2)
    assert np.array_equal(prod.center, [1.0, 2.0, 3.0])
    assert np.array_equal(prod.generators, [[1.0, 0.5, 0, 0, 0], [0, 0.25, 0, 0, 0], [0, 0, 0.1, 0.2, 0.3]])
    proj = prod.project([2, 0])
    assert np.array_equal(proj.center, [3.0, 1.0])
    assert np.array_equal(proj.generators, prod.generators[[2, 0]])
    padded = Zonotope([0.0], [[0.0, 1.0, 0.0, 2.0]])
    assert np.array_equal(padded.drop_zero_generators().generators, [[1.0, 2.0]])
    assert np.array_equal(padded.drop_zero_generators(keep=1).generators, [[0.0, 1.0, 2.0]])


def test_exact_translation_appends_zero_columns():
    z = Zonotope([1.0, 2.0], [[1.0], [1.0]])
    moved = z.translate([0.5, -2.0])
    assert np.array_equal(moved.center, [1.5, 0.0])
    assert np.array_equal(moved.generators, [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])


def test_rounding_translation_bounds_the_lost_part():
    z = Zonotope([1.0], [[1.0]])
    moved = z.translate([2.0**-60])
    assert moved.center[0] == 1.0
    assert moved.generators[0, 1] == 2.0**-60


@SETTINGS
@given(zonotopes(), st.integers(0, 2**32 - 1))
def test_interval_hull_contains_points(z, seed):
    hull = z.interval_hull()
    lo, hi = fr(hull.lo), fr(hull.hi)
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 8):
        x = exact_point(z, xi)
        assert all(a <= v <= b for a, v, b in zip(lo, x, hi))


@SETTINGS
@given(st.data(), zonotopes())
def test_support_function_bounds_exact_support(data, z):
    d = _matrix(data.draw, 3, z.dim)
    h = z.support_function(d)
    g = fr(z.generators)
    for row, bound in zip(d, h):
        dd = fr(row)
        exact = sum((a * b for a, b in zip(dd, fr(z.center))), Fraction(0))
        exact += sum((abs(sum((dd[i] * g[i][j] for i in range(z.dim)), Fraction(0))) for j in range(z.ngens)), Fraction(0))
        assert exact <= Fraction(float(bound))


def test_support_function_of_paper_zonotope():
    z = Zonotope([2.0, 1.5], [[-0.5, 0.4, 0.3, 0.0], [0.3, 0.8, 0.0, 0.3]])
    h = z.support_function(np.eye(2))
    assert Fraction(3.2) <= Fraction(float(h[0])) <= Fraction(3.2) + Fraction(1, 2**40)
    assert np.isscalar(z.support_function([1.0, 0.0]))


@settings(max_examples=30, deadline=None)
@given(zonotopes(dims=(1, 3), gens=(1, 5), elements=floats(-4, 4)), st.integers(0, 2**32 - 1))
def test_sample_points_are_inside(z, seed):
    points = z.sample(40, np.random.default_rng(seed))
    assert points.shape == (40, z.dim)
    for x in points:
        truth = exact_inside_2d3d(z.center, z.generators, fr(x))
        # a flat zonotope has no interior to prove membership in: its samples fall back to the centre
        assert truth or (truth is None and np.array_equal(x, z.center))


def test_overflow_is_a_domain_error():
    z = Zonotope([1e300, 1e300], [[1e300], [1e300]])
    with pytest.raises(DomainError, match="overflow"):
        z.affine_map([[1e300, 1e300]])


def test_bad_shapes_name_the_operation():
    z = Zonotope([0.0, 0.0], np.eye(2))
    with pytest.raises(ValueError, match="affine_map"):
        z.affine_map(np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        Zonotope([0.0, 0.0], np.eye(3))


def test_vertices_2d_are_sign_vertices():
    z = Zonotope([1.0, -1.0], [[1.0, 2.0, 0.0], [1.0, -1.0, 3.0]])
    verts = z.vertices_2d()
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T
    corners = {tuple(z.center + z.generators @ s) for s in signs}
    assert len(verts) == 6
    assert all(tuple(v) in corners for v in verts)
    area = 0.5 * np.sum(verts[:, 0] * np.roll(verts[:, 1], -1) - np.roll(verts[:, 0], -1) * verts[:, 1])
    # a zonotope's area is the sum over generator pairs of 4 |det(g_i, g_j)|
    assert area == 4 * (3 + 3 + 6)


def test_structured_subclass_keeps_its_blocks():
    s = StructuredZonotope([2.0, 1.5], [[-0.5, 0.4], [0.3, 0.8]], [-0.3, 0.3])
    assert s.q == 2
    assert np.array_equal(s.generators, [[-0.5, 0.4, 0.3, 0.0], [0.3, 0.8, 0.0, 0.3]])
    assert s.structured(2) is s
    assert type(s.translate([0.0, 0.0])) is Zonotope
    assert isinstance(Box([0.0], [1.0]).to_zonotope(), Zonotope)


@settings(max_examples=60, deadline=None)
@given(st.data(), zonotopes(dims=(1, 3), gens=(0, 4), elements=floats(-1070, 1020)), st.integers(0, 2**32 - 1))
def test_affine_map_near_underflow_and_overflow(data, z, seed):
    w = _matrix(data.draw, 2, z.dim, floats(-1070, 1020))
    try:
        out = z.affine_map(w)
    except DomainError:
        return  # an overflowed image is refused, never returned
    for xi in coefficient_samples(np.random.default_rng(seed), z.ngens, 3):
        assert diag_witness_ok(out, matvec(fr(w), exact_point(z, xi)), xi)
