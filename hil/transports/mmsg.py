"""Many datagrams per system call: Linux ``recvmmsg`` / ``sendmmsg`` through ctypes.

A datagram socket (CAN_RAW on vcan0, UDP) hands over one frame per ``recv`` and takes one per
``send``; a lockstep tick moves about ten CAN frames each way, so a per-frame loop costs ten
system calls where one does (a system call costs 0.3 us on the host and 16-80 us in a
user-mode Linux guest). :class:`MultiSocket` reads everything queued on a socket in one
``recvmmsg`` and writes a list of datagrams in one ``sendmmsg``, into and out of buffers made
once. Where libc has neither (not Linux, no ctypes), it falls back to a loop of ``recv`` /
``send`` calls with the same results, so callers need not care.

Only non-blocking calls: waiting is the caller's business; :class:`Waiter` waits for one
descriptor in one ``ppoll`` (CPython's ``select`` reads the clock before every wait with a
timeout, so that it can resume after a signal: one more system call where the clock has no
vDSO, as in a user-mode Linux guest).
"""

from __future__ import annotations

import ctypes
import errno
import select
import socket
import struct

MSG_DONTWAIT = 0x40
MSG_TRUNC = 0x20
MSG_WAITFORONE = 0x10000


class _Iovec(ctypes.Structure):
    _fields_ = [("iov_base", ctypes.c_void_p), ("iov_len", ctypes.c_size_t)]


class _Msghdr(ctypes.Structure):
    _fields_ = [("msg_name", ctypes.c_void_p), ("msg_namelen", ctypes.c_uint32),
                ("msg_iov", ctypes.POINTER(_Iovec)), ("msg_iovlen", ctypes.c_size_t),
                ("msg_control", ctypes.c_void_p), ("msg_controllen", ctypes.c_size_t),
                ("msg_flags", ctypes.c_int)]


class _Mmsghdr(ctypes.Structure):
    _fields_ = [("msg_hdr", _Msghdr), ("msg_len", ctypes.c_uint)]


class _Pollfd(ctypes.Structure):
    _fields_ = [("fd", ctypes.c_int), ("events", ctypes.c_short), ("revents", ctypes.c_short)]


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _libc():
    try:
        lib = ctypes.CDLL(None, use_errno=True)
        rec, snd, ppoll = lib.recvmmsg, lib.sendmmsg, lib.ppoll
    except (OSError, AttributeError):
        return None
    rec.argtypes = [ctypes.c_int, ctypes.POINTER(_Mmsghdr), ctypes.c_uint, ctypes.c_int,
                    ctypes.c_void_p]
    snd.argtypes = [ctypes.c_int, ctypes.POINTER(_Mmsghdr), ctypes.c_uint, ctypes.c_int]
    # ppoll is called with ready-made byref() arguments: no per-call argument conversion
    rec.restype = snd.restype = ppoll.restype = ctypes.c_int
    return rec, snd, ppoll


_LIBC = _libc()
POLLIN = 0x001


class Waiter:
    """Waits until one descriptor is readable: one ``ppoll`` and no clock read per wait (its
    structures made once; ``select.select`` where libc has no ``ppoll``)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        if _LIBC is not None:
            self._pfd = _Pollfd(fd, POLLIN, 0)
            self._ts = _Timespec(0, 0)
            self._args = (ctypes.byref(self._pfd), ctypes.c_ulong(1))
            self._bts = ctypes.byref(self._ts)
            self._ppoll = _LIBC[2]

    def wait(self, timeout: float | None) -> bool:
        """True when the descriptor is readable within ``timeout`` seconds (None: for ever).
        A signal ends the wait early (False: the caller looks again, and Python runs the
        signal's handler on return)."""
        if _LIBC is None:
            return bool(select.select((self.fd,), (), (), timeout)[0])
        if timeout is None:
            n = self._ppoll(*self._args, None, None)
        else:
            t = timeout if timeout > 0.0 else 0.0
            sec = int(t)
            self._ts.tv_sec, self._ts.tv_nsec = sec, int((t - sec) * 1e9)
            n = self._ppoll(*self._args, self._bts, None)
        if n < 0:
            err = ctypes.get_errno()
            if err == errno.EINTR:
                return False
            raise OSError(err, f"ppoll: {errno.errorcode.get(err, err)}")
        return n > 0


def _sockaddr_in(addr: tuple[str, int] | None) -> bytes | None:
    """``struct sockaddr_in`` of an IPv4 (host, port), or None (a bound or connected socket)."""
    if addr is None:
        return None
    return (socket.AF_INET.to_bytes(2, "little") + int(addr[1]).to_bytes(2, "big")
            + socket.inet_aton(addr[0]) + bytes(8))


class MultiSocket:
    """Batched non-blocking I/O on one datagram socket (see the module's docstring).

    ``slot``: the largest datagram expected (a longer one is cut and counted in
    ``truncated``); ``slots``: datagrams per call; ``peer``: the IPv4 destination of every
    send (None: the socket's own, as for CAN_RAW bound to an interface)."""

    def __init__(self, sock: socket.socket, slot: int, slots: int = 64,
                 peer: tuple[str, int] | None = None, use_mmsg: bool = True) -> None:
        self.sock = sock
        self.fd = sock.fileno()
        self.slot, self.slots = int(slot), int(slots)
        self.peer = peer
        self.truncated = 0
        self._rcvtimeo = -1.0  # the SO_RCVTIMEO that recv_wait set last (-1: never set)
        self.mmsg = use_mmsg and _LIBC is not None
        if not self.mmsg:
            return
        self._rbuf = ctypes.create_string_buffer(self.slot * self.slots)
        self._rview = memoryview(self._rbuf).cast("B")
        self._riov = (_Iovec * self.slots)()
        self._rvec = (_Mmsghdr * self.slots)()
        base = ctypes.addressof(self._rbuf)
        for i in range(self.slots):
            self._riov[i].iov_base = base + i * self.slot
            self._riov[i].iov_len = self.slot
            self._rvec[i].msg_hdr.msg_iov = ctypes.pointer(self._riov[i])
            self._rvec[i].msg_hdr.msg_iovlen = 1
        self._name = _sockaddr_in(peer)
        self._name_buf = (ctypes.create_string_buffer(self._name, len(self._name))
                          if self._name else None)
        self._siov = (_Iovec * self.slots)()
        self._svec = (_Mmsghdr * self.slots)()
        for i in range(self.slots):
            h = self._svec[i].msg_hdr
            h.msg_iov = ctypes.pointer(self._siov[i])
            h.msg_iovlen = 1
            if self._name_buf is not None:
                h.msg_name = ctypes.addressof(self._name_buf)
                h.msg_namelen = len(self._name)

    def fileno(self) -> int:
        return self.fd

    def recv_all(self) -> tuple[list[bytes], bool]:
        """Every datagram queued now (at most ``slots``), without waiting; and whether the
        queue may hold more (a full batch: call again before waiting)."""
        if not self.mmsg:
            return self._recv_loop()
        n = _LIBC[0](self.fd, self._rvec, self.slots, MSG_DONTWAIT, None)
        if n < 0:
            err = ctypes.get_errno()
            if err in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EINTR):
                return [], False
            if err == errno.ECONNREFUSED:  # UDP: an earlier send found no peer
                return [], True
            raise OSError(err, f"recvmmsg: {errno.errorcode.get(err, err)}")
        return self._taken(n), n == self.slots

    def recv_wait(self, timeout: float | None) -> tuple[list[bytes], bool, bool]:
        """Wait at most ``timeout`` seconds (None: for ever) for the first datagram, then take
        every one queued, in ONE blocking ``recvmmsg`` (``MSG_WAITFORONE``; the wait is the
        socket's ``SO_RCVTIMEO``, set again only when ``timeout`` changes): the datagrams,
        ``more`` (as :meth:`recv_all`) and whether any came (False: the time ran out or a
        signal came). For a blocking socket (the caller checks); else as ``ppoll`` +
        :meth:`recv_all`."""
        if not self.mmsg or self.sock.gettimeout() is not None:
            if not select.select((self.fd,), (), (), timeout)[0]:
                return [], False, False
            out, more = self.recv_all()
            return out, more, True
        t = 0.0 if timeout is None else max(1e-6, timeout)  # SO_RCVTIMEO 0: no time limit
        if t != self._rcvtimeo:
            sec = int(t)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO,
                                 struct.pack("ll", sec, int((t - sec) * 1e6)))
            self._rcvtimeo = t
        n = _LIBC[0](self.fd, self._rvec, self.slots, MSG_WAITFORONE, None)
        if n < 0:
            err = ctypes.get_errno()
            if err in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EINTR):
                return [], False, False
            raise OSError(err, f"recvmmsg: {errno.errorcode.get(err, err)}")
        out = self._taken(n)
        return out, n == self.slots, True

    def _taken(self, n: int) -> list[bytes]:
        out = []
        view, size, vec = self._rview, self.slot, self._rvec
        for i in range(n):
            h = vec[i]
            if h.msg_hdr.msg_flags & MSG_TRUNC:
                self.truncated += 1
                continue
            out.append(bytes(view[i * size:i * size + h.msg_len]))
        return out

    def _recv_loop(self) -> tuple[list[bytes], bool]:
        out = []
        recv = self.sock.recv
        for _ in range(self.slots):
            try:
                out.append(recv(self.slot, MSG_DONTWAIT))
            except (BlockingIOError, InterruptedError):
                return out, False
            except ConnectionRefusedError:
                return out, True
        return out, True

    def send_all(self, datagrams: list[bytes]) -> int:
        """Send ``datagrams`` in order without waiting; returns how many went (fewer when the
        socket's buffer is full: the caller waits for writability and sends the rest)."""
        if not datagrams:
            return 0
        if not self.mmsg or len(datagrams) == 1:  # one: a plain send is the cheaper call
            return self._send_loop(datagrams)
        sent, retried = 0, False
        while sent < len(datagrams):
            chunk = datagrams[sent:sent + self.slots]
            joined = bytearray(b"".join(chunk))  # one buffer; each iovec points into it
            base = ctypes.addressof((ctypes.c_char * len(joined)).from_buffer(joined))
            off = 0
            for i, d in enumerate(chunk):
                iov = self._siov[i]
                iov.iov_base = base + off
                iov.iov_len = len(d)
                off += len(d)
            n = _LIBC[1](self.fd, self._svec, len(chunk), MSG_DONTWAIT)
            if n < 0:
                err = ctypes.get_errno()
                if err == errno.ECONNREFUSED and not retried:  # an earlier ICMP error
                    retried = True
                    continue
                if err in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ENOBUFS, errno.EINTR):
                    return sent
                raise OSError(err, f"sendmmsg: {errno.errorcode.get(err, err)}")
            sent += n
            if n < len(chunk):
                return sent
        return sent

    def _send_loop(self, datagrams: list[bytes]) -> int:
        for i, d in enumerate(datagrams):
            try:
                if self.peer is None:
                    self.sock.send(d, MSG_DONTWAIT)
                else:
                    self.sock.sendto(d, MSG_DONTWAIT, self.peer)
            except (BlockingIOError, InterruptedError):
                return i
            except ConnectionRefusedError:
                continue
            except OSError as exc:
                if exc.errno == errno.ENOBUFS:
                    return i
                raise
        return len(datagrams)
