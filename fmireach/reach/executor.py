"""Executors of cells: in this process, in local worker processes, or on a Dask distributed cluster.

A task is plain picklable data, ``(problem, lo, hi)``; each process builds the
problem's ``Plant`` (equation extraction, cross-check, network) once and keeps
it for every later cell of the same problem. The computation of a cell does not
depend on where it runs, and results come back in the order of the tasks, so
every executor gives the same results. A cell that raises becomes unknown with
the error as its reason; the run goes on.

Faults and limits (``Limits``) end cells without ending the run; such a
result is unknown with ``stopped`` set and one of these reasons:

- ``cell timeout: not finished within S s``: the cell ran S seconds (counted
  from the start of its analysis, after its worker loaded the plant);
- ``run timeout: not finished within T s``: the run's budget ran out first;
  every cell not finished then gets it, and the executor halts;
- ``interrupted``: Ctrl-C; the executor halts;
- ``worker process died (signal 9) twice``: a local worker died running the
  cell (killed, crashed, exited); the cell is retried once in a new worker.

Once halted (``Executor.halted`` is the reason), an executor runs nothing more:
every later task gets the halting reason at once.
"""

from __future__ import annotations

import abc
import collections
import contextlib
import hashlib
import os
import pickle
import signal
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Callable, Sequence

from fmireach.errors import FmireachError, InputError
from fmireach.reach.engine import CellResult, Plant
from fmireach.reach.problem import Problem
from fmireach.reach.spec import UNKNOWN

INTERRUPTED = "interrupted"
#: Seconds a local worker gets after its cell's budget to stop the cell itself before it is killed.
GRACE = 1.0

_PLANTS: dict[str, Plant] = {}


def plant(problem: Problem) -> Plant:
    """Return this process's Plant of ``problem``, built on first use."""
    key = hashlib.sha256(pickle.dumps(problem)).hexdigest()
    p = _PLANTS.get(key)
    if p is None:
        p = _PLANTS[key] = Plant(problem)
    return p


@dataclass(frozen=True)
class Limits:
    """Wall-time limits of a run: ``cell`` seconds per cell, ``run`` seconds in all from ``start`` (``time.monotonic``).

    None is no limit.
    """

    cell: float | None = None
    run: float | None = None
    start: float = field(default_factory=time.monotonic)

    @property
    def cell_reason(self) -> str:
        """Return the reason of a cell stopped by the cell limit."""
        return f"cell timeout: not finished within {self.cell:g} s"

    @property
    def run_reason(self) -> str:
        """Return the reason of a cell stopped by the run limit."""
        return f"run timeout: not finished within {self.run:g} s"

    @property
    def deadline(self) -> float | None:
        """Return the ``time.monotonic()`` at which the run's budget ends, None without a run limit."""
        return None if self.run is None else self.start + self.run

    def remaining(self) -> float | None:
        """Return the seconds left of the run's budget (negative when spent), None without a run limit."""
        return None if self.run is None else self.deadline - time.monotonic()

    def expired(self) -> bool:
        """Return True when the run's budget is spent."""
        left = self.remaining()
        return left is not None and left <= 0

    def for_cell(self, with_run: bool) -> tuple[tuple[float, str], ...]:
        """Return the ``(seconds, reason)`` budgets a cell starting now gets: the cell limit, the rest of the run's."""
        budgets = [] if self.cell is None else [(self.cell, self.cell_reason)]
        if with_run and self.run is not None:
            budgets.append((self.remaining(), self.run_reason))
        return tuple(budgets)


class Stopped(Exception):
    """Raised inside a cell whose budget ran out; its message is the cell's reason."""


def stopped(task, reason: str, elapsed_s: float = 0.0) -> CellResult:
    """Return the unknown, stopped result of a task that did not finish, with ``reason`` and the time it ran."""
    _, lo, hi = task
    return CellResult(tuple(lo), tuple(hi), UNKNOWN, None, reason, elapsed_s=elapsed_s, stopped=True)


def _deadline_check(budgets: Sequence[tuple[float, str]]) -> Callable[[], None] | None:
    """Return a function raising ``Stopped`` once one of the ``(seconds, reason)`` budgets from now is spent."""
    if not budgets:
        return None
    now = time.monotonic()
    deadlines = sorted((now + seconds, reason) for seconds, reason in budgets)

    def check() -> None:
        t = time.monotonic()
        for deadline, reason in deadlines:
            if t >= deadline:
                raise Stopped(reason)

    return check


def run_cell(task: tuple[Problem, tuple[float, ...], tuple[float, ...]],
             budgets: Sequence[tuple[float, str]] = (), started: Callable[[], None] | None = None) -> CellResult:
    """Return the result of one cell; an error inside the cell gives an unknown result naming it.

    ``budgets`` are ``(seconds, reason)`` pairs counted from the start of the
    cell's analysis (after the plant is loaded, when ``started`` is called): a
    cell still running after one of them is stopped with that reason.
    """
    problem, lo, hi = task
    try:
        p = plant(problem)
        if started is not None:
            started()
        start = time.perf_counter()
        return p.reach_cell(lo, hi, _deadline_check(budgets))
    except Stopped as exc:
        return stopped(task, str(exc), time.perf_counter() - start)
    except FmireachError as exc:
        return CellResult(tuple(lo), tuple(hi), UNKNOWN, None, f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # a cell must not take the run down; its error is its reason
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return CellResult(tuple(lo), tuple(hi), UNKNOWN, None,
                          f"internal error {type(exc).__name__}: {exc} ({os.path.basename(where.filename)}:{where.lineno})")


class Executor(abc.ABC):
    """What every executor shares: its limits and, once a run timeout or Ctrl-C stopped it, ``halted`` (the reason)."""

    def __init__(self, limits: Limits | None = None):
        self.limits = limits or Limits()
        self.halted: str | None = None

    def map(self, tasks: Sequence) -> list[CellResult]:
        """Return the results of ``tasks`` in order; after a halt, every task stopped with its reason."""
        if self.halted is None and self.limits.expired():
            self.halted = self.limits.run_reason
        if self.halted is not None:
            return [stopped(t, self.halted) for t in tasks]
        return self._map(list(tasks))

    @abc.abstractmethod
    def _map(self, tasks: list) -> list[CellResult]:
        """Return the results of ``tasks`` in order (the executor not halted when called)."""

    def close(self) -> None:
        """Return nothing: nothing to release."""


class InProcess(Executor):
    """Runs cells one after the other in this process; limits are checked inside the cell (every integration step)."""

    def _map(self, tasks: list) -> list[CellResult]:
        results = []
        for task in tasks:
            if self.halted is None and self.limits.expired():
                self.halted = self.limits.run_reason
            if self.halted is not None:
                results.append(stopped(task, self.halted))
                continue
            try:
                r = run_cell(task, self.limits.for_cell(with_run=True))
            except KeyboardInterrupt:
                self.halted = INTERRUPTED
                r = stopped(task, INTERRUPTED)
            if r.stopped and self.limits.run is not None and r.reason == self.limits.run_reason:
                self.halted = r.reason
            results.append(r)
        return results


def _worker(conn) -> None:
    """Return nothing; serve ``(index, task, budgets)`` messages on ``conn`` until None or the parent is gone.

    Ctrl-C is the parent's to handle: the worker ignores SIGINT (the parent
    blocked it while starting this process, so none arrives before this).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        index, task, budgets = message
        result = run_cell(task, budgets, started=lambda: conn.send(("started", index)))
        try:
            conn.send(("done", index, result))
        except OSError:  # the parent is gone
            return


class _Worker:
    """A spawned worker process, its end of the pipe, and the cell it runs (index, start time)."""

    def __init__(self, context):
        parent, child = context.Pipe()
        self.process = context.Process(target=_worker, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.conn = parent
        self.index: int | None = None
        self.started: float | None = None

    def give(self, index: int, task, budgets) -> None:
        """Return nothing; send the worker a task with its ``(seconds, reason)`` budgets.

        A worker that died idle cannot take it; its death is then noticed like one while busy.
        """
        self.index, self.started = index, None
        try:
            self.conn.send((index, task, budgets))
        except OSError:
            pass

    def kill(self) -> None:
        """Return nothing; kill the process and wait for it."""
        self.process.kill()
        self.process.join()
        self.conn.close()

    def stop(self) -> None:
        """Return nothing; ask an idle worker to exit, killing it when it does not within a second."""
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.process.join(timeout=1.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


@contextlib.contextmanager
def _ctrl_c_deferred():
    """Return a context in which Ctrl-C waits: the KeyboardInterrupt is raised on leaving it.

    So a worker is never half started: SIGINT is blocked in this thread, which
    the new worker inherits (it ignores SIGINT once running), and in the main
    thread Python's handler is swapped for one that only takes note (other
    threads, such as a BLAS pool's, may receive the signal).
    """
    caught = []
    # a handler installed outside Python (None) could not be put back: it stays
    swap = threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is not None
    handler = signal.signal(signal.SIGINT, lambda *_: caught.append(True)) if swap else None
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if swap:
            signal.signal(signal.SIGINT, handler)
    if caught:
        raise KeyboardInterrupt


def _death(exitcode: int | None) -> str:
    """Return how a process ended: ``signal 9`` or ``exit code 1``."""
    if exitcode is not None and exitcode < 0:
        return f"signal {-exitcode}"
    return f"exit code {exitcode}"


class LocalProcesses(Executor):
    """Runs cells in ``jobs`` spawned worker processes (no state inherited from this one).

    A worker stops a cell over the cell limit itself; one that has not
    ``GRACE`` seconds later is killed (and replaced), as are the busy workers at
    the run limit and on Ctrl-C. A worker that dies (killed, crashed) costs
    only its cell, which is retried once in a new worker.
    """

    def __init__(self, jobs: int, limits: Limits | None = None):
        import multiprocessing

        super().__init__(limits)
        self.jobs = jobs
        self.context = multiprocessing.get_context("spawn")
        self.idle: list[_Worker] = []
        self.busy: list[_Worker] = []

    @property
    def running(self) -> dict[int, tuple[int, bool]]:
        """Return, per pid of a busy worker, the index of its task (in the current ``map``) and whether
        the cell's analysis started (False while the worker starts or loads the plant)."""
        return {w.process.pid: (w.index, w.started is not None) for w in list(self.busy)}

    def _map(self, tasks: list) -> list[CellResult]:
        results: list[CellResult | None] = [None] * len(tasks)
        queue = collections.deque(range(len(tasks)))
        deaths = collections.Counter()
        try:
            while queue or self.busy:
                while queue and len(self.busy) < self.jobs:
                    self._dispatch(queue.popleft(), tasks)
                self._wait()
                for w in list(self.busy):
                    self._collect(w, tasks, results, queue, deaths)
                if self.limits.expired():
                    self._halt(self.limits.run_reason, tasks, results)
                    break
        except KeyboardInterrupt:
            self._halt(INTERRUPTED, tasks, results)
        return results

    def _dispatch(self, i: int, tasks) -> None:
        """Return nothing; give task ``i`` to an idle worker, or to a new one."""
        with _ctrl_c_deferred():
            w = self.idle.pop() if self.idle else _Worker(self.context)
            self.busy.append(w)
            w.give(i, tasks[i], self.limits.for_cell(with_run=False))

    def _wait(self) -> None:
        """Return nothing; wait until a busy worker says something or dies, or the nearest budget ends."""
        from multiprocessing.connection import wait

        now = time.monotonic()
        ends = [self.limits.deadline] if self.limits.run is not None else []
        if self.limits.cell is not None:
            ends += [w.started + self.limits.cell + GRACE for w in self.busy if w.started is not None]
        timeout = max(0.0, min(ends) - now) if ends else None
        wait([w.conn for w in self.busy] + [w.process.sentinel for w in self.busy], timeout)

    def _collect(self, w: _Worker, tasks, results, queue, deaths) -> None:
        """Return nothing; take the worker's messages, and deal with its death or its cell's timeout."""
        try:
            while w.conn.poll():
                message = w.conn.recv()
                if message[0] == "started":
                    w.started = time.monotonic()
                else:
                    results[message[1]] = message[2]
                    self.busy.remove(w)
                    self.idle.append(w)
                    return
        except (EOFError, OSError):
            pass
        i = w.index
        if not w.process.is_alive() or w.conn.closed:
            w.process.join()
            self.busy.remove(w)
            w.conn.close()
            deaths[i] += 1
            if deaths[i] >= 2:
                results[i] = stopped(tasks[i], f"worker process died ({_death(w.process.exitcode)}) twice")
            else:
                queue.appendleft(i)
        elif self.limits.cell is not None and w.started is not None \
                and time.monotonic() - w.started >= self.limits.cell + GRACE:
            self.busy.remove(w)
            w.kill()
            results[i] = stopped(tasks[i], self.limits.cell_reason, time.monotonic() - w.started)

    def _halt(self, reason: str, tasks, results) -> None:
        """Return nothing; kill the busy workers and stop every unfinished task with ``reason``."""
        self.halted = reason
        for w in self.busy:
            w.kill()
        self.busy = []
        for i, r in enumerate(results):
            if r is None:
                results[i] = stopped(tasks[i], reason)

    def close(self) -> None:
        """Return nothing; stop the workers."""
        for w in self.busy:
            w.kill()
        for w in self.idle:
            w.stop()
        self.busy, self.idle = [], []


class Dask(Executor):
    """Runs cells on the Dask distributed scheduler at ``address`` (``tcp://HOST:PORT``).

    The cell limit is checked inside the cell on the worker; at the run limit
    or Ctrl-C the futures not finished are cancelled.
    """

    def __init__(self, address: str, timeout: float = 30.0, limits: Limits | None = None):
        super().__init__(limits)
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask distributed; install fmireach[dask]") from None
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot connect ({exc}); expected the address "
                             "tcp://HOST:PORT of a running Dask scheduler") from None

    def _map(self, tasks: list) -> list[CellResult]:
        from distributed import wait

        futures = self.client.map(run_cell, tasks, budgets=self.limits.for_cell(with_run=False), pure=False)
        try:
            wait(futures, timeout=self.limits.remaining())
        except TimeoutError:
            self.halted = self.limits.run_reason
        except KeyboardInterrupt:
            self.halted = INTERRUPTED
        results = []
        for task, f in zip(tasks, futures):
            if f.status == "finished":
                results.append(f.result())
            elif f.status == "error":
                results.append(stopped(task, f"worker failed: {type(f.exception()).__name__}: {f.exception()}"))
            else:
                results.append(stopped(task, self.halted or INTERRUPTED))
        self.client.cancel([f for f in futures if not f.done()])
        return results

    def close(self) -> None:
        """Return nothing; disconnect from the scheduler (the cluster keeps running)."""
        self.client.close()


class Adaptive(Executor):
    """Local worker processes for batches of cells, this process for a batch of one.

    A worker costs a process start and the plant's loading, which the process
    that loaded the problem has done already: one cell runs here (with the same
    limits, checked inside the cell), several in ``jobs`` workers.
    """

    def __init__(self, jobs: int, limits: Limits | None = None):
        super().__init__(limits)
        self.here = InProcess(self.limits)
        self.workers = LocalProcesses(jobs, self.limits)

    def _map(self, tasks: list) -> list[CellResult]:
        runner = self.here if len(tasks) == 1 else self.workers
        results = runner.map(tasks)
        self.halted = runner.halted
        return results

    def close(self) -> None:
        """Return nothing; stop the workers, if any started."""
        self.workers.close()


def executor(jobs: int | None = None, scheduler: str | None = None, limits: Limits | None = None,
             asked: bool = True) -> Executor:
    """Return the executor asked for: Dask when ``scheduler`` is given, else ``jobs`` local processes (1: in-process).

    ``asked=False`` (the number of jobs is a default, not the user's): a batch of one cell runs
    in this process instead of starting a worker for it (``Adaptive``).
    """
    if scheduler:
        return Dask(scheduler, limits=limits)
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: expected a positive number of worker processes")
    if jobs == 1:
        return InProcess(limits)
    return LocalProcesses(jobs, limits) if asked else Adaptive(jobs, limits)
