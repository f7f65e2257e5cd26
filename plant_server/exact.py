"""Exact rational arithmetic of the plant's own: the same bits on every CPU.

LAPACK and BLAS results (numpy's ``linalg`` and ``@``) differ in their last bits between CPUs
and OpenBLAS kernels, and libm's sin, cos and log between libm builds. What the plant and the
design pipeline derive once from the parameter file (M^-1, the decoupled coefficients, the
small eigenvalue problems of the reports) is therefore computed with
:class:`fractions.Fraction` and rounded to a float once (docs/numerics.md). The linear algebra
(frac, matrix, inverse, ...) is :mod:`protocol.exact`, shared with the autopilot's designs;
here is what only the plant uses:

* :class:`Poly`: a sparse polynomial with Fraction coefficients in named variables, enough to
  carry the decoupled model symbolically (velocities, |velocities|, sin and cos of an angle,
  the design speed u0);
* :func:`to_float`: a Fraction matrix rounded entry by entry into a numpy array;
* :func:`eigvals`: eigenvalues of a 1x1 to 3x3 real matrix from its exact characteristic
  polynomial, the roots found with IEEE + - * / and sqrt only (no libm, no LAPACK).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction

import numpy as np

from protocol.exact import frac, matrix

Monomial = tuple[str, ...]  # variable names, sorted, repeated for powers: ("q", "u0", "u0")


class Poly:
    """Polynomial with Fraction coefficients: {monomial: coefficient}, no zero coefficients."""

    __slots__ = ("terms",)

    def __init__(self, terms: Mapping[Monomial, Fraction] | None = None) -> None:
        self.terms: dict[Monomial, Fraction] = {m: c for m, c in (terms or {}).items() if c}

    @classmethod
    def var(cls, name: str) -> Poly:
        return cls({(name,): Fraction(1)})

    @classmethod
    def const(cls, c: float | Fraction) -> Poly:
        return cls({(): frac(c)})

    @staticmethod
    def _lift(x: Poly | float | int | Fraction) -> Poly:
        return x if isinstance(x, Poly) else Poly.const(x)

    def __add__(self, other: Poly | float | Fraction) -> Poly:
        out = dict(self.terms)
        for m, c in self._lift(other).terms.items():
            out[m] = out.get(m, 0) + c
        return Poly(out)

    __radd__ = __add__

    def __neg__(self) -> Poly:
        return Poly({m: -c for m, c in self.terms.items()})

    def __sub__(self, other: Poly | float | Fraction) -> Poly:
        return self + (-self._lift(other))

    def __rsub__(self, other: Poly | float | Fraction) -> Poly:
        return self._lift(other) - self

    def __mul__(self, other: Poly | float | Fraction) -> Poly:
        if not isinstance(other, Poly):
            k = frac(other)
            return Poly({m: c * k for m, c in self.terms.items()})
        out: dict[Monomial, Fraction] = {}
        for m1, c1 in self.terms.items():
            for m2, c2 in other.terms.items():
                m = tuple(sorted(m1 + m2))
                out[m] = out.get(m, 0) + c1 * c2
        return Poly(out)

    __rmul__ = __mul__

    def subs(self, values: Mapping[str, Fraction]) -> Poly:
        """Substitute exact values for some variables."""
        out: dict[Monomial, Fraction] = {}
        for m, c in self.terms.items():
            keep = tuple(v for v in m if v not in values)
            for v in m:
                if v in values:
                    c = c * values[v]
            out[keep] = out.get(keep, 0) + c
        return Poly(out)

    def rename(self, names: Mapping[str, str]) -> Poly:
        """Replace variables by others (e.g. |u0| by u0 where u0 > 0)."""
        out: dict[Monomial, Fraction] = {}
        for m, c in self.terms.items():
            mm = tuple(sorted(names.get(v, v) for v in m))
            out[mm] = out.get(mm, 0) + c
        return Poly(out)

    def value(self) -> Fraction:
        """The constant of a polynomial without variables (ValueError otherwise)."""
        if any(self.terms.keys() - {()}):
            raise ValueError(f"not a constant: variables {sorted(self.variables())}")
        return self.terms.get((), Fraction(0))

    def variables(self) -> set[str]:
        return {v for m in self.terms for v in m}

    def split(self, outer: Iterable[str]) -> dict[Monomial, Poly]:
        """Group by the monomial in the variables *not* in ``outer``: {rest: poly in outer}."""
        outer = set(outer)
        out: dict[Monomial, dict[Monomial, Fraction]] = {}
        for m, c in self.terms.items():
            rest = tuple(v for v in m if v not in outer)
            inner = tuple(v for v in m if v in outer)
            out.setdefault(rest, {})[inner] = c
        return {rest: Poly(t) for rest, t in out.items()}

    def coefficients_in(self, x: str, degree: int) -> list[Fraction]:
        """[a0, ..., a_degree] of a polynomial in ``x`` alone (ValueError beyond ``degree``)."""
        a = [Fraction(0)] * (degree + 1)
        for m, c in self.terms.items():
            if set(m) - {x} or len(m) > degree:
                raise ValueError(f"term {m} is not a power of {x} up to {degree}")
            a[len(m)] += c
        return a

    def __repr__(self) -> str:
        return f"Poly({self.terms!r})"


def to_float(a: Sequence[Sequence[Fraction]]) -> np.ndarray:
    """Round each entry once (float(Fraction) is correctly rounded)."""
    return np.array([[float(x) for x in row] for row in a], dtype=float)


def charpoly(a: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """[1, c1, ..., cn] with det(sI - A) = s^n + c1 s^(n-1) + ... + cn, for n <= 3."""
    n = len(a)
    if n == 1:
        return [Fraction(1), -a[0][0]]
    tr = sum(a[i][i] for i in range(n))
    minors = sum(a[i][i] * a[j][j] - a[i][j] * a[j][i] for i in range(n) for j in range(i + 1, n))
    if n == 2:
        return [Fraction(1), -tr, minors]
    if n == 3:
        det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
               - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
               + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
        return [Fraction(1), -tr, minors, -det]
    raise ValueError(f"charpoly: n = {n} > 3")


def quadratic_roots(b: float, c: float) -> list[complex]:
    """Roots of s^2 + b s + c (the stable form: no cancellation in the larger root)."""
    disc = b * b - 4.0 * c
    if disc >= 0.0:
        sq = math.sqrt(disc)
        big = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
        if big == 0.0:
            return [complex(0.0, 0.0), complex(0.0, 0.0)]
        return sorted([complex(big, 0.0), complex(c / big, 0.0)], key=lambda z: z.real)
    re, im = -0.5 * b, 0.5 * math.sqrt(-disc)
    return [complex(re, -im), complex(re, im)]


def _cubic_real_root(c: Sequence[Fraction]) -> float:
    """A real root of s^3 + c1 s^2 + c2 s + c3: bisection on the exact polynomial to a float
    bracket of adjacent doubles (deterministic, no rounding in the sign tests)."""
    def p(x: Fraction) -> Fraction:
        return ((x + c[1]) * x + c[2]) * x + c[3]

    bound = 1 + max(abs(c[1]), abs(c[2]), abs(c[3]))  # Cauchy: every root has |s| < bound
    lo, hi = -float(bound), float(bound)
    if p(frac(lo)) == 0:
        return lo
    for _ in range(2200):  # each step halves the bracket; 2200 covers every double exponent
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        pm = p(frac(mid))
        if pm == 0:
            return mid
        if pm > 0:  # p(lo) < 0 < p(hi) is kept (monic cubic: p(-bound) < 0)
            hi = mid
        else:
            lo = mid
    return lo if abs(p(frac(lo))) <= abs(p(frac(hi))) else hi


def eigvals(a: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """Eigenvalues of a real 1x1, 2x2 or 3x3 matrix, the same bits on every CPU: the exact
    characteristic polynomial, then closed forms and an exact-sign bisection for the real
    root of a cubic. Accurate to a few units in the last place of the polynomial's roots."""
    ex = matrix(a)
    c = charpoly(ex)
    n = len(ex)
    if n == 1:
        return np.array([complex(float(-c[1]), 0.0)])
    if n == 2:
        return np.array(quadratic_roots(float(c[1]), float(c[2])))
    r = _cubic_real_root(c)
    # deflate exactly: s^3 + c1 s^2 + c2 s + c3 = (s - r)(s^2 + b s + d) + remainder
    rf = frac(r)
    b = c[1] + rf
    d = c[2] + rf * b
    return np.array([complex(r, 0.0), *quadratic_roots(float(b), float(d))])
