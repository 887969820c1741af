"""A client of the service's stop stream (``WS /v1/stop/stream``), blocking or asyncio: groups in, decisions out.

One connection is one grasp execution: the server keeps the groups it has seen on the connection, so a model
with history (the temporal GRU) sees the execution so far. The client keeps them too: when the link drops it
reconnects with exponential backoff (:class:`Backoff`) and replays the execution's groups before the next one,
so a decision after a reconnect is the one an unbroken stream would have given. :meth:`StopStreamClient.reset`
starts the next execution (a new connection, an empty history).

The server's error replies become exceptions carrying its message and field: a group that fails validation
raises :class:`GroupRejectedError` and the stream goes on; a model that is not loaded (or not a stop model)
raises :class:`ModelUnavailableError` and is not retried. A server that stays unreachable after the backoff's
attempts raises :class:`StreamUnavailableError`.

Example::

    from graspprim.client import StopStreamClient

    with StopStreamClient("ws://127.0.0.1:8000", model="dt") as stream:
        d = stream.decide(mode=2, tactile=[1, 1, 0, 0, 1, 0, 0, 0], pressure=[1, 0, 0, 0, 0, 0, 0, 0], angle_deg=62.5)
        if d.stop: ...
"""

from __future__ import annotations

import asyncio
import json
import socket
import time
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import quote, urlsplit

from graspprim.errors import GraspPrimError

__all__ = ["AsyncStopStreamClient", "Backoff", "ClientError", "Decision", "GroupRejectedError",
           "ModelUnavailableError", "StopStreamClient", "StreamUnavailableError", "stream_url"]

STREAM_PATH = "/v1/stop/stream"
_POLICY_VIOLATION = 1008  # the server's close code for an unknown model / wrong task
_REPLAY_LIMIT = 4096  # groups of one execution kept for replay after a reconnect


class ClientError(GraspPrimError):
    """Root of the client's errors."""


class StreamUnavailableError(ClientError):
    """The stream could not be (re)opened within the backoff's attempts; the message has the last cause."""


class ServerError(ClientError):
    """An error reply of the server: ``message`` and the ``field`` it names (e.g. ``tactile.3``), ``seq``."""

    def __init__(self, message: str, field: str | None = None, seq: Any = None) -> None:
        super().__init__(message if field is None or field in message else f"{message} (field {field})")
        self.message, self.field, self.seq = message, field, seq


class GroupRejectedError(ServerError, ValueError):
    """The server refused one group (validation); the stream stays open and the group is not in its history."""


class ModelUnavailableError(ServerError):
    """The server has no stop model of that name (or it is not a stop model); it closed the stream."""


@dataclass(frozen=True)
class Backoff:
    """Reconnection schedule: wait ``initial_s * factor**k`` (at most ``max_s``) before attempt k+1.

    Attributes:
        initial_s: First wait, seconds (> 0).
        factor: Growth per attempt (>= 1).
        max_s: Longest wait, seconds.
        attempts: Connection attempts per (re)connect before :class:`StreamUnavailableError` (>= 1).
    """

    initial_s: float = 0.05
    factor: float = 2.0
    max_s: float = 2.0
    attempts: int = 6

    def __post_init__(self) -> None:
        for name, ok, allowed in (("initial_s", self.initial_s > 0, "> 0"), ("factor", self.factor >= 1, ">= 1"),
                                  ("max_s", self.max_s >= self.initial_s, ">= initial_s"),
                                  ("attempts", isinstance(self.attempts, int) and self.attempts >= 1, "an int >= 1")):
            if not ok:
                raise ValueError(f"Backoff.{name} must be {allowed}, got {getattr(self, name)!r}")

    def delays(self) -> list[float]:
        """Waits before attempts 2..attempts, seconds."""
        return [min(self.max_s, self.initial_s * self.factor**k) for k in range(self.attempts - 1)]


@dataclass(frozen=True)
class Decision:
    """One reply: ``stop`` (stop closing now), ``p_hold`` (probability that stopping now holds), the model's
    name and version, and the ``seq`` the group was sent with."""

    stop: bool
    p_hold: float
    model: str
    version: str
    seq: Any


def stream_url(base: str, model: str | None = None) -> str:
    """``ws://host:port/v1/stop/stream[?model=NAME]`` from a base URL (``ws``, ``wss``, ``http`` or ``https``)."""
    parts = urlsplit(base if "://" in base else f"ws://{base}")
    scheme = {"http": "ws", "https": "wss", "ws": "ws", "wss": "wss"}.get(parts.scheme)
    if scheme is None or not parts.netloc:
        raise ValueError(f"url must be ws://, wss://, http:// or https:// with a host, got {base!r}")
    path = parts.path.rstrip("/")
    path = path if path.endswith(STREAM_PATH) else path + STREAM_PATH
    return f"{scheme}://{parts.netloc}{path}" + (f"?model={quote(model)}" if model else "")


def _bits(name: str, value: int | Sequence[int]) -> list[int]:
    """8 switch bits from a list or an int mask (bit i = switch i, as the C export takes them)."""
    if isinstance(value, int) and not isinstance(value, bool):
        if not 0 <= value <= 255:
            raise ValueError(f"{name} as a mask must be 0..255, got {value}")
        return [(value >> i) & 1 for i in range(8)]
    return [int(v) for v in value]


def encode_group(mode: int | str, tactile: int | Sequence[int], pressure: int | Sequence[int], angle_deg: float,
                 load_nm: float | None = None, *, seq: Any) -> str:
    """The JSON text of one stream message (``load_nm``, the servo load in N·m, only when given)."""
    message = {"mode": mode, "tactile": _bits("tactile", tactile), "pressure": _bits("pressure", pressure),
               "angle_deg": float(angle_deg), "seq": seq}
    if load_nm is not None:
        message["load_nm"] = float(load_nm)
    return json.dumps(message)


def _group_args(group: dict[str, Any]) -> tuple[Any, Any, Any, Any, Any]:
    missing = [k for k in ("mode", "tactile", "pressure", "angle_deg") if k not in group]
    if missing:
        raise ValueError(f"group lacks {missing}; expected mode, tactile, pressure, angle_deg (and load_nm for a "
                         "paper+load model)")
    return group["mode"], group["tactile"], group["pressure"], group["angle_deg"], group.get("load_nm")


def _parse(text: str | bytes) -> dict[str, Any]:
    reply = json.loads(text)
    if not isinstance(reply, dict):
        raise ClientError(f"unexpected reply from the stream: {str(text)[:200]}")
    return reply


def _decision(reply: dict[str, Any]) -> Decision:
    return Decision(bool(reply["stop"]), float(reply["p_hold"]), str(reply["model"]), str(reply["version"]),
                    reply.get("seq"))


class _Execution:
    """What both clients share: sequence numbers and the groups of the current execution (for replay)."""

    def __init__(self) -> None:
        self.seq = 0
        self.sent: deque[str] = deque(maxlen=_REPLAY_LIMIT)

    def message(self, group: tuple[Any, Any, Any, Any, Any]) -> tuple[str, int]:
        self.seq += 1
        return encode_group(*group, seq=self.seq), self.seq

    def answered(self, texts: list[str], replies: list[dict[str, Any]]) -> tuple[list[Decision], tuple | None]:
        """Decisions of the accepted groups (which enter the replay log) and the first error reply as
        ``(message, field, seq)``, or ``None``."""
        decisions, first_error = [], None
        for text, reply in zip(texts, replies, strict=True):
            if "error" in reply:
                first_error = first_error or (reply["error"], reply.get("field"), reply.get("seq"))
                continue
            self.sent.append(text)
            decisions.append(_decision(reply))
        return decisions, first_error


def _nodelay(sock: Any) -> None:
    if sock is not None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


class StopStreamClient:
    """Blocking client of ``WS /v1/stop/stream``.

    Args:
        url: The service's base URL (``ws://127.0.0.1:8000``; ``http://`` works too) or the stream's URL.
        model: Stop model name (``None``: the service's default).
        timeout_s: Longest wait for one reply (and for opening the connection), seconds.
        backoff: Reconnection schedule.
        api_key: Sent as ``X-API-Key`` when given.
    """

    def __init__(self, url: str = "ws://127.0.0.1:8000", model: str | None = None, *, timeout_s: float = 5.0,
                 backoff: Backoff | None = None, api_key: str | None = None) -> None:
        self.url = stream_url(url, model)
        self.timeout_s = float(timeout_s)
        self.backoff = backoff or Backoff()
        self.headers = {"X-API-Key": api_key} if api_key else None
        self.reconnects = 0
        self._ws: Any = None
        self._execution = _Execution()

    def __enter__(self) -> StopStreamClient:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _open(self) -> Any:
        import inspect

        from websockets.sync.client import connect

        # websockets >= 17 warns unless a directly returned connection is asked for (we reconnect ourselves)
        direct = {"legacy": True} if "legacy" in inspect.signature(connect).parameters else {}
        last: Exception | None = None
        for wait in [0.0, *self.backoff.delays()]:
            time.sleep(wait)
            try:
                ws = connect(self.url, open_timeout=self.timeout_s, compression=None, proxy=None,
                             additional_headers=self.headers, **direct)
                _nodelay(getattr(ws, "socket", None))
                return ws
            except (OSError, TimeoutError) as exc:
                last = exc
            except Exception as exc:  # noqa: BLE001 - handshake refusals (HTTP status) are not retried
                raise StreamUnavailableError(f"{self.url}: the server refused the stream ({exc})") from exc
        raise StreamUnavailableError(f"{self.url}: no connection after {self.backoff.attempts} attempts "
                                     f"({type(last).__name__}: {last})")

    def connect(self) -> StopStreamClient:
        """Open the stream (with backoff); a no-op when it is open."""
        if self._ws is None:
            self._ws = self._open()
        return self

    def _reconnect(self) -> None:
        self._drop()
        self._ws = self._open()
        self.reconnects += 1
        replay = list(self._execution.sent)
        for text in replay:
            self._ws.send(text)
        for _ in replay:
            self._ws.recv(timeout=self.timeout_s)

    def _drop(self) -> None:
        if self._ws is not None:
            try:
                self._ws.close()
            except Exception:  # noqa: BLE001 - the link is already gone
                pass
        self._ws = None

    def _refusal(self, closed: Any) -> ModelUnavailableError:
        """The server's error for a stream it closed at once (its text frame arrived before the close)."""
        try:
            reply = _parse(self._ws.recv(timeout=0.2))
        except Exception:  # noqa: BLE001 - nothing pending: the close reason is all there is
            reply = {}
        self._drop()
        return ModelUnavailableError(reply.get("error") or closed.rcvd.reason or "the server closed the stream "
                                     "(policy violation: no such stop model)", reply.get("field"))

    def _unavailable(self, reply: Any) -> bool:
        """After an error reply without seq: True when the server also closed the stream (unknown model)."""
        from websockets.exceptions import ConnectionClosed

        try:
            self._ws.recv(timeout=0.2)
        except TimeoutError:
            return False
        except ConnectionClosed as exc:
            return exc.rcvd is not None and exc.rcvd.code == _POLICY_VIOLATION
        raise ClientError(f"unexpected extra reply after an error: {reply}")

    def _roundtrip(self, texts: list[str]) -> list[dict[str, Any]]:
        from websockets.exceptions import ConnectionClosed

        self.connect()
        for attempt in range(2):
            try:
                for text in texts:
                    self._ws.send(text)
                return [_parse(self._ws.recv(timeout=self.timeout_s)) for _ in texts]
            except TimeoutError as exc:
                self._drop()  # a late reply would answer the next group: start over on the next call
                raise ClientError(f"no reply from {self.url} within {self.timeout_s} s") from exc
            except (ConnectionClosed, OSError) as exc:
                if isinstance(exc, ConnectionClosed) and exc.rcvd is not None and exc.rcvd.code == _POLICY_VIOLATION:
                    raise self._refusal(exc) from exc
                if attempt:
                    raise StreamUnavailableError(f"{self.url}: the stream dropped again after a reconnect") from exc
                self._reconnect()
        raise AssertionError("unreachable")

    def _results(self, texts: list[str], replies: list[dict[str, Any]]) -> list[Decision]:
        decisions, err = self._execution.answered(texts, replies)
        if err is not None:
            if err[2] is None and (err[1] == "query.model" or self._unavailable(err)):
                self._drop()
                raise ModelUnavailableError(*err)
            raise GroupRejectedError(*err)
        return decisions

    def decide(self, mode: int | str, tactile: int | Sequence[int], pressure: int | Sequence[int],
               angle_deg: float, load_nm: float | None = None) -> Decision:
        """The stop decision for one group (mode 1 fingertip / 2 palm / 3 wrapping or its name; 8 tactile and
        8 pressure bits, as lists or int masks with bit i = switch i; the motor angle in degrees; the servo load
        in N·m, which a ``paper+load`` model needs and a ``paper`` model ignores).

        Raises:
            GroupRejectedError: the server refused the group (message and field from the server).
            ModelUnavailableError: the model is not loaded or not a stop model.
            StreamUnavailableError: no connection within the backoff's attempts.
            ClientError: no reply within ``timeout_s``.
        """
        text, _ = self._execution.message((mode, tactile, pressure, angle_deg, load_nm))
        return self._results([text], self._roundtrip([text]))[0]

    def decide_many(self, groups: Iterable[dict[str, Any]]) -> list[Decision]:
        """Decisions for consecutive groups of the execution (dicts with mode, tactile, pressure, angle_deg),
        sent back to back and answered in order. Raises as :meth:`decide` at the first refused group, after
        the others were answered (and entered the history)."""
        texts = [self._execution.message(_group_args(g))[0] for g in groups]
        return self._results(texts, self._roundtrip(texts)) if texts else []

    def reset(self) -> None:
        """End this execution: the next group opens a new connection with an empty history."""
        self._drop()
        self._execution = _Execution()

    def close(self) -> None:
        self._drop()


class AsyncStopStreamClient:
    """The asyncio twin of :class:`StopStreamClient` (same arguments, ``await`` the same methods)."""

    def __init__(self, url: str = "ws://127.0.0.1:8000", model: str | None = None, *, timeout_s: float = 5.0,
                 backoff: Backoff | None = None, api_key: str | None = None) -> None:
        self.url = stream_url(url, model)
        self.timeout_s = float(timeout_s)
        self.backoff = backoff or Backoff()
        self.headers = {"X-API-Key": api_key} if api_key else None
        self.reconnects = 0
        self._ws: Any = None
        self._execution = _Execution()

    async def __aenter__(self) -> AsyncStopStreamClient:
        return await self.connect()

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def _open(self) -> Any:
        from websockets.asyncio.client import connect

        last: Exception | None = None
        for wait in [0.0, *self.backoff.delays()]:
            await asyncio.sleep(wait)
            try:
                ws = await connect(self.url, open_timeout=self.timeout_s, compression=None, proxy=None,
                                   additional_headers=self.headers)
                _nodelay(ws.transport.get_extra_info("socket"))
                return ws
            except (OSError, TimeoutError) as exc:
                last = exc
            except Exception as exc:  # noqa: BLE001
                raise StreamUnavailableError(f"{self.url}: the server refused the stream ({exc})") from exc
        raise StreamUnavailableError(f"{self.url}: no connection after {self.backoff.attempts} attempts "
                                     f"({type(last).__name__}: {last})")

    async def connect(self) -> AsyncStopStreamClient:
        """Open the stream (with backoff); a no-op when it is open."""
        if self._ws is None:
            self._ws = await self._open()
        return self

    async def _drop(self) -> None:
        if self._ws is not None:
            try:
                await self._ws.close()
            except Exception:  # noqa: BLE001
                pass
        self._ws = None

    async def _recv(self) -> dict[str, Any]:
        return _parse(await asyncio.wait_for(self._ws.recv(), self.timeout_s))

    async def _reconnect(self) -> None:
        await self._drop()
        self._ws = await self._open()
        self.reconnects += 1
        replay = list(self._execution.sent)
        for text in replay:
            await self._ws.send(text)
        for _ in replay:
            await self._recv()

    async def _roundtrip(self, texts: list[str]) -> list[dict[str, Any]]:
        from websockets.exceptions import ConnectionClosed

        await self.connect()
        for attempt in range(2):
            try:
                for text in texts:
                    await self._ws.send(text)
                return [await self._recv() for _ in texts]
            except TimeoutError as exc:
                await self._drop()
                raise ClientError(f"no reply from {self.url} within {self.timeout_s} s") from exc
            except (ConnectionClosed, OSError) as exc:
                if isinstance(exc, ConnectionClosed) and exc.rcvd is not None and exc.rcvd.code == _POLICY_VIOLATION:
                    raise await self._refusal(exc) from exc
                if attempt:
                    raise StreamUnavailableError(f"{self.url}: the stream dropped again after a reconnect") from exc
                await self._reconnect()
        raise AssertionError("unreachable")

    async def _refusal(self, closed: Any) -> ModelUnavailableError:
        """As :meth:`StopStreamClient._refusal`."""
        try:
            reply = _parse(await asyncio.wait_for(self._ws.recv(), 0.2))
        except Exception:  # noqa: BLE001
            reply = {}
        await self._drop()
        return ModelUnavailableError(reply.get("error") or closed.rcvd.reason or "the server closed the stream "
                                     "(policy violation: no such stop model)", reply.get("field"))

    async def _unavailable(self) -> bool:
        from websockets.exceptions import ConnectionClosed

        try:
            await asyncio.wait_for(self._ws.recv(), 0.2)
        except TimeoutError:
            return False
        except ConnectionClosed as exc:
            return exc.rcvd is not None and exc.rcvd.code == _POLICY_VIOLATION
        return False

    async def _results(self, texts: list[str], replies: list[dict[str, Any]]) -> list[Decision]:
        decisions, err = self._execution.answered(texts, replies)
        if err is not None:
            if err[2] is None and (err[1] == "query.model" or await self._unavailable()):
                await self._drop()
                raise ModelUnavailableError(*err)
            raise GroupRejectedError(*err)
        return decisions

    async def decide(self, mode: int | str, tactile: int | Sequence[int], pressure: int | Sequence[int],
                     angle_deg: float, load_nm: float | None = None) -> Decision:
        """As :meth:`StopStreamClient.decide`."""
        text, _ = self._execution.message((mode, tactile, pressure, angle_deg, load_nm))
        return (await self._results([text], await self._roundtrip([text])))[0]

    async def decide_many(self, groups: Iterable[dict[str, Any]]) -> list[Decision]:
        """As :meth:`StopStreamClient.decide_many`."""
        texts = [self._execution.message(_group_args(g))[0] for g in groups]
        return await self._results(texts, await self._roundtrip(texts)) if texts else []

    async def reset(self) -> None:
        """End this execution: the next group opens a new connection with an empty history."""
        await self._drop()
        self._execution = _Execution()

    async def close(self) -> None:
        await self._drop()
