"""The ``fmireach reach-ode FILE.toml [--report R.json]`` command: a validated reach tube of an ODE."""

from __future__ import annotations

import dataclasses
import json
import time

from fmireach.errors import InputError, ProblemFileError
from fmireach.ode.problem import load_problem, reach_ode
from fmireach.version import __version__

EXIT_UNKNOWN = 3


def add_arguments(p) -> None:
    """Return nothing; add the arguments of ``reach-ode`` to its sub-parser ``p``."""
    p.description = ("Integrate an ODE problem file (TOML: [equations], [initial], "
                     "[parameters], [analysis]) and print the final enclosure.")
    p.add_argument("problem", metavar="FILE.toml")
    p.add_argument("--report", metavar="R.json", help="write the segments and the final box as JSON")
    p.set_defaults(handler=run)


def run(args) -> int:
    """Return the exit code (0 the horizon was covered, 3 unknown) after printing the final box."""
    spec = load_problem(args.problem)
    name = spec.pop("name")
    start = time.perf_counter()
    try:
        pipe = reach_ode(**spec)
    except InputError as exc:
        raise ProblemFileError(f"{args.problem}: {exc}") from None
    elapsed = time.perf_counter() - start
    last = pipe.segments[-1] if pipe.segments else None
    final_lo, final_hi = (pipe.final.bounds() if pipe.final is not None else ([], []))
    n = len(pipe.states)
    steps = len(pipe.segments)
    print(f"{name}: status {pipe.status}, {steps} step{'s' if steps != 1 else ''}, {elapsed:.3f} s")
    if pipe.reason:
        print(f"reason: {pipe.reason}")
    t_final = last.t[1] if last else 0.0
    for i, s in enumerate(pipe.states):
        print(f"  {s}(t = {t_final:g}) in [{final_lo[i]:.17g}, {final_hi[i]:.17g}]")
    if args.report:
        report = {
            "fmireach_version": __version__, "problem": name, "status": pipe.status,
            "reason": pipe.reason, "elapsed_s": elapsed, "states": list(pipe.states),
            "final": {"t": t_final, "lo": [float(v) for v in final_lo[:n]], "hi": [float(v) for v in final_hi[:n]]},
            "segments": [{"t": list(s.t), "lo": s.lo.tolist(), "hi": s.hi.tolist()} for s in pipe.segments],
            "settings": {"t_end": spec["t_end"], **dataclasses.asdict(spec["options"])},
        }
        try:
            with open(args.report, "w", encoding="utf-8") as fh:
                json.dump(report, fh, indent=1)
        except OSError as exc:
            raise InputError(f"--report {args.report}: cannot be written ({exc.strerror})") from None
    return 0 if pipe.status == "ok" else EXIT_UNKNOWN
