"""Every set class exported by fmireach.sets implements the ConvexSet protocol."""

from __future__ import annotations

import inspect

import numpy as np

import fmireach.sets as sets
from fmireach.sets import ConvexSet

REQUIRED = {"dim", "membership", "interval_hull", "support_function", "to_zonotope", "sample"}


def test_protocol_names_the_required_methods():
    assert ConvexSet.__abstractmethods__ == REQUIRED
    doc = inspect.getdoc(sets.protocol)
    assert all(f"``{name}" in doc for name in REQUIRED)  # the written protocol lists each of them


def test_every_exported_set_class_is_concrete():
    classes = [obj for obj in vars(sets).values() if inspect.isclass(obj) and issubclass(obj, ConvexSet)]
    assert {cls.__name__ for cls in classes} >= {"Box", "Zonotope", "StructuredZonotope"}
    for cls in classes:
        if cls is ConvexSet:
            continue
        assert not inspect.isabstract(cls), f"{cls.__name__} leaves {cls.__abstractmethods__} undefined"


def test_protocol_methods_answer_consistently():
    examples = [
        sets.Box([0.0, -1.0], [1.0, 1.0]),
        sets.Zonotope([2.0, 1.5], [[-0.5, 0.4, 0.3, 0.0], [0.3, 0.8, 0.0, 0.3]]),
        sets.StructuredZonotope([0.0, 0.0], [[1.0], [0.5]], [0.1, 0.2]),
    ]
    rng = np.random.default_rng(0)
    for s in examples:
        pts = s.sample(50, rng)
        assert pts.shape == (50, s.dim)
        assert np.all(s.contains(pts)) and np.all(s.membership(pts) == 1)
        # a box's corners lie on its zonotope's boundary, where membership may stay undecided
        assert np.all(s.to_zonotope().membership(pts) >= 0)
        assert np.all(s.interval_hull().contains(pts))
        d = rng.normal(size=(5, s.dim))
        assert np.all(pts @ d.T <= s.support_function(d))
