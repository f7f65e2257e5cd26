"""TORK AUV protocols: the CAN bus (``can/tork.dbc``) and the MAVLink HIL link
(``mavlink/tork.xml``), their codecs, E2E, the kind table, the mixer and the geometry.

The lowest layer: imports nothing of the project's other packages and does no I/O (it reads
only its own definition files at load). Layout and the lockstep protocol: README.md.
"""
