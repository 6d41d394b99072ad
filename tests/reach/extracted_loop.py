"""Closed-loop simulation of the extracted equations, the right-hand side the engine encloses.

The plant is ``Plant.equations`` (the model-exchange equations extracted from
the FMU's C sources, parameters and fixed inputs substituted; ``time`` the
solver's time) evaluated in float64, every trajectory stacked into one system that
``scipy.integrate.solve_ivp`` (DOP853) integrates period by period, restarted
at each period start because the inputs jump there. The controller is the FMU
simulation's (``LoopController``: onnxruntime on the pre-processed sampled
state, post-processing applied), the sample times are its too, so this and the
FMU simulation differ in the plant alone.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from fmireach.expr import compile
from fmireach.fmu.simulate import LoopController, Trajectories, sample_times
from fmireach.reach.engine import Plant
from fmireach.reach.falsify import closed_loop

#: Relative and absolute tolerance each trajectory is integrated at, as if it were integrated alone.
RTOL, ATOL = 1e-10, 1e-12


def simulate(p: Plant, x0: np.ndarray, inputs: dict[str, np.ndarray], points_per_period: int) -> Trajectories:
    """Return the closed-loop trajectories of ``p.equations`` from the rows of ``x0`` (``p.states`` order).

    ``inputs`` maps each free input to its values per period, shape (m, K), as
    ``initial_points`` draws them. scipy's error norm is the root mean square
    over the stacked components, so the tolerances are divided by the square
    root of their number: each component then meets ``RTOL`` and ``ATOL``
    whatever the others do. A trajectory whose controls are not finite stops
    there with the reason; a failed solve stops every trajectory still running.
    """
    loop = closed_loop(p.problem)
    names = p.controls + p.free
    rhs_program = compile(list(p.equations.values()), p.states + names + ("time",))
    controller = LoopController(loop, p.states) if loop.onnx is not None else None
    t = sample_times(loop, points_per_period)
    m, n = x0.shape
    steps, nc = loop.steps, len(p.controls)
    u = np.zeros((m, steps, len(names)))
    for i, name in enumerate(p.free):
        u[:, :, nc + i] = inputs[name]
    x = np.full((m, steps, points_per_period + 1, n), np.nan)
    x[:, 0, 0] = x0
    errors: list[str | None] = [None] * m
    live = np.ones(m, dtype=bool)
    for k in range(steps):
        if k > 0:
            x[:, k, 0] = x[:, k - 1, -1]
        rows = np.flatnonzero(live)
        if controller is not None and rows.size:
            u[rows, k, :nc] = controller(x[rows, k, 0])
        for j in rows[~np.all(np.isfinite(u[rows, k]), axis=1)]:
            errors[j], live[j] = f"a control is not finite at t = {t[k, 0]:g}", False
        rows = np.flatnonzero(live)
        if not rows.size:
            break
        held = [u[rows, k, i] for i in range(len(names))]

        def rhs(t_, z, r=rows.size, held=held):
            s = z.reshape(n, r)
            return np.concatenate(rhs_program.evaluate([s[i] for i in range(n)] + held + [np.full(r, t_)]))

        scale = np.sqrt(n * rows.size)
        sol = solve_ivp(rhs, (t[k, 0], t[k, -1]), x[rows, k, 0].T.ravel(), method="DOP853", t_eval=t[k],
                        rtol=RTOL / scale, atol=ATOL / scale)
        if not sol.success:
            for j in rows:
                errors[j] = f"solve_ivp failed in period {k}: {sol.message}"
            live[rows] = False
            continue
        x[rows, k] = sol.y.reshape(n, rows.size, -1).transpose(1, 2, 0)
    return Trajectories(p.states, names, t, x, u, tuple(errors))
