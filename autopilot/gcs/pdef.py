"""The parameter metadata file ground stations read, in ArduPilot's ``apm.pdef.xml`` form,
generated from the parameter table: MAVProxy (``param set_xml_filepath FILE``, then ``param
help NAME``) and Mission Planner show each parameter's description, range, unit and, for a
choice, its values.

The controllers' parameters are the vehicle's (``ArduSub:NAME``), the ``[gcs]`` ones a
library (``TORK_GCS``). ``documentation`` is the table's description, its source and, where
it is refused while armed, "Set disarmed only". :func:`pdef_xml` returns the text;
``python -m hil.gcs.pdef FILE`` writes it (files are hil's).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from autopilot.config import parameters
from autopilot.gcs.settings import gcs_parameters
from autopilot.params import Param

__all__ = ["pdef_xml"]


def _param(parent: ET.Element, p: Param, prefix: str) -> None:
    doc = f"{p.description}. Source: {p.source}."
    if not p.in_flight:
        doc += " Set disarmed only."
    e = ET.SubElement(parent, "param", humanName=p.description, name=f"{prefix}{p.name}",
                      documentation=doc, user="Standard")
    if p.type == "float":
        ET.SubElement(e, "field", name="Range").text = f"{p.min:g} {p.max:g}"
    if p.unit:
        ET.SubElement(e, "field", name="Units").text = p.unit
    if p.type in ("choice", "bool"):
        vals = ET.SubElement(e, "values")
        pairs = (zip(p.codes or range(len(p.choices)), p.choices) if p.type == "choice"
                 else ((0, "false"), (1, "true")))
        for code, label in pairs:
            ET.SubElement(vals, "value", code=str(code)).text = label


def pdef_xml() -> str:
    root = ET.Element("paramfile")
    veh = ET.SubElement(ET.SubElement(root, "vehicles"), "parameters", name="ArduSub")
    for p in parameters():
        _param(veh, p, "ArduSub:")
    lib = ET.SubElement(ET.SubElement(root, "libraries"), "parameters", name="TORK_GCS")
    for p in gcs_parameters():
        _param(lib, p, "")
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"

