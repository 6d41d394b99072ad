"""Executors of cells: in this process, in local worker processes, or on a Dask distributed cluster.

A task is plain picklable data, ``(problem, lo, hi)``; each process builds the
problem's ``Plant`` (equation extraction, cross-check, network) once and keeps
it for every later cell of the same problem. The computation of a cell does not
depend on where it runs, and results come back in the order of the tasks, so
every executor gives the same results. A cell that raises becomes unknown with
the error as its reason; the run goes on.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import traceback
from concurrent.futures import ProcessPoolExecutor
from typing import Sequence

from fmireach.errors import FmireachError, InputError
from fmireach.reach.engine import CellResult, Plant
from fmireach.reach.problem import Problem
from fmireach.reach.spec import UNKNOWN

_PLANTS: dict[str, Plant] = {}


def plant(problem: Problem) -> Plant:
    """Return this process's Plant of ``problem``, built on first use."""
    key = hashlib.sha256(pickle.dumps(problem)).hexdigest()
    p = _PLANTS.get(key)
    if p is None:
        p = _PLANTS[key] = Plant(problem)
    return p


def run_cell(task: tuple[Problem, tuple[float, ...], tuple[float, ...]]) -> CellResult:
    """Return the result of one cell; an error inside the cell gives an unknown result naming it."""
    problem, lo, hi = task
    try:
        return plant(problem).reach_cell(lo, hi)
    except FmireachError as exc:
        return CellResult(tuple(lo), tuple(hi), UNKNOWN, None, f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # a cell must not take the run down; its error is its reason
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return CellResult(tuple(lo), tuple(hi), UNKNOWN, None,
                          f"internal error {type(exc).__name__}: {exc} ({os.path.basename(where.filename)}:{where.lineno})")


class InProcess:
    """Runs cells one after the other in this process."""

    def map(self, tasks: Sequence) -> list[CellResult]:
        """Return the results of ``tasks`` in order."""
        return [run_cell(t) for t in tasks]

    def close(self) -> None:
        """Return nothing: nothing to release."""


class LocalProcesses:
    """Runs cells in ``jobs`` worker processes (spawned, so no state is inherited from this one)."""

    def __init__(self, jobs: int):
        import multiprocessing

        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))

    def map(self, tasks: Sequence) -> list[CellResult]:
        """Return the results of ``tasks`` in order."""
        return list(self.pool.map(run_cell, tasks))

    def close(self) -> None:
        """Return nothing; stop the workers."""
        self.pool.shutdown(wait=True, cancel_futures=True)


class Dask:
    """Runs cells on the Dask distributed scheduler at ``address`` (``tcp://HOST:PORT``)."""

    def __init__(self, address: str, timeout: float = 30.0):
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask distributed; install fmireach[dask]") from None
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {address}: cannot connect ({exc}); expected the address "
                             "tcp://HOST:PORT of a running Dask scheduler") from None

    def map(self, tasks: Sequence) -> list[CellResult]:
        """Return the results of ``tasks`` in order."""
        futures = self.client.map(run_cell, list(tasks), pure=False)
        return self.client.gather(futures)

    def close(self) -> None:
        """Return nothing; disconnect from the scheduler (the cluster keeps running)."""
        self.client.close()


def executor(jobs: int | None = None, scheduler: str | None = None):
    """Return the executor asked for: Dask when ``scheduler`` is given, else ``jobs`` local processes (1: in-process)."""
    if scheduler:
        return Dask(scheduler)
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: expected a positive number of worker processes")
    return InProcess() if jobs == 1 else LocalProcesses(jobs)
