"""``fmireach simulate PROBLEM.toml``: closed-loop FMU simulations from corners and random points of X0.

Exit codes (README.md, Usage): 0 no simulation violates a spec, 1 one does (its
violation replayed from scratch on the FMU binary), 2 bad input.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from fmireach.commands.arguments import add_rerun_argument
from fmireach.errors import InputError
from fmireach.reach.falsify import FalsificationOptions, check, closed_loop, initial_points, open_simulator, replay
from fmireach.reach.problem import load_problem

EXIT_NONE, EXIT_VIOLATED = 0, 1


def add_arguments(p) -> None:
    """Return nothing; add the arguments of ``simulate`` to its sub-parser ``p``."""
    p.description = ("Simulate the FMU binary in closed loop with the controller in onnxruntime "
                     "from the corners and seeded random points of the initial set; exit 1 if one violates "
                     "a spec (replayed from scratch), 0 if none does, 2 on bad input.")
    p.add_argument("problem", type=Path, help="problem file (TOML)")
    p.add_argument("--samples", type=int, default=None, help="random initial points after the corners "
                   "(default: [analysis].samples of the problem file)")
    p.add_argument("--seed", type=int, default=None, help="seed of the random points (default: [analysis].seed)")
    p.add_argument("--out", type=Path, default=None, help="write every trajectory to this JSON file")
    add_rerun_argument(p)
    p.set_defaults(handler=run)


def run(args) -> int:
    """Simulate, print a summary, write ``--out``; return the exit code."""
    if args.samples is not None and args.samples < 0:
        raise InputError(f"--samples {args.samples}: expected a number >= 0")
    problem = load_problem(args.problem)
    samples = problem.analysis.samples if args.samples is None else args.samples
    seed = problem.analysis.seed if args.seed is None else args.seed
    options = FalsificationOptions(samples=samples, seed=seed)
    started = time.perf_counter()
    with open_simulator(problem, options.points_per_period) as simulator:
        x0, inputs = initial_points(problem, samples, seed, simulator.loop.steps, options.max_corners)
        trajectories = simulator.run(x0, inputs)
        mode = simulator.mode
    elapsed = time.perf_counter() - started
    ok, rho, when, which = check(problem, trajectories)
    bad = np.flatnonzero(~ok)
    witness = None
    if bad.size:
        j = int(bad[np.argmin(rho[bad])])
        witness = replay(problem, x0[j], {u: v[j] for u, v in inputs.items()}, options.points_per_period)
    failed = [j for j, e in enumerate(trajectories.errors) if e is not None]
    if args.out is not None:
        _write(args.out, problem, trajectories, ok, rho, when, which, witness, elapsed, mode)
    summary = (f"{trajectories.count} simulations ({mode}, {elapsed:.2f} s), {bad.size} violating, "
               f"worst robustness {_fmt(np.nanmin(rho) if np.isfinite(rho).any() else math.inf)}")
    if args.rerun is not None:
        _record(args.rerun, problem, trajectories, witness, summary, failed, samples, seed, mode)
    print(f"{problem.name}: {summary}")
    for j in failed[:3]:
        print(f"  trajectory {j} stopped early: {trajectories.errors[j]}", file=sys.stderr)
    if witness is not None:
        print(f"  violation replayed from {witness.initial} at t = {witness.time:g}: {witness.spec}")
        return EXIT_VIOLATED
    if bad.size:
        print("  the violation did not reproduce on replay; not counted", file=sys.stderr)
    return EXIT_NONE


def _record(path: Path, problem, trajectories, witness, summary: str, failed: list[int], samples: int, seed: int,
            mode: str) -> None:
    """Return nothing; write the simulations, the spec regions and the outcome as a Rerun recording."""
    from fmireach.record import write_recording

    verdict = "violated (replayed)" if witness is not None else "no violation found"
    report = {"problem": problem.name, "verdict": verdict, "reason": summary, "states": list(problem.states),
              "controls": list(problem.controller.outputs) if problem.controller is not None else [],
              "segments": [], "control_sets": [], "witness": None if witness is None else witness.to_json(),
              "settings": {"samples": samples, "seed": seed, "mode": mode},
              "warnings": [f"trajectory {j} stopped early: {trajectories.errors[j]}" for j in failed]}
    write_recording(path, problem=problem, report=report, trajectories=trajectories)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _write(path: Path, problem, trajectories, ok, rho, when, which, witness, elapsed, mode) -> None:
    times = trajectories.times().tolist()
    samples = trajectories.samples()
    records = []
    for j in range(trajectories.count):
        records.append({
            "initial": dict(zip(trajectories.states, trajectories.x[j, 0, 0].tolist())),
            "times": times,
            "states": {s: [_number(v) for v in samples[j, :, i]] for i, s in enumerate(trajectories.states)},
            "controls": {u: [_number(v) for v in trajectories.u[j, :, i]] for i, u in enumerate(trajectories.inputs)},
            "robustness": _number(rho[j]),
            "satisfied": bool(ok[j]),
            "violation": None if ok[j] else {"time": _number(when[j]), "spec": which[j]},
            "error": trajectories.errors[j],
        })
    doc = {"problem": problem.name, "mode": mode, "elapsed_s": elapsed, "period": closed_loop(problem).period,
           "specs": [s.describe() for s in problem.specs], "trajectories": records,
           "witness": None if witness is None else witness.to_json()}
    try:
        path.write_text(json.dumps(doc, allow_nan=False))
    except OSError as exc:
        raise InputError(f"--out {path}: cannot be written ({exc.strerror or exc})") from None
