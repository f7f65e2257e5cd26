"""Exact arithmetic of the autopilot's designs of its own: the same gains on every CPU.

LAPACK and BLAS (numpy's ``linalg`` and ``@``) round differently on different CPUs and OpenBLAS
kernels, and libm's log differs between its builds; the designs of :mod:`autopilot.design` are
small closed-form problems (3x3 pole placement, a null vector, a cubic), so they are done in
:class:`fractions.Fraction` and each result is rounded to a float once (docs/numerics.md).
The linear algebra (frac, matrix, inverse, null_vector, ...) is :mod:`protocol.exact`, shared
with the plant; here is what only the designs use: the characteristic polynomial of given
poles and ln (for zeta from the overshoot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import Context, Decimal
from fractions import Fraction

from protocol.exact import frac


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
