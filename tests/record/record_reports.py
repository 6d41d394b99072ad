"""Reports built by hand from closed-loop simulations, in the shape of docs/reference.md#json-report, for recording tests.

A recording only draws what a report holds, so its tests need not wait for
the engine: each cell of the problem's split grid gets, per group of
``points`` sampling intervals, the hull of its own simulations (not an
enclosure of anything: a stand-in with the engine's layout), and per period
the hull of its controls.
"""

import numpy as np

from fmireach.reach.cells import grid


def report_from_simulations(problem, trajectories, points=1, statuses=("holds", "unknown"), witness=None):
    """Return a report dict: one cell per grid cell, segments and control sets hulls of the cell's simulations."""
    states = list(problem.states)
    controls = list(problem.controller.outputs) if problem.controller is not None else []
    x = trajectories.x[..., [trajectories.states.index(s) for s in states]]
    u = trajectories.u[..., [trajectories.inputs.index(c) for c in controls]]
    cells = grid(problem)
    x0 = x[:, 0, 0]
    owner = np.array([next(i for i, c in enumerate(cells) if np.all((c.lo <= p) & (p <= c.hi))) for p in x0])
    segments, control_sets, boxes = [], [], []
    steps = trajectories.t.shape[1] - 1
    for i, cell in enumerate(cells):
        mine = owner == i
        boxes.append({"cell": i, "lo": list(cell.lo), "hi": list(cell.hi), "status": statuses[i % len(statuses)]})
        if not np.any(mine):
            continue
        for k in range(trajectories.t.shape[0]):
            for p in range(0, steps, points):
                q = min(p + points, steps)
                part = x[mine, k, p:q + 1]
                segments.append({"cell": i, "t": [float(trajectories.t[k, p]), float(trajectories.t[k, q])],
                                 "lo": part.min(axis=(0, 1)).tolist(), "hi": part.max(axis=(0, 1)).tolist()})
            control_sets.append({"cell": i, "k": k, "lo": u[mine, k].min(axis=0).tolist(),
                                 "hi": u[mine, k].max(axis=0).tolist()})
    return {"problem": problem.name, "verdict": "unknown", "reason": "a report built from simulations (test)",
            "states": states, "controls": controls, "cells": len(cells), "cell_boxes": boxes,
            "segments": segments, "control_sets": control_sets, "witness": witness,
            "settings": {"split": dict(problem.analysis.split)}}
