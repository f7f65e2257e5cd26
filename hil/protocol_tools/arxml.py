"""The TORK CAN bus as AUTOSAR 4 ARXML, with its E2E protection as AUTOSAR end-to-end
properties: ``python -m hil.protocol_tools.arxml [OUT]`` (default ``build/tork.arxml``).

Why: the DBC keeps the E2E scheme in custom attributes (``E2E_Profile``, ``E2E_DataID``, ...),
which every converter drops (canmatrix to kcd/sym/json/arxml, cantools convert), and canmatrix's
own ARXML reuses signal paths (cantools refuses it) and loses scalings. This writer emits, from
the checked database (protocol.can.dbc.load):

- per frame a CAN-FRAME, an I-SIGNAL-I-PDU, its I-SIGNALs, SYSTEM-SIGNALs and LINEAR
  COMPU-METHODs (factor, offset and limits as in the DBC, the unit by UNIT), triggered in one
  CAN-CLUSTER at the DBC's baud rate;
- one END-TO-END-PROTECTION-SET with an END-TO-END-PROTECTION per frame: END-TO-END-PROFILE
  with CATEGORY = the DBC's E2E_Profile (``P01_CRC8H2F``: Profile 1's layout and data-ID mode
  BOTH, i.e. ``ALL-16-BIT``, with the CRC8H2F polynomial of Profile 2), DATA-IDS = the
  frame's data ID, CRC-OFFSET 0, COUNTER-OFFSET 8, DATA-LENGTH 64 bits.

cantools reads it back (``message.autosar.e2e``: category, data_ids, payload_length; the
signals with their scalings). Note: cantools' ``autosar.end_to_end`` helpers implement
Profiles 2 and 5 only; the TORK CRC is CRC8H2F (Profile 2's CRC) over the 16-bit data ID, low
byte first, then bytes 1-7 (Profile 1's order), so it is checked with the CRC primitive
(``crccheck.crc.Crc8Autosar``), not with ``check_profile2_crc`` (see protocol/can/e2e.py).
"""

from __future__ import annotations

import sys
from pathlib import Path
from xml.sax.saxutils import escape

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = ROOT / "build" / "tork.arxml"
NS = "http://autosar.org/schema/r4.0"


def _num(v: float) -> str:
    return repr(int(v)) if float(v).is_integer() else repr(float(v))


class _X:
    """A tiny indenting XML writer."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.depth = 0

    def open(self, tag: str, **attrs: str) -> None:
        a = "".join(f' {k.replace("_", "-")}="{escape(v)}"' for k, v in attrs.items())
        self.lines.append("  " * self.depth + f"<{tag}{a}>")
        self.depth += 1

    def close(self, tag: str) -> None:
        self.depth -= 1
        self.lines.append("  " * self.depth + f"</{tag}>")

    def leaf(self, tag: str, text: object, **attrs: str) -> None:
        a = "".join(f' {k}="{escape(v)}"' for k, v in attrs.items())
        self.lines.append("  " * self.depth + f"<{tag}{a}>{escape(str(text))}</{tag}>")

    def package(self, name: str) -> None:
        self.open("AR-PACKAGE")
        self.leaf("SHORT-NAME", name)
        self.open("ELEMENTS")

    def end_package(self) -> None:
        self.close("ELEMENTS")
        self.close("AR-PACKAGE")

    def parent(self, name: str) -> None:
        """A package that holds only sub-packages (one per frame: signal names repeat)."""
        self.open("AR-PACKAGE")
        self.leaf("SHORT-NAME", name)
        self.open("AR-PACKAGES")

    def end_parent(self) -> None:
        self.close("AR-PACKAGES")
        self.close("AR-PACKAGE")


def arxml_text(db, frames) -> str:
    """The ARXML document of the cantools database ``db`` and its checked ``frames``."""
    x = _X()
    x.lines.append('<?xml version="1.0" encoding="UTF-8"?>')
    x.open("AUTOSAR", xmlns=NS)
    x.open("AR-PACKAGES")
    baud = int(db.dbc.attributes["Baudrate"].value) if "Baudrate" in db.dbc.attributes else 500000
    msgs = [db.get_message_by_name(f.info.name) for f in frames]
    sig = {m.name: m.signals for m in msgs}

    x.package("Cluster")
    x.open("CAN-CLUSTER")
    x.leaf("SHORT-NAME", "TORK")
    x.open("CAN-CLUSTER-VARIANTS")
    x.open("CAN-CLUSTER-CONDITIONAL")
    x.leaf("BAUDRATE", baud)
    x.open("PHYSICAL-CHANNELS")
    x.open("CAN-PHYSICAL-CHANNEL")
    x.leaf("SHORT-NAME", "CAN")
    x.open("FRAME-TRIGGERINGS")
    for m in msgs:
        x.open("CAN-FRAME-TRIGGERING")
        x.leaf("SHORT-NAME", f"FT_{m.name}")
        x.leaf("FRAME-REF", f"/Frame/{m.name}", DEST="CAN-FRAME")
        x.leaf("CAN-ADDRESSING-MODE", "STANDARD")
        x.leaf("IDENTIFIER", m.frame_id)
        x.close("CAN-FRAME-TRIGGERING")
    x.close("FRAME-TRIGGERINGS")
    x.close("CAN-PHYSICAL-CHANNEL")
    x.close("PHYSICAL-CHANNELS")
    x.leaf("PROTOCOL-NAME", "CAN")
    x.leaf("PROTOCOL-VERSION", "2.0")
    x.close("CAN-CLUSTER-CONDITIONAL")
    x.close("CAN-CLUSTER-VARIANTS")
    x.close("CAN-CLUSTER")
    x.end_package()

    x.package("Frame")
    for m in msgs:
        x.open("CAN-FRAME")
        x.leaf("SHORT-NAME", m.name)
        x.leaf("FRAME-LENGTH", m.length)
        x.open("PDU-TO-FRAME-MAPPINGS")
        x.open("PDU-TO-FRAME-MAPPING")
        x.leaf("SHORT-NAME", f"PTF_{m.name}")
        x.leaf("PACKING-BYTE-ORDER", "MOST-SIGNIFICANT-BYTE-LAST")
        x.leaf("PDU-REF", f"/PDU/{m.name}", DEST="I-SIGNAL-I-PDU")
        x.leaf("START-POSITION", 0)
        x.close("PDU-TO-FRAME-MAPPING")
        x.close("PDU-TO-FRAME-MAPPINGS")
        x.close("CAN-FRAME")
    x.end_package()

    x.package("PDU")
    for m in msgs:
        x.open("I-SIGNAL-I-PDU")
        x.leaf("SHORT-NAME", m.name)
        x.leaf("LENGTH", m.length)
        if m.cycle_time:
            x.open("I-PDU-TIMING-SPECIFICATIONS")
            x.open("I-PDU-TIMING")
            x.open("TRANSMISSION-MODE-DECLARATION")
            x.open("TRANSMISSION-MODE-TRUE-TIMING")
            x.open("CYCLIC-TIMING")
            x.open("TIME-PERIOD")
            x.leaf("VALUE", _num(m.cycle_time / 1000.0))
            x.close("TIME-PERIOD")
            x.close("CYCLIC-TIMING")
            x.close("TRANSMISSION-MODE-TRUE-TIMING")
            x.close("TRANSMISSION-MODE-DECLARATION")
            x.close("I-PDU-TIMING")
            x.close("I-PDU-TIMING-SPECIFICATIONS")
        x.open("I-SIGNAL-TO-PDU-MAPPINGS")
        for s in sig[m.name]:
            x.open("I-SIGNAL-TO-I-PDU-MAPPING")
            x.leaf("SHORT-NAME", s.name)
            x.leaf("I-SIGNAL-REF", f"/ISignal/{m.name}/{s.name}", DEST="I-SIGNAL")
            x.leaf("PACKING-BYTE-ORDER", "MOST-SIGNIFICANT-BYTE-LAST")
            x.leaf("START-POSITION", s.start)
            x.close("I-SIGNAL-TO-I-PDU-MAPPING")
        x.close("I-SIGNAL-TO-PDU-MAPPINGS")
        x.leaf("UNUSED-BIT-PATTERN", 0)
        x.close("I-SIGNAL-I-PDU")
    x.end_package()

    x.parent("ISignal")
    for m in msgs:
        x.package(m.name)
        for s in sig[m.name]:
            x.open("I-SIGNAL")
            x.leaf("SHORT-NAME", s.name)
            x.leaf("LENGTH", s.length)
            x.open("NETWORK-REPRESENTATION-PROPS")
            x.open("SW-DATA-DEF-PROPS-VARIANTS")
            x.open("SW-DATA-DEF-PROPS-CONDITIONAL")
            x.leaf("BASE-TYPE-REF", f"/BaseType/{'S' if s.is_signed else 'U'}{s.length}",
                   DEST="SW-BASE-TYPE")
            x.leaf("COMPU-METHOD-REF", f"/Semantics/{m.name}/{s.name}", DEST="COMPU-METHOD")
            x.close("SW-DATA-DEF-PROPS-CONDITIONAL")
            x.close("SW-DATA-DEF-PROPS-VARIANTS")
            x.close("NETWORK-REPRESENTATION-PROPS")
            x.leaf("SYSTEM-SIGNAL-REF", f"/Signal/{m.name}/{s.name}", DEST="SYSTEM-SIGNAL")
            x.close("I-SIGNAL")
        x.end_package()
    x.end_parent()

    x.parent("Signal")
    for m in msgs:
        x.package(m.name)
        for s in sig[m.name]:
            x.open("SYSTEM-SIGNAL")
            x.leaf("SHORT-NAME", s.name)
            x.leaf("DYNAMIC-LENGTH", "false")
            x.open("PHYSICAL-PROPS")
            x.open("SW-DATA-DEF-PROPS-VARIANTS")
            x.open("SW-DATA-DEF-PROPS-CONDITIONAL")
            x.leaf("COMPU-METHOD-REF", f"/Semantics/{m.name}/{s.name}", DEST="COMPU-METHOD")
            x.close("SW-DATA-DEF-PROPS-CONDITIONAL")
            x.close("SW-DATA-DEF-PROPS-VARIANTS")
            x.close("PHYSICAL-PROPS")
            x.close("SYSTEM-SIGNAL")
        x.end_package()
    x.end_parent()

    units = sorted({s.unit for m in msgs for s in sig[m.name] if s.unit})
    x.parent("Semantics")
    for m in msgs:
        x.package(m.name)
        for s in sig[m.name]:
            lo = s.minimum if s.minimum is not None else None
            hi = s.maximum if s.maximum is not None else None
            x.open("COMPU-METHOD")
            x.leaf("SHORT-NAME", s.name)
            x.leaf("CATEGORY", "LINEAR")
            if s.unit:
                x.leaf("UNIT-REF", f"/Unit/U_{units.index(s.unit)}", DEST="UNIT")
            x.open("COMPU-INTERNAL-TO-PHYS")
            x.open("COMPU-SCALES")
            x.open("COMPU-SCALE")
            if lo is not None and hi is not None:  # internal (raw) limits
                x.leaf("LOWER-LIMIT", _num(round((lo - s.offset) / s.scale)),
                       INTERVAL_TYPE="CLOSED")
                x.leaf("UPPER-LIMIT", _num(round((hi - s.offset) / s.scale)),
                       INTERVAL_TYPE="CLOSED")
            x.open("COMPU-RATIONAL-COEFFS")
            x.open("COMPU-NUMERATOR")
            x.leaf("V", _num(s.offset))
            x.leaf("V", _num(s.scale))
            x.close("COMPU-NUMERATOR")
            x.open("COMPU-DENOMINATOR")
            x.leaf("V", 1)
            x.close("COMPU-DENOMINATOR")
            x.close("COMPU-RATIONAL-COEFFS")
            x.close("COMPU-SCALE")
            x.close("COMPU-SCALES")
            x.close("COMPU-INTERNAL-TO-PHYS")
            x.close("COMPU-METHOD")
        x.end_package()
    x.end_parent()

    x.package("Unit")
    for i, u in enumerate(units):
        x.open("UNIT")
        x.leaf("SHORT-NAME", f"U_{i}")
        x.leaf("DISPLAY-NAME", u)
        x.close("UNIT")
    x.end_package()

    x.package("BaseType")
    for signed, n in sorted({(s.is_signed, s.length) for m in msgs for s in sig[m.name]}):
        x.open("SW-BASE-TYPE")
        x.leaf("SHORT-NAME", f"{'S' if signed else 'U'}{n}")
        x.leaf("CATEGORY", "FIXED_LENGTH")
        x.leaf("BASE-TYPE-SIZE", n)
        x.leaf("BASE-TYPE-ENCODING", "2C" if signed else "NONE")
        x.close("SW-BASE-TYPE")
    x.end_package()

    x.package("E2E")
    x.open("END-TO-END-PROTECTION-SET")
    x.leaf("SHORT-NAME", "TORK_E2E")
    x.open("END-TO-END-PROTECTIONS")
    for f, m in zip(frames, msgs):
        a = m.dbc.attributes
        x.open("END-TO-END-PROTECTION")
        x.leaf("SHORT-NAME", f"E2E_{m.name}")
        x.open("END-TO-END-PROFILE")
        x.leaf("CATEGORY", a["E2E_Profile"].value)
        x.leaf("COUNTER-OFFSET", 8)
        x.leaf("CRC-OFFSET", 0)
        x.open("DATA-IDS")
        x.leaf("DATA-ID", f.info.data_id)
        x.close("DATA-IDS")
        x.leaf("DATA-ID-MODE", "ALL-16-BIT")
        x.leaf("DATA-LENGTH", 8 * m.length)
        x.close("END-TO-END-PROFILE")
        x.open("END-TO-END-PROTECTION-I-SIGNAL-I-PDUS")
        x.open("END-TO-END-PROTECTION-I-SIGNAL-I-PDU")
        x.leaf("I-SIGNAL-I-PDU-REF", f"/PDU/{m.name}", DEST="I-SIGNAL-I-PDU")
        x.close("END-TO-END-PROTECTION-I-SIGNAL-I-PDU")
        x.close("END-TO-END-PROTECTION-I-SIGNAL-I-PDUS")
        x.close("END-TO-END-PROTECTION")
    x.close("END-TO-END-PROTECTIONS")
    x.close("END-TO-END-PROTECTION-SET")
    x.end_package()

    x.close("AR-PACKAGES")
    x.close("AUTOSAR")
    return "\n".join(x.lines) + "\n"


def write_arxml(out: Path = DEFAULT_OUT, dbc_path: Path | None = None) -> Path:
    from protocol.can import dbc

    db, frames = dbc.load(dbc_path or dbc.DBC_PATH)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(arxml_text(db, frames), encoding="utf-8")
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    print(write_arxml(Path(args[0]) if args else DEFAULT_OUT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
