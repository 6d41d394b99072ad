"""A loaded controller network: point evaluation and sound zonotope propagation."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from fmireach import cache
from fmireach.arith.rounding import up
from fmireach.errors import DomainError, ONNXError
from fmireach.nn import backsub, deepz
from fmireach.nn.bounds import eval_error
from fmireach.nn.ops import features
from fmireach.sets import Zonotope
from fmireach.version import __version__


@dataclass(frozen=True)
class PropagationOptions:
    """How :meth:`Network.propagate` trades time for precision.

    - ``tighten``: bound pre-activations of every activation after the first by
      back-substitution (CROWN, Zhang et al. 2018) besides the zonotope's and the
      interval bounds, and choose DeepZ's slopes from the tightest (default on).
    - ``max_generators``: box the smallest appended generators beyond this many
      columns after each activation (Girard 2005); ``None`` keeps them all.
    """

    tighten: bool = True
    max_generators: int | None = None


#: Bumped when the layout of a cache entry changes.
_FORMAT = 1


def load(path, cached: bool = False, cache_dir=None) -> "Network":
    """Return the network stored in the ONNX file ``path``; raise ``ONNXError`` naming what is unsupported.

    ``cached``: read it through :func:`parse_cached` (in ``cache_dir``, as
    ``$FMIREACH_NO_CACHE`` says), as an analysis does.
    """
    return Network(path, cached, cache_dir)


#: The sources (files and folders under fmireach/) of the code that turns an ONNX file into a cache entry:
#: ``loader.parse``, the operators, and what they import from fmireach (tests/nn/test_network_cache.py checks
#: that the list is closed under their imports), besides this module (the entry's format).
LOADER_SOURCES = ("nn/loader.py", "nn/ops", "nn/bounds.py", "nn/network.py", "arith/rounding.py", "errors.py",
                  "version.py")


def _loader_digest() -> str:
    """Return the SHA-256 of ``LOADER_SOURCES``: all code that turned an ONNX file into a cached entry."""
    return cache.source_digest(LOADER_SOURCES)


def _entry_key(path) -> str | None:
    """Return the cache key of the ONNX file ``path``, None when it cannot be read (the loader then names it)."""
    try:
        onnx_hash = cache.file_digest(path)
    except OSError:
        return None
    text = repr((_FORMAT, __version__, _loader_digest(), onnx_hash))
    return hashlib.sha256(text.encode()).hexdigest()


def parse_cached(path: Path, cache_dir=None, enabled: bool | None = None):
    """Return ``loader.parse(path)``, from the cache when these ONNX bytes were read before by this same loader.

    The key covers the file's bytes, the fmireach version and fmireach's
    sources (a changed loader or operator never reads an old entry); a hit
    neither imports ``onnx`` nor runs its checker again. Errors are not cached.
    ``cache_dir`` None means the default directory; ``enabled`` None: as
    ``$FMIREACH_NO_CACHE`` says.
    """
    if enabled is None:
        enabled = cache.enabled_by_environment()
    key = _entry_key(path) if enabled else None
    if key is not None:
        entry = cache.entry_path(cache_dir, "onnx", key)
        parts = cache.read_entry(entry, key, 2)
        if parts is not None and isinstance(parts[0], list) and isinstance(parts[1], dict):
            return parts
    from fmireach.nn.loader import parse  # imports onnx, slower than all else a short run imports

    ops, info = parse(path)
    if key is not None and _entry_key(path) == key:
        cache.write_entry(entry, key, ops, info)
    return ops, info


class Network:
    """A feed-forward ONNX controller as a chain of registered nodes (``layers``).

    ``precision`` is the element type of the network input ("float32" or
    "float64"); ``evaluate`` computes in it, ``propagate`` over the reals with the
    stored weights converted exactly to float64, widened by the evaluator's rounding.
    """

    def __init__(self, path, cached: bool = False, cache_dir=None):
        self.path = Path(path)
        ops, info = parse_cached(self.path, cache_dir, enabled=None if cached else False)
        self.layers = tuple(ops)
        self.input_name, self.output_name = info["input"], info["output"]
        self.batch = info["batch"]
        self.in_shape, self.out_shape = info["in_shape"], info["out_shape"]
        self.precision, self.out_precision = info["precision"], info["out_precision"]
        self.opset = info["opset"]
        self.n_inputs, self.n_outputs = features(self.in_shape), features(self.out_shape)
        acts = [op for op in self.layers if op.kind not in ("affine", "pass")]
        #: index among the activations of one that produces the output (only passes after it), else None
        self._last_activation = len(acts) - 1 if acts and all(
            op.kind == "pass" for op in self.layers[self.layers.index(acts[-1]) + 1:]) else None

    def __repr__(self):
        sizes = f"{self.n_inputs} -> {self.n_outputs}, {len(self.layers)} nodes"
        return f"Network({str(self.path)!r}, {sizes}, {self.precision})"

    def check_inputs(self, n: int, what: str = "controller inputs") -> None:
        """Raise ``ONNXError`` unless the network takes ``n`` inputs."""
        if n != self.n_inputs:
            raise ONNXError(f"{self.path}: the network takes {self.n_inputs} inputs (shape (batch,) + {self.in_shape}) "
                            f"but the problem gives {n} {what}")

    def evaluate(self, x) -> np.ndarray:
        """Return the outputs ``(N, n_outputs)`` for inputs ``x`` of shape ``(N, n_inputs)``, computed in ``precision``.

        Any ``N`` is accepted, also for a network exported with a fixed batch size.
        Equals onnxruntime on the same inputs rounded to ``precision`` up to its own rounding.
        """
        x = np.asarray(x)
        if x.ndim != 2 or x.shape[1] != self.n_inputs:
            raise ONNXError(f"{self.path}: evaluate needs inputs of shape (N, {self.n_inputs}), got {x.shape}")
        y = x.astype(self.precision).reshape((x.shape[0],) + self.in_shape)
        for op in self.layers:
            y = op.evaluate(y)
        return y.reshape(x.shape[0], self.n_outputs)

    def propagate(self, zonotope, options: PropagationOptions = PropagationOptions()):
        """Return a ``Zonotope`` Z such that N(x) ∈ Z for every x of ``zonotope`` (evaluator's values included).

        The first columns of Z's generators are the input's generators, transformed, in order.
        """
        c, G = self.propagate_arrays(zonotope.center, zonotope.generators, options)
        return Zonotope(c, G)

    def propagate_arrays(self, center, generators, options: PropagationOptions = PropagationOptions()):
        """Return ``(c, G)``, the zonotope of :meth:`propagate` for the input zonotope ``(center, generators)``."""
        state = self._input_state(center, generators)
        return _finish(*self._run(state, options))

    def interval_bounds(self, lo, hi):
        """Return ``(lo, hi)`` enclosing N(x) for every x of the box ``[lo, hi]``: interval bound propagation."""
        lo, hi = (np.asarray(v, dtype=np.float64).reshape(-1) for v in (lo, hi))
        mid = 0.5 * (lo + hi)
        rad = np.maximum(up(hi - mid), up(mid - lo))
        state = self._widen_input(deepz.State(mid, np.zeros((mid.size, 0)), rad, 0))
        return self._forward(state, PropagationOptions(tighten=False)).bounds()

    def activation_bounds(self, center, generators, options: PropagationOptions = PropagationOptions()):
        """Return, per activation node, the ``(lo, hi)`` bounds of its input that :meth:`propagate` relaxes on.

        For every x of the zonotope, each activation's input lies in its ``[lo, hi]``.
        """
        state = self._input_state(center, generators)
        box = deepz.State(state.c, np.zeros((state.c.size, 0)), state.radius(), 0)
        interval_bounds, used = [], []
        self._forward(box, PropagationOptions(tighten=False), collect=interval_bounds)
        self._forward(state, options, given=interval_bounds, collect=used)
        return used

    def _input_state(self, center, generators):
        c = np.asarray(center, dtype=np.float64).reshape(-1)
        G = np.asarray(generators, dtype=np.float64).reshape(c.size, -1)
        self.check_inputs(c.size, "zonotope dimensions")
        return self._widen_input(deepz.State(c, G.copy(), np.zeros(c.size), G.shape[1]))

    def _widen_input(self, state):
        """Return the state widened by the rounding of inputs to a float32 network."""
        if self.precision == "float64":
            return state
        return deepz.widen(state, eval_error(state.magnitude(), 1, "float32"))

    def _run(self, state, options):
        """Return ``(final state, interval-propagation state)`` from the input state."""
        box = deepz.State(state.c, np.zeros((state.c.size, 0)), state.radius(), 0)
        interval_bounds = []
        box = self._forward(box, PropagationOptions(tighten=False), collect=interval_bounds)
        return self._forward(state, options, given=interval_bounds), box

    def _forward(self, state, options, given=None, collect=None):
        """Return the state after all layers.

        Activations intersect their input bounds with ``given`` and append the bounds used to ``collect``.
        """
        records = []
        x0 = (state.c, state.G, state.d)
        k = 0
        with np.errstate(over="ignore", invalid="ignore"):
            for op in self.layers:
                self._check_finite(state, op)
                if op.kind == "affine":
                    form = op.linear_form()
                    state, base, noise = deepz.affine(state, form, op.in_precision)
                    records.append(backsub.AffineRecord(form, base, noise))
                    continue
                if op.kind == "pass":
                    noise = op.pass_error(state.magnitude())
                    state = deepz.widen(state, noise)
                    records.append(backsub.PassRecord(noise))
                    continue
                lo, hi = state.bounds()
                if given is not None:
                    lo, hi = np.maximum(lo, given[k][0]), np.minimum(hi, given[k][1])
                if options.tighten and k > 0:
                    lo, hi = _tighten(op, lo, hi, records, x0)
                if collect is not None:
                    collect.append((lo, hi))
                # the last activation keeps the exact hull of its image: the output is compared with interval
                # propagation (``_finish``), and nothing after it gains from a narrower band
                # rows without generators take the interval image (``deepz.relax``): no slope to choose for them
                hull = k == self._last_activation or not state.G.any()
                relaxation = op.hull_relaxation(lo, hi) if hull else op.relaxation(lo, hi)
                if options.tighten:
                    magnitude = np.maximum(np.abs(lo), np.abs(hi))
                    records.append(backsub.ActivationRecord(*op.lines(lo, hi, relaxation), magnitude))
                state = deepz.relax(state, *relaxation)
                state = deepz.reduce_generators(state, options.max_generators)
                k += 1
            self._check_finite(state, None)
        return state

    def _check_finite(self, state, op):
        """Raise ``DomainError`` when the set reaching ``op`` (None: the output) overflowed float64."""
        if np.isfinite(state.c).all() and np.isfinite(state.radius()).all():
            return
        where = f"node '{op.name}' ({op.op_type})" if op is not None else "the output"
        raise DomainError(f"{self.path}: the propagated set overflows float64 before {where}; "
                          "split or shrink the input set")


def _tighten(op, lo, hi, records, x0):
    """Return ``[lo, hi]`` intersected with back-substitution bounds where they can matter."""
    kinks = getattr(op, "breakpoints", None)
    if kinks is None:
        rows = np.flatnonzero(hi > lo)
    else:
        rows = np.flatnonzero(np.any([(lo < b) & (b < hi) for b in kinks], axis=0)) if kinks else np.array([], int)
    if rows.size == 0:
        return lo, hi
    blo, bhi = backsub.bounds(rows, records, *x0)
    lo, hi = lo.copy(), hi.copy()
    lo[rows] = np.maximum(lo[rows], blo)
    hi[rows] = np.minimum(hi[rows], bhi)
    return lo, hi


def _finish(state, ibp):
    """Return ``(c, G)`` of the final state, rows wider than interval propagation replaced by its box."""
    lo, hi = state.bounds()
    ilo, ihi = ibp.bounds()
    worse = (hi - lo) > (ihi - ilo)
    c, G, d = state.c.copy(), state.G.copy(), state.d.copy()
    if worse.any():
        mid = 0.5 * (ilo + ihi)
        c[worse] = mid[worse]
        G[worse] = 0.0
        d[worse] = np.maximum(up(ihi - mid), up(mid - ilo))[worse]
    box = np.flatnonzero(d > 0.0)
    # a subnormal box radius is rounded up to the smallest normal: a column of subnormals is useless and slow
    d = np.maximum(d, np.where(d > 0.0, 2.0**-1022, 0.0))
    cols = np.zeros((c.size, box.size))
    cols[box, np.arange(box.size)] = d[box]
    return c, np.hstack([G, cols])
