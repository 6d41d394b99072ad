"""The reach tube as arrays: made from the cells' segments, written as the report's rows and read back exactly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fmireach.reach.report import _finite
from fmireach.sets import Tube

floats = st.floats(allow_nan=False, allow_infinity=False, width=64)  # an unbounded end is -inf / inf


@settings(max_examples=100, deadline=None)
@given(st.lists(st.lists(st.tuples(floats, floats, st.lists(st.one_of(floats, st.just(-math.inf)), min_size=2,
                                                            max_size=2),
                                   st.lists(st.one_of(floats, st.just(math.inf)), min_size=2, max_size=2)),
                         max_size=4), max_size=4))
def test_report_rows_read_back_bit_for_bit(cells):
    tube = Tube.from_cells(cells, 2)
    assert len(tube) == sum(len(c) for c in cells)
    assert tube.cell.tolist() == [i for i, c in enumerate(cells) for _ in c]
    assert tube.t.tolist() == [[a, b] for c in cells for a, b, _, _ in c]
    # through JSON as the report writes it (non-finite ends as null) and back
    rows = json.loads(json.dumps(_finite(tube.to_json()), allow_nan=False))
    back = Tube.of(rows, 2)
    for a, b in ((tube.cell, back.cell), (tube.t, back.t), (tube.lo, back.lo), (tube.hi, back.hi)):
        assert a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))  # bit for bit, -0.0 too
    assert Tube.of(back, 2) is back


def test_report_rows_read_none_as_unbounded_and_a_missing_cell_as_0():
    tube = Tube.of([{"t": [0.0, 0.5], "lo": [1.0, None], "hi": [2.0, None]}], 2)
    assert tube.cell.tolist() == [0] and tube.t.tolist() == [[0.0, 0.5]]
    assert tube.lo.tolist() == [[1.0, -math.inf]] and tube.hi.tolist() == [[2.0, math.inf]]
    assert Tube.of([], 3).lo.shape == (0, 3) and Tube.from_cells([[], []], 3).hi.shape == (0, 3)


def test_rows_of_the_wrong_width_are_refused_naming_the_row():
    rows = [{"cell": 0, "t": [0, 1], "lo": [0.0, 0.0], "hi": [1.0, 1.0]},
            {"cell": 0, "t": [1, 2], "lo": [0.0], "hi": [1.0, 1.0]}]
    with pytest.raises(ValueError, match="segment 1: lo has 1 entries for 2 states"):
        Tube.of(rows, 2)
    with pytest.raises(ValueError, match="the tube has 2 states, expected 3"):
        Tube.of(Tube.of(rows[:1], 2), 3)


def test_the_arrays_are_read_only():
    tube = Tube.from_cells([[(0.0, 1.0, [0.0], [1.0])]], 1)
    with pytest.raises(ValueError):
        tube.lo[0, 0] = 5.0
