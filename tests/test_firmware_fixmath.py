"""Q16.16 arithmetic of the fixed build (firmware_c/src/ap_fix.[ch]) against exact references:
products and quotients against rational arithmetic (round to nearest, ties away from zero,
saturated), the accumulator, and the stated error bounds of sin, cos and tanh (<= 0.51 LSB
against the exact function of the represented input; firmware_c/tests/test_fix.c checks every
LSB on +-8 pi, this the whole range by sampling and by hypothesis)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hil import cbinding as cb

LSB = 2.0**-16
MAX = 2**31 - 1
BOUND_LSB = 0.51
raw = st.integers(-MAX, MAX)


@pytest.fixture(scope="module")
def lib():
    return cb.load("c-fixed").lib


def _round_away(q: Fraction) -> int:
    n = math.floor(abs(q) + Fraction(1, 2))
    return n if q >= 0 else -n


def _sat(n: int) -> int:
    return max(-MAX, min(MAX, n))


@settings(max_examples=500, deadline=None)
@given(raw, raw)
def test_mul_is_the_exact_product_rounded_and_saturated(a, b):
    lib = cb.load("c-fixed").lib
    assert lib.ap_fix_mul(a, b) == _sat(_round_away(Fraction(a * b, 65536)))


@settings(max_examples=500, deadline=None)
@given(raw, raw)
def test_div_is_the_exact_quotient_rounded_and_saturated(a, b):
    lib = cb.load("c-fixed").lib
    if b == 0:
        assert lib.ap_fix_div(a, b) == (MAX if a > 0 else -MAX if a < 0 else 0)
    else:
        assert lib.ap_fix_div(a, b) == _sat(_round_away(Fraction(a * 65536, b)))


@settings(max_examples=300, deadline=None)
@given(raw, raw)
def test_add_sub_saturate(a, b):
    lib = cb.load("c-fixed").lib
    assert lib.ap_fix_add(a, b) == _sat(a + b)
    assert lib.ap_fix_sub(a, b) == _sat(a - b)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(raw, raw), min_size=1, max_size=50))
def test_the_accumulator_is_exact(pairs):
    lib = cb.load("c-fixed").lib
    acc = 0
    for a, b in pairs:
        acc = lib.ap_fix_acc_mac(acc, a, b)
    exact = sum(a * b for a, b in pairs)
    if abs(exact) < 2**63 - 1 and all(abs(sum(x * y for x, y in pairs[:i])) < 2**63 - 2**62
                                      for i in range(len(pairs) + 1)):
        assert acc == exact
        assert lib.ap_fix_acc_value(acc) == _sat(_round_away(Fraction(exact, 65536)))


def _errors_lsb(fn, exact, xs: np.ndarray) -> np.ndarray:
    got = np.array([fn(int(x)) for x in xs], dtype=float) * LSB
    return np.abs(got - exact(xs * LSB)) / LSB


@pytest.mark.parametrize(("name", "exact"), [("sin", np.sin), ("cos", np.cos),
                                              ("tanh", np.tanh)])
def test_function_error_bound_over_the_whole_range(lib, name, exact):
    rng = np.random.default_rng(20170614)
    xs = np.concatenate([rng.integers(-MAX, MAX, 60_000),  # the whole range
                         rng.integers(-8 * 65536, 8 * 65536, 60_000),  # where the laws live
                         np.arange(-2000, 2001), [-MAX, MAX]])
    err = _errors_lsb(getattr(lib, f"ap_fix_{name}"), exact, xs)
    assert err.max() <= BOUND_LSB, (name, int(xs[err.argmax()]), err.max())
    assert err.max() >= 0.45  # negative control: the final rounding is visible, ~0.5 LSB


@settings(max_examples=300, deadline=None)
@given(raw)
def test_sin_cos_tanh_bounds_and_symmetry(x):
    lib = cb.load("c-fixed").lib
    xd = x * LSB
    assert abs(lib.ap_fix_sin(x) * LSB - math.sin(xd)) <= BOUND_LSB * LSB
    assert abs(lib.ap_fix_cos(x) * LSB - math.cos(xd)) <= BOUND_LSB * LSB
    assert abs(lib.ap_fix_tanh(x) * LSB - math.tanh(xd)) <= BOUND_LSB * LSB
    assert lib.ap_fix_sin(-x) == -lib.ap_fix_sin(x)
    assert lib.ap_fix_cos(-x) == lib.ap_fix_cos(x)
    assert lib.ap_fix_tanh(-x) == -lib.ap_fix_tanh(x)
    assert -65536 <= lib.ap_fix_tanh(x) <= 65536


def test_exact_points_and_saturation(lib):
    assert lib.ap_fix_sin(0) == 0 and lib.ap_fix_cos(0) == 65536 and lib.ap_fix_tanh(0) == 0
    assert lib.ap_fix_tanh(MAX) == 65536 and lib.ap_fix_tanh(-MAX) == -65536
    assert lib.ap_fix_tanh(int(6.5 * 65536)) == 65536  # 1 - tanh(6.5) < 0.5 LSB
    assert lib.ap_fix_mul(300 * 65536, 300 * 65536) == MAX
    assert lib.ap_fix_neg(-MAX) == MAX and lib.ap_fix_abs(-2**31) == MAX


def test_the_nan_sentinel_is_outside_the_arithmetic(lib):
    """AP_FIX_NAN (INT32_MIN) marks a non-finite input; no operation produces it."""
    nan = -2**31
    assert lib.ap_host_from_double(math.nan) == nan
    assert lib.ap_host_from_double(-math.inf) == nan and lib.ap_host_from_double(-1e300) == -MAX
    for a, b in ((-MAX, -MAX), (-MAX, MAX), (MAX, -MAX), (-MAX, 1)):
        for op in (lib.ap_fix_add, lib.ap_fix_sub, lib.ap_fix_mul, lib.ap_fix_div):
            assert op(a, b) != nan
