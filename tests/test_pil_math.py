"""The powers of two in tanh's expm1 that the PIL float budget (issue 10) took out of the
per-tick path, in the Python mirror autopilot/controllers/detmath.py (the C double build gives
the same bits: tests/test_detmath.py; the float build's FMA and its tanh limit 9.25 are
firmware_c/tests/test_math.c, every float of 0.5 <= |x| < 1):

* ``_expm1_dd``'s k = -2/-3 branch multiplies by 0.25 or 0.125 where it took ``_pow2(k)``: the
  same number wherever that branch runs, since k is -2 or -3 there for every argument tanh
  gives it (x = -2|t| with |t| < 1: a dense sweep, both ends and random doubles);
* ``_expm1`` from k = 2 to 56 takes ``p = _pow2(k)`` once and ``1 / p`` for ``_pow2(-k)``: an
  exact power of two, so the same bits; y p is then y 2^k as before.
"""

from __future__ import annotations

import math
import random

from autopilot.controllers import detmath as dm


def _dd_branch_ks(xs) -> set[int]:
    """k of every x in expm1_dd's reduced branch (x <= -0.5 ln 2)."""
    return {dm._expm1_reduce(x, -x)[0] for x in xs if not x > -dm.HALF_LN2}


def test_expm1_dd_reduced_branch_has_k_minus_1_2_or_3_only():
    rnd = random.Random(7)
    n = 200_000
    sweep = [-dm.HALF_LN2 - (2.0 - dm.HALF_LN2) * i / n for i in range(n + 1)]
    ends = [-2.0, -1.9999999999999998, -dm.ONE_HALF_LN2, -dm.HALF_LN2,
            -dm.ONE_HALF_LN2 * (1 + 2 ** -52), -dm.ONE_HALF_LN2 * (1 - 2 ** -52)]
    # tanh's own arguments: -2 |t| for the float grid of |t| in [0.5, 1) and random doubles
    grid = [-2.0 * (0.5 + i * 2.0 ** -24) for i in range(0, 2 ** 23, 97)]
    rand = [-2.0 * rnd.uniform(0.17, 1.0) for _ in range(100_000)]
    ks = _dd_branch_ks(sweep + ends + grid + rand)
    assert ks == {-1, -2, -3}, ks  # -1 has its own branch; the rest is -2 or -3
    assert dm._pow2(-2) == 0.25 and dm._pow2(-3) == 0.125
    # the branch is reached: tanh at |x| in [0.7, 1) goes through k = -2 and -3
    assert {dm._expm1_reduce(-2 * t, 2 * t)[0] for t in (0.7, 0.8, 0.9, 0.99)} == {-2, -3}


def test_expm1_one_power_of_two_is_the_two_it_replaced():
    for k in range(2, 57):
        p = dm._pow2(k)
        assert 1.0 / p == dm._pow2(-k) and p == 2.0 ** k
    rnd = random.Random(11)
    # tanh's expm1 arguments, 2|x| for 1 <= |x| < 22: both sides of k = 20 and k > 56
    xs = [rnd.uniform(2.0, 44.0) for _ in range(20_000)] + [2.0, 13.8, 13.9, 38.8, 38.9, 44.0]
    ks = set()
    for x in xs:
        ks.add(dm._expm1_reduce(x, x)[0])
        assert abs(dm._expm1(x) - math.expm1(x)) <= math.ulp(math.expm1(x))
    assert min(ks) == 3 and max(ks) == 63 and {19, 20, 56, 57} <= ks
