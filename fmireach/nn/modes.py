"""Controllers with a discrete state: a classifier network per mode, ``argmax`` to the new mode, a rule to the control.

Each control period the network of the current mode (the previous decision)
runs on the pre-processed state; the index of its largest output is the new
mode; the rule of the new mode gives the driven inputs as expressions of the
states: its ``outputs``, or, when the new mode equals the previous one and its
``unchanged`` condition holds at the state, the ``unchanged`` outputs (a pilot
who already complies with an advisory keeps the rate). VerticalCAS is the
pattern: nine advisories, a network per previous advisory, an acceleration per
advisory.

On points (``ModeSwitch.choose``) the decision is numpy's ``argmax`` (the
first of equal scores). On sets, ``possible_modes`` returns every index that
no other score is proved larger than on the whole output zonotope (whatever
the tie rule), so the true decision is always among them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from fmireach.expr import RIGOROUS, Expr, Inequality, compile
from fmireach.sets import Zonotope


@dataclass(frozen=True)
class ModeRule:
    """The control of one new mode: ``outputs`` (driven input -> expression of the states); when the mode is kept
    and every inequality of ``unchanged_where`` holds at the state, ``unchanged`` instead (None: no such case)."""

    outputs: tuple[tuple[str, Expr], ...]
    unchanged_where: tuple[Inequality, ...] | None = None
    unchanged: tuple[tuple[str, Expr], ...] | None = None


@dataclass(frozen=True)
class ModeSwitch:
    """A mode variable ``name`` over ``values`` starting at ``values[initial]``; ``networks[i]`` runs in mode i and
    scores every mode (its output j is mode j); ``rules[j]`` gives the control once mode j is chosen.

    Plain comparable data (paths and expressions): the simulator and the engine compile it themselves.
    """

    name: str
    values: tuple[str, ...]
    initial: int
    networks: tuple[Path, ...]
    rules: tuple[ModeRule, ...]

    @property
    def driven(self) -> tuple[str, ...]:
        """Return the inputs the rule drives, in the order of the first mode's outputs."""
        return tuple(u for u, _ in self.rules[0].outputs)

    def compile(self, states: Sequence[str]) -> "CompiledRule":
        """Return the rule compiled over ``states`` (what a simulator given this switch runs on points)."""
        return CompiledRule(self, states)


class CompiledRule:
    """A ``ModeSwitch``'s rule compiled over ``states``: per mode the output programs and the condition's program."""

    def __init__(self, switch: ModeSwitch, states: Sequence[str]):
        self.switch = switch
        driven = switch.driven
        self.outputs = [compile([dict(r.outputs)[u] for u in driven], list(states)) for r in switch.rules]
        self.kept = [None if r.unchanged is None else compile([dict(r.unchanged)[u] for u in driven], list(states))
                     for r in switch.rules]
        self.where = [None if r.unchanged_where is None else
                      (compile([q.expr for q in r.unchanged_where], list(states)),
                       tuple(q.strict for q in r.unchanged_where)) for r in switch.rules]

    def kept_truth(self, mode: int, values) -> bool | None:
        """Return whether mode ``mode``'s ``unchanged`` condition holds on the whole set ``values`` (one enclosure
        per state: Taylor models or intervals), True, False when it fails on the whole set, None when the
        enclosures decide neither; False for a mode without the condition."""
        if self.where[mode] is None:
            return False
        program, strict = self.where[mode]
        decided = True
        for v, s in zip(program.evaluate(values, RIGOROUS), strict):
            lo, hi = _bounds(v)
            if (hi <= 0) if s else (hi < 0):
                return False
            if not ((lo > 0) if s else (lo >= 0)):
                decided = False
        return True if decided else None

    def choose(self, previous: np.ndarray, scores: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the new modes (m,) and the driven inputs (m, driven) at points: ``previous`` (m,) modes,
        ``scores`` (m, modes) the networks' outputs, ``x`` (m, states) the states, in floats."""
        new = np.argmax(scores, axis=1)
        u = np.zeros((len(new), len(self.switch.driven)))
        columns = [x[:, i] for i in range(x.shape[1])]
        for j in np.unique(new):
            rows = new == j
            u[rows] = np.stack(self.outputs[j].evaluate([c[rows] for c in columns]), axis=1)
            if self.kept[j] is not None:
                program, strict = self.where[j]
                g = program.evaluate([c[rows] for c in columns])
                holds = np.all([(v > 0) if s else (v >= 0) for v, s in zip(g, strict)], axis=0) & \
                    (previous[rows] == j)
                kept = np.stack(self.kept[j].evaluate([c[rows] for c in columns]), axis=1)
                u[rows] = np.where(holds[:, None], kept, u[rows])
        return new, u


def _bounds(v) -> tuple[float, float]:
    """Return float bounds of a rigorous evaluation result (Taylor model, interval or float)."""
    if hasattr(v, "bound"):
        v = v.bound()
    if isinstance(v, float):
        return v, v
    return float(v.lo), float(v.hi)


def possible_modes(center, generators) -> tuple[int, ...]:
    """Return the indices j whose score is not proved below another one on the zonotope ``center + G [-1, 1]^p``.

    Score i is proved below score j when an outward-rounded upper bound of
    ``y_i - y_j`` over the zonotope (its support function in the direction
    ``e_i - e_j``: the difference as one zonotope, so shared generators cancel)
    is negative. Every point's argmax, whatever the tie rule, is in the result: sound.
    """
    z = Zonotope(center, generators)
    n = z.dim
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    d = np.zeros((len(pairs), n))
    for r, (i, j) in enumerate(pairs):
        d[r, i], d[r, j] = 1.0, -1.0
    above = z.support_function(d)
    beaten = {i for (i, _), h in zip(pairs, above) if h < 0}
    return tuple(i for i in range(n) if i not in beaten)
