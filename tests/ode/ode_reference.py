"""Shared helpers of the ODE tests: reference trajectories and the containment check."""

import numpy as np
from scipy.integrate import solve_ivp

from fmireach.expr import compile, parse

#: Slack allowed beyond the computed hulls: the reference solver's own error (DOP853, rtol = atol = 1e-12).
REFERENCE_SLACK = 1e-9


def sample_box(lo, hi, n_random, seed=0):
    """Return the corners of the box and ``n_random`` uniform points in it, shape (npoints, dim)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    wide = np.flatnonzero(hi > lo)
    corners = np.tile(lo, (2 ** len(wide), 1))
    for k in range(2 ** len(wide)):
        for bit, i in enumerate(wide):
            if (k >> bit) & 1:
                corners[k, i] = hi[i]
    d = len(lo)
    rng = np.random.default_rng(seed)
    return np.vstack([corners, rng.uniform(lo, hi, size=(n_random, d))])


def check_flowpipe(pipe, equations, points, parameters=None, samples=20, slack=REFERENCE_SLACK):
    """Return the number of checked (point, time) pairs; assert every trajectory lies in its segments.

    ``points`` has one column per state then one per uncertain parameter (in
    the order of ``parameters``' interval entries); the equations may read
    ``time``; trajectories come from one vectorised ``solve_ivp`` (DOP853,
    rtol = atol = 1e-12).
    """
    states = list(equations)
    fixed = {k: v for k, v in (parameters or {}).items() if not isinstance(v, (tuple, list))}
    held = [k for k, v in (parameters or {}).items() if isinstance(v, (tuple, list))]
    exprs = [parse(equations[s]).substitute(fixed) for s in states]
    program = compile(exprs, states + held + ["time"])
    n, npts = len(states), len(points)

    def rhs(t, z):
        x = z.reshape(n, npts)
        out = program.evaluate([x[i] for i in range(n)] + [points[:, n + j] for j in range(len(held))]
                               + [np.full(npts, t)])
        return np.concatenate([np.broadcast_to(o, (npts,)) for o in out])

    segs = pipe.segments
    assert segs, "the flowpipe has no segments"
    times = np.unique(np.concatenate([np.linspace(s.t[0], s.t[1], samples) for s in segs]))
    sol = solve_ivp(rhs, (segs[0].t[0], segs[-1].t[1]), points[:, :n].T.reshape(-1), method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=times)
    assert sol.success, sol.message
    traj = sol.y.reshape(n, npts, len(times))
    checked = 0
    for s in segs:
        idx = np.flatnonzero((times >= s.t[0]) & (times <= s.t[1]))
        v = traj[:, :, idx]
        lo, hi = s.lo[:, None, None], s.hi[:, None, None]
        bad = (v < lo - slack) | (v > hi + slack)
        assert not bad.any(), (f"trajectory outside the segment {s.t}: state {states[np.argwhere(bad)[0][0]]}, "
                               f"hull [{s.lo}, {s.hi}]")
        checked += v.shape[1] * v.shape[2]
    return checked
