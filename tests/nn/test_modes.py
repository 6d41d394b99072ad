"""Mode controllers (``fmireach.nn.modes``): the argmax over a zonotope, the rule on points and on sets."""

from __future__ import annotations

import numpy as np
import pytest

from fmireach.arith import Interval
from fmireach.expr import parse, parse_condition
from fmireach.nn.modes import CompiledRule, ModeRule, ModeSwitch, possible_modes


def _argmax_samples(center, generators, count=20000, seed=0):
    rng = np.random.default_rng(seed)
    g = np.asarray(generators, dtype=np.float64)
    xi = rng.uniform(-1, 1, (count, g.shape[1]))
    xi[:8] = np.sign(rng.uniform(-1, 1, (8, g.shape[1])))  # some vertices
    return set(np.argmax(np.asarray(center) + xi @ g.T, axis=1).tolist())


def test_a_score_proved_below_another_is_not_possible():
    # y0 in [-1, 1], y1 in [1.5, 2.5], y2 in [-3, -1]: only 1 can be the largest
    assert possible_modes([0.0, 2.0, -2.0], [[1.0], [0.5], [1.0]]) == (1,)


def test_shared_generators_cancel_in_the_difference():
    # the intervals of y0 and y1 overlap, but y1 - y0 = 0.1 everywhere: y1 always wins
    c, g = [0.0, 0.1], [[1.0, 0.0], [1.0, 0.0]]
    assert possible_modes(c, g) == (1,)
    assert _argmax_samples(c, g) == {1}


def test_undecided_scores_are_all_possible_and_contain_every_sampled_argmax():
    c, g = [0.0, 0.2, -5.0], [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]]
    possible = possible_modes(c, g)
    assert possible == (0, 1)
    assert _argmax_samples(c, g) <= set(possible)
    assert _argmax_samples(c, g) == {0, 1}


def test_a_difference_of_exactly_zero_is_not_a_proof():
    # equal scores: whichever tie rule, both stay possible
    assert possible_modes([1.0, 1.0], [[0.0], [0.0]]) == (0, 1)
    # a difference of an ulp is within the bound's own rounding allowance (undecided: sound); 1e-9 is proved
    assert possible_modes([1.0, 1.0 + 2**-52], [[0.0], [0.0]]) == (0, 1)
    assert possible_modes([1.0, 1.0 + 1e-9], [[0.0], [0.0]]) == (1,)


@pytest.mark.parametrize("seed", range(5))
def test_random_zonotopes_contain_their_sampled_argmax(seed):
    rng = np.random.default_rng(seed)
    c = rng.normal(size=6)
    g = rng.normal(size=(6, 3)) * 0.3
    assert _argmax_samples(c, g, seed=seed) <= set(possible_modes(c, g))


def _switch() -> ModeSwitch:
    """Three modes: A drives u = 0, B u = -1 (0 when kept with x <= 0), C u = 2 * x."""
    where = parse_condition("x <= 0", {"x"}).inequalities
    rules = (ModeRule((("u", parse("0")),)),
             ModeRule((("u", parse("-1")),), where, (("u", parse("0")),)),
             ModeRule((("u", parse("2 * x", {"x"})),)))
    return ModeSwitch("m", ("A", "B", "C"), 0, (), rules)


def test_the_rule_on_points_takes_the_argmax_and_the_kept_case():
    rule = CompiledRule(_switch(), ["x"])
    previous = np.array([0, 1, 1, 2, 1])
    scores = np.array([[1.0, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 3]])
    x = np.array([[5.0], [-1.0], [1.0], [3.0], [4.0]])
    new, u = rule.choose(previous, scores, x)
    assert new.tolist() == [0, 1, 1, 2, 2]
    # kept B with x <= 0: 0; kept B with x > 0: -1; C: 2 x
    assert u[:, 0].tolist() == [0.0, 0.0, -1.0, 6.0, 8.0]


def test_the_kept_condition_over_a_set_is_true_false_or_undecided():
    rule = CompiledRule(_switch(), ["x"])
    assert rule.kept_truth(1, [Interval(-2.0, -1.0)]) is True
    assert rule.kept_truth(1, [Interval(0.5, 1.0)]) is False
    assert rule.kept_truth(1, [Interval(-1.0, 1.0)]) is None
    assert rule.kept_truth(0, [Interval(-1.0, 1.0)]) is False  # a mode without the condition
