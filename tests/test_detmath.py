"""autopilot/controllers/detmath.py and its C twin firmware_c/src/ap_math.c: sin, cos and tanh
from + - * / alone.

* constants: pi/2 in parts, 2/pi's bits and ln 2's parts recomputed from Machin's formula and
  decimal's ln, in Python and in the C source;
* accuracy against a 256-bit integer reference: sin, cos, tanh < 1 ulp (max printed), at
  random arguments in every range, the doubles nearest multiples of pi/2 and the double
  closest to one (Payne-Hanek's worst case);
* against this machine's libm on a dense sweep and random arguments: sin, cos within 1 ulp;
  tanh within 2, and wherever it is more than 1 ulp from libm it is the closer to the truth
  (glibc's tanh errs by up to 1.9 ulp here, ours by 0.54);
* special values and the controllers' contract (they pass finite values only);
* the C double build gives the same bits as Python (random doubles of every exponent,
  random bit patterns, specials), and the autopilot calls no libm function at run time.
"""

from __future__ import annotations

import ast
import math
import random
import re
import struct
from decimal import Context, Decimal
from fractions import Fraction
from pathlib import Path

from autopilot.controllers import detmath as dm

ROOT = Path(__file__).resolve().parents[1]
C_SOURCE = ROOT / "firmware_c" / "src" / "ap_math.c"

# --- the reference: fixed point with 256 bits, pi from Machin's formula ----------------------
FB = 256
PI_BITS = 1400  # x 2/pi mod 4 for x < 2^1024 needs ~1024 + 130 bits of pi


def _arctan_inv(n: int, bits: int) -> int:
    """arctan(1/n) 2^bits."""
    one = 1 << (bits + 20)
    total, term, k, sign = 0, one // n, 1, 1
    while term:
        total += sign * (term // k)
        term //= n * n
        k, sign = k + 2, -sign
    return total >> 20


PI = 4 * (4 * _arctan_inv(5, PI_BITS) - _arctan_inv(239, PI_BITS))  # pi 2^PI_BITS
HALF_PI = PI // 2


def _fixed_sin_cos(r: int) -> tuple[int, int]:
    """sin and cos of r 2^-FB, |r| <= ~pi/4, in 2^-FB (Taylor)."""
    one = 1 << FB
    r2 = r * r >> FB
    s, t, k = r, r, 1
    while t:
        t = -t * r2 // ((2 * k) * (2 * k + 1)) >> FB
        s, k = s + t, k + 1
    c, t, k = one, one, 1
    while t:
        t = -t * r2 // ((2 * k - 1) * (2 * k)) >> FB
        c, k = c + t, k + 1
    return s, c


def ref_sin_cos(x: float) -> tuple[Fraction, Fraction]:
    fx = Fraction(x)
    if abs(x) < 2.0**-30:
        return fx - fx**3 / 6 + fx**5 / 120, 1 - fx**2 / 2 + fx**4 / 24
    xs = fx.numerator * (1 << PI_BITS) // fx.denominator  # exact: the denominator is 2^k
    n = (2 * xs + HALF_PI) // (2 * HALF_PI)
    r = (xs - n * HALF_PI) >> (PI_BITS - FB)
    s, c = _fixed_sin_cos(r)
    s, c = Fraction(s, 1 << FB), Fraction(c, 1 << FB)
    return ((s, c), (c, -s), (-s, -c), (-c, s))[n % 4]


def _fixed_exp_neg(y: Fraction) -> int:
    """e^-y 2^-FB for 0 <= y <= 50: Taylor at y / 2^8, squared 8 times."""
    one = 1 << FB
    z = -(y.numerator << FB) // (y.denominator << 8)
    e, t, k = one, one, 1
    while t:
        t = t * z // k >> FB
        e, k = e + t, k + 1
    for _ in range(8):
        e = e * e >> FB
    return e


def ref_tanh(x: float) -> Fraction:
    fx = Fraction(x)
    if abs(x) < 2.0**-30:
        return fx - fx**3 / 3 + 2 * fx**5 / 15
    if abs(x) > 40.0:
        return Fraction(1 if x > 0 else -1)
    e = _fixed_exp_neg(2 * abs(fx))
    t = Fraction((1 << FB) - e, (1 << FB) + e)
    return t if x > 0 else -t


def ulp_error(got: float, exact: Fraction) -> float:
    """|got - exact| in ulps of the binade of |exact|."""
    if exact == 0:
        return 0.0 if got == 0.0 else math.inf
    m, e = math.frexp(float(abs(exact)))
    if m == 0.5 and Fraction(float(abs(exact))) > abs(exact):  # rounded up to 2^e
        e -= 1
    return float(abs(Fraction(got) - exact) / Fraction(2) ** (max(e, -1021) - 53))


def _sample(rng: random.Random, n: int) -> dict[str, list[float]]:
    return {
        "|x| < pi/4": [rng.uniform(-0.785, 0.785) for _ in range(n)],
        "|x| < 8": [rng.uniform(-8.0, 8.0) for _ in range(n)],
        "|x| < 2^20 pi/2": [rng.uniform(-1.6e6, 1.6e6) for _ in range(n)],
        "large": [math.ldexp(rng.uniform(0.5, 1.0), rng.randint(21, 1024)) * rng.choice((-1, 1))
                  for _ in range(n)],
        "tiny": [math.ldexp(rng.uniform(0.5, 1.0), rng.randint(-1074, -20)) for _ in range(n)],
    }


# --- constants -------------------------------------------------------------------------------

def _trunc(value: int, bits_from: int, bits: int) -> Fraction:
    """pi/2's binary digits from 2^-bits_from to 2^-(bits_from + bits - 1), as a Fraction."""
    v = value >> (PI_BITS - bits_from - bits + 1)
    return Fraction(v & ((1 << bits) - 1), 1 << (bits_from + bits - 1))


def test_the_constants_are_pi_over_2_two_over_pi_and_ln2():
    pio2 = Fraction(HALF_PI, 1 << PI_BITS)
    p1 = Fraction(HALF_PI >> (PI_BITS - 32), 1 << 32)  # 1 + 32 bits
    p2 = Fraction((HALF_PI >> (PI_BITS - 65)) & ((1 << 33) - 1), 1 << 65)
    p3 = Fraction((HALF_PI >> (PI_BITS - 98)) & ((1 << 33) - 1), 1 << 98)
    assert Fraction(dm.PIO2_1) == p1 and Fraction(dm.PIO2_2) == p2 and Fraction(dm.PIO2_3) == p3
    assert dm.PIO2_3T == float(pio2 - p1 - p2 - p3)
    assert dm.PIO2_HI == float(pio2) and dm.PIO2_LO == float(pio2 - Fraction(dm.PIO2_HI))
    assert dm.INVPIO2 == float(1 / pio2)
    two_over_pi = (1 << (2 * PI_BITS)) // HALF_PI  # 2/pi 2^PI_BITS
    assert dm.TWO_OVER_PI == two_over_pi >> (PI_BITS - dm.TWO_OVER_PI_BITS)
    ln2 = Fraction(Decimal(2).ln(Context(prec=60)))
    hi = Fraction(math.floor(ln2 * 2**32), 2**32)
    assert Fraction(dm.LN2_HI) == hi and dm.LN2_LO == float(ln2 - hi)
    assert dm.INVLN2 == float(1 / ln2)


def _c_double_constants() -> dict[str, float]:
    text = C_SOURCE.read_text(encoding="utf-8")
    block = text[text.index("#if defined(AP_SCALAR_DOUBLE)\ntypedef"):text.index("#else")]
    return {name: float.fromhex(value.strip("()"))
            for name, value in re.findall(r"^#define K_(\w+) \(?(-?0x[0-9a-f.p+-]+)\)?",
                                          block, flags=re.M)}


def test_the_c_source_has_the_same_constants_and_table():
    c = _c_double_constants()
    for name in ("S1", "S2", "S3", "S4", "S5", "S6", "C1", "C2", "C3", "C4", "C5", "C6",
                 "INVPIO2", "PIO2_1", "PIO2_2", "PIO2_3", "PIO2_3T", "PIO2_HI", "PIO2_LO",
                 "LN2_HI", "LN2_LO", "INVLN2", "Q1", "Q2", "Q3", "Q4", "Q5", "HALF_LN2",
                 "ONE_HALF_LN2", "PIO4_LIMIT", "MEDIUM_LIMIT"):
        assert c[name] == getattr(dm, name), name
    words = re.findall(r"0x([0-9A-F]{8})U", C_SOURCE.read_text(encoding="utf-8"))
    table = "".join(words[2:2 + dm.TWO_OVER_PI_BITS // 32]).lower()
    assert words[:2] == ["00000000", "00000000"]
    assert int(table, 16) == dm.TWO_OVER_PI


# --- accuracy --------------------------------------------------------------------------------

def test_sin_and_cos_are_within_one_ulp_of_the_truth():
    rng = random.Random(11)
    worst = {}
    for label, xs in _sample(rng, 600).items():
        for x in xs:
            s, c = ref_sin_cos(x)
            for name, f, exact in (("sin", dm.sin, s), ("cos", dm.cos, c)):
                worst[name, label] = max(worst.get((name, label), 0.0), ulp_error(f(x), exact))
    print({k: f"{v:.3f}" for k, v in worst.items()})
    assert max(worst.values()) < 1.0


def test_near_multiples_of_pi_over_2_and_the_hardest_double():
    """Where x - n pi/2 cancels most: the doubles nearest k pi/2, and 6381956970095103 2^797,
    the double nearest a multiple of pi/2 (Muller, Elementary Functions, 11.3)."""
    xs = [float(Fraction(k * HALF_PI, 1 << PI_BITS)) for k in range(1, 3001)]
    rng = random.Random(12)
    xs += [float(Fraction(rng.randrange(1 << 20, 1 << 60) * HALF_PI, 1 << PI_BITS))
           for _ in range(300)]
    xs.append(math.ldexp(6381956970095103.0, 797))
    worst = 0.0
    for x in xs:
        s, c = ref_sin_cos(x)
        worst = max(worst, ulp_error(dm.sin(x), s), ulp_error(dm.cos(x), c))
    print(f"max {worst:.3f} ulp over {len(xs)} near-multiples")
    assert worst < 1.0


def test_tanh_is_within_one_ulp_of_the_truth():
    rng = random.Random(13)
    xs = ([rng.uniform(-1.0, 1.0) for _ in range(3000)] + [rng.uniform(-25.0, 25.0)
                                                           for _ in range(2000)]
          + [math.ldexp(rng.uniform(0.5, 1.0), rng.randint(-40, 0)) for _ in range(1000)])
    worst = max(ulp_error(dm.tanh(x), ref_tanh(x)) for x in xs)
    print(f"tanh max {worst:.3f} ulp")
    assert worst < 1.0


def _ulps_from(a: float, b: float) -> int:
    """How many doubles lie between a and b (0 when equal)."""
    def key(v: float) -> int:
        i = struct.unpack("<q", struct.pack("<d", v))[0]
        return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)
    return abs(key(a) - key(b))


def test_against_this_machines_libm_on_a_dense_sweep_and_random_arguments():
    rng = random.Random(14)
    sweep = [-8.0 + 16.0 * i / 200000 for i in range(200001)]
    xs = sweep + [rng.uniform(-1e6, 1e6) for _ in range(50000)]
    for name, mine, libm in (("sin", dm.sin, math.sin), ("cos", dm.cos, math.cos)):
        far = [x for x in xs if _ulps_from(mine(x), libm(x)) > 1]
        assert far == [], (name, far[:5])
    tx = sweep + [rng.uniform(-25.0, 25.0) for _ in range(50000)]
    gaps = [(x, _ulps_from(dm.tanh(x), math.tanh(x))) for x in tx]
    assert max(g for _, g in gaps) <= 2
    for x, g in gaps:
        if g == 2:  # libm is the one that is off
            exact = ref_tanh(x)
            assert ulp_error(dm.tanh(x), exact) < ulp_error(math.tanh(x), exact), x
    print(f"tanh: {sum(g == 2 for _, g in gaps)} of {len(tx)} two ulps from libm, ours closer")


def test_special_values():
    assert math.copysign(1.0, dm.sin(0.0)) == 1.0 and math.copysign(1.0, dm.sin(-0.0)) == -1.0
    assert dm.cos(0.0) == dm.cos(-0.0) == 1.0
    assert dm.sin(math.pi / 2) == 1.0 and dm.sin(-math.pi / 2) == -1.0
    assert dm.cos(math.pi / 2) == math.cos(math.pi / 2) == 6.123233995736766e-17
    assert dm.sin(math.pi) == math.sin(math.pi) and dm.cos(math.pi) == -1.0
    assert dm.sin(1e-300) == 1e-300 and dm.cos(1e-300) == 1.0
    assert dm.tanh(0.0) == 0.0 and math.copysign(1.0, dm.tanh(-0.0)) == -1.0
    assert dm.tanh(22.0) == 1.0 and dm.tanh(-1e300) == -1.0
    assert dm.tanh(math.inf) == 1.0 and dm.tanh(-math.inf) == -1.0
    for f in (dm.sin, dm.cos, dm.tanh):
        assert math.isnan(f(math.nan))
    for f in (dm.sin, dm.cos):  # no exception, unlike math.sin(inf)
        assert math.isnan(f(math.inf)) and math.isnan(f(-math.inf))


def test_expm1_against_libm():
    """The private expm1 (fdlibm's) on the range tanh uses and beyond, within 1 ulp."""
    rng = random.Random(15)
    xs = [rng.uniform(-40.0, 44.0) for _ in range(50000)] + [rng.uniform(-1, 1)
                                                             for _ in range(50000)]
    assert max(_ulps_from(dm._expm1(x), math.expm1(x)) for x in xs) <= 1


# --- the C twin ------------------------------------------------------------------------------

def _c_arguments() -> list[float]:
    rng = random.Random(16)
    xs = [x for group in _sample(rng, 20000).values() for x in group]
    xs += [struct.unpack("<d", struct.pack("<Q", rng.getrandbits(64)))[0] for _ in range(50000)]
    xs += [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, 1.7976931348623157e308,
           math.pi / 2, math.pi, 22.0, -22.0, 1.0, -1.0, dm.PIO4_LIMIT, dm.MEDIUM_LIMIT,
           math.ldexp(6381956970095103.0, 797)]
    xs += [rng.uniform(-2.0, 2.0) * 1e-9 for _ in range(5000)]
    return xs


def _same(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return struct.pack("<d", a) == struct.pack("<d", b)


def test_the_c_double_build_gives_the_same_bits():
    from hil import cbinding as c_binding

    lib = c_binding.load("c-double").lib
    xs = _c_arguments()
    for name, py, c in (("sin", dm.sin, lib.ap_math_sin), ("cos", dm.cos, lib.ap_math_cos),
                        ("tanh", dm.tanh, lib.ap_math_tanh)):
        differ = [x for x in xs if not _same(py(x), c(x))]
        assert differ == [], (name, len(differ), differ[:5])
    print(f"{len(xs)} arguments, sin, cos and tanh bit for bit")


def test_the_c_double_fmod_is_libms():
    """C's fmod (ap_math_fmod, exact) is what Python's float % uses."""
    from hil import cbinding as c_binding

    lib = c_binding.load("c-double").lib
    rng = random.Random(17)
    pairs = [(rng.uniform(-100.0, 100.0), 2.0 * math.pi) for _ in range(20000)]
    pairs += [(math.ldexp(rng.uniform(-1, 1), rng.randint(-1074, 1023)),
               math.ldexp(rng.uniform(-1, 1), rng.randint(-1074, 60))) for _ in range(20000)]
    pairs = [(a, m) for a, m in pairs if m != 0.0]  # math.fmod raises there; C gives NaN
    assert all(_same(lib.ap_math_fmod(a, m), math.fmod(a, m)) for a, m in pairs)
    assert math.isnan(lib.ap_math_fmod(1.0, 0.0)) and math.isnan(lib.ap_math_fmod(math.inf, 1.0))
    assert lib.ap_math_fmod(-7.0, math.inf) == -7.0


# --- the autopilot calls no libm at run time ---------------------------------------------------

LIBM_NAMES = {"sin", "cos", "tan", "tanh", "sinh", "cosh", "asin", "acos", "atan", "atan2",
              "exp", "expm1", "exp2", "log", "log1p", "log2", "log10", "pow", "hypot", "erf",
              "erfc", "gamma", "lgamma", "cbrt", "arcsin", "arccos", "arctan", "arctan2",
              "power", "float_power", "arctanh", "arcsinh"}


def test_the_autopilot_calls_no_libm_function():
    """math.* and numpy's transcendental functions are not used anywhere in autopilot/ (the
    design uses exact arithmetic, the controllers detmath); ``**`` of floats would be pow."""
    found = []
    for path in sorted((ROOT / "autopilot").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and node.attr in LIBM_NAMES
                    and isinstance(node.value, ast.Name)
                    and node.value.id in ("math", "np", "numpy", "cmath")):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value.id}.{node.attr}")
            if isinstance(node, ast.ImportFrom) and node.module in ("math", "numpy", "cmath"):
                found += [f"{path.relative_to(ROOT)}:{node.lineno} from {node.module} import "
                          f"{a.name}" for a in node.names if a.name in LIBM_NAMES]
    assert found == []
