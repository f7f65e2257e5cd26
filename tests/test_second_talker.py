"""A second talker on the CAN bus (issue 14 item 4), real processes over can-server (in real
time, so that the forger, a Python thread of the test, keeps pace with the bus): a second
python-can client on the hub (hil/transports/canhub_client.py) sends valid-CRC frames with its
own alive counters: command frames answering the plant's ticks, SIM_Tick markers going back in
time, end markers. Each must end in the safe state within 3 control periods with the cause
(DUPLICATE_SOURCE) recorded, the vehicle never below FS_DEPTH_MAX."""

from __future__ import annotations

import json
import threading
import time
from dataclasses import replace
from pathlib import Path

import can
import numpy as np
import pytest

from autopilot.config import AutopilotConfig
from autopilot.node import AutopilotNode
from hil.links import link_adapters
from hil.orchestrate import run_processes
from hil.scenario import load_scenario
from hil.transports.canhub_client import CanHubBus
from protocol import kinds
from protocol.messages import Tick
from protocol.packet import Packet

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
DT = 0.01
SIM_TICK_ID = kinds.kind("sim_tick").frame_id
START = 150  # the forger's first tick
FS_DEPTH_MAX_M = AutopilotConfig().fs_depth_max_m
#: no .rrd timelines: nothing here reads them, and loading rerun is about half of a short
#: run's CPU (the npz and json records, the capture and the trajectory are all written)
NO_RERUN = ["--no-rerun"]


@pytest.fixture(scope="module")
def short():
    """smoke_10s cut to 3 s of real time: the forging starts at 1.5 s (START), the failsafe
    follows within 3 ticks, and 1.5 s more show the mission running on to its own end."""
    sc = load_scenario(SCEN / "smoke_10s.toml")
    seg = replace(sc.schedule.segments[0], t1_s=3.0)
    return replace(sc, duration_s=3.0, schedule=replace(sc.schedule, segments=(seg,)))


class Forger(threading.Thread):
    """The second node: listens to the hub, and from tick START on does ``what``."""

    def __init__(self, out: Path, what: str, n_ticks: int) -> None:
        super().__init__(daemon=True)
        self.out, self.what, self.n = out, what, n_ticks
        self.first: int | None = None  # the tick of the first forged frame
        self.sent = 0
        self.stop = threading.Event()
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # reported by the test
            self.error = exc

    def _run(self) -> None:
        port_file = self.out / "canhub.port"
        deadline = time.monotonic() + 30.0
        while not port_file.exists():
            if time.monotonic() > deadline or self.stop.is_set():
                return
            time.sleep(0.01)
        channel = f"127.0.0.1:{int(port_file.read_text().split()[0])}"
        for _ in range(100):  # the hub may not listen yet
            try:
                bus = CanHubBus(channel=channel)
                break
            except can.CanInitializationError:
                time.sleep(0.05)
        else:
            raise RuntimeError(f"no hub at {channel}")
        listen = AutopilotNode(link_adapters("can")[1])  # reads the plant's ticks
        plant_link, ap_link = link_adapters("can")
        me = AutopilotNode(ap_link)  # the forger's own counters, valid CRCs
        try:
            while not self.stop.is_set():
                try:
                    fr = bus.recv_raw(0.05)
                except can.CanOperationError:  # the hub closed at the end of the run
                    return
                if fr is None:
                    continue
                ev = listen.receive(Packet.can(*fr))
                if ev is None or ev.tick < START:
                    continue
                if self.what == "commands":  # answer each tick: thrust, planes hard over
                    bus.send_raw(me.commands((20.0, 0.0, 0.26, 0.26), ev.tick, ev.sim_time_s))
                    self.sent += 2
                elif self.sent == 0:  # once: 15 ticks back in time, or 3 end markers
                    if self.what == "ticks":
                        back = [Tick(ev.tick - 100 + i, (ev.tick - 100 + i) * DT)
                                for i in range(15)]
                    else:
                        back = [Tick(self.n, self.n * DT)] * 3
                    for t in back:
                        bus.send_raw(plant_link.encode([t], tick=t))
                    self.sent = len(back)
                if self.first is None:
                    self.first = ev.tick
        finally:
            bus.shutdown()


def _first_forged_tick(capture: Path, what: str, n: int) -> int | None:
    """The plant's latest tick on the bus when the first forged frame passed (from the hub's
    capture, in bus order): a thruster command with a tick echo (real time answers echo 0),
    a tick marker back in time, or an end marker (tick n)."""
    tick_rx = link_adapters("can")[1]
    cmd_rx = link_adapters("can")[0]
    last = None
    for line in capture.read_text().splitlines():
        parts = line.split()
        if len(parts) < 3 or "#" not in parts[2]:
            continue
        fid, data = parts[2].split("#")
        pkt = Packet.can(int(fid, 16), bytes.fromhex(data))
        for d in (tick_rx if what != "commands" else cmd_rx).decode(pkt):
            m = d.message
            if isinstance(m, Tick):
                if (what == "ends" and m.tick >= n) or (last is not None and m.tick < last):
                    return last
                last = m.tick
            elif what == "commands" and getattr(m, "tick_echo", 0):
                return last
        if what == "commands" and pkt.id == SIM_TICK_ID:
            for d in tick_rx.decode(pkt):
                if isinstance(d.message, Tick):
                    last = d.message.tick
    return None


@pytest.mark.parametrize("what", ["commands", "ticks", "ends"])
def test_a_second_talker_ends_in_the_safe_state_with_the_cause(what, short, tmp_path):
    forger = Forger(tmp_path, what, int(round(short.duration_s / DT)))
    forger.start()
    try:
        tr, s, crashed = run_processes(short, "can-server", "realtime", tmp_path,
                                       progress=False, timeout_s=60.0,
                                       extra_plant=NO_RERUN, extra_autopilot=NO_RERUN)
    finally:
        forger.stop.set()
        forger.join(5.0)
    assert forger.error is None and forger.first is not None and forger.sent > 0
    assert not crashed  # the mission runs to its end (tick n), in failsafe
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    assert aj["failsafe_cause"] == "DUPLICATE_SOURCE" and aj["mode_final"] == "FAILSAFE"
    (fs,) = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert fs["cause"] == "DUPLICATE_SOURCE"
    k0 = _first_forged_tick(tmp_path / "bus.log", what, forger.n)
    assert k0 is not None and k0 >= START - 1
    assert k0 <= fs["tick"] <= k0 + 3  # within 3 control periods of the first forged frame
    assert s["autopilot_final"]["failsafe_cause"] == "DUPLICATE_SOURCE"  # in the summary
    assert aj["restarts"] == 0  # the forged ticks restarted nothing
    assert s["sim_time_s"] == pytest.approx(short.duration_s)  # not ended by a forged end
    node = aj["node"]
    if what == "commands":
        pj = json.loads((tmp_path / "plant.json").read_text())
        k = pj["node"]["duplicate_source_tick"]
        assert k is not None and k0 <= k <= k0 + 3
        assert np.all(tr.cmd[k + 1:] == 0.0)  # actuator nodes neutral from then on
        assert node["foreign_own_frames"] > 2
    elif what == "ticks":
        assert node["forged_ticks"] >= 1
    else:
        assert node["forged_ends"] >= 1
    assert float(np.max(tr.state[:, 2])) < FS_DEPTH_MAX_M


def test_interleaved_command_counters_are_a_second_source_and_loss_is_not():
    """The plant's counter discipline alone: 20 % of the frames lost is no second source; a
    second sender's interleaved counters are within 2 ticks, and the nodes go neutral."""
    import random

    from plant_server.actuators import ActuatorCommand
    from plant_server.node import PlantNode
    from plant_server.params import default_params

    plant = PlantNode(link_adapters("can")[0], default_params(), 1 / DT)
    genuine = AutopilotNode(link_adapters("can")[1])
    second = AutopilotNode(link_adapters("can")[1])
    rng = random.Random(1)
    for k in range(3000):
        plant.tick = k
        for p in genuine.commands((10.0, 0.0, 0.1, 0.0), k, k * DT):
            if rng.random() > 0.2:
                plant.receive(p)
    assert plant.duplicate_tick is None and plant.command_now().x_prop_n == pytest.approx(10.0)
    for k in range(3000, 3010):
        plant.tick = k
        for p in (genuine.commands((10.0, 0.0, 0.1, 0.0), k, k * DT)
                  + second.commands((20.0, 0.0, 0.26, 0.26), k, k * DT)):
            plant.receive(p)
    assert plant.duplicate_tick is not None and plant.duplicate_tick <= 3001
    assert plant.command_now() == ActuatorCommand()  # neutral: fins 0, no thrust
    assert plant.cmd.reported("fin") == plant.cmd.reported("thr") == 2  # FAULT
