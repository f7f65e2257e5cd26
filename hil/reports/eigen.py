"""Open-loop eigenvalues at the cruise trim: the full model's diagonal blocks, the full model with
every coupling, and the thesis's decoupled models (the first table of docs/reproduction.md).

Owns the eigenvalue table and the eigenvalues of the full linearized model. The Jacobian of the
12-state model at (u0, trim thrust) is block triangular: x, y, z and psi feed nothing back
(their columns are zero outside the rows already set aside: four zero eigenvalues), and the
remaining states fall into independent groups (the linearization about straight and level
flight decouples lateral from longitudinal). Both facts are checked on the matrix, not assumed.
Each group's eigenvalues come from its exact characteristic polynomial (Faddeev-LeVerrier in
Fractions), real roots isolated by a Sturm sequence and bisected on exact signs to adjacent
doubles, the rest of degree <= 2 after exact deflation: IEEE + - * / and sqrt only, the same
bits on every CPU (docs/numerics.md). An eigenvalue belongs to the mode whose states hold the
largest part of its eigenvector (numpy picks the mode only; it computes no printed digit).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from plant_server import decoupled as dc
from plant_server import exact
from plant_server.model import trim_surge
from plant_server.params import VehicleParams, default_params
from protocol.exact import frac, matrix

U0 = 1.54
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: mode -> its states (indices of the 12-state vector)
MODES: dict[str, tuple[int, ...]] = {
    "surge u": (6,),
    "roll (phi, p)": (3, 9),
    "heave-pitch (theta, w, q)": (4, 8, 10),
    "sway-yaw (v, r)": (7, 11),
}


def charpoly(a: list[list[Fraction]]) -> list[Fraction]:
    """[1, c1, ..., cn] with det(sI - A) = s^n + c1 s^(n-1) + ... + cn (Faddeev-LeVerrier,
    exact for any n)."""
    n = len(a)
    m = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    coeffs = [Fraction(1)]
    for k in range(1, n + 1):
        am = [[sum(a[i][t] * m[t][j] for t in range(n)) for j in range(n)] for i in range(n)]
        c = -sum(am[i][i] for i in range(n)) / k
        coeffs.append(c)
        m = [[am[i][j] + (c if i == j else 0) for j in range(n)] for i in range(n)]
    return coeffs


def _value(p: list[Fraction], x: Fraction) -> Fraction:
    acc = Fraction(0)
    for c in p:
        acc = acc * x + c
    return acc


def _rem(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    """Remainder of a / b (descending coefficients, b[0] != 0)."""
    a = list(a)
    while len(a) >= len(b):
        f = a[0] / b[0]
        a = [x - f * y for x, y in zip(a, b + [Fraction(0)] * (len(a) - len(b)), strict=True)]
        a.pop(0)
    while a and a[0] == 0:
        a.pop(0)
    return a


def _sturm(p: list[Fraction]) -> list[list[Fraction]]:
    n = len(p) - 1
    chain = [p, [c * (n - i) for i, c in enumerate(p[:-1])]]
    while len(chain[-1]) > 1:
        r = _rem(chain[-2], chain[-1])
        if not r:
            break
        chain.append([-c for c in r])
    return chain


def _changes(chain: list[list[Fraction]], x: Fraction) -> int:
    signs = [v for v in (_value(q, x) for q in chain) if v != 0]
    return sum((a > 0) != (b > 0) for a, b in zip(signs, signs[1:], strict=False))


def _bisect(p: list[Fraction], lo: float, hi: float) -> float:
    """The double nearest a simple root in (lo, hi): bisection on exact signs."""
    plo = _value(p, frac(lo))
    for _ in range(2200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        pm = _value(p, frac(mid))
        if pm == 0:
            return mid
        if (pm > 0) == (plo > 0):
            lo, plo = mid, pm
        else:
            hi = mid
    return lo if abs(_value(p, frac(lo))) <= abs(_value(p, frac(hi))) else hi


def real_roots(p: list[Fraction]) -> list[float]:
    """The distinct real roots of the polynomial p (descending, p[0] = 1), ascending."""
    chain = _sturm(p)
    bound = float(1 + max(abs(c) for c in p[1:]))  # Cauchy: every root has |s| < bound
    todo, out = [(-bound, bound)], []
    while todo:
        lo, hi = todo.pop()
        k = _changes(chain, frac(lo)) - _changes(chain, frac(hi))  # roots in (lo, hi]
        if k == 0:
            continue
        if k == 1 and _value(p, frac(lo)) * _value(p, frac(hi)) < 0:
            out.append(_bisect(p, lo, hi))
            continue
        mid = 0.5 * (lo + hi)
        if _value(p, frac(mid)) == 0:
            out.append(mid)
        if mid in (lo, hi):
            raise ValueError("real_roots: roots closer than two doubles")
        todo += [(lo, mid), (mid, hi)]
    return sorted(out)


def eigvals(a: np.ndarray) -> list[complex]:
    """Eigenvalues of a real square matrix whose characteristic polynomial has at most one
    complex pair (what the trim's groups have); ValueError otherwise."""
    if len(a) <= 3:
        return list(exact.eigvals(a))
    p = charpoly(matrix(a))
    reals = real_roots(p)
    rest = p
    for r in reals:  # exact deflation by (s - r), r the double found; remainder dropped
        rf, q = frac(r), [rest[0]]
        for c in rest[1:-1]:
            q.append(c + rf * q[-1])
        rest = q
    out = [complex(r, 0.0) for r in reals]
    if len(rest) == 1:
        return out
    if len(rest) == 3:
        return out + exact.quadratic_roots(float(rest[1] / rest[0]), float(rest[2] / rest[0]))
    if len(rest) == 5:
        for b, c in _two_quadratics(rest):
            out += exact.quadratic_roots(b, c)
        return out
    raise ValueError(f"eigvals: {len(rest) - 1} complex roots left (at most two pairs solved)")


def _two_quadratics(p: list[Fraction]) -> list[tuple[float, float]]:
    """A quartic without real roots as (s^2 + b1 s + c1)(s^2 + b2 s + c2) (Ferrari): y = c1 +
    c2 is a real root of the resolvent cubic y^3 - B y^2 + (A C - 4 D) y - (A^2 D - 4 B D + C^2)
    for s^4 + A s^3 + B s^2 + C s + D; then c1, c2 solve t^2 - y t + D and b1, b2 solve
    t^2 - A t + (B - y), paired so that b1 c2 + b2 c1 = C."""
    a, b, c, d = (x / p[0] for x in p[1:])
    resolvent = [Fraction(1), -b, a * c - 4 * d, -(a * a * d - 4 * b * d + c * c)]
    best = None
    for y in reversed(real_roots(resolvent)):
        yf = frac(y)
        d1, d2 = yf * yf - 4 * d, a * a - 4 * (b - yf)
        if d1 < 0 or d2 < 0:
            continue
        s1, s2 = math.sqrt(float(d1)), math.sqrt(float(d2))
        cs = (0.5 * (y + s1), 0.5 * (y - s1))
        bs = (0.5 * (float(a) + s2), 0.5 * (float(a) - s2))
        for b1, b2 in (bs, bs[::-1]):
            err = abs(b1 * cs[1] + b2 * cs[0] - float(c))
            if best is None or err < best[0]:
                best = (err, [(b1, cs[0]), (b2, cs[1])])
    if best is None:
        raise ValueError("eigvals: the quartic has no real factorization (not possible)")
    return best[1]


def groups(a: np.ndarray) -> tuple[list[int], list[list[int]]]:
    """(states set aside, independent groups) of a Jacobian: a state is set aside while its
    column is zero in every row still kept but its own; the kept states are split into the
    connected parts of their coupling graph."""
    keep = list(range(len(a)))
    changed = True
    while changed:
        changed = False
        for j in list(keep):
            if all(a[i, j] == 0.0 for i in keep if i != j):
                keep.remove(j)
                changed = True
    aside = [j for j in range(len(a)) if j not in keep]
    parts, seen = [], set()
    for s in keep:
        if s in seen:
            continue
        part, stack = [], [s]
        while stack:
            i = stack.pop()
            if i in seen:
                continue
            seen.add(i)
            part.append(i)
            stack += [j for j in keep if j not in seen and (a[i, j] != 0.0 or a[j, i] != 0.0)]
        parts.append(sorted(part))
    return aside, parts


def full_model_modes(A: np.ndarray) -> dict[str, list[complex]]:
    """{mode: eigenvalues} of the full Jacobian ``A`` (12 x 12), "kinematics" for the states
    set aside (their diagonal entries: zeros)."""
    aside, parts = groups(A)
    out: dict[str, list[complex]] = {m: [] for m in MODES}
    out["kinematics"] = [complex(A[j, j], 0.0) for j in aside]
    for part in parts:
        sub = A[np.ix_(part, part)]
        for lam in eigvals(sub):
            _, _, vh = np.linalg.svd(sub - lam * np.eye(len(part)))
            vec = np.abs(vh[-1].conj())  # the null vector of A - lambda I
            share = {m: sum(vec[part.index(i)] ** 2 for i in idx if i in part)
                     for m, idx in MODES.items()}
            out[max(share, key=share.get)].append(lam)
    return out


def fmt(ev) -> str:
    ev = sorted(ev, key=lambda z: (z.real, z.imag))
    return ", ".join(f"{round(z.real, 4) + 0.0:+.4f}"
                     + (f"{round(z.imag, 4) + 0.0:+.4f}i" if abs(z.imag) > 1e-9 else "")
                     for z in ev)


def eigen_rows(p: VehicleParams | None = None) -> list[tuple[str, str, str, str]]:
    """(mode, the full model's diagonal block, the full model, the thesis's decoupled model)."""
    p = p or default_params()
    s0 = np.zeros(12)
    s0[6] = U0
    A, _ = dc.linearize_full(s0, trim_surge(U0, p), p)
    full = full_model_modes(A)

    def block(mode: str) -> str:
        idx = list(MODES[mode])
        return fmt(exact.eigvals(A[np.ix_(idx, idx)]))

    s = dc.surge_coefficients(U0, p)
    r = dc.roll_coefficients(p)
    c = dc.lon_coefficients(U0, p)
    lat = dc.lateral_linear(U0, p)
    A_lon = np.array([[0, 0, 1],
                      [c["f_w"]["sin_theta"], c["f_w"]["w"], c["f_w"]["q"]],
                      [c["f_q"]["sin_theta"], c["f_q"]["w"], c["f_q"]["q"]]])
    A_roll = np.array([[0.0, 1.0], [r["f_p"]["sin_phi"], r["f_p"]["p"]]])
    pitch = dc.pitch_linear(U0, p)
    decoupled = {
        "surge u": np.array([[2 * s["f_u"]["u|u|"] * U0]]),
        "roll (phi, p)": A_roll,
        "heave-pitch (theta, w, q)": A_lon,
        "sway-yaw (v, r)": lat.A[:2, :2],
    }
    rows = []
    for mode in ("surge u", "roll (phi, p)", "heave-pitch (theta, w, q)"):
        rows.append((mode, block(mode), fmt(full[mode]), fmt(exact.eigvals(decoupled[mode]))))
    rows.append(("pitch only (theta, q), w = 0 as (5.5)", "n/a", "n/a",
                 fmt(exact.eigvals(pitch.A[1:, 1:]))))
    rows.append(("sway-yaw (v, r)", block("sway-yaw (v, r)"), fmt(full["sway-yaw (v, r)"]),
                 fmt(exact.eigvals(decoupled["sway-yaw (v, r)"]))))
    kin = full["kinematics"]
    rows.append((f"kinematics ({', '.join(STATE_NAMES[j] for j in groups(A)[0])})", "n/a",
                 fmt(kin), "n/a"))
    return rows
