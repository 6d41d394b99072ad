"""Network: evaluation equal to onnxruntime, sampling soundness with exact membership, exact-arithmetic containment."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from nn_nets import BENCHMARK_BOXES, GENERATED, benchmark_path, generated, reference_outputs

from fmireach.errors import DomainError, ONNXError
from fmireach.nn import PropagationOptions, load
from fmireach.sets import Zonotope
from fmireach.sets.membership import membership, verify_coefficients

OPSETS = (7, 8, 9, 11, 12, 13, 15, 17, 19, 21)
TOLERANCE = {"float64": 1e-12, "float32": 1e-5}


def _benchmark(name):
    return benchmark_path(name)


#: Bits of the sampling grids: generators on 2**-GRID of their row's size, coefficients on 2**-GRID.
GRID = 16


def _random_zonotope(lo, hi, rng, extra=3):
    """Return ``(c, G)``: a random zonotope inside the box with ``n + extra`` generators (none along fixed axes).

    Entries lie on binary grids so that sampled points ``c + G e`` are computed
    exactly: a point rounded off the input set could leave the propagated set.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = lo.size
    G = rng.normal(size=(n, n + extra))
    G *= ((hi - lo) / 2 / np.abs(G).sum(axis=1))[:, None]
    step = np.exp2(np.floor(np.log2(np.maximum(np.abs(G).max(axis=1), 1e-300))) - GRID)
    G = np.trunc(G / step[:, None]) * step[:, None]
    fine = step * 2.0**-GRID
    moving = np.any(G != 0.0, axis=1)
    c = np.where(moving, np.round((lo + hi) / 2 / np.where(moving, fine, 1.0)) * fine, (lo + hi) / 2)
    return c, G


def _samples(c, G, rng, count):
    """Return ``(points, coefficients)``: ``count`` points of the zonotope, a tenth of them near vertices.

    Coefficients stay within ±0.99: where the output set is flat up to rounding
    boxes, images of exact vertices lie within rounding of its boundary, where a
    floating-point membership proof cannot decide. Points are exact (see ``_random_zonotope``).
    """
    e = rng.uniform(-0.99, 0.99, size=(count, G.shape[1]))
    e[: count // 10] = np.sign(e[: count // 10]) * 0.99
    e = np.round(e * 2.0**GRID) * 2.0**-GRID
    x = c + e @ G.T
    for i in range(0, count, max(1, count // 7)):
        exact = [Fraction(float(ci)) + sum(Fraction(float(g)) * Fraction(float(v)) for g, v in zip(row, e[i]))
                 for ci, row in zip(c, G)]
        assert [Fraction(float(v)) for v in x[i]] == exact
    return x, e


def _prove_inside(cz, Gz, y, e):
    """Return, per point, +1 if proved inside the zonotope ``(cz, Gz)``, else 0 or -1.

    The zonotope is split into the Cartesian product of its blocks of coordinates
    that share generators. A one-coordinate block is an interval, decided exactly
    in Fractions (clipped outputs sit exactly on its ends). In larger blocks a
    witness is tried first: the sample's own input coefficients ``e`` for the
    input's columns and a least-squares fit for the others, proved or not by
    ``verify_coefficients`` (this also decides sets flat up to rounding boxes);
    the general rigorous membership test takes the points left over, then a
    linear-program witness, corrected exactly in Fractions if need be.
    """
    verdict = np.ones(y.shape[0], dtype=np.int8)
    for rows in _blocks(Gz):
        cols = np.flatnonzero(np.any(Gz[rows] != 0.0, axis=0))
        if rows.size == 1:
            radius = sum(Fraction(abs(float(g))) for g in Gz[rows[0], cols])
            centre = Fraction(float(cz[rows[0]]))
            inside = np.array([abs(Fraction(float(v)) - centre) <= radius for v in y[:, rows[0]]])
            verdict = np.minimum(verdict, np.where(inside, 1, -1).astype(np.int8))
            continue
        c, G, p = cz[rows], Gz[np.ix_(rows, cols)], y[:, rows]
        part = np.zeros(y.shape[0], dtype=np.int8)
        fixed = cols < e.shape[1]
        if fixed.any() and (~fixed).any():
            residual = p - c - e[:, cols[fixed]] @ G[:, fixed].T
            rest = np.linalg.lstsq(G[:, ~fixed], residual.T, rcond=None)[0].T
            xi = np.empty((y.shape[0], cols.size))
            xi[:, fixed], xi[:, ~fixed] = e[:, cols[fixed]], rest
            part[verify_coefficients(c, G, p, xi)] = 1
        open_ = np.flatnonzero(part == 0)
        if open_.size:
            part[open_] = membership(c, G, p[open_])
        open_ = np.flatnonzero(part == 0)
        if open_.size and fixed.any() and (~fixed).any():
            # last resort for thin sets: the least-max-norm fit of the other columns by a linear program,
            # proved in floating point or else corrected exactly in Fractions
            residual = p[open_] - c - e[np.ix_(open_, cols[fixed])] @ G[:, fixed].T
            xi = np.empty((open_.size, cols.size))
            xi[:, fixed] = e[np.ix_(open_, cols[fixed])]
            xi[:, ~fixed] = [_least_max_norm(G[:, ~fixed], r) for r in residual]
            proved = verify_coefficients(c, G, p[open_], xi)
            proved |= np.array([not ok and _exact_witness(c, G, pt, x) for ok, pt, x in zip(proved, p[open_], xi)], bool)
            part[open_[proved]] = 1
        verdict = np.minimum(verdict, part)
    return verdict


def _least_max_norm(A, b):
    """Return ``x`` minimising ``max |x_j|`` subject to ``A x = b``, a candidate witness.

    The equations are whitened first (``S^-1 U^T`` of ``A``'s SVD) so that thin
    directions are solved as accurately as thick ones.
    """
    from scipy.optimize import linprog

    u, sv, _ = np.linalg.svd(A, full_matrices=False)
    keep = sv > sv[0] * 1e-300
    w = u[:, keep].T / sv[keep, None]
    A, b = w @ A, w @ b
    m = A.shape[1]
    eye, ones = np.eye(m), np.ones((m, 1))
    res = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.block([[eye, -ones], [-eye, -ones]]), b_ub=np.zeros(2 * m),
                  A_eq=np.hstack([A, np.zeros((A.shape[0], 1))]), b_eq=b, bounds=[(None, None)] * m + [(0, None)])
    return res.x[:m] if res.status == 0 else np.full(m, np.inf)


def _exact_witness(c, G, point, xi):
    """Return whether ``point`` is proved in the zonotope in Fractions, correcting the witness ``xi`` exactly.

    The exact residual ``point - c - G xi`` is absorbed by solving ``B delta = residual``
    exactly on a basis ``B`` of columns; the point is inside if ``|xi + delta| <= 1``.
    """
    import scipy.linalg

    if not np.all(np.isfinite(xi)):
        return False
    n = G.shape[0]
    basis = scipy.linalg.qr(G, pivoting=True, mode="economic")[2][:n]
    if basis.size < n:
        return False
    Fx = [Fraction(float(v)) for v in xi]
    rows = [[Fraction(float(G[i, j])) for j in basis] for i in range(n)]
    rhs = [Fraction(float(point[i])) - Fraction(float(c[i])) - sum(Fraction(float(G[i, j])) * Fx[j] for j in range(G.shape[1]))
           for i in range(n)]
    for k in range(n):  # Gaussian elimination with exact pivots
        piv = next((r for r in range(k, n) if rows[r][k] != 0), None)
        if piv is None:
            return False
        rows[k], rows[piv], rhs[k], rhs[piv] = rows[piv], rows[k], rhs[piv], rhs[k]
        for r in range(n):
            if r != k and rows[r][k] != 0:
                f = rows[r][k] / rows[k][k]
                rows[r] = [a - f * b for a, b in zip(rows[r], rows[k])]
                rhs[r] -= f * rhs[k]
    for k, j in enumerate(basis):
        Fx[j] += rhs[k] / rows[k][k]
    return all(abs(v) <= 1 for v in Fx)


def _blocks(G):
    """Return the coordinate blocks of ``G``: rows connected through shared non-zero columns."""
    n = G.shape[0]
    label = np.arange(n)
    nz = G != 0.0
    changed = True
    while changed:
        changed = False
        for j in range(G.shape[1]):
            rows = np.flatnonzero(nz[:, j])
            if rows.size > 1 and np.ptp(label[rows]) > 0:
                low = label[rows].min()
                label[np.isin(label, label[rows])] = low
                changed = True
    return [np.flatnonzero(label == v) for v in np.unique(label)]


def _assert_sound(path, lo, hi, seed=0, count=10_000, options=PropagationOptions()):
    """Assert every onnxruntime output at ``count`` points of a random zonotope is proved inside the propagated one."""
    net = load(path)
    rng = np.random.default_rng(seed)
    c, G = _random_zonotope(lo, hi, rng)
    x, e = _samples(c, G, rng, count)
    y = reference_outputs(path, x, net.precision).astype(np.float64).reshape(count, -1)
    cz, Gz = net.propagate_arrays(c, G, options)
    verdict = _prove_inside(cz, Gz, y, e)
    assert np.all(verdict == 1), f"{np.sum(verdict != 1)} of {count} outputs not proved inside"
    return net, c, G, cz, Gz


def _relative_error(a, b):
    return np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b)))


@pytest.mark.parametrize("name", sorted(BENCHMARK_BOXES))
def test_benchmark_evaluation_equals_onnxruntime(name):
    path = _benchmark(name)
    net = load(path)
    x = np.random.default_rng(1).normal(size=(200, net.n_inputs)) * 3
    assert net.precision == "float64"
    assert _relative_error(net.evaluate(x), reference_outputs(path, x, net.precision)) <= TOLERANCE[net.precision]


@pytest.mark.parametrize("name", sorted(BENCHMARK_BOXES))
def test_benchmark_sampling_soundness(name):
    lo, hi = BENCHMARK_BOXES[name]
    net, c, G, cz, Gz = _assert_sound(_benchmark(name), lo, hi)
    assert Gz.shape[1] >= G.shape[1] and cz.shape == (net.n_outputs,)


@pytest.mark.parametrize("name", ["tora/controller.onnx", "acc/controller_tanh.onnx", "quadrotor/controller.onnx"])
def test_benchmark_sampling_soundness_without_tightening_and_reduced(name):
    lo, hi = BENCHMARK_BOXES[name]
    _assert_sound(_benchmark(name), lo, hi, seed=3, count=3000, options=PropagationOptions(tighten=False, max_generators=20))


@pytest.mark.parametrize("name", sorted(BENCHMARK_BOXES))
def test_benchmark_never_wider_than_interval_propagation(name):
    lo, hi = (np.asarray(v, float) for v in BENCHMARK_BOXES[name])
    net = load(_benchmark(name))
    cz, Gz = net.propagate_arrays((lo + hi) / 2, np.diag((hi - lo) / 2))
    ilo, ihi = net.interval_bounds(lo, hi)
    assert np.all(2 * np.abs(Gz).sum(axis=1) <= (ihi - ilo) * (1 + 1e-12))


@pytest.mark.parametrize("dtype", ["float32", "float64"])
@pytest.mark.parametrize("name", sorted(GENERATED))
def test_generated_sampling_soundness(tmp_path, name, dtype):
    path = generated(tmp_path, name, dtype)
    n = GENERATED[name][1]
    _assert_sound(path, [-2.0] * n, [2.0] * n, seed=hash(name) % 1000)


@pytest.mark.parametrize("batch", ["N", 10])
@pytest.mark.parametrize("opset", OPSETS)
@pytest.mark.parametrize("dtype", ["float32", "float64"])
@pytest.mark.parametrize("name", sorted(GENERATED))
def test_generated_evaluation_equals_reference_across_opsets(tmp_path, name, dtype, opset, batch):
    path = generated(tmp_path, name, dtype, opset, batch)
    net = load(path)
    assert (net.precision, net.opset, net.batch) == (dtype, opset, batch)
    x = np.random.default_rng(opset).normal(size=(40, net.n_inputs)) * 2
    y = net.evaluate(x)
    assert y.dtype == np.dtype(dtype)
    assert _relative_error(y, reference_outputs(path, x, dtype)) <= TOLERANCE[dtype]


@pytest.mark.parametrize("opset", [7, 11, 13, 21])
@pytest.mark.parametrize("name", sorted(GENERATED))
def test_generated_sampling_soundness_across_opsets(tmp_path, name, opset):
    n = GENERATED[name][1]
    _assert_sound(generated(tmp_path, name, "float32", opset, 10), [-1.5] * n, [1.5] * n, seed=opset, count=1000)


def _exact_affine_relu(path, x):
    """Return the exact real outputs of the generated ``affine_relu`` network, in Fractions."""
    import onnx
    from onnx import numpy_helper

    model = onnx.load(str(path))
    k = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    names = [n for n in k]
    w1, b1, w2, b2, w3, c3 = (k[n] for n in names)
    F = np.vectorize(Fraction, otypes=[object])

    def relu(v, a):
        return np.array([u if u >= 0 else a * u for u in v], dtype=object)

    out = []
    for row in F(x.astype(np.float64)):
        h = relu(F(w1.astype(np.float64)).dot(row) + F(b1.astype(np.float64)), 0)
        h = relu(F(w2.astype(np.float64)).T.dot(h) + F(b2.astype(np.float64)), Fraction(float(np.float32(0.1))))
        out.append(Fraction(0.5) * F(w3.astype(np.float64)).T.dot(h) + 2 * F(c3.astype(np.float64)).reshape(-1))
    return out


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_exact_real_outputs_lie_in_the_propagated_zonotope(tmp_path, dtype):
    path = generated(tmp_path, "affine_relu", dtype)
    net = load(path)
    rng = np.random.default_rng(7)
    c, G = _random_zonotope([-2.0] * 3, [2.0] * 3, rng)
    e = rng.uniform(-1, 1, size=(60, G.shape[1]))
    e[:20] = np.sign(e[:20])
    x = c + e @ G.T
    cz, Gz = net.propagate_arrays(c, G)
    exact = _exact_affine_relu(path, x)
    # zero slack, in Fractions: given the input's own coefficients e, each output lies within the other generators
    q = G.shape[1]
    F = np.vectorize(Fraction, otypes=[object])
    head, rest = F(Gz[:, :q]), F(np.abs(Gz[:, q:])).sum(axis=1)
    for y, row in zip(exact, F(e)):
        assert np.all(abs(y - F(cz) - head.dot(row)) <= rest)


def test_exact_pre_activation_values_lie_in_the_bounds(tmp_path):
    path = generated(tmp_path, "affine_relu", "float64")
    net = load(path)
    rng = np.random.default_rng(11)
    c, G = _random_zonotope([-2.0] * 3, [2.0] * 3, rng)
    used = net.activation_bounds(c, G)
    import onnx
    from onnx import numpy_helper

    k = [numpy_helper.to_array(t).astype(np.float64) for t in onnx.load(str(path)).graph.initializer]
    F = np.vectorize(Fraction, otypes=[object])
    e = rng.uniform(-1, 1, size=(100, G.shape[1]))
    e[:30] = np.sign(e[:30])
    Fc, FG = F(c), F(G)
    for row in F(e):
        x = Fc + FG.dot(row)
        z1 = F(k[0]).dot(x) + F(k[1])
        h = np.array([max(v, 0) for v in z1], dtype=object)
        z2 = F(k[2]).T.dot(h) + F(k[3])
        for z, (lo, hi) in ((z1, used[0]), (z2, used[1])):
            assert all(Fraction(float(a)) <= v <= Fraction(float(b)) for v, a, b in zip(z, lo, hi))


def test_propagate_returns_a_zonotope_keeping_the_input_columns_first():
    path = _benchmark("tora/controller.onnx")
    net = load(path)
    lo, hi = BENCHMARK_BOXES["tora/controller.onnx"]
    c, G = _random_zonotope(lo, hi, np.random.default_rng(5))
    z = net.propagate(Zonotope(c, G))
    cz, Gz = net.propagate_arrays(c, G)
    np.testing.assert_array_equal(z.center, cz)
    np.testing.assert_array_equal(z.generators, Gz)
    # the output restricted to the input's own coefficients: sampled outputs minus their input-column part
    # stay within the remaining generators (the dependency on the input survives)
    e = np.random.default_rng(6).uniform(-1, 1, size=(2000, G.shape[1]))
    y = net.evaluate(c + e @ G.T)[:, 0]
    rest = np.abs(Gz[0, G.shape[1]:]).sum()
    assert np.all(np.abs(y - cz[0] - e @ Gz[0, : G.shape[1]]) <= rest * (1 + 1e-9))


def test_check_inputs_and_evaluate_shapes():
    net = load(_benchmark("acc/controller_relu.onnx"))
    net.check_inputs(5)
    with pytest.raises(ONNXError, match=r"controller_relu.onnx: the network takes 5 inputs .* gives 4 controller inputs"):
        net.check_inputs(4)
    with pytest.raises(ONNXError, match=r"evaluate needs inputs of shape \(N, 5\), got \(3, 4\)"):
        net.evaluate(np.zeros((3, 4)))
    with pytest.raises(ONNXError, match="5 inputs .* 3 zonotope dimensions"):
        net.propagate_arrays(np.zeros(3), np.eye(3))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 12, 13])
@pytest.mark.parametrize("options", [PropagationOptions(), PropagationOptions(tighten=False), PropagationOptions(max_generators=8)])
@pytest.mark.parametrize("name", sorted(BENCHMARK_BOXES))
def test_benchmark_sampling_soundness_on_wider_boxes(name, options, seed):
    lo, hi = (np.asarray(v, float) for v in BENCHMARK_BOXES[name])
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 3 + 0.01 * (hi > lo)
    _assert_sound(_benchmark(name), mid - half, mid + half, seed=seed, options=options)


def test_overflow_is_a_domain_error_and_a_point_stays_a_tiny_set():
    net = load(_benchmark("acc/controller_tanh.onnx"))
    with pytest.raises(DomainError, match=r"controller_tanh.onnx: the propagated set overflows float64 before node .*\(Tanh\)"):
        net.propagate_arrays(np.array([30, 1.4, 30, 1e308, 2.0]), np.eye(5) * 1e308)
    x = np.array([30, 1.4, 30.1, 90, 2.0])
    cz, Gz = net.propagate_arrays(x, np.zeros((5, 0)))
    y = reference_outputs(_benchmark("acc/controller_tanh.onnx"), x[None], "float64")[0]
    assert np.all(np.abs(y - cz) <= np.abs(Gz).sum(axis=1)) and np.all(np.abs(Gz).sum(axis=1) <= 1e-10 * (1 + np.abs(y)))
