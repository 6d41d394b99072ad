"""Benchmark of zonotope propagation: output widths next to interval propagation and CROWN, and speed.

Run ``pytest -m bench -s tests/nn/bench_nn.py`` or ``python tests/nn/bench_nn.py``.
CROWN widths are auto_LiRPA's on the same boxes (ANCHORS, "Network bounds"); the
width is the largest output interval width. Times are medians of repeated calls.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from nn_nets import BENCHMARK_BOXES, benchmark_path

from fmireach.nn import PropagationOptions, load

#: network -> (label, CROWN width by auto_LiRPA, its time in ms)
CROWN = {
    "acc/controller_relu.onnx": ("ACC 5x20 ReLU", 0.449, 8.8),
    "single_pendulum/controller.onnx": ("Single pendulum 2x25 ReLU", 0.237, 2.6),
    "double_pendulum/controller_less_robust.onnx": ("Double pendulum less 2x25", 0.587, 2.6),
    "double_pendulum/controller_more_robust.onnx": ("Double pendulum more 2x25", 2.800, 3.1),
    "tora/controller.onnx": ("TORA 3x100 ReLU", 0.460, 4.6),
    "tora_heterogeneous/controller_relu_tanh.onnx": ("TORA-Hetero ReLU+tanh", 0.0352, 4.2),
    "tora_heterogeneous/controller_sigmoid.onnx": ("TORA-Hetero sigmoid", 0.0559, 10.4),
    "unicycle/controller.onnx": ("Unicycle 1x500 ReLU", 0.108, 1.3),
    "airplane/controller.onnx": ("Airplane 100-100-20 ReLU", 196.2, 4.4),
    "quadrotor/controller.onnx": ("QUAD 3x64 sigmoid", 11.01, 7.8),
}


def _median_ms(fn, repeat=41):
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


def precision_table() -> list[str]:
    """Return the lines of the precision table (box as a zonotope with one generator per input)."""
    lines = ["| network | IBP width | DeepZ width | ours (DeepZ + back-substitution) | CROWN | ours / CROWN | ours ms | DeepZ ms |",
             "|---|---|---|---|---|---|---|---|"]
    for name, (label, crown, _) in CROWN.items():
        path = benchmark_path(name)
        if not path.exists():
            continue
        net = load(path)
        lo, hi = (np.asarray(v, float) for v in BENCHMARK_BOXES[name])
        c, G = (lo + hi) / 2, np.diag((hi - lo) / 2)
        ilo, ihi = net.interval_bounds(lo, hi)
        widths = {}
        for key, opts in (("tight", PropagationOptions()), ("deepz", PropagationOptions(tighten=False))):
            cz, Gz = net.propagate_arrays(c, G, opts)
            widths[key] = float(np.max(2 * np.abs(Gz).sum(axis=1)))
            widths[key + "_ms"] = _median_ms(lambda: net.propagate_arrays(c, G, opts), 21)
        ibp = float(np.max(ihi - ilo))
        assert widths["tight"] <= ibp * (1 + 1e-12) and widths["deepz"] <= ibp * (1 + 1e-12)
        lines.append(f"| {label} | {ibp:.4g} | {widths['deepz']:.4g} | {widths['tight']:.4g} | {crown:.4g} | "
                     f"{widths['tight'] / crown:.3f} | {widths['tight_ms']:.2f} | {widths['deepz_ms']:.2f} |")
    return lines


def speed_table() -> list[str]:
    """Return the lines of the speed table: a 10-generator zonotope through unicycle and TORA."""
    lines = ["| network | generators | ours ms (median) | DeepZ only ms | auto_LiRPA CROWN ms |", "|---|---|---|---|---|"]
    for name in ("unicycle/controller.onnx", "tora/controller.onnx"):
        path = benchmark_path(name)
        if not path.exists():
            continue
        net = load(path)
        lo, hi = (np.asarray(v, float) for v in BENCHMARK_BOXES[name])
        G = np.random.default_rng(0).normal(size=(lo.size, 10))
        G *= ((hi - lo) / 2 / np.abs(G).sum(axis=1))[:, None]
        c = (lo + hi) / 2
        tight = _median_ms(lambda: net.propagate_arrays(c, G))
        loose = _median_ms(lambda: net.propagate_arrays(c, G, PropagationOptions(tighten=False)))
        lines.append(f"| {CROWN[name][0]} | 10 | {tight:.3f} | {loose:.3f} | {CROWN[name][2]} |")
    return lines


@pytest.mark.bench
def test_print_precision_and_speed():
    print("\n" + "\n".join(precision_table()) + "\n\n" + "\n".join(speed_table()))


if __name__ == "__main__":
    print("\n".join(precision_table()) + "\n\n" + "\n".join(speed_table()))
