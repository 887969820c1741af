"""A minimal single-threaded blocking WebSocket client for the latency benchmarks.

The ``websockets`` sync client hands every frame from a reader thread to the caller, which adds thread wake-up
jitter to each round trip; this client reads and writes the socket itself (text frames only, masked as RFC 6455
requires, no extensions), so the measured time is the server's plus the loopback's.
"""

from __future__ import annotations

import base64
import os
import socket
import struct

__all__ = ["RawWebSocket"]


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

    def send(self, text: str) -> None:
        payload = text.encode()
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        m = self.mask
        masked = bytes(b ^ m[i & 3] for i, b in enumerate(payload))
        self.sock.sendall(header + m + masked)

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
                m = self.mask
                self.sock.sendall(struct.pack("!BB", 0x8A, 0x80 | len(payload)) + m
                                  + bytes(b ^ m[i & 3] for i, b in enumerate(payload)))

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
            self.sock.sendall(struct.pack("!BB", 0x88, 0x80) + self.mask)
        except OSError:
            pass
        self.sock.close()
