"""Single-threaded WebSocket stream drivers for the latency benchmarks (raw sockets, no reader thread).

The ``websockets`` sync client hands every frame from a reader thread to the caller, which adds thread wake-up
jitter to each round trip; :class:`RawWebSocket` reads and writes the socket itself (text frames only, masked as
RFC 6455 requires, no extensions, ``TCP_NODELAY``), so the measured time is the server's plus the loopback's.

:func:`run_streams` drives ``n`` streams -- ``n`` separate connections, each with its own 1 kHz schedule -- from
one ``select`` loop: it waits until ``spin_s`` before the next due slot, then polls (zero-timeout ``select``)
until the slot, sends, and timestamps every reply when it is read. :func:`wake_floor` runs the same wait with no
I/O, so a late wake-up of the machine itself (not of the service) can be told apart. :func:`set_realtime` (the
server's ``--realtime-priority``) puts the calling thread under ``SCHED_FIFO``, as a cell's control loop runs.
"""

from __future__ import annotations

import base64
import gc
import os
import select
import socket
import struct
import time

import numpy as np

from graspprim.service.cli import set_realtime

__all__ = ["RawWebSocket", "run_streams", "set_realtime", "wake_floor"]


class RawWebSocket:
    """``RawWebSocket(host, port, path)``; ``send(text)``, ``recv() -> str``, ``close()``."""

    def __init__(self, host: str, port: int, path: str, timeout: float = 10.0) -> None:
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n")
        self.sock.sendall(request.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("connection closed during the WebSocket handshake")
            head += chunk
        status, _, rest = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise ConnectionError(f"handshake refused: {status[:200]!r}")
        self.buf = bytearray(rest)
        self.mask = os.urandom(4)

    def _masked(self, opcode: int, payload: bytes) -> bytes:
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
        key = int.from_bytes((self.mask * (n // 4 + 1))[:n], "big")
        return header + self.mask + (int.from_bytes(payload, "big") ^ key).to_bytes(n, "big")

    def frame(self, text: str) -> bytes:
        """The masked text frame of ``text`` (encode once, send many times with :meth:`send_frame`)."""
        return self._masked(0x1, text.encode())

    def send(self, text: str) -> None:
        self.sock.sendall(self.frame(text))

    def send_frame(self, frame: bytes) -> None:
        self.sock.sendall(frame)

    def recv(self) -> str:
        """Block until one complete text frame has arrived (answering pings on the way)."""
        while (text := self._frame()) is None:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("connection closed")
            self.buf += chunk
        return text

    def fileno(self) -> int:
        return self.sock.fileno()

    def _frame(self) -> str | None:
        """Pop one complete text frame from the buffer (answering pings), or ``None`` if none is complete."""
        while True:
            if len(self.buf) < 2:
                return None
            b0, b1 = self.buf[0], self.buf[1]
            n, off = b1 & 0x7F, 2
            if n == 126:
                if len(self.buf) < 4:
                    return None
                n, off = struct.unpack("!H", self.buf[2:4])[0], 4
            elif n == 127:
                if len(self.buf) < 10:
                    return None
                n, off = struct.unpack("!Q", self.buf[2:10])[0], 10
            if len(self.buf) < off + n:
                return None
            payload = bytes(self.buf[off:off + n])
            del self.buf[:off + n]
            opcode = b0 & 0x0F
            if opcode == 0x1:
                return payload.decode()
            if opcode == 0x8:
                raise ConnectionError("server closed the stream")
            if opcode == 0x9:
                self.sock.sendall(self._masked(0xA, payload))

    def read_available(self) -> list[str]:
        """Read what the socket holds now (call when select says readable); return the complete text frames."""
        chunk = self.sock.recv(65536)
        if not chunk:
            raise ConnectionError("connection closed")
        self.buf += chunk
        out = []
        while (frame := self._frame()) is not None:
            out.append(frame)
        return out

    def close(self) -> None:
        try:
            self.sock.sendall(self._masked(0x8, b""))
        except OSError:
            pass
        self.sock.close()


def _start(start_at: float | None) -> float:
    """``perf_counter`` time of the wall-clock ``start_at`` (so child processes share one schedule)."""
    return time.perf_counter() + (0.02 if start_at is None else start_at - time.time())


def run_streams(port: int, path: str, texts: list[str], *, n_streams: int = 1, seconds: float = 10.0,
                rate_hz: float = 1000.0, offsets_s: list[float] | None = None, start_at: float | None = None,
                spin_s: float = 0.0, warmup: int = 200) -> dict:
    """``n_streams`` connections to ``path``, stream ``k`` sending ``texts[i % len]`` at its slots
    ``t0 + offsets_s[k] + i / rate_hz`` (seconds) whether or not the previous reply came back.

    Returns:
        ``{"slot", "sent", "recv"}``: float arrays ``(n_streams, n)`` of ``perf_counter`` seconds (``recv`` is NaN
        for a reply that never came), and ``errors`` (error replies).
    """
    socks = [RawWebSocket("127.0.0.1", port, path) for _ in range(n_streams)]
    period, n = 1.0 / rate_hz, int(seconds * rate_hz)
    offsets = np.asarray(offsets_s if offsets_s is not None else [0.0] * n_streams, dtype=np.float64)
    frames = [[ws.frame(t) for t in texts] for ws in socks]
    for ws, fr in zip(socks, frames, strict=True):
        for i in range(warmup):
            ws.send_frame(fr[i % len(texts)])
            ws.recv()
    by_fd = {ws.fileno(): k for k, ws in enumerate(socks)}
    gc.collect()  # before the schedule is fixed: a full collection of a large heap can take a second
    slot = _start(start_at) + offsets[:, None] + np.arange(n)[None, :] * period
    sent = np.full((n_streams, n), np.nan)
    recv = np.full((n_streams, n), np.nan)
    nxt, got, errors, m = [0] * n_streams, [0] * n_streams, 0, len(texts)
    slots = slot.tolist()
    clock, sel = time.perf_counter, select.select
    gc.disable()  # the timed loop makes no reference cycles; a collection would be a client-side stall
    try:
        end = slot[:, -1].max() + 1.0
        while True:
            pending = [k for k in range(n_streams) if nxt[k] < n]
            if not pending and got == nxt:
                break
            k = min(pending, key=lambda s: slots[s][nxt[s]]) if pending else -1
            due = slots[k][nxt[k]] if pending else end
            now = clock()
            if now > end:
                break
            readable = sel(socks, [], [], max(0.0, due - now - spin_s))[0]
            for ws in readable:
                s = by_fd[ws.fileno()]
                for reply in ws.read_available():
                    recv[s, got[s]] = clock()
                    got[s] += 1
                    errors += reply.startswith('{"error"')
            if pending and clock() >= due:
                i = nxt[k]
                sent[k, i] = clock()
                socks[k].send_frame(frames[k][i % m])
                nxt[k] = i + 1
    finally:
        gc.enable()
        for ws in socks:
            ws.close()
    return {"slot": slot, "sent": sent, "recv": recv, "errors": errors}


def wake_floor(seconds: float = 10.0, rate_hz: float = 1000.0, spin_s: float = 0.0) -> np.ndarray:
    """The wait of :func:`run_streams` with no sockets: how late (seconds) this process resumes at each slot."""
    period, n = 1.0 / rate_hz, int(seconds * rate_hz)
    late = np.empty(n)
    t0, clock, sel = _start(None), time.perf_counter, select.select
    for i in range(n):
        due = t0 + i * period
        while (now := clock()) < due:
            sel([], [], [], max(0.0, due - now - spin_s))
        late[i] = now - due
    return late
