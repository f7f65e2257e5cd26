"""The fault injector: its vocabulary, its determinism and what each fault does."""

from __future__ import annotations

import pytest

from hil.faults import FaultError, FaultInjector, parse_fault, side_of
from protocol.packet import Packet


@pytest.mark.parametrize("bad", ["drop", "explode:nav_depth", "drop:nav_sonar",
                                 "drop:nav_depth:p=2", "drop:nav_depth:from_s=5:to_s=4",
                                 "noise:nav_depth",
                                 "stuck:sim_tick", "drop:nav_depth:x=1", "drop:nav_depth:p"])
def test_bad_specs_are_rejected(bad):
    with pytest.raises(FaultError):
        parse_fault(bad)


def test_sides():
    assert side_of(parse_fault("drop:nav_depth")) == ("plant",)
    assert side_of(parse_fault("drop:ap_fincmd")) == ("autopilot",)
    assert side_of(parse_fault("corrupt:*:p=0.1")) == ("plant", "autopilot")


def _pkts(n=10):
    return [Packet.can(0x103, bytes([i]) * 8) for i in range(n)]


def comp(_):
    return "nav_depth"


def test_drop_is_seeded_and_windowed():
    a = FaultInjector.from_specs(["drop:nav_depth:p=0.5:seed=3"], "plant")
    b = FaultInjector.from_specs(["drop:nav_depth:p=0.5:seed=3"], "plant")
    ra = a.apply_packets(1.0, 0, _pkts(200), comp)
    assert ra == b.apply_packets(1.0, 0, _pkts(200), comp)
    assert 60 < len(ra) < 140
    w = FaultInjector.from_specs(["off:nav_depth:from_s=5:to_s=6"], "plant")
    assert len(w.apply_packets(4.9, 0, _pkts(), comp)) == 10
    assert w.apply_packets(5.5, 1, _pkts(), comp) == []
    assert len(w.apply_packets(6.0, 2, _pkts(), comp)) == 10


def test_duplicate_corrupt_delay():
    d = FaultInjector.from_specs(["duplicate:nav_depth"], "plant")
    assert len(d.apply_packets(0, 0, _pkts(3), comp)) == 6
    c = FaultInjector.from_specs(["corrupt:nav_depth"], "plant")
    out = c.apply_packets(0, 0, _pkts(5), comp)
    for (_, _, a), (_, _, b) in zip(out, _pkts(5)):
        assert bin(int.from_bytes(a, "little") ^ int.from_bytes(b, "little")).count("1") == 1
    late = FaultInjector.from_specs(["delay:nav_depth:ticks=2"], "plant")
    assert late.apply_packets(0, 0, _pkts(2), comp) == []
    assert late.apply_packets(0, 1, [], comp) == []
    assert late.apply_packets(0, 2, [], comp) == _pkts(2)


def test_value_faults():
    s = [0.0] * 12
    st = FaultInjector.from_specs(["stuck:nav_depth:from_s=1"], "plant")
    assert st.apply_values(0.5, [*s[:2], 3.0, *s[3:]], True)[2] == 3.0
    assert st.apply_values(1.0, [*s[:2], 4.0, *s[3:]], True)[2] == 4.0  # held from here
    assert st.apply_values(2.0, [*s[:2], 9.0, *s[3:]], True)[2] == 4.0
    nz = FaultInjector.from_specs(["noise:nav_attitude:std=0.1"], "plant")
    out = nz.apply_values(0.0, s, True)
    assert out[3] != 0.0 and out[2] == 0.0
    cmd = FaultInjector.from_specs(["stuck:ap_fincmd"], "autopilot")
    assert cmd.apply_values(0.0, [1.0, 0.0, 0.1, 0.2], False)[2:] == [0.1, 0.2]
    assert cmd.apply_values(0.1, [1.0, 0.0, 0.3, 0.4], False)[2:] == [0.1, 0.2]


@pytest.mark.parametrize("spec, field", [
    ("drop:nav_depth:from_s=nan", "from_s"),  # the window would never open
    ("drop:nav_depth:from_s=inf", "from_s"),
    ("drop:nav_depth:from_s=-1", "from_s"),
    ("drop:nav_depth:to_s=nan", "to_s"),
    ("drop:nav_depth:p=nan", "p"),
    ("noise:nav_depth:std=nan", "std"),  # would make every value NaN
    ("noise:nav_depth:std=inf", "std"),
    ("noise:nav_depth:std=-0.1", "std"),
    ("delay:nav_depth:ticks=0", "ticks"),
])
def test_non_finite_or_negative_options_are_rejected_by_name(spec, field):
    with pytest.raises(ValueError, match=rf"{field} must be") as exc:
        parse_fault(spec)
    assert isinstance(exc.value, FaultError)


def test_an_open_ended_window_is_still_allowed():
    f = parse_fault("noise:nav_depth:std=0.1:from_s=0:to_s=inf")
    assert f.active(1e9) and f.std == 0.1
    assert parse_fault("drop:nav_depth:from_s=2.5:to_s=3").active(2.5)


def test_reset_forgets_held_frames_and_stuck_values():
    """A plant restart starts a new run: frames held back by ``delay`` and a ``stuck`` value of
    the old run must not leak into it."""
    inj = FaultInjector.from_specs(["delay:ap_fincmd:ticks=3", "stuck:ap_thrustercmd"],
                                   "autopilot")
    assert inj.apply_packets(0.0, 0, [Packet.can(0x20, b"old")], lambda p: "ap_fincmd") == []
    assert inj.apply_values(0.0, [5.0, 0.0, 0.0, 0.0], sensors=False)[0] == 5.0
    inj.reset()
    assert inj.apply_packets(0.03, 3, [], lambda p: "ap_fincmd") == []  # "old" is gone
    assert inj.apply_values(0.0, [1.0, 0.0, 0.0, 0.0], sensors=False)[0] == 1.0
