"""The C line-of-sight guidance (firmware_c/src/ap_guidance.c) against autopilot/guidance.py:
a recorded sequence of positions (a square of four waypoints flown by a vehicle that turns
towards the Python guidance's heading, with non-finite inputs and jumps mixed in) replayed
through both; the double build gives the same bits on every output and state, the float build
the same legs and reached events with headings within 1e-4 rad."""

from __future__ import annotations

import math
import random

import pytest

from autopilot import guidance as G
from hil import cbinding as c_binding

SQUARE = [(30.0, 0.0, 5.0), (30.0, 30.0, 5.0), (0.0, 30.0, 6.5), (0.0, 0.0, 5.0)]


#: hold times and acceptance radii per corner (NAV_WAYPOINT param1, param2; 0: WP_RADIUS)
HOLDS, RADII = [0.0, 6.0, 0.0, 2.5], [0.0, 4.0, 0.0, 1.0]


def square(holds: bool = False) -> G.GuidanceParams:
    if holds:
        return G.params_for(8.0, 2.0, SQUARE, HOLDS, RADII)
    return G.params_for(8.0, 2.0, SQUARE)


def recorded(n: int = 12000, dt: float = 0.01, holds: bool = False) -> list[tuple[float, float]]:
    """Positions of a vehicle at 1.5 m/s whose heading follows the Python guidance's psi_d
    with a 1 s lag, then perturbed (cross-track offsets, NaN, inf, a jump back)."""
    p = square(holds)
    st = G.init(p)
    x = y = psi = 0.0
    out = []
    for _ in range(n):
        o = G.step(p, st, G.GuidanceInput(x, y), dt)
        err = (o.psi_d - psi + math.pi) % (2 * math.pi) - math.pi
        psi += err * dt
        x += 1.5 * math.cos(psi) * dt
        y += 1.5 * math.sin(psi) * dt
        out.append((x, y))
    r = random.Random(3)
    for i in r.sample(range(n), 200):
        out[i] = (out[i][0] + r.uniform(-5, 5), out[i][1] + r.uniform(-5, 5))
    for i in r.sample(range(n), 20):
        out[i] = (r.choice([math.nan, math.inf, -math.inf]), out[i][1])
    out[n // 2: n // 2] = [(15.0, -40.0)] * 50 + [(-1e6, 1e6), (1e-300, -1e-300)]
    return out


def c_params(ffi, p: G.GuidanceParams):
    cp = ffi.new("ap_guidance_params_t *")
    cp.lookahead_m, cp.radius_m, cp.n_wp = p.lookahead_m, p.radius_m, p.n_wp
    for i in range(p.n_wp):
        cp.wp_x[i], cp.wp_y[i], cp.wp_z[i] = p.wp_x[i], p.wp_y[i], p.wp_z[i]
        if p.wp_hold_s:
            cp.wp_hold_s[i], cp.wp_radius_m[i] = p.wp_hold_s[i], p.wp_radius_m[i]
    return cp


def replay(variant: str, seq, holds: bool = False):
    mod = c_binding.load(variant)
    ffi, lib = mod.ffi, mod.lib
    p = square(holds)
    cp = c_params(ffi, p)
    assert lib.ap_guidance_params_valid(cp)
    cst, cin, cout = (ffi.new("ap_guidance_state_t *"), ffi.new("ap_guidance_input_t *"),
                      ffi.new("ap_guidance_output_t *"))
    lib.ap_guidance_init(cp, cst)
    st = G.init(p)
    rows = []
    for x, y in seq:
        o = G.step(p, st, G.GuidanceInput(x, y), 0.01)
        cin.x, cin.y = x, y
        lib.ap_guidance_step(cp, cst, cin, cout, 0.01)
        rows.append((o, (cout.psi_d, cout.depth_d, cout.leg, cout.reached, cout.e_m,
                         bool(cout.done), bool(cout.holding)),
                     (st.leg, st.x0, st.y0, st.started, st.psi_d, st.depth_d, st.nan_count,
                      st.holding, st.held_s),
                     (cst.leg, cst.x0, cst.y0, bool(cst.started), cst.psi_d, cst.depth_d,
                      cst.nan_count, bool(cst.holding), cst.held_s)))
    return rows


def test_c_double_guidance_equals_python_bit_for_bit():
    seq = recorded()
    rows = replay("c-double", seq)
    reached = [o.reached for o, *_ in rows if o.reached >= 0]
    assert reached[:4] == [0, 1, 2, 3]  # the sequence flies the whole square
    assert rows[-1][2][6] == 20  # the non-finite inputs were counted
    for k, (o, c, s, cs) in enumerate(rows):
        py = (o.psi_d, o.depth_d, o.leg, o.reached, o.e_m, o.done, o.holding)
        assert py == c, (k, py, c)
        assert s == cs, (k, s, cs)
    # the functions alone, over a sweep of arguments
    lib = c_binding.load("c-double").lib
    r = random.Random(5)
    for _ in range(5000):
        x, y = r.uniform(-1e3, 1e3) * 10 ** r.uniform(-12, 6), r.uniform(-1e3, 1e3)
        assert lib.ap_guidance_atan(x) == G.atan(x)
        assert lib.ap_guidance_atan2(y, x) == G.atan2(y, x)
        assert lib.ap_guidance_sqrt(abs(x)) == G.sqrt(abs(x))


def test_c_double_hold_times_and_radii_equal_python_bit_for_bit():
    """Corner 1 held 6 s inside a 4 m circle, corner 3 held 2.5 s inside 1 m (the loiter
    flown by the recorded vehicle, perturbed as above): every output and state equal."""
    rows = replay("c-double", recorded(14000, holds=True), holds=True)
    holding = [k for k, (o, *_) in enumerate(rows) if o.holding]
    assert len(holding) > 600  # the 6 s and 2.5 s holds at 100 Hz (NaN steps hold too)
    assert [o.reached for o, *_ in rows if o.reached >= 0][:4] == [0, 1, 2, 3]
    for k, (o, c, s, cs) in enumerate(rows):
        py = (o.psi_d, o.depth_d, o.leg, o.reached, o.e_m, o.done, o.holding)
        assert py == c, (k, py, c)
        assert s == cs, (k, s, cs)


@pytest.mark.parametrize("variant", ["c-float"])
@pytest.mark.parametrize("holds", [False, True])
def test_c_float_guidance_follows_python(variant, holds):
    """Same legs and reached events, headings within 1e-4 rad; a hold's float clock (600
    float32 sums of 0.01) may end it one step apart: that step is not compared, the legs'
    changes are at most one step apart."""
    rows = replay(variant, recorded(6000, holds=holds), holds=holds)
    changes_py = [k for k in range(1, len(rows)) if rows[k][0].leg != rows[k - 1][0].leg]
    changes_c = [k for k in range(1, len(rows)) if rows[k][1][2] != rows[k - 1][1][2]]
    assert len(changes_py) == len(changes_c) >= 2
    assert all(abs(a - b) <= (1 if holds else 0) for a, b in zip(changes_py, changes_c))
    for k, (o, c, _, _) in enumerate(rows):
        if o.leg != c[2]:  # the step a hold ends on one side only
            continue
        assert (o.reached, o.done) == (c[3], c[5]), k
        d = (o.psi_d - c[0] + math.pi) % (2 * math.pi) - math.pi
        assert abs(d) < 1e-4 and abs(o.depth_d - c[1]) < 1e-5, (k, o, c)
