"""MAVLink 2 signing on the HIL link (issue 9 item 7, HIL side): protocol.mavlink.signing
against pymavlink's signing both ways, the framer taking signed packets only on a link with a
key (still bounded), unsigned, badly signed and replayed datagrams refused and counted, and a
lockstep run over a signed link equal to the in-process run bit for bit."""

from __future__ import annotations

import io
import json
import time
from dataclasses import replace
from pathlib import Path

from hil.inproc import run_inproc
from hil.links import make_quantizing_link
from hil.run import run_command
from hil.scenario import load_scenario
from hil.summary import build_summary
from protocol.generated import mavlink_tork as mavlink
from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink
from protocol.mavlink.framing import MAX_PACKETS, tile
from protocol.mavlink.signing import EPOCH_2015_S, Signing, timestamp_of
from protocol.messages import DecodeStatus, FinCommand, ThrusterCommand, Tick

ROOT = Path(__file__).resolve().parents[1]
KEY = bytes(range(1, 33))


def _clock(t0: float = EPOCH_2015_S + 1000.0):
    box = [t0]
    return box, (lambda: box[0])


def _command(link: MavlinkLink, k: int = 0) -> bytes:
    tick = Tick(k, k * 0.01)
    pk = link.encode([FinCommand(0.01, 0.01, -0.02, -0.02), ThrusterCommand(10.0, 0.5, 0)],
                     tick=tick)
    return pk[0].data


def test_timestamps_are_10_us_since_2015_and_rise_per_packet_whatever_the_clock():
    assert timestamp_of(EPOCH_2015_S + 1.0) == 100_000
    box, clock = _clock()
    s = Signing(KEY, clock)
    unsigned = _command(MavlinkLink(AUTOPILOT_ID))
    a = s.sign(unsigned)
    ts_a = int.from_bytes(a[-12:-6], "little")
    assert ts_a == timestamp_of(box[0])
    box[0] -= 5.0  # the clock steps back: the timestamps do not
    b = s.sign(unsigned)
    assert int.from_bytes(b[-12:-6], "little") == ts_a + 1
    assert a[2] == b[2] == mavlink.MAVLINK_IFLAG_SIGNED and len(a) == len(unsigned) + 13


def test_signed_packets_interoperate_with_pymavlink_both_ways():
    _, clock = _clock(time.time())
    ours = Signing(KEY, clock).sign(_command(MavlinkLink(AUTOPILOT_ID)))
    ref = mavlink.MAVLink(None)
    ref.signing.secret_key = KEY
    m = ref.decode(bytearray(ours))
    assert m.get_type() == "HIL_ACTUATOR_CONTROLS"
    assert (ref.signing.goodsig_count, ref.signing.badsig_count) == (1, 0)
    buf = io.BytesIO()
    tx = mavlink.MAVLink(buf, *AUTOPILOT_ID)
    tx.signing.secret_key, tx.signing.sign_outgoing = KEY, True
    tx.signing.timestamp = timestamp_of(time.time())
    tx.heartbeat_send(1, 2, 3, 4, 5)
    check = Signing(KEY, clock)
    assert check.check(buf.getvalue(), tile(buf.getvalue(), True))
    assert check.stats()["accepted"] == 1


def test_framer_takes_signed_packets_only_with_a_key_and_stays_bounded():
    signed = Signing(KEY, _clock()[1]).sign(_command(MavlinkLink(AUTOPILOT_ID)) * 3)
    assert tile(signed) is None
    assert len(tile(signed, True)) == 3
    assert tile(signed[:-1], True) is None
    flood = Signing(KEY, _clock()[1]).sign(_command(MavlinkLink(AUTOPILOT_ID)) * MAX_PACKETS)
    assert len(tile(flood, True)) == MAX_PACKETS
    assert tile(flood + flood[:len(flood) // MAX_PACKETS], True) is None  # one too many


def test_unsigned_badly_signed_and_replayed_datagrams_refused_and_counted():
    _, clock = _clock(time.time())
    _, later = _clock(time.time() + 10.0)  # a forger's timestamps are new
    tx = MavlinkLink(AUTOPILOT_ID, signing=Signing(KEY, clock))
    rx_sig = Signing(KEY, clock)
    rx = MavlinkLink(PLANT_ID, signing=rx_sig)
    good = tx.encode([FinCommand(0.01, 0.01, -0.02, -0.02), ThrusterCommand(10.0, 0.5, 0)],
                     tick=Tick(0, 0.0), lockstep=False)[0]
    out = rx.decode(good)
    assert [d.status for d in out] == [DecodeStatus.OK] * 2
    assert rx.decode(good)[0].status is DecodeStatus.BAD_CRC  # the same bytes again: replay
    unsigned = MavlinkLink(AUTOPILOT_ID).encode(
        [FinCommand(0.0, 0.0, 0.0, 0.0), ThrusterCommand(0.0, 0.0, 0)], tick=Tick(0, 0.0),
        lockstep=False)[0]
    assert rx.decode(unsigned)[0].status is DecodeStatus.BAD_CRC
    wrong = MavlinkLink(AUTOPILOT_ID, signing=Signing(bytes(32 * [7]), later)).encode(
        [FinCommand(0.0, 0.0, 0.0, 0.0), ThrusterCommand(0.0, 0.0, 0)], tick=Tick(0, 0.0),
        lockstep=False)[0]
    assert rx.decode(wrong)[0].status is DecodeStatus.BAD_CRC
    st = rx_sig.stats()
    assert (st["accepted"], st["refused_replay"], st["refused_unsigned"],
            st["refused_bad_signature"]) == (1, 1, 1, 1)
    assert not MavlinkLink(PLANT_ID).decode(good)[0].message  # no key: signed refused


def test_lockstep_over_a_signed_mavlink_link_is_the_inproc_run_bit_for_bit(tmp_path):
    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    sc = replace(sc, duration_s=3.0)
    ref = build_summary(run_inproc(sc, make_quantizing_link("mavlink", sc)), sc, "inproc")
    key = tmp_path / "hil.key"
    key.write_text(KEY.hex() + "\n")
    out = tmp_path / "run"
    scen = tmp_path / "short.toml"
    scen.write_text((ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()
                    .replace("duration_s = 10.0", "duration_s = 3.0"))
    rc = run_command(str(scen), "mavlink", "lockstep", str(out), plots=False, progress=False,
                     hil_signing_key=str(key), rerun=False)  # no .rrd read here
    s = json.loads((out / "summary.json").read_text())
    assert rc in (0, 1) and s["acceptance"]["passed"] == ref["acceptance"]["passed"]  # 3 s
    assert s["trajectory_sha256"] == ref["trajectory_sha256"]
    for name in ("plant.json", "autopilot.json"):
        sig = json.loads((out / name).read_text())["transport"]["signing"]
        assert sig["signed"] > 300 and sig["accepted"] > 300, (name, sig)
        assert sig["refused_unsigned"] == sig["refused_bad_signature"] == 0, (name, sig)


def test_hil_run_refuses_a_signing_key_off_mavlink_or_all_zero(tmp_path, capsys):
    key = tmp_path / "k"
    key.write_text(KEY.hex())
    scen = str(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    assert run_command(scen, "can-server", out=str(tmp_path / "a"),
                       hil_signing_key=str(key)) == 2
    assert "--transport mavlink" in capsys.readouterr().err
    key.write_text("00" * 32)
    assert run_command(scen, "mavlink", out=str(tmp_path / "b"), hil_signing_key=str(key)) == 2
    assert "all-zero" in capsys.readouterr().err
