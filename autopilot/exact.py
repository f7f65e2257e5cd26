"""Exact rational linear algebra for controller design: the same gains on every CPU.

LAPACK and BLAS (numpy's ``linalg`` and ``@``) round differently on different CPUs and OpenBLAS
kernels, and libm's log differs between its builds; the designs of :mod:`autopilot.design` are
small closed-form problems (3x3 pole placement, a null vector, a cubic), so they are done here
in :class:`fractions.Fraction` (a float converts exactly, + - * / are exact) and each result
is rounded to a float once: the correctly rounded value of the exact expression
(docs/numerics.md). ``plant_server.exact`` holds the plant's counterpart; the two packages do
not import each other (ARCHITECTURE.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import Context, Decimal
from fractions import Fraction

Matrix = list[list[Fraction]]


def frac(x: float | int | Fraction) -> Fraction:
    """Exact Fraction of a finite number (ValueError on NaN or infinity)."""
    if isinstance(x, Fraction | int):
        return Fraction(x)
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite value {x!r} in a design")
    return Fraction(x)


def matrix(a) -> Matrix:
    """A 2-D array-like of floats as Fractions, exactly."""
    return [[frac(float(x)) for x in row] for row in a]


def vector(a) -> list[Fraction]:
    return [frac(float(x)) for x in a]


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


def inverse(a: Matrix) -> Matrix:
    """Exact inverse (ZeroDivisionError if singular)."""
    n = len(a)
    w, pivots = rref([list(row) + identity(n)[i] for i, row in enumerate(a)])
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


def poly_from_roots(roots: Sequence[complex | float]) -> list[Fraction]:
    """[1, c1, ..., cn] of prod (s - r_i), exactly (ValueError unless the roots come in exact
    conjugate pairs, so that the coefficients are real)."""
    re = [Fraction(1)]
    im = [Fraction(0)]
    for r in roots:
        z = complex(r)
        zr, zi = frac(z.real), frac(z.imag)
        # (p)(s - z): new[k] = p[k] - z p[k-1]
        nre = re + [Fraction(0)]
        nim = im + [Fraction(0)]
        for k in range(1, len(nre)):
            nre[k] -= zr * re[k - 1] - zi * im[k - 1]
            nim[k] -= zr * im[k - 1] + zi * re[k - 1]
        re, im = nre, nim
    if any(im):
        raise ValueError(f"poles {list(roots)} are not closed under conjugation")
    return re


def ln(x: float) -> float:
    """Natural logarithm from 40 significant digits of decimal arithmetic (libmpdec: integer
    arithmetic, the same on every CPU, where libm's log differs between its builds)."""
    if not (x > 0.0 and math.isfinite(x)):
        raise ValueError(f"ln needs a finite x > 0, got {x}")
    return float(Decimal(x).ln(Context(prec=40)))
