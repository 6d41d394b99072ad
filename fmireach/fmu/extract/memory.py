"""The interpreter's memory: typed objects whose cells are addressed by paths of fields and indices.

An object's cells map a path (tuple of member names and indices) to a scalar
value. Reading a path that holds no cell but has cells below it yields an
``Aggregate`` (a struct copied as a whole). A missing cell reads as 0 in a
zero-initialised object (static storage, ``calloc``, ``memset(.., 0, ..)``), as a
fresh object in a *lazy* object when the cell is a pointer (the adapter's view
of an instance whose allocation it does not interpret), and as ``Opaque``
otherwise. A heap block is untyped until it is first stored in a typed pointer,
whose pointee type it then takes.
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from typing import NamedTuple

import numpy as np

from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.values import CONDITIONS, Aggregate, Choice, Expr, Obj, Opaque, Ptr, indicator, select


class Memory:
    """Objects, their types and their cells."""

    def __init__(self, types: ctype.TypeTable):
        self.types = types
        self.cells: dict[Obj, dict[tuple, object]] = {}
        self.ctypes: dict[Obj, tuple | None] = {}
        self.lazy: set[Obj] = set()
        self.zero: set[Obj] = set()
        self._serial = itertools.count()

    def new(self, name: str, t: tuple | None, *, lazy: bool = False, zero: bool = False) -> Obj:
        """Return a fresh object called ``name`` of type ``t``."""
        obj = Obj(name, next(self._serial))
        self.cells[obj] = {}
        self.ctypes[obj] = t
        if lazy:
            self.lazy.add(obj)
        if zero:
            self.zero.add(obj)
        return obj

    def type_at(self, obj: Obj, path: tuple) -> tuple | None:
        """Return the type of the cell at ``path`` in ``obj`` (None when unknown)."""
        t = self.ctypes.get(obj)
        for part in path:
            if t is None:
                return None
            if isinstance(part, int):
                t = ctype.element(t)
            else:
                t = self.types.field(t, part)
        return t

    def store(self, obj: Obj, path: tuple, value: object) -> None:
        """Write ``value`` at ``path``, converted to the cell's type; aggregates are spread."""
        cells = self.cells[obj]
        if isinstance(value, Aggregate):
            for key in [k for k in cells if k[: len(path)] == path and len(k) > len(path)]:
                del cells[key]
            for suffix, v in value.cells:
                cells[path + suffix] = v
            return
        t = self.type_at(obj, path)
        if isinstance(value, Ptr):
            self._adopt(value, t)
        cells[path] = convert(value, t)

    def _adopt(self, pointer: Ptr, t: tuple | None) -> None:
        """Give an untyped heap block (``malloc``, ``calloc``) the pointee type of ``t``, where it is first stored.

        So after ``comp = calloc(1, sizeof(ModelInstance))`` the block holds instances:
        their arrays decay to pointers and their doubles read 0.0, as the C code expects.
        """
        if (t is not None and t[0] == "ptr" and t[1][0] not in ("void", "func") and pointer.path == (0,)
                and pointer.obj in self.ctypes and self.ctypes[pointer.obj] is None):
            self.ctypes[pointer.obj] = ("array", t[1], None)

    def load(self, obj: Obj, path: tuple) -> object:
        """Return the value at ``path`` (see the module docstring for missing cells)."""
        cells = self.cells[obj]
        if path in cells:
            return cells[path]
        n = len(path)
        below = tuple((k[n:], v) for k, v in cells.items() if len(k) > n and k[:n] == path)
        t = self.type_at(obj, path)
        if below or (t is not None and t[0] in ("struct", "array")):
            return Aggregate(below)
        if obj in self.zero:
            return Fraction(0) if ctype.is_float(t) else 0
        if obj in self.lazy and t is not None and t[0] == "ptr":
            target = self.new(f"{Ptr(obj, path).describe()}*", ("array", t[1], None), lazy=True)
            pointer = Ptr(target, (0,))
            cells[path] = pointer
            return pointer
        return Opaque(f"{Ptr(obj, path).describe()} is read before it is written", (obj, path))

    def snapshot(self) -> "Snapshot":
        """Return a copy of the cells, types and lazy and zero objects (``restore`` puts it back)."""
        return Snapshot({obj: dict(cells) for obj, cells in self.cells.items()}, dict(self.ctypes),
                        set(self.lazy), set(self.zero))

    def restore(self, snapshot: "Snapshot") -> None:
        """Make the memory what it was at ``snapshot`` (objects created since are forgotten)."""
        self.cells = {obj: dict(cells) for obj, cells in snapshot.cells.items()}
        self.ctypes, self.lazy, self.zero = dict(snapshot.ctypes), set(snapshot.lazy), set(snapshot.zero)

    def merge(self, other: "Snapshot", join) -> None:
        """Make every cell hold ``join(other's value, this memory's value)`` where the two differ.

        ``other`` is the state one branch left, this memory the state the other
        branch left; a cell only one of them wrote holds, in the other, what a
        read would have found there (0 in a zero object, else an ``Opaque``
        value), except a pointer a lazy object bound on a read, which the other
        state would have bound alike. Objects only one state knows are kept.
        """
        new = set(other.cells) - set(self.cells)
        for obj, t in other.ctypes.items():
            self.ctypes.setdefault(obj, t)
        self.lazy |= other.lazy
        self.zero |= new & other.zero
        for obj, cells in other.cells.items():
            if obj in new:
                self.cells[obj] = dict(cells)
                continue
            mine = self.cells[obj]
            for path in set(cells) | set(mine):
                theirs = cells[path] if path in cells else self._unwritten(obj, path, other.zero, mine.get(path))
                ours = mine[path] if path in mine else self._unwritten(obj, path, self.zero, theirs)
                if theirs is not ours:
                    mine[path] = join(theirs, ours)

    def _unwritten(self, obj: Obj, path: tuple, zero: set, bound: object) -> object:
        """Return what a read of the unwritten cell ``path`` gives in a state whose zero objects are ``zero``."""
        t = self.type_at(obj, path)
        if obj in zero:
            return Fraction(0) if ctype.is_float(t) else 0
        if obj in self.lazy and isinstance(bound, Ptr) and bound.obj in self.lazy:
            return bound
        return Opaque(f"{Ptr(obj, path).describe()} is read before it is written", (obj, path))

    def clear(self, obj: Obj, path: tuple, zero: bool) -> None:
        """Forget every cell at or below ``path``; with ``zero`` the whole object reads 0 afterwards."""
        cells = self.cells[obj]
        n = len(path)
        for key in [k for k in cells if k[:n] == path]:
            del cells[key]
        if zero and not path[:-1] and (not path or path[-1] == 0):
            self.zero.add(obj)


class Snapshot(NamedTuple):
    """A copy of a ``Memory``'s state (``Memory.snapshot``)."""

    cells: dict
    ctypes: dict
    lazy: set
    zero: set


def convert(value: object, t: tuple | None) -> object:
    """Return ``value`` converted as C converts on assignment to type ``t`` (exact for reals)."""
    if t is None:
        return value
    if isinstance(value, Choice) and t[0] in ("int", "float"):
        return select(value.cond, convert(value.a, t), convert(value.b, t))
    if t[0] == "float":
        if isinstance(value, CONDITIONS):
            value = indicator(value)
        if isinstance(value, int):
            return Fraction(value)
        if t[1] == 4 and isinstance(value, Fraction):
            return Fraction(float(np.float32(float(value))))
        if t[1] == 4 and not isinstance(value, Opaque) and not isinstance(value, Fraction):
            return Opaque("a real value is rounded to single precision (float)")
        return value
    if t[0] == "int":
        if isinstance(value, Fraction):
            return int(value)
        if isinstance(value, Expr):
            return Opaque("a symbolic real is converted to an integer")
    return value
