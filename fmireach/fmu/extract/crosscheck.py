"""The cross-check gate: the extracted right-hand side against the FMU binary's derivatives.

The binary for this platform is loaded through fmpy; when the FMU ships none
it is compiled from the sources (:mod:`fmireach.fmu.build`, cached by the
FMU's content) and ``compiled`` says so. It is instantiated for model
exchange, given the parameter values, initialised and put in continuous-time
mode (an FMU that declares co-simulation only is checked through the
model-exchange functions its binary exports: OpenModelica's co-simulation
steps those derivatives with its own solver); then at ``points`` random points (states and inputs from the region,
by default a box around the start values and an input's declared [min, max],
widened by 10 % of its width on each side; time in the region's ``time``
interval, by default [0, 1]) its derivatives are
compared with the extracted expressions evaluated in float64. The error of
component ``i`` at a point is ``|a - b| / max(|a|, |b|, s_i)``, ``s_i`` the root
mean square of the binary's values of component ``i`` over all points, so that
derivatives passing through zero are judged on their own scale rather than on
cancellation noise. Where the FMU provides directional derivatives, they are
compared with the symbolic Jacobian the same way.

A piecewise right-hand side (``ite``, ``min``, ``max``, ``abs``, tables) is
also compared on both sides of every switching surface it has
(``surfaces.switching_surfaces``): for each, at ``SURFACE_POINTS`` random
points one state, input or time is moved to where the surface's ``g``
changes sign in the sampling box (a grid, then bisection), and the binary is
compared there and at ``SURFACE_OFFSET`` (relative) to either side. Where the
FMU has event indicators, each point is first given to the binary's event
update (``fmi2EnterEventMode``, ``fmi2NewDiscreteStates`` until no new
discrete states are needed, ``fmi2EnterContinuousTimeMode``), so that its
relations are decided for that point, as the extracted ``ite`` decides them;
a point's time is then the start time where a side condition over time (a
relation of time decided at the start) fails at the time sampled.
At a point within ``SURFACE_BAND`` (relative) of a surface, the model may take
either piece (a relation's hysteresis, rounding): the binary's value is
compared with every combination of the pieces meeting there and the closest
counts.
"""

from __future__ import annotations

import ctypes
import tempfile
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np

from fmireach.errors import FMUError
from fmireach.expr import compile as compile_program
from fmireach.expr import derivative
from fmireach.expr import nodes as _expr
from fmireach.fmu import archive, read_model_description
from fmireach.fmu.build import provide_binary
from fmireach.fmu.extract.ode import ExtractedODE
from fmireach.fmu.extract.surfaces import Surface, pieces, switching_surfaces

#: Largest accepted error (see the module docstring).
TOLERANCE = 1e-9
#: Fewest random points a cross-check may use.
MIN_POINTS = 100
#: Points at which directional derivatives are compared (each costs one call per state).
JACOBIAN_POINTS = 10
#: Passes of the binary's event iteration allowed at one sampled point.
EVENT_ITERATIONS = 100
#: Random points per switching surface moved onto it (each gives three: on it and to either side).
SURFACE_POINTS = 4
#: Relative distance of the points beside a surface from the point on it (in the variable moved).
SURFACE_OFFSET = 1e-6
#: Relative size of ``g`` below which a point counts as on the surface: either piece may hold there.
SURFACE_BAND = 1e-9
#: Grid values of the moved variable searched for a sign change of ``g``, and bisection steps after.
_GRID, _BISECTIONS = 129, 80
#: Most surfaces one point may lie on for its piece combinations to be enumerated (2 ** this many).
_MAX_SHARED = 6


@dataclass(frozen=True)
class CrossCheckResult:
    """Return value of ``cross_check`` (only ever passed: a mismatch raises): points, largest error, binary origin."""

    points: int
    max_rel_err: float
    passed: bool
    compiled: bool
    jacobian_checked: bool
    #: Switching surfaces of the right-hand side, those that cross the sampling box, and the points on and beside them.
    surfaces: int = 0
    surfaces_met: int = 0
    surface_points: int = 0
    #: Whether each point went through the binary's event update first.
    event_updated: bool = False


def _declared_ranges(path: Path) -> dict[str, tuple[float, float]]:
    """Return the finite ``min``/``max`` ranges the model description declares, by variable name."""
    md = fmpy.read_model_description(str(path), validate=False)
    ranges = {}
    for v in md.modelVariables:
        lo, hi = _number(v.min), _number(v.max)
        if lo is not None and hi is not None and lo < hi:
            ranges[v.name] = (lo, hi)
    return ranges


def _number(text: object) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if np.isfinite(value) else None


def default_region(ode: ExtractedODE, info, declared: dict[str, tuple[float, float]] | None = None
                   ) -> dict[str, tuple[float, float]]:
    """Return the sampling box: an input's declared [min, max], else start ± (|start|/2 + 1/2)."""
    region = {}
    for name in ode.states + ode.inputs:
        if name in ode.inputs and declared and name in declared:
            region[name] = declared[name]
            continue
        start = info.variable(name).start
        c = float(start) if isinstance(start, (int, float)) else 0.0
        r = abs(c) / 2 + 0.5
        region[name] = (c - r, c + r)
    return region


def sampling_box(path: Path, model, region: dict[str, tuple[float, float]] | None, points: int
                 ) -> tuple[object, dict[str, tuple[float, float]]]:
    """Return the model description and the sampling box (``default_region`` updated by ``region``) of a check."""
    if points < MIN_POINTS:
        raise FMUError(f"{path}: a cross-check needs at least {MIN_POINTS} points (got {points})")
    info = read_model_description(path)
    box = default_region(model, info, _declared_ranges(path))
    box.update(region or {})
    return info, box


class _Binary:
    """An FMU binary in continuous-time mode, for FMI 2 and 3 alike."""

    def __init__(self, root: Path, info, parameters: dict[str, float]):
        self.info = info
        self.fmi3 = info.fmi_version.startswith("3")
        if self.fmi3:
            from fmpy.fmi3 import FMU3Model as Model
        else:
            from fmpy.fmi2 import FMU2Model as Model
        self.model = Model(guid=info.guid, unzipDirectory=str(root),
                           modelIdentifier=info.model_identifier, instanceName="crosscheck")
        self.model.instantiate()
        vrs = [info.variable(n).value_reference for n in parameters]
        if self.fmi3:
            self.model.enterInitializationMode(startTime=0.0)
            self._set(vrs, list(parameters.values()))
            self.model.exitInitializationMode()
            self.model.updateDiscreteStates()
        else:
            self.model.setupExperiment(startTime=0.0)
            self._set(vrs, list(parameters.values()))
            self.model.enterInitializationMode()
            self.model.exitInitializationMode()
            self.model.newDiscreteStates()
        self.model.enterContinuousTimeMode()

    def _set(self, vrs: list[int], values: list[float]) -> None:
        if vrs:
            (self.model.setFloat64 if self.fmi3 else self.model.setReal)(vrs, values)

    def derivatives(self, t: float, x: np.ndarray, inputs: dict[str, float], update: bool = False) -> np.ndarray:
        """Return the binary's derivatives at time ``t``, state ``x`` and the given inputs.

        With ``update`` the point goes through an event update first, so the
        binary's relations are those of the point.
        """
        self.model.setTime(t)
        self._set([self.info.variable(n).value_reference for n in inputs], list(inputs.values()))
        x = np.ascontiguousarray(x, dtype=np.float64)
        dx = np.zeros_like(x)
        pointer = ctypes.POINTER(ctypes.c_double)
        self.model.setContinuousStates(x.ctypes.data_as(pointer), len(x))
        if update:
            self._event_update()
        if self.fmi3:
            self.model.getContinuousStateDerivatives(dx.ctypes.data_as(pointer), len(x))
        else:
            self.model.getDerivatives(dx.ctypes.data_as(pointer), len(x))
        return dx

    def _event_update(self) -> None:
        """Run an event at the point set: enter event mode, iterate the discrete states, back to continuous time."""
        self.model.enterEventMode()
        for _ in range(EVENT_ITERATIONS):
            if self.fmi3:
                needed, terminate, *_ = self.model.updateDiscreteStates()
            else:
                needed, terminate, *_ = self.model.newDiscreteStates()
            if terminate:
                raise FMUError("the binary terminates the simulation at the event update of a sampled point")
            if not needed:
                break
        else:
            raise FMUError(f"the binary's event iteration at a sampled point does not end in {EVENT_ITERATIONS} passes")
        self.model.enterContinuousTimeMode()

    def jacobian_column(self, state: str) -> np.ndarray:
        """Return d(derivatives)/d(state) from the binary's directional derivative."""
        unknown = [self.info.variable(self.info.derivatives[s]).value_reference for s in self.info.states]
        known = [self.info.variable(state).value_reference]
        return np.array(self.model.getDirectionalDerivative(unknown, known, [1.0]), dtype=np.float64)

    def close(self) -> None:
        """Terminate and free the instance, then release the library."""
        self.model.terminate()
        self.model.freeInstance()
        self.model.freeLibrary()


def _errors(a: np.ndarray, b: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """Return the relative errors of ``a`` against ``b`` (see the module text); ``scale`` defaults to b's RMS."""
    scale = np.sqrt(np.mean(b * b, axis=0)) if scale is None else scale
    denominator = np.maximum(np.maximum(np.abs(a), np.abs(b)), scale)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.where(a == b, 0.0, np.abs(a - b) / denominator)
    return np.where(np.isnan(err), np.inf, err)


def cross_check(path: str | Path, ode: ExtractedODE, region: dict[str, tuple[float, float]] | None = None,
                points: int = 100, seed: int = 0, cache_dir=None, cache_enabled: bool | None = None
                ) -> CrossCheckResult:
    """Return the comparison of ``ode`` with the FMU binary; FMUError naming the worst point on mismatch.

    ``cache_dir`` and ``cache_enabled`` say where a binary compiled here is
    cached (as ``cache_dir`` and ``enabled`` of ``fmireach.fmu.cache.extract_cached``).
    """
    path = Path(path)
    info, box = sampling_box(path, ode, region, points)
    rng = np.random.default_rng(seed)
    names = ode.states + ode.inputs
    lo = np.array([box[n][0] for n in names], dtype=np.float64)
    hi = np.array([box[n][1] for n in names], dtype=np.float64)
    lo, hi = lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)
    samples = lo + (hi - lo) * rng.random((points, len(names)))
    t_lo, t_hi = box.get("time", (0.0, 1.0))
    times = t_lo + (t_hi - t_lo) * rng.random(points)
    surfaces = switching_surfaces(ode.derivatives[s] for s in ode.states)
    met = 0
    if surfaces:
        near, near_times, met = _surface_points(ode, surfaces, rng, (lo, hi), (t_lo, t_hi))
        samples, times = np.concatenate([samples, near]), np.concatenate([times, near_times])
    update = bool(surfaces) and info.event_indicator_count > 0
    if update:
        times = _within_time_conditions(ode, times)
    with tempfile.TemporaryDirectory(prefix="fmireach-") as tmp:
        root = archive.extract(path, Path(tmp) / "fmu")
        compiled = provide_binary(path, info, root, cache_dir, cache_enabled)
        try:
            binary = _Binary(root, info, ode.parameters)
        except Exception as exc:  # fmpy raises bare Exception on a failed FMI call
            if not info.has_model_exchange:
                raise FMUError(f"{path}: no model-exchange interface, and its co-simulation binary does not give "
                               f"its derivatives through the model-exchange functions ({exc}): the binary's "
                               "derivatives cannot be compared") from exc
            raise FMUError(f"{path}: the binary could not be initialised: {exc}") from exc
        try:
            n = len(ode.states)
            found = np.array([binary.derivatives(t, s[:n], dict(zip(ode.inputs, s[n:])), update)
                              for t, s in zip(times, samples)])
            expected = _evaluate(ode, samples, times)
            err = _errors(expected, found)
            if surfaces:
                err = _on_surfaces(ode, surfaces, samples, times, found, err)
            jac = None
            if info.provides_directional_derivative:
                jac = _jacobians(binary, ode, samples[:JACOBIAN_POINTS], times[:JACOBIAN_POINTS], update)
        except FMUError:
            raise
        except Exception as exc:
            raise FMUError(f"{path}: the binary failed during the cross-check: {exc}") from exc
        finally:
            binary.close()
    row, column = np.unravel_index(int(np.argmax(err)), err.shape)
    if err[row, column] > TOLERANCE:
        raise FMUError(
            f"{path}: cross-check failed: der({ode.states[column]}) extracted {float(expected[row, column])!r} "
            f"but the binary gives {float(found[row, column])!r} (relative error {err[row, column]:.3g} > "
            f"{TOLERANCE:g}) at {_point(names, samples[row])}")
    max_err = float(err[row, column])
    if jac is not None:
        k = min(points, JACOBIAN_POINTS)
        row, column = np.unravel_index(int(np.argmax(jac)), jac.shape)
        if jac[row, column] > TOLERANCE:
            block, point = divmod(int(row), k)
            raise FMUError(
                f"{path}: cross-check failed: directional derivatives differ from the extracted Jacobian: "
                f"d der({ode.states[column]}) / d {ode.states[block]} (relative error {jac[row, column]:.3g} > "
                f"{TOLERANCE:g}) at {_point(names, samples[point])}")
        max_err = max(max_err, float(jac[row, column]))
    return CrossCheckResult(points=points, max_rel_err=max_err, passed=True, compiled=compiled,
                            jacobian_checked=jac is not None, surfaces=len(surfaces),
                            surfaces_met=met, surface_points=len(samples) - points, event_updated=update)


def _point(names: tuple[str, ...], values: np.ndarray) -> str:
    return ", ".join(f"{n}={float(v)!r}" for n, v in zip(names, values))


def _environment(ode: ExtractedODE, samples: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    names = ode.states + ode.inputs
    env = {name: samples[:, i] for i, name in enumerate(names)}
    env.update({k: np.full(len(samples), v) for k, v in ode.parameters.items()})
    env["time"] = times
    return env


def _evaluate(ode: ExtractedODE, samples: np.ndarray, times: np.ndarray, exprs=None) -> np.ndarray:
    """Return the float values of ``exprs`` (default: the derivatives in state order) at the points, one row each."""
    exprs = [ode.derivatives[s] for s in ode.states] if exprs is None else list(exprs)
    env = _environment(ode, samples, times)
    inputs = sorted(set().union(*(e.variables() for e in exprs)))
    program = compile_program(exprs, inputs)
    with np.errstate(all="ignore"):
        out = program.evaluate([env[n] for n in inputs])
    return np.stack([np.broadcast_to(np.asarray(o, dtype=np.float64), (len(samples),)) for o in out], axis=1)


def _within_time_conditions(ode: ExtractedODE, times: np.ndarray) -> np.ndarray:
    """Return the times, those where a side condition over time and parameters fails moved to the start time.

    Such a condition records a relation of time decided at the start (a time
    event ends the interval where the equations hold); the binary's event
    update decides it at the sampled time, so a point is only compared where
    the equations hold. The start time satisfies every such condition.
    """
    from fmireach.fmu.extract.interpreter import START_TIME
    from fmireach.fmu.extract.values import COMPARE

    allowed = set(ode.parameters) | {"time"}
    keep = np.ones(len(times), dtype=bool)
    for op, g in ode.constraints:
        if "time" in g.variables() and g.variables() <= allowed:
            values = _evaluate(ode, np.zeros((len(times), len(ode.states + ode.inputs))), times, [g])[:, 0]
            keep &= np.array([bool(COMPARE[op](float(v), 0.0)) for v in values])
    return np.where(keep, times, START_TIME)


def _surface_points(ode: ExtractedODE, surfaces: tuple[Surface, ...], rng, box: tuple[np.ndarray, np.ndarray],
                    time: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, int]:
    """Return points on every surface met in the box and ``SURFACE_OFFSET`` to either side, their times, surfaces met.

    For each surface, ``SURFACE_POINTS`` random points each have one of g's
    states, inputs or time (the first whose range holds a sign change of g)
    moved to where g changes sign; a surface g never crosses in the box gives no points.
    """
    lo, hi = box
    names = ode.states + ode.inputs
    rows, stamps = [], []
    met = 0
    for surface in surfaces:
        before = len(rows)
        movable = [v for v in sorted(surface.g.variables()) if v in names or v == "time"]
        for _ in range(SURFACE_POINTS):
            point = lo + (hi - lo) * rng.random(len(names))
            t = time[0] + (time[1] - time[0]) * rng.random()
            for v in movable:
                span = time if v == "time" else (lo[names.index(v)], hi[names.index(v)])
                root = _crossing(ode, surface.g, point, t, v, span, rng)
                if root is None:
                    continue
                step = SURFACE_OFFSET * max(1.0, abs(root))
                for value in (root, root - step, root + step):
                    moved, when = point.copy(), t
                    if v == "time":
                        when = value
                    else:
                        moved[names.index(v)] = value
                    rows.append(moved)
                    stamps.append(when)
                break
        met += len(rows) > before
    if not rows:
        return np.zeros((0, len(names))), np.zeros(0), met
    return np.array(rows), np.array(stamps), met


def _crossing(ode: ExtractedODE, g, point: np.ndarray, t: float, name: str, span: tuple[float, float],
              rng) -> float | None:
    """Return a value of ``name`` in ``span`` where g, the other values at ``point``, changes sign (None: nowhere)."""
    grid = np.linspace(span[0], span[1], _GRID)
    values = _g_along(ode, g, point, t, name, grid)
    sign = np.sign(values)
    changes = np.flatnonzero((sign[:-1] * sign[1:] <= 0) & np.isfinite(values[:-1]) & np.isfinite(values[1:]))
    if not len(changes):
        return None
    k = int(changes[rng.integers(len(changes))])
    a, b = grid[k], grid[k + 1]
    ga = values[k]
    for _ in range(_BISECTIONS):
        m = 0.5 * (a + b)
        if m in (a, b):
            break
        gm = _g_along(ode, g, point, t, name, np.array([m]))[0]
        if gm == 0:
            return float(m)
        if np.sign(gm) == np.sign(ga):
            a, ga = m, gm
        else:
            b = m
    return float(a)


def _g_along(ode: ExtractedODE, g, point: np.ndarray, t: float, name: str, values: np.ndarray) -> np.ndarray:
    names = ode.states + ode.inputs
    samples = np.repeat(point[None, :], len(values), axis=0)
    times = np.full(len(values), t)
    if name == "time":
        times = values
    else:
        samples[:, names.index(name)] = values
    return _evaluate(ode, samples, times, [g])[:, 0]


def _on_surfaces(ode: ExtractedODE, surfaces: tuple[Surface, ...], samples: np.ndarray, times: np.ndarray,
                 found: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Return ``err`` where each point within ``SURFACE_BAND`` of surfaces has its smallest error over their pieces.

    The scale of each component stays that of all points (``_errors``).
    """
    g = _evaluate(ode, samples, times, [s.g for s in surfaces])
    size = _scales(ode, surfaces, samples, times)
    on = np.abs(g) <= SURFACE_BAND * size
    scale = np.sqrt(np.mean(found * found, axis=0))
    err = err.copy()
    for row in np.flatnonzero(on.any(axis=1)):
        shared = [s for s, hit in zip(surfaces, on[row]) if hit][:_MAX_SHARED]
        best = err[row]
        for variant in _variants(ode, shared):
            value = _evaluate(ode, samples[row:row + 1], times[row:row + 1], variant)
            best = np.minimum(best, _errors(value, found[row:row + 1], scale)[0])
        err[row] = best
    return err


def _scales(ode: ExtractedODE, surfaces: tuple[Surface, ...], samples: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Return, per point and surface, max(1, |terms compared|): what ``SURFACE_BAND`` is relative to."""
    terms = [t for s in surfaces for t in s.scale()]
    values = np.abs(_evaluate(ode, samples, times, terms))
    out = np.ones((len(samples), len(surfaces)))
    k = 0
    for j, s in enumerate(surfaces):
        width = len(s.scale())
        out[:, j] = np.maximum(1.0, np.max(values[:, k:k + width], axis=1))
        k += width
    return out


def _variants(ode: ExtractedODE, shared: list[Surface]):
    """Yield the derivatives (state order) with each shared surface's node replaced by one of its pieces."""
    options = {}
    for s in shared:
        options.setdefault(id(s.node), s)
    chosen = list(options.values())
    for combination in np.ndindex(*(len(pieces(s)) for s in chosen)):
        replace = {id(s.node): (s, k) for s, k in zip(chosen, combination)}

        def rebuilt(node, args, replace=replace):
            if id(node) in replace:
                surface, k = replace[id(node)]
                return pieces(surface, tuple(args))[k]
            return node if node.kind in ("const", "var") else _expr.rebuild(node, tuple(args))

        yield _expr.transform([ode.derivatives[s] for s in ode.states], rebuilt)


def _jacobians(binary: _Binary, ode: ExtractedODE, samples: np.ndarray, times: np.ndarray,
               update: bool = False) -> np.ndarray:
    """Return the errors of the binary's Jacobian columns against the symbolic ones, one row per point."""
    env = _environment(ode, samples, times)
    rows = []
    columns = {s: [derivative(ode.derivatives[d], s) for d in ode.states] for s in ode.states}
    names = sorted(set(env))
    for s in ode.states:
        program = compile_program(columns[s], names)
        with np.errstate(all="ignore"):
            symbolic = np.stack([np.broadcast_to(np.asarray(o, dtype=np.float64), (len(samples),))
                                 for o in program.evaluate([env[n] for n in names])], axis=1)
        found = []
        n = len(ode.states)
        for t, point in zip(times, samples):
            binary.derivatives(t, point[:n], dict(zip(ode.inputs, point[n:])), update)
            found.append(binary.jacobian_column(s))
        rows.append(_errors(symbolic, np.array(found)))
    return np.concatenate(rows, axis=0)
