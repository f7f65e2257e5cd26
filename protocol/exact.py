"""Exact rational linear algebra: the shared pure arithmetic of the design (no I/O, no numpy).

The plant's derived numbers (M^-1, the decoupled coefficients) and the autopilot's designs
(pole placement, the SIMS null vector) are small linear-algebra problems that LAPACK and BLAS
would answer with other last bits on other CPUs and OpenBLAS kernels. They are done in
:class:`fractions.Fraction` instead: a float converts exactly, + - * / of Fractions are exact,
and a result rounded to a float once is the correctly rounded value of its exact expression
(docs/numerics.md). This module is that arithmetic, for both: ``plant_server`` and
``autopilot`` may import ``protocol`` but not each other (ARCHITECTURE.md). Each keeps what is
its own: ``plant_server.exact`` the symbolic polynomials and the report's eigenvalues,
``autopilot.exact`` the characteristic polynomial of given poles and ln.

Matrices are lists of rows of Fractions; the inputs may be any nested sequence of finite
numbers (numpy arrays too), converted exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

Matrix = list[list[Fraction]]


def frac(x: float | int | Fraction) -> Fraction:
    """Exact Fraction of a finite number (ValueError on NaN or infinity)."""
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int):
        return Fraction(x)
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite value {x!r} in an exact computation")
    return Fraction(x)


def matrix(a) -> Matrix:
    """A 2-D array-like of numbers as Fractions, exactly."""
    return [[frac(x) for x in row] for row in a]


def vector(a) -> list[Fraction]:
    return [frac(x) for x in a]


def matmul(a: Matrix, b: Matrix) -> Matrix:
    return [[sum((a[i][k] * b[k][j] for k in range(len(b))), Fraction(0))
             for j in range(len(b[0]))] for i in range(len(a))]


def matvec(a: Matrix, x: Sequence[Fraction]) -> list[Fraction]:
    return [sum((aij * xj for aij, xj in zip(row, x)), Fraction(0)) for row in a]


def identity(n: int) -> Matrix:
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]


def rref(a: Matrix) -> tuple[Matrix, list[int]]:
    """Reduced row echelon form and the pivot columns (exact)."""
    w = [list(row) for row in a]
    rows, cols = len(w), len(w[0])
    pivots: list[int] = []
    r = 0
    for c in range(cols):
        piv = next((i for i in range(r, rows) if w[i][c] != 0), None)
        if piv is None:
            continue
        w[r], w[piv] = w[piv], w[r]
        inv = 1 / w[r][c]
        w[r] = [x * inv for x in w[r]]
        for i in range(rows):
            if i != r and w[i][c] != 0:
                k = w[i][c]
                w[i] = [x - k * y for x, y in zip(w[i], w[r])]
        pivots.append(c)
        r += 1
        if r == rows:
            break
    return w, pivots


def inverse(a) -> Matrix:
    """Exact inverse by Gauss-Jordan elimination (ZeroDivisionError if singular)."""
    n = len(a)
    w, pivots = rref([[frac(x) for x in row] + identity(n)[i] for i, row in enumerate(a)])
    if pivots[:n] != list(range(n)):
        raise ZeroDivisionError("singular matrix")
    return [row[n:] for row in w]


def null_vector(a: Matrix) -> list[Fraction]:
    """The null vector of a matrix of nullity 1, scaled so its free component is 1
    (ValueError if the null space is not one-dimensional)."""
    n = len(a[0])
    w, pivots = rref(a)
    free = [c for c in range(n) if c not in pivots]
    if len(free) != 1:
        raise ValueError(f"null space of dimension {len(free)}, expected 1")
    f = free[0]
    x = [Fraction(0)] * n
    x[f] = Fraction(1)
    for row, c in zip(w, pivots):
        x[c] = -row[f]
    return x
