"""sin, cos and tanh for the controllers, the same bits on every CPU and under every libm
(mirrored bit for bit by firmware_c/src/ap_math.c: ap_math_sin, ap_math_cos, ap_math_tanh).

libm's sin, cos and tanh differ between its builds (glibc's FMA and non-FMA variants in about
0.05 % of arguments; aarch64's is another build again), so the controllers' outputs for given
inputs did too (docs/numerics.md). These are written with operations IEEE 754 defines to the
bit: + - * / and comparisons of doubles, int <-> float conversions, and exact Python integers;
every polynomial is evaluated in one fixed order (no fused multiply-add: CPython has none, the
C build has -ffp-contract=off). The algorithms are fdlibm's (Sun Microsystems, 1993: "Developed
at SunPro, a Sun Microsystems, Inc. business. Permission to use, copy, modify, and distribute
this software is freely granted, provided that this notice is preserved."):

* sin, cos: |x| <= ~pi/4 straight to the kernels (k_sin.c, k_cos.c; degree 13 and 14
  polynomials); |x| < 2^20 pi/2: x - n pi/2 by Cody-Waite with pi/2 in three 33-bit parts
  plus a tail (each n * part exact), both subtractions' rounding errors kept by two-sums;
  larger |x|: Payne-Hanek with exact integers, 192 bits of 2/pi from bit q-1 of |x| = m 2^q,
  the remainder carried as a double-double (y0, y1) into the kernels;
* tanh: s_tanh.c, 1 - 2/(expm1(2|x|) + 2) from 1 to 22, +-1 beyond; below 1 fdlibm's
  -t/(t + 2), t = expm1(-2|x|), here with t a double-double (s_expm1.c's last roundings kept)
  and the quotient corrected with Dekker's exact product.

Accuracy (tests/test_detmath.py, against a 256-bit reference): sin and cos < 0.71 ulp, tanh
< 0.58 ulp; sin and cos within 1 ulp of this machine's glibc, tanh within 2 (glibc's own
errs by 1.9). Special values: sin(+-0) = +-0, cos(0) = 1, tanh(+-0) = +-0, tanh(+-inf) = +-1;
sin and cos of +-inf and every NaN give NaN (no exception: the controllers test their inputs
with ``finite`` first and never pass one). Arguments are floats. Cost: 15-25 times libm's
(docs/numerics.md).
"""

from __future__ import annotations

_hex = float.fromhex

# --- the kernels on [-pi/4, pi/4]: fdlibm k_sin.c, k_cos.c ---------------------------------
S1 = _hex("-0x1.5555555555549p-3")
S2 = _hex("0x1.111111110f8a6p-7")
S3 = _hex("-0x1.a01a019c161d5p-13")
S4 = _hex("0x1.71de357b1fe7dp-19")
S5 = _hex("-0x1.ae5e68a2b9cebp-26")
S6 = _hex("0x1.5d93a5acfd57cp-33")
C1 = _hex("0x1.555555555554cp-5")
C2 = _hex("-0x1.6c16c16c15177p-10")
C3 = _hex("0x1.a01a019cb1590p-16")
C4 = _hex("-0x1.27e4f809c52adp-22")
C5 = _hex("0x1.1ee9ebdb4b1c4p-29")
C6 = _hex("-0x1.8fae9be8838d4p-37")

TINY = _hex("0x1p-27")  # sin x = x, cos x = 1 below (the next term is < 2^-55 relative)
PIO4_LIMIT = _hex("0x1.921fcp-1")  # fdlibm's |x| < ~pi/4 test (high word <= 0x3fe921fb)
MEDIUM_LIMIT = _hex("0x1.921fcp+20")  # ~2^20 pi/2: n < 2^20, so n * PIO2_i is exact
MAX_FINITE = _hex("0x1.fffffffffffffp+1023")


def _ksin(x: float, y: float) -> float:
    """sin(x + y) for |x + y| <= ~pi/4, |y| <= ulp(x)/2 (fdlibm __kernel_sin)."""
    z = x * x
    w = z * z
    r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * S1)


def _kcos(x: float, y: float) -> float:
    """cos(x + y) for |x + y| <= ~pi/4 (fdlibm __kernel_cos)."""
    z = x * x
    w = z * z
    r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


# --- x mod pi/2 -------------------------------------------------------------------------------
INVPIO2 = _hex("0x1.45f306dc9c883p-1")  # 2/pi, rounded
PIO2_1 = _hex("0x1.921fb544p+0")  # the first 33 bits of pi/2
PIO2_2 = _hex("0x1.0b4611a6p-34")  # the next 33
PIO2_3 = _hex("0x1.3198a2ep-69")  # the next 33
PIO2_3T = _hex("0x1.b839a252049c1p-104")  # pi/2 - PIO2_1 - PIO2_2 - PIO2_3, rounded
PIO2_HI = _hex("0x1.921fb54442d18p+0")  # pi/2 as a double-double
PIO2_LO = _hex("0x1.1a62633145c07p-54")

#: the first 1184 bits of the binary fraction of 2/pi (the same 37 words as ap_math.c)
TWO_OVER_PI_BITS = 1184
TWO_OVER_PI = int(
    "a2f9836e4e441529fc2757d1f534ddc0db6295993c439041fe5163abdebbc561b7246e3a424dd2e006492eea"
    "09d1921cfe1deb1cb129a73ee88235f52ebb4484e99c7026b45f7e413991d639835339f49c845f8bbdf9283b"
    "1ff897ffde05980fef2f118b5a0a6d1f6d367ecf27cb09b74f463f669e5fea2d7527bac7ebe5f17b3d0739f7"
    "8a5292ea6bfb5fb11f8d5d0856033046", 16)
WINDOW = 192  # bits of 2/pi used per reduction: enough for any double (see _rem_pio2_large)
SPLIT = 134217729.0  # 2^27 + 1: Veltkamp's split of a double into two 26-bit halves


def _two_prod_err(a: float, b: float, p: float) -> float:
    """a b - p exactly, for p = fl(a b) (Dekker, with Veltkamp's split; no FMA)."""
    c = SPLIT * a
    a_hi = c - (c - a)
    a_lo = a - a_hi
    c = SPLIT * b
    b_hi = c - (c - b)
    b_lo = b - b_hi
    return ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo


def _pow2(k: int) -> float:
    """2^k, exactly (-1022 <= k <= 1023)."""
    return float(1 << k) if k >= 0 else 1.0 / float(1 << -k)


def _rem_pio2_medium(ax: float) -> tuple[int, float, float]:
    """(n mod 4, y0, y1) with ax - n pi/2 = y0 + y1, for pi/4 <~ ax < MEDIUM_LIMIT: Cody-Waite
    with n PIO2_1, n PIO2_2, n PIO2_3 exact and both subtractions' rounding errors kept
    (Knuth's two-sum), so that no branch on the cancellation is needed (fdlibm takes its
    second and third rounds only where it cancels)."""
    n = int(ax * INVPIO2 + 0.5)
    fn = float(n)
    r = ax - fn * PIO2_1  # exact (Sterbenz)
    w = fn * PIO2_2
    s = r - w
    bb = s - r
    e = (r - (s - bb)) + (-w - bb)  # r - w = s + e exactly
    w = fn * PIO2_3
    s2 = s - w
    bb = s2 - s
    e += (s - (s2 - bb)) + (-w - bb)
    tail = e - fn * PIO2_3T
    y0 = s2 + tail
    return n & 3, y0, (s2 - y0) + tail


def _rem_pio2_large(ax: float) -> tuple[int, float, float]:
    """(n mod 4, y0, y1) with ax - n pi/2 = y0 + y1, for finite ax >= MEDIUM_LIMIT.

    ax = m 2^q with 2^52 <= m < 2^53. Bits of 2/pi before bit q-1 contribute multiples of 4
    quarter turns; a window of WINDOW bits from there gives ax 2/pi mod 4 to 2^(55-WINDOW) =
    2^-137 quarter turns, where no double lies closer than about 2^-62 to a multiple of pi/2.
    The product's low WINDOW bits: 2 bits of n, 190 of fraction f (folded to [-1/2, 1/2));
    the top 64 bits of |f| times pi/2 as a double-double (Dekker's exact product)."""
    num, den = ax.as_integer_ratio()
    nb = num.bit_length()
    m = num >> (nb - 53) if nb > 53 else num << (53 - nb)  # exact: num's odd part fits 53 bits
    q = (nb - 53) - (den.bit_length() - 1)
    end = q - 1 + WINDOW - 1  # the last bit of the window, counted from 1 after the point
    tw = (TWO_OVER_PI >> (TWO_OVER_PI_BITS - end)) & ((1 << WINDOW) - 1)
    p = (m * tw) & ((1 << WINDOW) - 1)
    n = p >> (WINDOW - 2)
    f = p & ((1 << (WINDOW - 2)) - 1)
    neg = f >> (WINDOW - 3) != 0  # fraction >= 1/2: the next n, a negative remainder
    if neg:
        n += 1
        f = (1 << (WINDOW - 2)) - f
    if f == 0:
        return n & 3, 0.0, 0.0
    length = f.bit_length()
    g = (f << 64) >> length  # the top 64 bits of f, its leading 1 at bit 63
    a = float(g >> 11) * _hex("0x1p-53")  # g 2^-64 = a + b, both exact
    b = float(g & 0x7FF) * _hex("0x1p-64")
    hi = a * PIO2_HI
    lo = _two_prod_err(a, PIO2_HI, hi) + (a * PIO2_LO + b * PIO2_HI)
    y0 = hi + lo
    y1 = lo - (y0 - hi)
    scale = _pow2(length - (WINDOW - 2))
    y0 *= scale
    y1 *= scale
    return (n & 3, -y0, -y1) if neg else (n & 3, y0, y1)


def _rem_pio2(ax: float) -> tuple[int, float, float]:
    return _rem_pio2_medium(ax) if ax < MEDIUM_LIMIT else _rem_pio2_large(ax)


def _sin_cos_reduced(ax: float, q: int) -> float:
    """sin(ax) for q = 0, cos(ax) = sin(ax + pi/2) for q = 1, for finite ax >~ pi/4: with
    ax - n pi/2 = y0 + y1, the kernel of quadrant (n + q) mod 4."""
    n, y0, y1 = _rem_pio2(ax)
    n = (n + q) & 3
    if n == 0:
        return _ksin(y0, y1)
    if n == 1:
        return _kcos(y0, y1)
    if n == 2:
        return -_ksin(y0, y1)
    return -_kcos(y0, y1)


def sin(x: float) -> float:
    """sin(x), < 1 ulp, the same bits everywhere (NaN for +-inf and NaN)."""
    ax = abs(x)
    if ax < PIO4_LIMIT:
        if ax < TINY:
            return x
        z = x * x
        w = z * z
        r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
        return x + z * x * (S1 + z * r)
    if not ax <= MAX_FINITE:
        return x * 0.0  # NaN
    s = _sin_cos_reduced(ax, 0)
    return s if x > 0.0 else -s


def cos(x: float) -> float:
    """cos(x), < 1 ulp, the same bits everywhere (NaN for +-inf and NaN)."""
    ax = abs(x)
    if ax < PIO4_LIMIT:
        if ax < TINY:
            return 1.0
        return _kcos(x, 0.0)
    if not ax <= MAX_FINITE:
        return x * 0.0  # NaN
    return _sin_cos_reduced(ax, 1)


# --- tanh, through expm1: fdlibm s_tanh.c, s_expm1.c ------------------------------------------
LN2_HI = _hex("0x1.62e42feep-1")  # ln 2 in 32 bits (k LN2_HI exact for |k| < 2^21)
LN2_LO = _hex("0x1.a39ef35793c76p-33")
INVLN2 = _hex("0x1.71547652b82fep+0")
Q1 = _hex("-0x1.11111111110f4p-5")
Q2 = _hex("0x1.a01a019fe5585p-10")
Q3 = _hex("-0x1.4ce199eaadbb7p-14")
Q4 = _hex("0x1.0cfca86e65239p-18")
Q5 = _hex("-0x1.afdb76e09c32dp-23")
HALF_LN2 = _hex("0x1.62e43p-2")  # fdlibm's high-word bounds, as doubles: |x| > 0.5 ln 2
ONE_HALF_LN2 = _hex("0x1.0a2b2p+0")  # |x| < 1.5 ln 2
TINY_EXPM1 = _hex("0x1p-54")
TINY_TANH = _hex("0x1p-28")


def _expm1_poly(x: float) -> tuple[float, float]:
    """(hxs, e) of fdlibm's expm1 for |x| <= ~0.35: e^x - 1 = x - (x e - hxs)."""
    hfx = 0.5 * x
    hxs = x * hfx
    r1 = 1.0 + hxs * (Q1 + hxs * (Q2 + hxs * (Q3 + hxs * (Q4 + hxs * Q5))))
    t = 3.0 - r1 * hfx
    return hxs, hxs * ((r1 - t) / (6.0 - x * t))


def _expm1_reduce(x: float, ax: float) -> tuple[int, float, float]:
    """(k, r, c) with x = k ln 2 + r + c, for |x| >= 0.5 ln 2 (fdlibm)."""
    if ax < ONE_HALF_LN2:
        if x > 0.0:
            hi, lo, k = x - LN2_HI, LN2_LO, 1
        else:
            hi, lo, k = x + LN2_HI, -LN2_LO, -1
    else:
        k = int(INVLN2 * x + (0.5 if x > 0.0 else -0.5))  # truncation, as C's cast
        t = float(k)
        hi = x - t * LN2_HI  # exact
        lo = t * LN2_LO
    r = hi - lo
    return k, r, (hi - r) - lo


def _expm1(x: float) -> float:
    """e^x - 1 for finite |x| < 700, < 1 ulp (fdlibm's expm1 without its overflow and
    x < -56 ln 2 shortcuts; tanh calls it on [2, 44])."""
    ax = abs(x)
    if ax < HALF_LN2:
        if ax < TINY_EXPM1:
            return x
        hxs, e = _expm1_poly(x)
        return x - (x * e - hxs)
    k, x, c = _expm1_reduce(x, ax)
    hxs, e = _expm1_poly(x)
    e = x * (e - c) - c
    e -= hxs  # e^x - 1 = 2^k (1 + x - e) - 1 from here
    if k == -1:
        return 0.5 * (x - e) - 0.5
    if k == 1:
        if x < -0.25:
            return -2.0 * (e - (x + 0.5))
        return 1.0 + 2.0 * (x - e)
    if k <= -2 or k > 56:
        y = 1.0 - (e - x)
        return y * _pow2(k) - 1.0
    p = _pow2(k)  # 2 <= k <= 56: p and 1 / p exact
    if k < 20:
        y = (1.0 - 1.0 / p) - (e - x)
    else:
        y = x - (e + 1.0 / p)
        y += 1.0
    return y * p


def _expm1_dd(x: float) -> tuple[float, float]:
    """e^x - 1 = hi + lo (|lo| <= ulp(hi)/2) to about 2^-58 relative, for -2 <= x <= -2^-27
    (tanh below 1): fdlibm's reduction and polynomial, e^r = 1 + r + r^2/2 - e1, the terms
    summed with hxs = r^2/2 exact (Dekker) and every large sum's rounding error kept."""
    if x > -HALF_LN2:  # k = 0: x + hxs - x e
        hxs, e = _expm1_poly(x)
        hi = x + hxs
        lo = (((x - hi) + hxs) + _two_prod_err(x, 0.5 * x, hxs)) - x * e
    else:
        k, x, c = _expm1_reduce(x, -x)
        hxs, e = _expm1_poly(x)
        e1 = x * (e - c) - c
        ehxs = _two_prod_err(x, 0.5 * x, hxs)
        if k == -1:  # -0.5 + (x + hxs - e1) / 2
            a = 0.5 * x
            hi = a - 0.5
            lo = (-0.5 - hi) + a
            b = 0.5 * hxs
            h2 = hi + b
            lo += ((hi - h2) + b) + 0.5 * ehxs - 0.5 * e1
            hi = h2
        else:  # k = -2 or -3: 2^k (1 + x + hxs - e1) - 1
            hi = 1.0 + x
            lo = (1.0 - hi) + x
            h2 = hi + hxs
            lo += ((hi - h2) + hxs) + ehxs - e1
            s = 0.25 if k == -2 else 0.125  # x > -2: k >= -3
            ys = h2 * s
            hi = ys - 1.0
            lo = ((-1.0 - hi) + ys) + lo * s
    h = hi + lo
    return h, lo - (h - hi)


def tanh(x: float) -> float:
    """tanh(x), < 1 ulp, the same bits everywhere; +-1 from |x| >= 22 (and at +-inf)."""
    ax = abs(x)
    if ax >= 22.0:
        return 1.0 if x > 0.0 else -1.0
    if not ax < 22.0:
        return x + x  # NaN
    if ax < TINY_TANH:
        return x
    if ax >= 1.0:  # fdlibm: 1 - 2 / (e^(2|x|) + 1)
        z = 1.0 - 2.0 / (_expm1(2.0 * ax) + 2.0)
    else:  # -t / (t + 2), t = e^(-2|x|) - 1, in double-double (fdlibm's rounds it thrice)
        th, tl = _expm1_dd(-2.0 * ax)
        d = th + 2.0
        dl = ((2.0 - d) + th) + tl
        z = -th / d
        p = z * d
        z += ((((-th - p) - _two_prod_err(z, d, p)) - tl) - z * dl) / d
    return z if x > 0.0 else -z
