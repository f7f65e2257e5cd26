"""MultiSocket.recv_wait (hil/transports/mmsg.py): the wait and the read in one blocking
``recvmmsg``, as the socketcan path waits (checked here on a UDP socket on 127.0.0.1, which
the host always has; the socketcan tests run it on vcan0)."""

from __future__ import annotations

import socket
import time

import pytest

from hil.transports.mmsg import _LIBC, MultiSocket


@pytest.fixture
def pair():
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.connect(rx.getsockname())
    yield rx, tx
    rx.close()
    tx.close()


@pytest.mark.parametrize("mmsg", [True, False] if _LIBC is not None else [False])
def test_recv_wait_takes_all_that_is_queued_and_times_out_empty(pair, mmsg):
    rx, tx = pair
    ms = MultiSocket(rx, 64, 8, use_mmsg=mmsg)
    t0 = time.monotonic()
    assert ms.recv_wait(0.05) == ([], False, False)  # nothing came: the time ran out
    assert time.monotonic() - t0 >= 0.04
    for i in range(3):
        tx.send(bytes([i]) * 5)
    time.sleep(0.01)
    got, more, woken = ms.recv_wait(1.0)
    assert woken and not more and got == [b"\x00" * 5, b"\x01" * 5, b"\x02" * 5]
    for i in range(10):  # more than one batch (8 slots): ``more`` says read again
        tx.send(bytes([i]))
    time.sleep(0.01)
    got, more, woken = ms.recv_wait(None)
    assert woken and more and len(got) == 8
    assert ms.recv_all() == ([bytes([8]), bytes([9])], False)
    assert ms.recv_wait(0.02) == ([], False, False)  # a new time limit is set again
