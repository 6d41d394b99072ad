"""Closed-loop simulation of the FMU binary driven by an ONNX controller run in onnxruntime.

Every control period ``tau`` the controller is evaluated, in onnxruntime, on
the pre-processed sampled state; its post-processed outputs are written to the
FMU's inputs and held, together with the free inputs (disturbances, fixed
values) of that period, while the plant is integrated to the period's end.

The plant is the FMU binary itself, or, when the FMU ships none for this
platform, the one compiled here from its sources (:mod:`fmireach.fmu.build`,
cached by the FMU's content; ``Simulator.compiled`` says which). With model
exchange (preferred) the derivatives come from ``fmi2GetDerivatives`` /
``fmi3GetContinuousStateDerivatives`` and CVode (SUNDIALS, as shipped with
fmpy) integrates them at relative and absolute tolerance ``RTOL``, restarting at every period because the inputs jump
there. CVode runs its Adams-Moulton method (orders up to 12): on these
non-stiff plants at tight tolerance it needs a third of the steps of BDF
(``fmpy simulate``'s choice) and ends closer to closed forms. A model-exchange
FMU without event indicators is a pure ODE, its instance holding nothing but
time, states, inputs and parameters, all of which are set before each use: so
one instance serves every trajectory and all trajectories advance period by
period together, one batched network call per period, and one CVode system
per period stacking the live trajectories (each evaluation of its right-hand
side sets each trajectory's inputs and states in turn). Its tolerance is
scaled so every trajectory is integrated at least as accurately as alone; the
fixed-point corrector needs no Jacobian, whose difference quotients would
cost a stacked evaluation per component. When the stacked system fails, its
trajectories are integrated one by one, so a failure stays with its own
trajectory.

A model-exchange FMU with event indicators runs through its events as fmpy's
master algorithm (``fmpy.simulation.simulateME``) does, one trajectory after
the other, the instance reset and re-initialised for each (states set as
start values: the discrete state is the trajectory's own). CVode integrates
with root finding on ``fmi2GetEventIndicators``/``fmi3GetEventIndicators``
(``CVodeRootInit``), stopping at each output point and at the next time
event the FMU announced (``nextEventTime``); at a root or a time event the
FMU enters event mode at the located time and states, its event update
(``fmi2NewDiscreteStates``/``fmi3UpdateDiscreteStates``) runs until it needs
no other pass (at most ``MAX_EVENT_ITERATIONS``), it returns to
continuous-time mode and CVode restarts from the states it then holds. Setting
the inputs at a period's start is an event as well (an input may change a
relation), as fmpy handles input events. More than ``MAX_EVENTS`` events in
one period end the trajectory with an error naming them (Zeno behaviour,
chattering); so does an FMU that asks to terminate. A trajectory's samples are
the states at the sample times; an event at a sample time gives the state after
it. ``fmi2CompletedIntegratorStep`` is not called: CVode's internal steps are
not reported (the FMUs fmireach exports and the FMU SDK's need no such call).

FMUs without model exchange run in co-simulation, one trajectory after the
other, the instance reset and re-initialised for each, the FMU's own solver
stepping ``points_per_period`` communication steps per period and handling
its own events.

Results come in the per-period shape of reach results (``Trajectories``), so
simulations overlay flowpipe segments period by period.
"""

from __future__ import annotations

import ctypes
import functools
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from fmireach.errors import FMUError, ONNXError
from fmireach.expr import Expr, compile as compile_program
from fmireach.fmu import archive, read_model_description
from fmireach.fmu.build import provide_binary

#: Relative (and absolute) tolerance of CVode.
RTOL = 1e-10
#: Largest number of CVode steps between two output points.
MAX_STEPS = 100_000
#: Largest number of events in one control period; more end the trajectory (Zeno behaviour, chattering).
MAX_EVENTS = 1000
#: Output points and time events closer than this (relative to the time) to where the integration is are taken
#: as reached: CVode cannot step so little.
TOO_CLOSE = 1e-12
#: Largest number of event-update calls (``fmi2NewDiscreteStates``, ``fmi3UpdateDiscreteStates``) at one event.
MAX_EVENT_ITERATIONS = 100


@dataclass(frozen=True)
class ClosedLoop:
    """What to simulate: the FMU with parameter overrides, the controller and its wiring, the horizon.

    ``controller_inputs`` are network input i as expressions of the FMU's
    states (parameters already substituted); ``controller_outputs`` maps FMU
    inputs to expressions of the network outputs ``y[j]``. Without ``onnx``
    the loop is open: ``steps`` periods of ``period`` seconds with the free
    inputs only.
    """

    fmu: Path
    period: float
    steps: int
    onnx: Path | None = None
    controller_inputs: tuple[Expr, ...] = ()
    controller_outputs: Mapping[str, Expr] = field(default_factory=dict)
    parameters: Mapping[str, float] = field(default_factory=dict)
    #: A controller with a discrete state (``fmireach.nn.modes.ModeSwitch``, given from above: this layer only
    #: reads its ``networks``, ``values`` and ``initial`` and runs ``compile(states).choose``): the network of
    #: each trajectory's mode runs, the argmax of its outputs is the new mode and the switch's rule gives
    #: ``controller_outputs``'s inputs; None: ``onnx`` and ``controller_outputs`` are the controller.
    modes: object | None = None
    #: The network as an evaluator in place of onnxruntime (``evaluate(x)`` of shape (N, inputs) -> (N, outputs),
    #: ``n_inputs``, ``n_outputs``; ``fmireach.nn.Network`` given from above), for searches that need many
    #: evaluations and no onnxruntime session; a loop without it runs onnxruntime. Not part of the loop's identity.
    network: object | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Trajectories:
    """Closed-loop simulations of m trajectories over K periods, sampled P + 1 times per period.

    ``t[k]`` are the sample times of period k, both ends included
    (``t[k, -1] == t[k + 1, 0]``); ``x[j, k]`` the states (order ``states``)
    of trajectory j at those times; ``u[j, k]`` the FMU inputs (order
    ``inputs``: controller-driven first, then free) held over period k.
    ``errors[j]`` says why trajectory j stopped early (its later samples are
    NaN), None when it ran to the end. ``modes[j, k]`` is the mode index
    chosen for period k by a mode controller (-1 where not run), None without one.
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    errors: tuple[str | None, ...]
    modes: np.ndarray | None = None

    @property
    def count(self) -> int:
        """Return the number of trajectories."""
        return self.x.shape[0]

    def times(self) -> np.ndarray:
        """Return all sample times, each period end once: shape (K P + 1,)."""
        return np.concatenate([self.t[:, :-1].ravel(), self.t[-1:, -1]])

    def samples(self) -> np.ndarray:
        """Return the states at ``times()``: shape (m, K P + 1, n)."""
        m, _, _, n = self.x.shape
        return np.concatenate([self.x[:, :, :-1].reshape(m, -1, n), self.x[:, -1, -1:]], axis=1)

    def values(self) -> dict[str, np.ndarray]:
        """Return name -> samples of shape (K P + 1, m), the layout ``Spec.check_trajectory`` reads."""
        s = self.samples()
        return {name: s[:, :, i].T for i, name in enumerate(self.states)}

    def first(self, periods: int) -> "Trajectories":
        """Return the first ``periods`` periods of these trajectories, exact."""
        return Trajectories(self.states, self.inputs, self.t[:periods], self.x[:, :periods], self.u[:, :periods],
                            self.errors, None if self.modes is None else self.modes[:, :periods])

    def join(self, other: "Trajectories") -> "Trajectories":
        """Return these trajectories followed by ``other`` (same loop and grid), exact."""
        if other.states != self.states or other.inputs != self.inputs or not np.array_equal(other.t, self.t):
            raise ValueError("join: trajectories of different loops or grids")
        modes = None if self.modes is None else np.concatenate([self.modes, other.modes])
        return Trajectories(self.states, self.inputs, self.t, np.concatenate([self.x, other.x]),
                            np.concatenate([self.u, other.u]), self.errors + other.errors, modes)


class OnnxController:
    """The network in onnxruntime: ``evaluate(x)`` maps inputs (N, n_inputs) to outputs (N, n_outputs)."""

    def __init__(self, path: Path):
        import onnxruntime

        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        try:
            self.session = onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types, not exported uniformly
            raise ONNXError(f"{path}: onnxruntime cannot load the controller: {str(exc).splitlines()[0]}") from None
        self.path = Path(path)
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        if len(inputs) != 1 or len(outputs) < 1:
            raise ONNXError(f"{path}: expected one input tensor and at least one output, "
                            f"got {len(inputs)} inputs and {len(outputs)} outputs")
        self.input_name, self.output_name = inputs[0].name, outputs[0].name
        self.dtype = {"tensor(double)": np.float64, "tensor(float)": np.float32}.get(inputs[0].type)
        if self.dtype is None:
            raise ONNXError(f"{path}: input {self.input_name!r} has type {inputs[0].type}; expected float or double")
        self.n_inputs = _features(path, inputs[0])
        self.n_outputs = _features(path, outputs[0])
        self.batch = inputs[0].shape[0] if isinstance(inputs[0].shape[0], int) else None

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Return the network's outputs at the rows of ``x``, as onnxruntime computes them (float64)."""
        x = np.ascontiguousarray(x, dtype=self.dtype)
        try:
            if self.batch is None:
                y = self.session.run([self.output_name], {self.input_name: x})[0]
            else:
                y = np.concatenate([self.session.run([self.output_name], {self.input_name: x[i:i + self.batch]})[0]
                                    for i in range(0, len(x), self.batch)])
        except Exception as exc:  # see __init__
            raise ONNXError(f"{self.path}: onnxruntime failed: {str(exc).splitlines()[0]}") from None
        return np.asarray(y, dtype=np.float64).reshape(len(x), self.n_outputs)


def _features(path: Path, arg) -> int:
    shape = arg.shape
    if len(shape) < 1 or not all(isinstance(d, int) for d in shape[1:]):
        raise ONNXError(f"{path}: tensor {arg.name!r} has shape {shape}; expected (batch, features...)")
    return math.prod(shape[1:])


def sample_times(loop: ClosedLoop, points_per_period: int) -> np.ndarray:
    """Return the sample times (K, P + 1) of ``loop``: t[k, i] = tau (k P + i) / P, so period ends coincide exactly."""
    k = np.arange(loop.steps)[:, None] * points_per_period + np.arange(points_per_period + 1)[None, :]
    return loop.period * k / points_per_period


class LoopController:
    """The controller of a ``ClosedLoop`` over ``states``: pre-processing, the network (in onnxruntime, or the
    loop's ``network``), post-processing."""

    def __init__(self, loop: ClosedLoop, states: Sequence[str]):
        self.network = loop.network if loop.network is not None else OnnxController(loop.onnx)
        if len(loop.controller_inputs) != self.network.n_inputs:
            raise ONNXError(f"{loop.onnx}: the network takes {self.network.n_inputs} inputs, "
                            f"the loop gives {len(loop.controller_inputs)}")
        self._pre = compile_program(list(loop.controller_inputs), list(states))
        y_names = [f"y[{j}]" for j in range(self.network.n_outputs)]
        self._post = compile_program(list(loop.controller_outputs.values()), y_names)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Return the driven inputs (m, outputs of the loop) at the sampled states ``x`` (m, states), in floats."""
        net_in = np.stack(self._pre.evaluate([x[:, i] for i in range(x.shape[1])]), axis=1)
        y = self.network.evaluate(net_in)
        return np.stack(self._post.evaluate([y[:, j] for j in range(y.shape[1])]), axis=1)


class ModeController:
    """The controller of a ``ClosedLoop`` with ``modes``: per trajectory a mode, the network of its mode in
    onnxruntime, argmax to the new mode, the switch's rule to the driven inputs (``fmireach.nn.modes``)."""

    def __init__(self, loop: ClosedLoop, states: Sequence[str]):
        switch = loop.modes
        self.networks = [OnnxController(p) for p in switch.networks]
        for net in self.networks:
            if net.n_inputs != len(loop.controller_inputs) or net.n_outputs != len(switch.values):
                raise ONNXError(f"{net.path}: the network takes {net.n_inputs} inputs and gives {net.n_outputs} "
                                f"outputs; the loop gives {len(loop.controller_inputs)} and has "
                                f"{len(switch.values)} modes")
        self._pre = compile_program(list(loop.controller_inputs), list(states))
        self.rule = switch.compile(states)
        self.initial = switch.initial
        self.mode = np.zeros(0, dtype=int)

    def reset(self, m: int) -> None:
        """Return nothing; start ``m`` trajectories in the initial mode."""
        self.mode = np.full(m, self.initial, dtype=int)

    def __call__(self, x: np.ndarray, rows: Sequence[int]) -> np.ndarray:
        """Return the driven inputs at the states ``x`` of trajectories ``rows``, their modes advanced."""
        rows = np.asarray(rows, dtype=int)
        net_in = np.stack(self._pre.evaluate([x[:, i] for i in range(x.shape[1])]), axis=1)
        previous = self.mode[rows]
        scores = np.empty((len(rows), len(self.networks)))
        for i in np.unique(previous):
            which = previous == i
            scores[which] = self.networks[i].evaluate(net_in[which])
        new, u = self.rule.choose(previous, scores, x)
        self.mode[rows] = new
        return u


class Simulator:
    """Runs a ``ClosedLoop`` many times; the FMU is loaded and instantiated once (use as a context manager)."""

    def __init__(self, loop: ClosedLoop, points_per_period: int = 20, info=None):
        """``info`` is ``loop.fmu``'s model description when the caller has read it already (else it is read here)."""
        if points_per_period < 1:
            raise ValueError("points_per_period must be >= 1")
        self.loop = loop
        self.points = points_per_period
        self.info = info if info is not None else read_model_description(loop.fmu)
        self.states = self.info.states
        for name in loop.parameters:
            if name not in self.info.parameters:
                raise FMUError(f"{loop.fmu}: {name!r} is not a real parameter of the FMU")
        self.driven = tuple(loop.controller_outputs)
        if loop.modes is not None:
            self.controller = ModeController(loop, self.states)
        else:
            self.controller = LoopController(loop, self.states) if loop.onnx is not None else None
        for name in self.driven:
            if name not in self.info.inputs:
                raise FMUError(f"{loop.fmu}: the controller drives {name!r}, which is not an input of the FMU; "
                               f"its inputs are {list(self.info.inputs)}")
        if not self.info.has_model_exchange and not self.info.has_co_simulation:
            raise FMUError(f"{loop.fmu}: the FMU declares neither model exchange nor co-simulation")
        self._plant = None
        self._dir = tempfile.TemporaryDirectory(prefix="fmireach-sim-")
        try:
            root = archive.extract(loop.fmu, self._dir.name)
            self.compiled = provide_binary(loop.fmu, self.info, root)
            if self.info.has_model_exchange and self.info.event_indicator_count:
                self._plant = _EventModelExchange(root, self.info, dict(loop.parameters))
            elif self.info.has_model_exchange:
                self._plant = _ModelExchange(root, self.info, dict(loop.parameters))
            else:
                self._plant = _CoSimulation(root, self.info, dict(loop.parameters))
        except BaseException:
            self._dir.cleanup()
            raise

    @property
    def mode(self) -> str:
        """Return "model exchange" or "co-simulation", how the plant is run."""
        return self._plant.mode

    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Free the FMU instance and the integrator; remove the extracted archive."""
        if self._plant is not None:
            self._plant.close()
            self._plant = None
        self._dir.cleanup()

    def run(self, x0: np.ndarray, inputs: Mapping[str, np.ndarray] | None = None,
            stop: Callable[[Trajectories], bool] | None = None) -> Trajectories:
        """Return the closed-loop trajectories from the rows of ``x0`` (m, n states).

        ``inputs`` maps each free FMU input to its values, a number, an array
        (m,) held for the whole run, or (m, K) per period. ``stop``, when all
        trajectories advance together (model exchange), sees the trajectories
        of the periods done after each period but the last; when it returns
        True the run ends there and the result covers those periods only.
        """
        x0 = np.atleast_2d(np.asarray(x0, dtype=np.float64))
        m, n = x0.shape
        if n != len(self.states):
            raise ValueError(f"x0 has {n} columns; the FMU has {len(self.states)} states {list(self.states)}")
        K, P = self.loop.steps, self.points
        inputs = dict(inputs or {})
        free = tuple(inputs)
        missing = [u for u in self.info.inputs if u not in free and u not in self.driven]
        if missing:
            raise FMUError(f"{self.loop.fmu}: input {missing[0]!r} is neither driven by the controller nor given")
        names = self.driven + free
        u = np.zeros((m, K, len(names)))
        for i, name in enumerate(free):
            if name not in self.info.inputs:
                raise FMUError(f"{self.loop.fmu}: {name!r} is not an input of the FMU; "
                               f"its inputs are {list(self.info.inputs)}")
            v = np.asarray(inputs[name], dtype=np.float64)
            u[:, :, len(self.driven) + i] = np.broadcast_to(v[:, None] if v.ndim == 1 else v, (m, K))
        t = sample_times(self.loop, self.points)
        x = np.full((m, K, P + 1, n), np.nan)
        errors: list[str | None] = [None] * m
        vrs = [self.info.variable(name).value_reference for name in names]
        batch = max(m, 1) if self._plant.shared else 1
        done = K
        modes = None
        if self.loop.modes is not None:
            self.controller.reset(m)
            modes = np.full((m, K), -1, dtype=int)
        for first in range(0, m, batch):
            rows = list(range(first, min(m, first + batch)))
            for j in rows:
                x[j, 0, 0] = self._plant.start(x0[j])
            for k in range(K):
                live = [j for j in rows if errors[j] is None]
                if not live:
                    break
                if k > 0:
                    x[live, k, 0] = x[live, k - 1, P]
                if modes is not None:
                    u[live, k, :len(self.driven)] = self.controller(x[live, k, 0], live)
                    modes[live, k] = self.controller.mode[live]
                elif self.controller is not None:
                    u[live, k, :len(self.driven)] = self.controller(x[live, k, 0])
                finite = np.isfinite(u[live, k]).all(axis=1).tolist()
                for j in (j for j, ok in zip(live, finite) if not ok):
                    i = int(np.argmin(np.isfinite(u[j, k])))
                    errors[j] = f"input {names[i]} = {u[j, k, i]} at t = {t[k, 0]:g}"
                live = [j for j, ok in zip(live, finite) if ok]
                if live:
                    out = x[live, k]
                    for j, error in zip(live, self._plant.advance(out, t[k], vrs, u[live, k])):
                        errors[j] = error
                    x[live, k] = out
                if stop is not None and batch == m and k + 1 < K and \
                        stop(Trajectories(self.states, names, t[:k + 1], x[:, :k + 1], u[:, :k + 1], tuple(errors),
                                          None if modes is None else modes[:, :k + 1])):
                    done = k + 1
                    break
        return Trajectories(self.states, names, t[:done], x[:, :done], u[:, :done], tuple(errors),
                            None if modes is None else modes[:, :done])


class _ModelExchange:
    """One model-exchange instance shared by all trajectories; CVode integrates the live ones of a period as one system."""

    mode = "model exchange"
    shared = True

    def __init__(self, root: Path, info, parameters: dict[str, float]):
        from fmpy.sundials import cvode

        self.cv = cvode
        self.info, self.n = info, len(info.states)
        self.fmi3 = info.fmi_version.startswith("3")
        self.model = _instantiate(root, info, parameters, "ModelExchange")
        dll, self.component = self.model.dll, self.model.component
        prefix, get_dx = ("fmi3", "GetContinuousStateDerivatives") if self.fmi3 else ("fmi2", "GetDerivatives")
        # the right-hand side's calls take raw addresses: no ctypes objects built per evaluation
        address, size = ctypes.c_void_p, ctypes.c_size_t
        set_real = (address, address, size, address, size) if self.fmi3 else (address, address, size, address)
        self._set_real = _c_function(dll, f"{prefix}SetFloat64" if self.fmi3 else "fmi2SetReal", *set_real)
        self._set_time = _c_function(dll, f"{prefix}SetTime", address, ctypes.c_double)
        self._set_x = _c_function(dll, f"{prefix}SetContinuousStates", address, address, size)
        self._get_dx = _c_function(dll, prefix + get_dx, address, address, size)
        self._integrators: dict[int, _CVode] = {}
        # per period: one (set inputs, address of the inputs, byte offset of the states) per trajectory
        self._blocks: list[tuple[Callable[[int], int], int, int]] = []
    def _inputs_setter(self, vrs: list[int]) -> Callable[[int], int]:
        """Return a function setting the inputs ``vrs`` to the doubles at an address, returning the FMI status."""
        refs, count = (ctypes.c_uint * len(vrs))(*vrs), len(vrs)
        if not count:
            return lambda values: 0
        if self.fmi3:
            return lambda values: self._set_real(self.component, refs, count, values, count)
        return functools.partial(self._set_real, self.component, refs, count)

    def _rhs(self, t: float, y: int, ydot: int) -> int:
        # CVode retries a smaller step after a positive (recoverable) return
        component, n, set_x, get_dx = self.component, self.n, self._set_x, self._get_dx
        if self._set_time(component, t) > 1:
            return -1
        for set_inputs, values, offset in self._blocks:
            if set_inputs(values) > 1 or set_x(component, y + offset, n) > 1:
                return -1
            status = get_dx(component, ydot + offset, n)
            if status > 1:
                return 1 if status == 2 else -1
        return 0

    def start(self, x0: np.ndarray) -> np.ndarray:
        return x0

    def advance(self, out: np.ndarray, times: np.ndarray, vrs: list[int],
                values: np.ndarray) -> list[str | None]:
        """Fill out[j, 1:] with the states at times[1:] from out[j, 0] under inputs values[j]; return errors or Nones.

        All rows are integrated as one system; when that fails, each row
        alone, so a failure is reported for the trajectories that fail only.
        """
        m, set_inputs = len(out), self._inputs_setter(vrs)
        values = np.ascontiguousarray(values, dtype=np.float64)
        base, stride = values.ctypes.data, values.strides[0]
        if m == 1:
            status = set_inputs(base)
            if status > 1:
                return [f"the FMU refused the inputs at t = {times[0]:g} (status {status})"]
        self._blocks = [(set_inputs, base + j * stride, j * self.n * 8) for j in range(m)]
        if m not in self._integrators:
            self._integrators[m] = _CVode(self.cv, self.n, m, self._rhs)
        error = self._integrators[m].integrate(out, times)
        if error is None or m == 1:
            return [error] * m
        return [self.advance(out[j:j + 1], times, vrs, values[j:j + 1])[0] for j in range(m)]

    def close(self) -> None:
        for integrator in self._integrators.values():
            integrator.free()
        _free(self.model)


class _EventStop(Exception):
    """Why a trajectory through events ends early: the message its error reports."""


class _EventModelExchange(_ModelExchange):
    """Model exchange through events, one trajectory after the other, as fmpy's master algorithm runs it.

    The instance is reset and re-initialised for every trajectory (states set
    as start values): its discrete state is the trajectory's own. CVode
    integrates with root finding on the FMU's event indicators; at a root, or
    at the time of a time event (``nextEventTime``), the FMU enters event
    mode, its event update runs until it needs no other pass, and CVode is
    restarted from the states the FMU then holds. Setting the inputs at a
    period's start is an event too (an input may change a relation).
    """

    shared = False

    def __init__(self, root: Path, info, parameters: dict[str, float]):
        super().__init__(root, info, parameters)
        self.parameters, self.nz = parameters, info.event_indicator_count
        prefix = "fmi3" if self.fmi3 else "fmi2"
        address, size = ctypes.c_void_p, ctypes.c_size_t
        self._get_z = _c_function(self.model.dll, f"{prefix}GetEventIndicators", address, address, size)
        self._get_x = _c_function(self.model.dll, f"{prefix}GetContinuousStates", address, address, size)
        self._x = np.zeros(self.n)
        self._next_time: float | None = None
        self._solver = _CVode(self.cv, self.n, 1, self._rhs, (self.nz, self._indicators))

    def _indicators(self, t: float, y: int, z: int) -> int:
        component = self.component
        if self._set_time(component, t) > 1 or self._set_x(component, y, self.n) > 1:
            return -1
        return -1 if self._get_z(component, z, self.nz) > 1 else 0

    def _states(self) -> np.ndarray:
        if self._get_x(self.component, self._x.ctypes.data, self.n) > 1:
            raise _EventStop("the FMU failed to give its continuous states")
        return self._x.copy()

    def start(self, x0: np.ndarray) -> np.ndarray:
        from fmpy.fmi1 import FMICallException

        start = dict(zip(self.info.states, map(float, x0)))
        try:
            self.model.reset()
            self._next_time = _initialise(self.model, self.info, {**self.parameters, **start}, True)
            self.model.enterContinuousTimeMode()
        except FMICallException as exc:
            raise FMUError(f"{self.info.path}: the model-exchange binary cannot be re-initialised: {exc}") from None
        return self._states()

    def _event(self, t: float, x: np.ndarray) -> np.ndarray:
        """Return the states after the FMU's event update at ``t`` from the states ``x``; _EventStop why not."""
        from fmpy.fmi1 import FMICallException

        if self._set_time(self.component, t) > 1 or \
                self._set_x(self.component, np.ascontiguousarray(x).ctypes.data, self.n) > 1:
            raise _EventStop(f"the FMU refused the time or the states at the event at t = {t:g}")
        update = self.model.updateDiscreteStates if self.fmi3 else self.model.newDiscreteStates
        try:
            self.model.enterEventMode()
            for _ in range(MAX_EVENT_ITERATIONS):
                needed, terminate, _, _, defined, next_time = update()
                if terminate:
                    raise _EventStop(f"the FMU asked to terminate the simulation at the event at t = {t:g}")
                if not needed:
                    break
            else:
                raise _EventStop(f"the event iteration at t = {t:g} has not ended after {MAX_EVENT_ITERATIONS} "
                                 "event updates")
            self.model.enterContinuousTimeMode()
        except FMICallException as exc:
            raise _EventStop(f"the FMU's event update failed at t = {t:g}: {exc}") from None
        self._next_time = float(next_time) if defined else None
        return self._states()

    def advance(self, out: np.ndarray, times: np.ndarray, vrs: list[int],
                values: np.ndarray) -> list[str | None]:
        """Fill out[0, 1:] (one trajectory) with the states at times[1:] through the events; [an error or None]."""
        set_inputs = self._inputs_setter(vrs)
        values = np.ascontiguousarray(values[0], dtype=np.float64)
        status = set_inputs(values.ctypes.data)
        if status > 1:
            return [f"the FMU refused the inputs at t = {times[0]:g} (status {status})"]
        self._blocks = [(set_inputs, values.ctypes.data, 0)]
        try:
            return [self._through_events(out[0], times, bool(vrs))]
        except _EventStop as exc:
            return [str(exc)]

    def _domains(self, t: float, x: np.ndarray) -> tuple[np.ndarray, bool]:
        """Return where each event indicator is > 0 at ``t``, ``x`` (FMI's domains z > 0, z <= 0), and whether one is 0."""
        z = np.zeros(self.nz)
        if self._indicators(t, np.ascontiguousarray(x).ctypes.data, z.ctypes.data) < 0:
            raise _EventStop(f"the FMU failed to give its event indicators at t = {t:g}")
        return z > 0, bool((z == 0).any())

    def _watch(self, t: float, x: np.ndarray) -> np.ndarray | None:
        """Return the domains at ``t``, ``x`` where an indicator is exactly 0 there (CVode will not see it leave)."""
        domains, zero = self._domains(t, x)
        return domains if zero else None

    def _through_events(self, out: np.ndarray, times: np.ndarray, input_event: bool) -> str | None:
        t = float(times[0])
        if input_event:
            out[0] = self._event(t, out[0])
        solver, events = self._solver, 0
        solver.restart(t, out[0])
        # an indicator exactly 0 where the integration starts: CVode reports no root when it leaves 0, so its first
        # step is watched for it leaving the domain z <= 0 (an event, which the FMU would otherwise not see)
        watch = self._watch(t, out[0])
        for i, end in enumerate(times[1:].tolist(), start=1):
            while True:
                timed = self._next_time is not None and self._next_time <= end
                target = self._next_time if timed else end
                root = False
                if target - t > TOO_CLOSE * max(1.0, abs(t)):
                    flag, t = solver.step(target, one_step=watch is not None)
                    if flag < 0:
                        return f"CVode failed at t = {t:g} (flag {flag}): {solver.message}"
                    root = flag == self.cv.CV_ROOT_RETURN
                    if watch is not None and not root:
                        root, watch = bool((self._domains(t, solver.data[0])[0] != watch).any()), None
                else:
                    # closer than CVode steps: the states there are those here, to the rounding of the time
                    t = max(t, target)
                if not root and not (timed and t >= target):
                    if t >= end:
                        out[i] = solver.data[0]
                        break
                    continue
                events += 1
                if events > MAX_EVENTS:
                    return (f"more than {MAX_EVENTS} events in the period from t = {times[0]:g}, the last at "
                            f"t = {t:g}: the events accumulate (Zeno behaviour or chattering); the trajectory "
                            "ends there")
                x = self._event(t, solver.data[0])
                solver.restart(t, x)
                watch = self._watch(t, x)
                if t >= end:
                    out[i] = x
                    break
        return None

    def close(self) -> None:
        self._solver.free()
        super().close()


class _CoSimulation:
    """One co-simulation instance, reset and re-initialised for every trajectory."""

    mode = "co-simulation"
    shared = False

    def __init__(self, root: Path, info, parameters: dict[str, float]):
        self.info, self.root, self.parameters = info, root, parameters
        self.model = None
        self.state_vrs = [info.variable(s).value_reference for s in info.states]

    def start(self, x0: np.ndarray) -> np.ndarray:
        from fmpy.fmi1 import FMICallException

        start = dict(zip(self.info.states, map(float, x0)))
        if self.model is not None:
            try:
                self.model.reset()
                _initialise(self.model, self.info, {**self.parameters, **start}, False)
                return self._states()
            except FMICallException:
                # an instance that cannot reset (or failed before) is replaced
                _free(self.model)
        self.model = _instantiate(self.root, self.info, self.parameters, "CoSimulation", start)
        return self._states()

    def _states(self) -> np.ndarray:
        get = self.model.getFloat64 if self.info.fmi_version.startswith("3") else self.model.getReal
        return np.array(get(self.state_vrs), dtype=np.float64)

    def advance(self, out: np.ndarray, times: np.ndarray, vrs: list[int],
                values: np.ndarray) -> list[str | None]:
        """Fill out[0, 1:] (one trajectory) with the states at times[1:]; return [an error message or None]."""
        return [self._step(out[0], times, vrs, values[0])]

    def _step(self, out: np.ndarray, times: np.ndarray, vrs: list[int], values: np.ndarray) -> str | None:
        from fmpy.fmi1 import FMICallException

        reached = times[0]
        try:
            if vrs:
                (self.model.setFloat64 if self.info.fmi_version.startswith("3") else self.model.setReal)(
                    vrs, list(map(float, values)))
            for i in range(1, len(times)):
                self.model.doStep(currentCommunicationPoint=times[i - 1],
                                  communicationStepSize=times[i] - times[i - 1])
                out[i] = self._states()
                reached = times[i]
        except FMICallException as exc:
            return f"co-simulation failed after t = {reached:g}: {exc}"
        return None

    def close(self) -> None:
        if self.model is not None:
            _free(self.model)


def _instantiate(root: Path, info, parameters: dict[str, float], kind: str, start: dict | None = None):
    """Return an initialised FMU instance (ME: in continuous-time mode; CS: ready to step)."""
    from fmpy.fmi1 import FMICallException

    identifier = info.model_identifiers[kind]
    fmi3 = info.fmi_version.startswith("3")
    try:
        if fmi3:
            from fmpy.fmi3 import FMU3Model, FMU3Slave
            model = (FMU3Model if kind == "ModelExchange" else FMU3Slave)(
                guid=info.guid, unzipDirectory=str(root), modelIdentifier=identifier, instanceName="fmireach")
        else:
            from fmpy.fmi2 import FMU2Model, FMU2Slave
            model = (FMU2Model if kind == "ModelExchange" else FMU2Slave)(
                guid=info.guid, unzipDirectory=str(root), modelIdentifier=identifier, instanceName="fmireach")
        model.instantiate()
        _initialise(model, info, {**parameters, **(start or {})}, kind == "ModelExchange")
        if kind == "ModelExchange":
            model.enterContinuousTimeMode()
    except (FMICallException, OSError) as exc:
        raise FMUError(f"{info.path}: the {kind} binary cannot be instantiated and initialised: {exc}") from None
    return model


def _initialise(model, info, values: dict[str, float], model_exchange: bool) -> float | None:
    """Set ``values`` (parameters, start values), initialise at t = 0, settle the discrete states; return the next
    event time the model-exchange event update gave (None: none)."""
    vrs = [info.variable(k).value_reference for k in values]
    update = None
    if info.fmi_version.startswith("3"):
        model.enterInitializationMode(startTime=0.0)
        if vrs:
            model.setFloat64(vrs, list(values.values()))
        model.exitInitializationMode()
        if model_exchange:
            update = model.updateDiscreteStates
    else:
        model.setupExperiment(startTime=0.0)
        if vrs:
            model.setReal(vrs, list(values.values()))
        model.enterInitializationMode()
        model.exitInitializationMode()
        if model_exchange:
            update = model.newDiscreteStates
    if update is None:
        return None
    for _ in range(MAX_EVENT_ITERATIONS):
        needed, _, _, _, defined, next_time = update()
        if not needed:
            return float(next_time) if defined else None
    raise FMUError(f"{info.path}: the initial event iteration has not ended after {MAX_EVENT_ITERATIONS} event "
                   "updates")


def _c_function(library, name: str, *argtypes):
    """Return a handle of its own on ``library``'s C function ``name`` returning int (fmpy's handle keeps its types)."""
    function = library._FuncPtr((name, library))
    function.argtypes, function.restype = list(argtypes), ctypes.c_int
    return function


def _free(model) -> None:
    from fmpy.fmi1 import FMICallException

    try:
        model.terminate()
    except FMICallException:
        pass  # an instance in error state cannot terminate; it is freed all the same
    model.freeInstance()
    model.freeLibrary()


#: CVode's right-hand side ``int f(double t, N_Vector y, N_Vector ydot, void *user_data)``, vectors as addresses.
_RHS = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
#: CVode's task of one internal step (fmpy's ``cvode`` module names only ``CV_NORMAL``).
_CV_ONE_STEP = 2
#: CVode's root function ``int g(double t, N_Vector y, double *gout, void *user_data)``, as addresses.
_ROOTS = _RHS


class _CVode:
    """CVode (Adams-Moulton, functional iteration) on ``blocks`` stacked systems of ``n`` states each.

    ``rhs(t, y, ydot)`` gets the addresses of the stacked vectors. The
    tolerances are ``RTOL / sqrt(blocks)``: CVode's error test bounds the
    weighted RMS norm over all components, so each block's own norm is then
    at most what it would be integrated alone at ``RTOL``.
    """

    def __init__(self, cv, n: int, blocks: int, rhs, roots: tuple[int, Callable[[float, int, int], int]] | None = None):
        from fmpy.sundials.libraries import sundials_core, sundials_nvecserial
        from fmpy.sundials.nvector_serial import N_VNew_Serial
        from fmpy.sundials.sundials_nvector import N_Vector
        from fmpy.sundials.sundials_context import SUNContext_Create, SUNContext_PushErrHandler
        from fmpy.sundials.sundials_types import SUN_COMM_NULL, SUNContext, SUNErrHandlerFn

        size = n * blocks
        self.cv, self.core, self.n, self.blocks = cv, sundials_core, n, blocks
        lib = cv.sundials_cvode
        lib.CVodeSStolerances.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
        lib.CVodeSetStopTime.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.CVodeSetMaxHnilWarns.argtypes = [ctypes.c_void_p, ctypes.c_int]
        for name in ("N_VDestroy", "SUNContext_ClearErrHandlers", "SUNNonlinSolFree"):
            getattr(sundials_core, name).argtypes = [ctypes.c_void_p]
        sundials_core.SUNContext_Free.argtypes = [ctypes.POINTER(ctypes.c_void_p)]
        self.lib = lib
        self.message = ""
        self.context = SUNContext()
        SUNContext_Create(SUN_COMM_NULL, ctypes.byref(self.context))
        # errors become the trajectory's message instead of lines on stderr
        sundials_core.SUNContext_ClearErrHandlers(self.context)
        self._handler = SUNErrHandlerFn(self._error)
        SUNContext_PushErrHandler(self.context, self._handler, None)
        self.vector = N_VNew_Serial(size, self.context)
        # the C accessor: fmpy's NV_DATA_S casts in Python and would cost a third of the run
        data = sundials_nvecserial.N_VGetArrayPointer_Serial
        data.argtypes, data.restype = [N_Vector], ctypes.POINTER(ctypes.c_double)
        self.data = np.ctypeslib.as_array(data(self.vector), (blocks, n))
        # the callback sees the vectors as addresses and passes their data on as addresses
        address = _c_function(sundials_nvecserial, "N_VGetArrayPointer_Serial", ctypes.c_void_p)
        address.restype = ctypes.c_void_p
        self._callback = _RHS(lambda t, y, ydot, _: rhs(t, address(y), address(ydot)))
        self._rhs = ctypes.cast(self._callback, cv.CVRhsFn)
        # the output loop calls CVode on raw addresses too (fmpy's handle converts its typed arguments per call)
        self._step = _c_function(lib, "CVode", ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p,
                                 ctypes.c_int)
        self.mem = cv.CVodeCreate(cv.CV_ADAMS, self.context)
        cv.CVodeInit(self.mem, self._rhs, 0.0, self.vector)
        tolerance = RTOL / math.sqrt(blocks)
        lib.CVodeSStolerances(self.mem, tolerance, tolerance)
        # functional iteration: no Jacobian, whose difference quotients would cost a right-hand side per column
        lib.SUNNonlinSol_FixedPoint.argtypes = [ctypes.c_void_p, ctypes.c_int, SUNContext]
        lib.SUNNonlinSol_FixedPoint.restype = ctypes.c_void_p
        lib.CVodeSetNonlinearSolver.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self.nonlinear = lib.SUNNonlinSol_FixedPoint(self.vector, 0, self.context)
        lib.CVodeSetNonlinearSolver(self.mem, self.nonlinear)
        cv.CVodeSetMaxNumSteps(self.mem, MAX_STEPS)
        if roots is not None:
            count, indicators = roots
            self._root_callback = _ROOTS(lambda t, y, z, _: indicators(t, address(y), z))
            cv.CVodeRootInit(self.mem, count, ctypes.cast(self._root_callback, cv.CVRootFn))
            cv.CVodeSetNoInactiveRootWarn(self.mem)
        # a step too small for t + h != t ends in a failure the trajectory reports; no warnings on stderr
        lib.CVodeSetMaxHnilWarns(self.mem, -1)

    def _error(self, line, func, file, message, code, user_data, context) -> None:
        self.message = (message or b"").decode("utf-8", "replace")

    def integrate(self, out: np.ndarray, times: np.ndarray) -> str | None:
        """Fill out[:, 1:] (blocks, points, n) with the solution at times[1:] from out[:, 0]; return an error or None."""
        self.data[:] = out[:, 0]
        self.cv.CVodeReInit(self.mem, float(times[0]), self.vector)
        self.lib.CVodeSetStopTime(self.mem, float(times[-1]))
        reached = ctypes.c_double(0.0)
        step, mem, normal = self._step, self.mem, self.cv.CV_NORMAL
        vector, where = ctypes.cast(self.vector, ctypes.c_void_p).value, ctypes.addressof(reached)
        for i, t in enumerate(times[1:].tolist(), start=1):
            flag = step(mem, t, vector, where, normal)
            if flag < 0:
                return f"CVode failed at t = {reached.value:g} (flag {flag}): {self.message}"
            out[:, i] = self.data
        return None

    def restart(self, t: float, x: np.ndarray) -> None:
        """Restart the integration at ``t`` from the states ``x`` (one block)."""
        self.data[0] = x
        self.cv.CVodeReInit(self.mem, t, self.vector)

    def step(self, target: float, one_step: bool = False) -> tuple[int, float]:
        """Return CVode's flag and the time reached integrating towards ``target``, not past it (a root stops it).

        ``one_step``: one internal step only (CVode's ``CV_ONE_STEP``).
        """
        self.lib.CVodeSetStopTime(self.mem, target)
        reached = ctypes.c_double(0.0)
        flag = self._step(self.mem, target, ctypes.cast(self.vector, ctypes.c_void_p).value,
                          ctypes.addressof(reached), _CV_ONE_STEP if one_step else self.cv.CV_NORMAL)
        return flag, reached.value

    def free(self) -> None:
        self.cv.CVodeFree(ctypes.byref(ctypes.c_void_p(self.mem)))
        self.core.SUNNonlinSolFree(self.nonlinear)
        self.core.N_VDestroy(self.vector)
        self.core.SUNContext_Free(ctypes.byref(self.context))
