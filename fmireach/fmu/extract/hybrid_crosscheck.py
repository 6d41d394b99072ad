"""The cross-check gate of a hybrid automaton: modes, indicators and event updates against the FMU binary.

The binary (shipped for this platform, else compiled from the sources as for
``cross_check``) is driven through fmpy's model-exchange interface. Each mode
is reached the way the automaton says: from the initialisation, through the
events of a path of transitions, each at a sampled pre-event state on its
guard. In each mode, at ``points`` random states, inputs and times (the box
of ``crosscheck.default_region``, widened by 10 % on each side), the binary's
derivatives and event indicators (``fmi2GetEventIndicators``) are compared
with the mode's expressions. Each transition is then checked at
``event_points`` pre-event states on its guard: the indicator's pivot state
solved for z = 0 (exactly, z being affine in it), the other values sampled
until the transition's guard holds; the binary, brought to the source mode,
runs ``enterEventMode`` and ``newDiscreteStates`` until it needs no more, and
its states afterwards are compared with the resets, its derivatives and
indicators there with the target mode's, and the indicators' signs with the
target's invariant. Errors are relative as in
``cross_check`` (``TOLERANCE``). A transition whose guard no sample meets
(one with an equality, say) is listed in ``unsampled``, not checked.
"""

from __future__ import annotations

import ctypes
import tempfile
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from fmireach.errors import FMUError
from fmireach.expr import evaluate
from fmireach.fmu import archive
from fmireach.fmu.build import provide_binary
from fmireach.fmu.extract.crosscheck import TOLERANCE, _point, sampling_box
from fmireach.fmu.extract.hybrid import FALLING, ExtractedHybrid, Transition, affine_form
from fmireach.fmu.extract.values import COMPARE

#: Pre-event states each transition is checked at.
EVENT_POINTS = 20
#: Samples drawn per pre-event state wanted before a guard counts as never met.
TRIES = 200


@dataclass(frozen=True)
class HybridCrossCheckResult:
    """Return value of ``cross_check_hybrid`` (a mismatch raises): what was compared and the largest error."""

    modes: int
    points: int
    transitions: int
    event_points: int
    unsampled: tuple[str, ...]
    unreached: tuple[int, ...]
    max_rel_err: float
    compiled: bool


class _EventBinary:
    """An FMI 2 binary driven through initialisation, continuous-time mode and events."""

    def __init__(self, root: Path, info, parameters: dict[str, float]):
        from fmpy.fmi2 import FMU2Model

        self.info, self.parameters = info, parameters
        self.model = FMU2Model(guid=info.guid, unzipDirectory=str(root), modelIdentifier=info.model_identifier,
                               instanceName="crosscheck")
        self.model.instantiate()
        self.fresh = True

    def start(self) -> None:
        """Bring the instance to continuous-time mode after initialisation (resetting it first)."""
        if not self.fresh:
            self.model.reset()
        self.fresh = False
        self.model.setupExperiment(startTime=0.0)
        self._set(self.parameters)
        self.model.enterInitializationMode()
        self.model.exitInitializationMode()
        self._iterate()
        self.model.enterContinuousTimeMode()

    def _set(self, values: dict[str, float]) -> None:
        if values:
            self.model.setReal([self.info.variable(n).value_reference for n in values], list(values.values()))

    def _iterate(self) -> None:
        for _ in range(100):
            needed, terminate, *_ = self.model.newDiscreteStates()
            if terminate:
                raise FMUError("the binary terminates the simulation at an event")
            if not needed:
                return
        raise FMUError("the binary's event iteration does not end")

    def place(self, t: float, x: np.ndarray, inputs: dict[str, float]) -> None:
        """Set time, states and inputs."""
        self.model.setTime(t)
        self._set(inputs)
        x = np.ascontiguousarray(x, dtype=np.float64)
        self.model.setContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(x))

    def read(self, name: str, n: int) -> np.ndarray:
        """Return the derivatives, indicators or states (``name`` the fmpy getter)."""
        out = np.zeros(n)
        if n:
            getattr(self.model, name)(out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n)
        return out

    def event(self, t: float, x: np.ndarray, inputs: dict[str, float]) -> np.ndarray:
        """Return the states after an event at (t, x, inputs); the instance is back in continuous-time mode."""
        self.place(t, x, inputs)
        self.model.enterEventMode()
        self._iterate()
        post = self.read("getContinuousStates", len(x))
        self.model.enterContinuousTimeMode()
        return post

    def close(self) -> None:
        self.model.terminate()
        self.model.freeInstance()
        self.model.freeLibrary()


def _relative(a: float, b: float, scale: float) -> float:
    if a == b:
        return 0.0
    err = abs(a - b) / max(abs(a), abs(b), scale)
    return float("inf") if np.isnan(err) else err


class _Check:
    """The comparisons of one cross-check, their largest error and the mismatch they raise."""

    def __init__(self, path: Path, automaton: ExtractedHybrid, binary: _EventBinary, rng, box, time):
        self.path, self.automaton, self.binary, self.rng = path, automaton, binary, rng
        self.box, self.time = box, time
        self.names = automaton.states + automaton.inputs
        self.max_err = 0.0

    def env(self, t: float, point: np.ndarray) -> dict:
        return {**self.automaton.parameters, **dict(zip(self.names, map(float, point))), "time": t}

    def sample(self) -> tuple[float, np.ndarray]:
        lo = np.array([self.box[n][0] for n in self.names])
        hi = np.array([self.box[n][1] for n in self.names])
        lo, hi = lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)
        return float(self.time[0] + (self.time[1] - self.time[0]) * self.rng.random()), \
            lo + (hi - lo) * self.rng.random(len(self.names))

    def compare(self, what: str, extracted: float, found: float, scale: float, where: str) -> None:
        err = _relative(extracted, found, scale)
        if err > TOLERANCE:
            raise FMUError(f"{self.path}: hybrid cross-check failed: {what} extracted {extracted!r} but the binary "
                           f"gives {found!r} (relative error {err:.3g} > {TOLERANCE:g}) at {where}")
        self.max_err = max(self.max_err, err)

    def mode(self, index: int, t: float, point: np.ndarray, label: str = "", entered: bool = False) -> None:
        """Compare the binary's derivatives and indicators with mode ``index``'s at one point (already placed).

        With ``entered`` (the point is where an event left the binary) the
        indicators must also lie in the mode's invariant.
        """
        mode = self.automaton.modes[index]
        env = self.env(t, point)
        n = len(self.automaton.states)
        dx = self.binary.read("getDerivatives", n)
        z = self.binary.read("getEventIndicators", len(mode.indicators))
        where = f"{_point(self.names, point)}, time={t!r}{label}"
        for state, found in zip(self.automaton.states, dx):
            self.compare(f"der({state}) in mode {index}", float(evaluate(mode.derivatives[state], env)),
                         float(found), 1.0, where)
        for i, found in enumerate(z):
            self.compare(f"event indicator {i} in mode {index}", float(evaluate(mode.indicators[i], env)),
                         float(found), 1.0, where)
            domain = mode.invariant[i] if entered and mode.invariant else None
            if domain is not None and (found > 0) != (domain == ">"):
                raise FMUError(f"{self.path}: hybrid cross-check failed: event indicator {i} is {float(found)!r} "
                               f"in the binary, outside the domain z {domain} 0 of mode {index} at {where}")

    def split(self, point: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """Return the states and the inputs of a sampled point."""
        n = len(self.automaton.states)
        return point[:n], dict(zip(self.automaton.inputs, map(float, point[n:])))

    def on_guard(self, transition: Transition) -> tuple[float, np.ndarray] | None:
        """Return a pre-event (time, point) with z = 0 where the transition's guard holds, else None.

        The equalities of the guard are solved for one of their variables and
        z = 0 for its pivot, last (each affine, exactly in rationals); the
        other values are sampled until the inequalities hold.
        """
        a = self.automaton
        z = a.modes[transition.source].indicators[transition.indicator]
        affine = affine_form(z, a.parameters)
        if affine is None or not affine[0] or not set(affine[0]) <= set(self.names):
            return None
        pivot = min(affine[0])
        solve = []
        for op, g in transition.guard:
            form = affine_form(g, a.parameters) if op == "==" else None
            free = sorted(set(form[0]) & set(self.names) - {pivot} - {n for n, _ in solve}) if form else []
            if op == "==" and not free:
                return None
            if free:
                solve.append((free[0], form))
        solve.append((pivot, affine))
        for _ in range(TRIES):
            t, point = self.sample()
            for name, (coefficients, constant) in solve:
                rest = sum((c * Fraction(float(point[self.names.index(n)])) for n, c in coefficients.items()
                            if n != name), constant)
                point[self.names.index(name)] = float(-rest / coefficients[name])
            env = self.env(t, point)
            if all(COMPARE[op](float(evaluate(g, env)), 0.0) for op, g in transition.guard):
                return t, point
        return None

    def event(self, transition: Transition, t: float, point: np.ndarray) -> None:
        """Compare the binary's event at a pre-event point with the transition (the binary in its source mode)."""
        a = self.automaton
        n = len(a.states)
        x, inputs = self.split(point)
        post = self.binary.event(t, x, inputs)
        env = self.env(t, point)
        side = "falling" if transition.direction == FALLING else "rising"
        what = f"after the {side} crossing of event indicator {transition.indicator} in mode {transition.source}"
        where = f"pre-event {_point(self.names, point)}, time={t!r}"
        for state, found in zip(a.states, post):
            reset = transition.resets.get(state)
            expected = float(evaluate(reset, env)) if reset is not None else float(env[state])
            self.compare(f"{state} {what}", expected, float(found), 1.0, where)
        after = np.concatenate([post, point[n:]])
        self.binary.place(t, post, inputs)
        self.mode(transition.target, t, after, label=f" ({what}, in mode {transition.target})", entered=True)


def _paths(automaton: ExtractedHybrid) -> dict[int, list[Transition]]:
    """Return, for each mode, the transitions of a shortest path to it from the initial mode."""
    paths = {automaton.initial: []}
    queue = deque([automaton.initial])
    while queue:
        m = queue.popleft()
        for t in automaton.transitions:
            if t.source == m and t.target not in paths and not any(op == "==" for op, _ in t.guard):
                paths[t.target] = paths[m] + [t]
                queue.append(t.target)
    return paths


def cross_check_hybrid(path: str | Path, automaton: ExtractedHybrid, region: dict | None = None,
                       points: int = 100, event_points: int = EVENT_POINTS, seed: int = 0, cache_dir=None,
                       cache_enabled: bool | None = None) -> HybridCrossCheckResult:
    """Return the comparison of ``automaton`` with the FMU binary; FMUError naming the worst point on mismatch."""
    path = Path(path)
    info, box = sampling_box(path, automaton, region, points)
    time = box.pop("time", (0.0, 1.0))
    rng = np.random.default_rng(seed)
    paths = _paths(automaton)
    unsampled: list[str] = []
    checked = 0
    with tempfile.TemporaryDirectory(prefix="fmireach-") as tmp:
        root = archive.extract(path, Path(tmp) / "fmu")
        compiled = provide_binary(path, info, root, cache_dir, cache_enabled)
        binary = _EventBinary(root, info, automaton.parameters)
        check = _Check(path, automaton, binary, rng, box, time)
        try:
            # one pre-event point per transition of the paths, so every mode is reached the same way each time
            approach = {}
            for trail in paths.values():
                for t in trail:
                    if id(t) not in approach:
                        approach[id(t)] = check.on_guard(t)
            reachable = {m: trail for m, trail in paths.items() if all(approach[id(t)] for t in trail)}

            def enter(mode: int) -> None:
                binary.start()
                for t in reachable[mode]:
                    time_of, point = approach[id(t)]
                    binary.event(time_of, *check.split(point))

            for mode in sorted(reachable):
                enter(mode)
                for _ in range(points):
                    t, point = check.sample()
                    binary.place(t, *check.split(point))
                    check.mode(mode, t, point)
            for transition in automaton.transitions:
                if transition.source not in reachable:
                    continue
                samples = [check.on_guard(transition) for _ in range(event_points)]
                if any(s is None for s in samples):
                    side = "falling" if transition.direction == FALLING else "rising"
                    unsampled.append(f"mode {transition.source}, {side} crossing of indicator "
                                     f"{transition.indicator}, guard "
                                     + (" and ".join(f"{g.to_string()} {op} 0" for op, g in transition.guard)
                                        or "none"))
                    continue
                for t, point in samples:
                    enter(transition.source)
                    check.event(transition, t, point)
                checked += 1
        except FMUError:
            raise
        except Exception as exc:
            raise FMUError(f"{path}: the binary failed during the hybrid cross-check: {exc}") from exc
        finally:
            binary.close()
    return HybridCrossCheckResult(
        modes=len(reachable), points=points, transitions=checked, event_points=event_points,
        unsampled=tuple(unsampled), unreached=tuple(m for m in range(len(automaton.modes)) if m not in reachable),
        max_rel_err=check.max_err, compiled=compiled)
