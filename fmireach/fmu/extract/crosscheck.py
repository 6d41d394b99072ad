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
from fmireach.fmu import archive, read_model_description
from fmireach.fmu.build import provide_binary
from fmireach.fmu.extract.ode import ExtractedODE

#: Largest accepted error (see the module docstring).
TOLERANCE = 1e-9
#: Fewest random points a cross-check may use.
MIN_POINTS = 100
#: Points at which directional derivatives are compared (each costs one call per state).
JACOBIAN_POINTS = 10


@dataclass(frozen=True)
class CrossCheckResult:
    """Return value of ``cross_check`` (only ever passed: a mismatch raises): points, largest error, binary origin."""

    points: int
    max_rel_err: float
    passed: bool
    compiled: bool
    jacobian_checked: bool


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

    def derivatives(self, t: float, x: np.ndarray, inputs: dict[str, float]) -> np.ndarray:
        """Return the binary's derivatives at time ``t``, state ``x`` and the given inputs."""
        self.model.setTime(t)
        self._set([self.info.variable(n).value_reference for n in inputs], list(inputs.values()))
        x = np.ascontiguousarray(x, dtype=np.float64)
        dx = np.zeros_like(x)
        pointer = ctypes.POINTER(ctypes.c_double)
        self.model.setContinuousStates(x.ctypes.data_as(pointer), len(x))
        if self.fmi3:
            self.model.getContinuousStateDerivatives(dx.ctypes.data_as(pointer), len(x))
        else:
            self.model.getDerivatives(dx.ctypes.data_as(pointer), len(x))
        return dx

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


def _errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    scale = np.sqrt(np.mean(b * b, axis=0))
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
            found = np.array([binary.derivatives(t, s[:n], dict(zip(ode.inputs, s[n:])))
                              for t, s in zip(times, samples)])
            expected = _evaluate(ode, samples, times)
            err = _errors(expected, found)
            jac = None
            if info.provides_directional_derivative:
                jac = _jacobians(binary, ode, samples[:JACOBIAN_POINTS], times[:JACOBIAN_POINTS])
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
                            jacobian_checked=jac is not None)


def _point(names: tuple[str, ...], values: np.ndarray) -> str:
    return ", ".join(f"{n}={float(v)!r}" for n, v in zip(names, values))


def _environment(ode: ExtractedODE, samples: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    names = ode.states + ode.inputs
    env = {name: samples[:, i] for i, name in enumerate(names)}
    env.update({k: np.full(len(samples), v) for k, v in ode.parameters.items()})
    env["time"] = times
    return env


def _evaluate(ode: ExtractedODE, samples: np.ndarray, times: np.ndarray) -> np.ndarray:
    env = _environment(ode, samples, times)
    inputs = sorted(set().union(*(e.variables() for e in ode.derivatives.values())))
    program = compile_program([ode.derivatives[s] for s in ode.states], inputs)
    with np.errstate(all="ignore"):
        out = program.evaluate([env[n] for n in inputs])
    return np.stack([np.broadcast_to(np.asarray(o, dtype=np.float64), (len(samples),)) for o in out], axis=1)


def _jacobians(binary: _Binary, ode: ExtractedODE, samples: np.ndarray, times: np.ndarray) -> np.ndarray:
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
            binary.derivatives(t, point[:n], dict(zip(ode.inputs, point[n:])))
            found.append(binary.jacobian_column(s))
        rows.append(_errors(symbolic, np.array(found)))
    return np.concatenate(rows, axis=0)
