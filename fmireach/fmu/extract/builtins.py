"""The C library as the symbolic interpreter sees it: math functions, memory, logging.

Math functions map to the expression language (exactly: ``sinh x = (e^x -
e^-x)/2``, ``log10 x = log x / log 10``, ``pow`` to powers) and record their
domain conditions; ``fabs``, ``fmin`` and ``fmax`` become the piecewise nodes
``abs``, ``min`` and ``max``; the other non-smooth ones (``floor``, ``fmod``...)
are exact on concrete arguments and give an ``Opaque`` value on symbolic ones. Memory
functions act on the interpreter's cells; logging functions do nothing.
A function that is neither defined in the sources nor listed here is external.
"""

from __future__ import annotations

import math
from fractions import Fraction

from fmireach.expr import nodes as _expr
from fmireach.fmu.extract import ctype
from fmireach.fmu.extract.preprocess import where
from fmireach.fmu.extract.values import (
    Expr, Opaque, Ptr, SymCond, Text, arith, as_expr, call, concrete, const, is_real, negate, power,
)

_SMOOTH = ("exp", "sin", "cos", "atan", "tanh")
#: Piecewise functions of C and the expression nodes they are (C's for non-NaN arguments).
_PIECEWISE = {"fabs": _expr.absolute, "fmin": _expr.minimum, "fmax": _expr.maximum}
_NON_SMOOTH = {
    "floor": math.floor, "ceil": math.ceil, "trunc": math.trunc, "round": None,
    "fmod": None, "copysign": None, "atan2": None, "asin": None, "acos": None,
    "hypot": None, "cbrt": None, "expm1": None, "log1p": None, "log2": None, "exp2": None,
}
_QUIET = ("printf", "fprintf", "sprintf", "snprintf", "vsnprintf", "vfprintf", "vprintf", "puts", "fputs",
          "fflush", "free", "setlocale", "fclose")


def _real(interp, value: object, fname: str, node) -> Fraction | Expr | Opaque:
    value = concrete(value)
    if isinstance(value, int):
        return Fraction(value)
    if is_real(value) or isinstance(value, Opaque):
        return value
    raise interp.refuse(f"{fname} of a non-real argument", node)


def _math(fname: str):
    def run(interp, args, node):
        x = _real(interp, args[0], fname, node)
        if isinstance(x, Opaque):
            return x
        if fname == "sqrt":
            if not isinstance(x, Fraction):
                interp.require(SymCond(">=", x, const(0)), node)
            elif x < 0:
                raise interp.refuse("sqrt of a negative constant", node)
        if fname in ("log", "log10"):
            if not isinstance(x, Fraction):
                interp.require(SymCond(">", x, const(0)), node)
            elif x <= 0:
                raise interp.refuse(f"{fname} of a non-positive constant", node)
        if fname == "tan" and not isinstance(x, Fraction):
            interp.require(SymCond("!=", call("cos", x), const(0)), node)
        if fname == "log10":
            return arith("/", call("log", x), call("log", const(10)))
        if fname in ("sinh", "cosh"):
            e, f = call("exp", x), call("exp", negate(x))
            return arith("/", arith("-" if fname == "sinh" else "+", e, f), const(2))
        return call(fname, x)
    return run


def _pow(interp, args, node):
    a = _real(interp, args[0], "pow", node)
    b = _real(interp, args[1], "pow", node)
    for v in (a, b):
        if isinstance(v, Opaque):
            return v
    b = concrete(b)
    if isinstance(b, Fraction) and b.denominator == 1:
        if b < 0 and not isinstance(a, Fraction):
            interp.require(SymCond("!=", a, const(0)), node)
        if isinstance(a, Fraction) and a == 0 and b < 0:
            raise interp.refuse("pow(0, negative)", node)
        return power(a, b)
    if isinstance(a, Fraction) and a <= 0:
        raise interp.refuse("pow of a non-positive base to a non-integer exponent", node)
    if not isinstance(a, Fraction):
        interp.require(SymCond(">", a, const(0)), node)
    return power(a, b)


def _non_smooth(fname: str):
    fn = _NON_SMOOTH[fname]

    def run(interp, args, node):
        values = [concrete(a) for a in args]
        if fn is not None and all(isinstance(v, (int, Fraction)) for v in values):
            result = fn(*[Fraction(v) for v in values])
            return Fraction(result)
        return Opaque(f"{fname} (non-smooth or unsupported) of a symbolic value at {interp_where(interp, node)}")
    return run


def _piecewise(fname: str):
    node = _PIECEWISE[fname]

    def run(interp, args, node_):
        values = [_real(interp, a, fname, node_) for a in args]
        opaque = next((v for v in values if isinstance(v, Opaque)), None)
        if opaque is not None:
            return opaque
        return concrete(node(*(as_expr(v) for v in values)))
    return run


def interp_where(interp, node) -> str:
    """Return file:line of ``node``, or of the node being interpreted."""
    return where(node or interp.node)


def _quiet(interp, args, node):
    return 0


def _finite_test(result: int):
    def run(interp, args, node):
        x = concrete(args[0])
        if isinstance(x, (int, Fraction)):
            return result
        if isinstance(x, Opaque):
            return x
        # A symbolic real denotes a real number: never NaN, never infinite.
        return result
    return run


def _abort(interp, args, node):
    raise interp.refuse("the model aborts on this path (abort/exit/longjmp)", node)


def _assert(interp, args, node):
    cond = concrete(args[0])
    if isinstance(cond, Expr):
        cond = SymCond("!=", cond, const(0))
    if isinstance(cond, SymCond):
        interp.require(cond, node)
        return None
    if not interp.truth(cond, node):
        raise interp.refuse("an assertion of the model fails", node)
    return None


def _alloc(interp, args, node, zero: bool):
    return Ptr(interp.memory.new(f"heap@{interp_where(interp, node)}", None, zero=zero), (0,))


def _malloc(interp, args, node):
    return _alloc(interp, args, node, zero=False)


def _calloc(interp, args, node):
    return _alloc(interp, args, node, zero=True)


def _elements(interp, pointer: Ptr, nbytes: object, node) -> int:
    if not isinstance(nbytes, int):
        raise interp.refuse("memory function with a size that is not a concrete integer", node)
    t = interp.memory.type_at(pointer.obj, pointer.path)
    size = interp.types.sizeof(t) if t is not None else 8
    return nbytes // max(size, 1)


def _memcpy(interp, args, node):
    dst, src, nbytes = args[0], args[1], concrete(args[2])
    if not isinstance(dst, Ptr) or not isinstance(src, Ptr):
        raise interp.refuse("memcpy between unknown pointers", node)
    n = _elements(interp, src if interp.memory.type_at(src.obj, src.path) else dst, nbytes, node)
    values = [interp.memory.load(src.obj, src.offset(i).path) for i in range(n)]
    for i, value in enumerate(values):
        interp.memory.store(dst.obj, dst.offset(i).path, value)
    return dst


def _memset(interp, args, node):
    dst, byte, nbytes = args[0], concrete(args[1]), concrete(args[2])
    if not isinstance(dst, Ptr) or byte != 0:
        raise interp.refuse("memset other than to zero of known memory", node)
    t = interp.memory.type_at(dst.obj, dst.path)
    if t is None or t[0] == "struct" or dst.path in ((), (0,)):
        interp.memory.clear(dst.obj, dst.path if dst.path != (0,) else (), zero=True)
        return dst
    for i in range(_elements(interp, dst, nbytes, node)):
        interp.memory.store(dst.obj, dst.offset(i).path, Fraction(0) if ctype.is_float(t) else 0)
    return dst


def _setjmp(interp, args, node):
    return 0


def _string_copy(interp, args, node):
    # Strings never hold model reals: copying one changes nothing the derivatives can read.
    return args[0]


def _string_length(interp, args, node):
    if isinstance(args[0], Text):
        return len(args[0].value.encode().decode("unicode_escape"))
    return Opaque(f"length of a string not known here at {interp_where(interp, node)}")


def library() -> dict:
    """Return the builtin functions by C name: each takes (interpreter, args, node)."""
    table: dict = {name: _math(name) for name in _SMOOTH + ("sqrt", "log", "log10", "tan", "sinh", "cosh")}
    table.update({name: _non_smooth(name) for name in _NON_SMOOTH})
    table.update({name: _piecewise(name) for name in _PIECEWISE})
    table.update({name: _quiet for name in _QUIET})
    table.update({"pow": _pow, "isnan": _finite_test(0), "isinf": _finite_test(0), "isfinite": _finite_test(1),
                  "abort": _abort, "exit": _abort, "longjmp": _abort, "fmireach_assert": _assert,
                  "malloc": _malloc, "calloc": _calloc, "memcpy": _memcpy, "memmove": _memcpy,
                  "memset": _memset, "setjmp": _setjmp, "strlen": _string_length})
    table.update({name: _string_copy for name in ("strcpy", "strncpy", "strcat", "strncat")})
    return table
