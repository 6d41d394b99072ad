"""Box: exact membership, enclosing centre/radius, splits that cover, support bounds, zonotope enclosure."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.sets import Box
from sets_exact import diag_witness_ok, floats, fr

SETTINGS = settings(max_examples=80, deadline=None)


@st.composite
def boxes(draw, dims=(1, 4), elements=None):
    n = draw(st.integers(*dims))
    a = draw(st.lists(floats() if elements is None else elements, min_size=n, max_size=n))
    b = draw(st.lists(floats() if elements is None else elements, min_size=n, max_size=n))
    return Box(np.minimum(a, b), np.maximum(a, b))


@SETTINGS
@given(boxes(elements=floats(-1070, 1023)))
def test_center_and_radius_enclose(box):
    c, r = fr(box.center), fr(box.radius)
    for lo, hi, ci, ri in zip(fr(box.lo), fr(box.hi), c, r):
        assert lo <= ci <= hi
        assert ci - ri <= lo and hi <= ci + ri


@SETTINGS
@given(boxes(), st.integers(0, 2**32 - 1))
def test_to_zonotope_contains_corners_and_samples(box, seed):
    z = box.to_zonotope()
    pts = np.vstack([box.vertices(), box.sample(20, np.random.default_rng(seed))])
    for x in pts:
        assert diag_witness_ok(z, fr(x), [])
    assert np.all(box.contains(pts))


@SETTINGS
@given(boxes(dims=(1, 3)), st.lists(st.integers(1, 4), min_size=3, max_size=3), st.integers(0, 2**32 - 1))
def test_split_cells_cover_the_box_and_stay_inside(box, counts, seed):
    counts = counts[: box.dim]
    cells = box.split(counts)
    assert len(cells) == int(np.prod(counts))
    for cell in cells:
        assert np.all(cell.lo >= box.lo) and np.all(cell.hi <= box.hi)
    pts = np.vstack([box.vertices(), box.sample(30, np.random.default_rng(seed))])
    covered = np.zeros(len(pts), dtype=bool)
    for cell in cells:
        covered |= cell.contains(pts)
    assert np.all(covered)
    # neighbours share their cut: the grid along each axis has no gap
    for i, k in enumerate(counts):
        cuts = sorted({float(c.lo[i]) for c in cells} | {float(c.hi[i]) for c in cells})
        assert cuts[0] == box.lo[i] and cuts[-1] == box.hi[i] and len(cuts) <= k + 1


def test_membership_is_exact_on_the_boundary():
    box = Box([0.0, -1.0], [1.0, 1.0])
    pts = [[0.0, -1.0], [1.0, 1.0], [np.nextafter(1.0, 2.0), 0.0], [0.5, np.nextafter(-1.0, -2.0)]]
    assert list(box.membership(pts)) == [1, 1, -1, -1]
    assert box.membership([0.5, 0.5]) == 1


@SETTINGS
@given(st.data(), boxes())
def test_support_function_bounds_every_corner(data, box):
    d = np.array(data.draw(st.lists(floats(), min_size=box.dim, max_size=box.dim)))
    h = Fraction(float(box.support_function(d)))
    dd = fr(d)
    for v in box.vertices():
        assert sum((a * b for a, b in zip(dd, fr(v))), Fraction(0)) <= h


def test_vertices_and_interval_hull():
    box = Box([0.0, 1.0], [2.0, 3.0])
    assert {tuple(v) for v in box.vertices()} == {(0.0, 1.0), (0.0, 3.0), (2.0, 1.0), (2.0, 3.0)}
    assert box.interval_hull() is box


def test_bad_boxes_say_what_to_fix():
    with pytest.raises(ValueError, match="dimension 1; swap"):
        Box([0.0, 2.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        Box([0.0], [np.inf])
    with pytest.raises(ValueError, match="positive"):
        Box([0.0], [1.0]).split([0])
