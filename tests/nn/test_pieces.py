"""Piecewise network bounds joined into one affine enclosure: soundness in exact arithmetic, and the gain."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from nn_nets import benchmark_path, reference_outputs

from fmireach.nn import PropagationOptions, load, propagate_pieces
from fmireach.sets import StructuredZonotope


def _quadrotor():
    path = benchmark_path("quadrotor/controller.onnx")
    return path, load(path)


def _input(radius):
    """Return the quadrotor's input set: tracked columns on the six wide inputs, a boxed part on two of them.

    Dyadic entries, so that sampled points are computed exactly.
    """
    tracked = np.zeros((12, 6))
    tracked[np.arange(6), np.arange(6)] = radius
    tracked[2, 5] = radius / 4  # h also moves with the sixth variable: the split is not along an axis only
    box = np.zeros(12)
    box[[2, 5]] = radius / 64
    return StructuredZonotope(np.zeros(12), tracked, box)


def test_joined_bound_encloses_the_network_at_the_same_tracked_point():
    path, net = _quadrotor()
    z = _input(0.375)
    out = propagate_pieces(net, z, 6, 16, PropagationOptions())
    rng = np.random.default_rng(3)
    grid = 2.0**-12
    xi = np.round(rng.uniform(-1, 1, (400, 6)) / grid) * grid
    xi[:64] = np.sign(xi[:64])  # vertices of the tracked box
    e = np.round(rng.uniform(-1, 1, (400, 2)) / grid) * grid
    e[:32] = np.sign(e[:32])
    x = xi @ z.tracked.T
    x[:, [2, 5]] += e * z.box_radius[[2, 5]]
    y = reference_outputs(path, x, net.precision).astype(np.float64)
    for j in range(400):
        for col, i in enumerate((2, 5)):  # the premise: the sampled points are exactly the set's points
            exact = sum(Fraction(float(g)) * Fraction(float(v)) for g, v in zip(z.tracked[i], xi[j]))
            assert Fraction(float(x[j, i])) == exact + Fraction(float(e[j, col])) * Fraction(float(z.box_radius[i]))
        for k in range(3):
            fit = Fraction(float(out.center[k])) + sum(Fraction(float(m)) * Fraction(float(v))
                                                       for m, v in zip(out.tracked[k], xi[j]))
            assert abs(Fraction(float(y[j, k])) - fit) <= Fraction(float(out.box_radius[k]))


def test_pieces_shrink_the_sigmoid_relaxation_of_the_torques():
    _, net = _quadrotor()
    z = _input(0.375)
    whole = propagate_pieces(net, z, 6, 1, PropagationOptions())
    reference = net.propagate(z).structured(6)
    assert np.array_equal(whole.generators, reference.generators) and np.array_equal(whole.center, reference.center)
    split = propagate_pieces(net, z, 6, 64, PropagationOptions())
    # the torques barely move over the box, but the whole box's DeepZ bands add up over 192 neurons
    assert np.all(split.box_radius <= whole.box_radius)
    assert np.all(split.box_radius[1:] < 0.1 * whole.box_radius[1:])
