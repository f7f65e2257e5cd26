"""The exit codes of plant-server, autopilot and hil run: one table, every code distinct, and
the table in the module's docstring says the same as the constants."""

from __future__ import annotations

import re

from hil.processes import exitcodes


def test_every_exit_code_is_distinct_and_documented():
    codes = {k: v for k, v in vars(exitcodes).items() if k.startswith("EXIT_")}
    assert len(set(codes.values())) == len(codes)  # no two names share a code
    assert exitcodes.NAMES == {v: k for k, v in codes.items()}
    rows = dict((name, int(code)) for code, name in
                re.findall(r"^(\d+)\s+(EXIT_\w+)\s", exitcodes.__doc__, re.M))
    assert rows == codes
    assert codes["EXIT_PLANT_GONE"] != codes["EXIT_LOCKSTEP_LOST"]


def test_the_run_uses_the_codes_the_table_gives_it():
    from hil import run

    text = open(run.__file__).read()
    returned = {int(x) for x in re.findall(r"return (\d+)\b", text)}
    returned |= {int(x) for x in re.findall(r"return \d+ if .* else (\d+)", text)}
    assert returned <= {exitcodes.EXIT_OK, exitcodes.EXIT_REJECTED, exitcodes.EXIT_USAGE,
                        exitcodes.EXIT_RUN_FAILED, exitcodes.EXIT_STOPPED}, returned
    assert exitcodes.EXIT_REJECTED in returned and exitcodes.EXIT_RUN_FAILED in returned
