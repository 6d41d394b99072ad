"""Precision and speed beside Flow* on its own examples (run with ``pytest -m bench -s tests/ode/bench_ode.py``).

Each problem is integrated as Flow*'s example defines it (ODE, initial box,
horizon); the integrator settings are ours, chosen per problem like Flow*'s
(order, step). Printed: the median CPU time of the runs, the widths of the
interval hull of the last segment (what Flow*'s plots show) and of the
enclosure at the horizon, Flow*'s figures, and the ratios (goal: width ratio
<= 1.5, time ratio <= 2).
"""

import statistics
import time

import pytest

from fmireach.ode import IntegratorOptions, reach_ode

#: name: (equations, initial box, horizon, our options, Flow* time in s, Flow* final widths)
PROBLEMS = {
    "Van der Pol": (
        {"x": "y", "y": "(1 - x**2)*y - x"}, {"x": (1.1, 1.4), "y": (2.35, 2.45)}, 10.0,
        IntegratorOptions(order_t=8, order_q=6, abs_tol=1e-7, max_step=0.2), 0.26, (0.294, 0.411)),
    "Brusselator": (
        {"x": "1 + x*(x*y - 4)", "y": "x*(3 - x*y)"}, {"x": (1.48, 1.52), "y": (2.98, 3.02)}, 20.0,
        IntegratorOptions(order_t=8, order_q=4, abs_tol=1e-9, max_step=0.2), 7.9, (0.0065, 0.0159)),
    "Jet engine": (
        {"x": "-0.5 - y - x**2*(1.5 + 0.5*x)", "y": "3*x - y"}, {"x": (0.8, 1.2), "y": (0.8, 1.2)}, 20.0,
        IntegratorOptions(order_t=8, order_q=6, abs_tol=1e-7, max_step=0.2), 0.37, (0.0026, 0.0072)),
    "Lorenz": (
        {"x": "10*(y - x)", "y": "x*(28 - z) - y", "z": "x*y - 2.67*z"},
        {"x": (14.999, 15.001), "y": (14.999, 15.001), "z": (35.999, 36.001)}, 7.0,
        IntegratorOptions(order_t=8, order_q=8, abs_tol=1e-10, max_step=0.02), 27.0, (7.18, 9.93)),
    "Roessler": (
        {"x": "-y - z", "y": "x + 0.2*y", "z": "0.2 + z*(x - 5.7)"},
        {"x": (-0.2, 0.2), "y": (-8.6, -8.2), "z": (-0.2, 0.2)}, 10.0,
        IntegratorOptions(order_t=8, order_q=8, abs_tol=1e-9, max_step=0.1), 5.7, None),
}


def run(name, repeats):
    """Return (median CPU seconds, flowpipe) of ``repeats`` runs of one problem."""
    equations, initial, t_end, options, _, _ = PROBLEMS[name]
    times, pipe = [], None
    for _ in range(repeats):
        start = time.process_time()
        pipe = reach_ode(equations, initial, t_end, options=options)
        times.append(time.process_time() - start)
    return statistics.median(times), pipe


def table(repeats=3):
    """Return the comparison table as Markdown lines."""
    lines = ["| problem | status | steps | our time (s) | Flow* time (s) | time ratio | our last-segment widths "
             "| widths at T | Flow* widths | width ratios |", "|---" * 10 + "|"]
    for name, (_, _, _, _, flow_time, flow_widths) in PROBLEMS.items():
        seconds, pipe = run(name, repeats if flow_time < 5 else 1)
        last = pipe.segments[-1]
        seg_w = last.hi - last.lo
        lo, hi = pipe.final.bounds()
        fin_w = hi - lo
        ratios = "–" if flow_widths is None else ", ".join(f"{a / b:.2f}" for a, b in zip(seg_w, flow_widths))
        fw = "(not read)" if flow_widths is None else ", ".join(f"{w:g}" for w in flow_widths)
        lines.append(f"| {name} | {pipe.status} | {len(pipe.segments)} | {seconds:.2f} | {flow_time:g} | "
                     f"{seconds / flow_time:.1f} | {', '.join(f'{w:.4g}' for w in seg_w)} | "
                     f"{', '.join(f'{w:.4g}' for w in fin_w)} | {fw} | {ratios} |")
    return lines


@pytest.mark.bench
def test_flowstar_comparison_table():
    lines = table()
    print("\n" + "\n".join(lines))
    assert all("| ok |" in line for line in lines[2:]), "a problem ended unknown"


if __name__ == "__main__":
    print("\n".join(table()))
