"""Linear algebraic loops solved symbolically: Gaussian elimination over exact real values.

The entries are Fractions or expressions. A column's pivot is a concrete
non-zero entry when there is one (the largest, which keeps expression growth
down), otherwise the first symbolic entry, whose non-vanishing becomes a side
condition. The result is exact: ``x`` with ``A x = b`` wherever the recorded
pivots are non-zero.
"""

from __future__ import annotations

from fractions import Fraction

from fmireach.fmu.extract.values import Expr, SymCond, arith, as_expr, concrete, const


def solve(a: list[list[object]], b: list[object], require) -> list[object]:
    """Return the solution of ``a x = b`` (exact); ``require(SymCond)`` records symbolic pivots.

    Raises ``ZeroDivisionError`` when a column has no possible pivot (the
    matrix is singular for every value of the symbols).
    """
    n = len(b)
    m = [[concrete(v) for v in row] + [concrete(b[i])] for i, row in enumerate(a)]
    for col in range(n):
        rows = range(col, n)
        concrete_rows = [r for r in rows if isinstance(m[r][col], Fraction | int) and m[r][col] != 0]
        if concrete_rows:
            pivot = max(concrete_rows, key=lambda r: abs(m[r][col]))
        else:
            symbolic = [r for r in rows if isinstance(m[r][col], Expr)]
            if not symbolic:
                raise ZeroDivisionError(f"column {col} of the linear system has no non-zero pivot")
            pivot = symbolic[0]
            require(SymCond("!=", as_expr(m[pivot][col]), const(0)))
        m[col], m[pivot] = m[pivot], m[col]
        p = m[col][col]
        for r in range(col + 1, n):
            factor = concrete(m[r][col])
            if isinstance(factor, Fraction | int) and factor == 0:
                continue
            ratio = arith("/", factor, p)
            m[r] = [concrete(arith("-", m[r][k], arith("*", ratio, m[col][k]))) if k > col else 0
                    for k in range(n + 1)]
    x: list[object] = [0] * n
    for row in reversed(range(n)):
        total = m[row][n]
        for k in range(row + 1, n):
            coefficient = m[row][k]
            if not (isinstance(coefficient, Fraction | int) and coefficient == 0):
                total = arith("-", total, arith("*", coefficient, x[k]))
        x[row] = concrete(arith("/", total, m[row][row]))
    return x
