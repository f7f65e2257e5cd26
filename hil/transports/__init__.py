"""Transports: one small interface, one module per backend (STYLE.md, python-can BusABC).

* :mod:`hil.transports.base`: the interface (:class:`~hil.transports.base.Transport`: send,
  recv, recv_batch, close, stats), the frame paths' (``FramePath``) and the decorators
  (capture: ``TappedTransport``; faults: :class:`hil.faults.FaultyTransport`);
* :mod:`hil.transports.can_link`: the vehicle CAN bus through python-can, whatever the
  backend (``socketcan`` on vcan0, ``torkhub`` the CAN bus server on 127.0.0.1 of
  :mod:`hil.transports.canhub`, python-can-remote's ``remote``, ``udp_multicast`` (netns) in a
  private network namespace only, ``virtual`` inside one process);
* :mod:`hil.transports.fastpath`: the direct paths under python-can for the backends the
  processes fly on (the hub's records, CAN_RAW frames, udp_multicast datagrams): a tick's
  frames in one system call each way;
* :mod:`hil.transports.mmsg`: ``recvmmsg`` / ``sendmmsg`` (many datagrams per system call);
* :mod:`hil.transports.mavlink_udp`: MAVLink over UDP on 127.0.0.1;
* :mod:`hil.transports.netns`: the private network namespace that udp_multicast needs.

Every socket binds to 127.0.0.1 (or lives in a private namespace). Nothing here knows the
vehicle: frames in, frames out, counted.
"""
