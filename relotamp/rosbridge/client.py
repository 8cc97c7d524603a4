"""A small rosbridge v2 client on asyncio + `websockets` (no ROS, no Twisted).

Why not roslibpy: its Twisted reactor runs in a thread and cannot be restarted in one
process, so a test suite (or a CLI that reconnects) gets one connection per process; this
client is plain asyncio, one `asyncio.run` per run, as many as needed.

Operations (rosbridge v2 JSON, every request carrying an `id`): advertise, unadvertise,
publish, subscribe, unsubscribe, call_service.  Incoming `publish` messages go to the
topic's callbacks; `status` messages are kept (`statuses`) and an error status fails the
request that caused it when the caller waits for it.  A lost link is noticed at once when
the socket closes and within `ping_timeout` seconds when it goes silent (websocket pings
every `ping_interval`); after that every send raises `LinkError`.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import select
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlparse

from relotamp.errors import InputError, RelotampError

Callback = Callable[[dict[str, Any], float], None]
"""A subscription callback: the message dict and its receive time (`time.monotonic()`)."""


class LinkError(RelotampError):
    """The websocket to rosbridge could not be opened, or was lost (exit code 1)."""


def check_url(url: str) -> str:
    """A `ws://` or `wss://` URL with a host; InputError otherwise (before any connect)."""
    parsed = urlparse(url)
    if parsed.scheme not in ("ws", "wss") or not parsed.hostname:
        raise InputError(f"bad rosbridge URL {url!r}: expected ws://HOST:PORT (rosbridge listens on 9090)")
    try:
        parsed.port  # noqa: B018 - raises ValueError on a bad port
    except ValueError:
        raise InputError(f"bad rosbridge URL {url!r}: the port is not a number in 0-65535") from None
    return url


@dataclass(frozen=True)
class Status:
    """A rosbridge `status` message: level (error, warning, info), text, request id."""

    level: str
    msg: str
    id: str | None


class RosbridgeClient:
    """One websocket to a rosbridge server; use `async with` or `connect()`/`close()`."""

    def __init__(self, url: str, *, ping_interval: float = 0.25, ping_timeout: float = 0.5, open_timeout: float = 3.0):
        self.url = check_url(url)
        self.ping_interval = ping_interval
        self.ping_timeout = ping_timeout
        self.open_timeout = open_timeout
        self.statuses: list[Status] = []
        self.lost_reason: str | None = None
        self.last_receive = 0.0
        self._ws: Any = None
        self._reader: asyncio.Task | None = None
        self._lost = asyncio.Event()
        self._ids = itertools.count(1)
        self._subs: dict[str, dict[str, Callback]] = {}
        self._advertised: dict[str, str] = {}
        self._pending: dict[str, asyncio.Future] = {}
        self._closing = False
        #: messages dispatched so far (`catch_up` watches it)
        self.received = 0

    async def __aenter__(self) -> RosbridgeClient:
        await self.connect()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # -- link -------------------------------------------------------------------------
    async def connect(self) -> None:
        """Open the websocket; LinkError if refused, unreachable or not a websocket."""
        from websockets.asyncio.client import connect

        try:
            self._ws = await connect(
                self.url,
                ping_interval=self.ping_interval,
                ping_timeout=self.ping_timeout,
                open_timeout=self.open_timeout,
                close_timeout=0.5,
                max_queue=256,
            )
        except (OSError, TimeoutError) as exc:
            raise LinkError(f"cannot connect to rosbridge at {self.url}: {exc or type(exc).__name__}") from None
        except Exception as exc:  # websockets' handshake errors (InvalidHandshake, InvalidURI...)
            raise LinkError(f"cannot connect to rosbridge at {self.url}: {exc}") from None
        self.last_receive = time.monotonic()
        self._reader = asyncio.get_running_loop().create_task(self._read())

    @property
    def connected(self) -> bool:
        return self._ws is not None and self.lost_reason is None

    async def wait_lost(self) -> str:
        """Wait until the link is lost; the reason."""
        await self._lost.wait()
        return self.lost_reason or "link closed"

    def _mark_lost(self, reason: str) -> None:
        if self.lost_reason is None:
            self.lost_reason = reason
            self._lost.set()
            for fut in self._pending.values():
                if not fut.done():
                    fut.set_exception(LinkError(f"rosbridge link lost: {reason}"))

    async def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            async for raw in self._ws:
                self.last_receive = time.monotonic()
                self._dispatch(raw)
            self._mark_lost("the server closed the connection")
        except ConnectionClosed as exc:
            if exc.rcvd is not None:
                self._mark_lost(f"the server closed the connection ({exc.rcvd.code})")
            elif "ping" in str(exc):
                self._mark_lost(f"no answer to pings within {self.ping_timeout:g} s")
            else:
                self._mark_lost("the connection was cut")
        except asyncio.CancelledError:
            self._mark_lost("client closed")
            raise
        except Exception as exc:  # a bug in a callback must not hide the link state
            self._mark_lost(f"reader failed: {type(exc).__name__}: {exc}")

    def _dispatch(self, raw: str | bytes) -> None:
        self.received += 1
        try:
            data = json.loads(raw)
        except ValueError:
            self.statuses.append(Status("error", "undecodable message from the server", None))
            return
        if not isinstance(data, dict):
            return
        op = data.get("op")
        if op == "publish":
            topic, msg = data.get("topic"), data.get("msg")
            if isinstance(msg, dict):
                now = time.monotonic()
                for callback in list(self._subs.get(topic, {}).values()):
                    callback(msg, now)
        elif op == "status":
            status = Status(str(data.get("level", "")), str(data.get("msg", "")), data.get("id"))
            self.statuses.append(status)
            fut = self._pending.get(status.id) if status.id else None
            if fut is not None and not fut.done() and status.level == "error":
                fut.set_exception(LinkError(f"rosbridge refused request {status.id}: {status.msg}"))
        elif op == "service_response":
            fut = self._pending.get(data.get("id"))
            if fut is not None and not fut.done():
                if data.get("result", True):
                    fut.set_result(data.get("values") or {})
                else:
                    fut.set_exception(LinkError(f"service {data.get('service')} failed: {data.get('values')}"))

    async def catch_up(self, max_turns: int = 64) -> None:
        """Let the reader dispatch what has already arrived.

        After a stall of this process (the OS gave the CPU to others, a long computation)
        messages wait in the socket and in websockets' queue, and a check made at once
        would judge the poses by what was read, not by what arrived.  Yields to the loop
        until, for three turns running, the socket has no unread bytes and nothing new was
        dispatched (a read, its frames, the reader's turn); at most `max_turns` turns."""
        fd = self._socket_fd()
        quiet = 0
        for _ in range(max_turns):
            before = self.received
            await asyncio.sleep(0)
            pending = fd is not None and bool(select.select([fd], [], [], 0)[0])
            quiet = quiet + 1 if self.received == before and not pending else 0
            if quiet >= 3 or not self.connected:
                return

    def _socket_fd(self) -> int | None:
        transport = getattr(self._ws, "transport", None)
        sock = transport.get_extra_info("socket") if transport is not None else None
        try:
            return sock.fileno() if sock is not None else None
        except (OSError, ValueError):
            return None

    async def close(self) -> None:
        """Unadvertise and unsubscribe what this client opened, then close (idempotent)."""
        if self._ws is None or self._closing:
            return
        self._closing = True
        if self.lost_reason is None:
            try:
                for topic in list(self._advertised):
                    await self.unadvertise(topic)
                for topic in list(self._subs):
                    await self.unsubscribe(topic)
            except LinkError:
                pass
        with contextlib.suppress(Exception):  # closing a broken socket: nothing more to do
            await asyncio.wait_for(self._ws.close(), timeout=1.0)
        if self._reader is not None:
            self._reader.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._reader
        self._mark_lost("client closed")

    # -- operations -------------------------------------------------------------------
    def _next_id(self, op: str) -> str:
        return f"{op}:{next(self._ids)}"

    async def _send(self, data: dict[str, Any]) -> None:
        from websockets.exceptions import ConnectionClosed

        if self._ws is None:
            raise LinkError("not connected to rosbridge")
        if self.lost_reason is not None:
            raise LinkError(f"rosbridge link lost: {self.lost_reason}")
        try:
            await self._ws.send(json.dumps(data, separators=(",", ":")))
        except ConnectionClosed as exc:
            self._mark_lost(f"the connection closed ({exc})")
            raise LinkError(f"rosbridge link lost: {self.lost_reason}") from None

    async def advertise(self, topic: str, msg_type: str, *, latch: bool = False, queue_size: int = 1) -> str:
        """Announce that this client publishes `topic` of `msg_type`; the request id."""
        rid = self._next_id("advertise")
        await self._send(
            {"op": "advertise", "id": rid, "topic": topic, "type": msg_type, "latch": latch, "queue_size": queue_size}
        )
        self._advertised[topic] = rid
        return rid

    async def unadvertise(self, topic: str) -> None:
        rid = self._advertised.pop(topic, None)
        if rid is not None:
            await self._send({"op": "unadvertise", "id": rid, "topic": topic})

    async def publish(self, topic: str, msg: dict[str, Any]) -> None:
        """Publish on an advertised topic."""
        await self._send({"op": "publish", "id": self._next_id("publish"), "topic": topic, "msg": msg})

    async def subscribe(
        self, topic: str, msg_type: str, callback: Callback, *, throttle_rate: int = 0, queue_length: int = 1
    ) -> str:
        """Receive `topic` in `callback(msg, receive_time)`; the subscription id (one
        client may subscribe to a topic several times, each id its own)."""
        rid = self._next_id("subscribe")
        self._subs.setdefault(topic, {})[rid] = callback
        await self._send(
            {
                "op": "subscribe",
                "id": rid,
                "topic": topic,
                "type": msg_type,
                "throttle_rate": throttle_rate,
                "queue_length": queue_length,
            }
        )
        return rid

    async def unsubscribe(self, topic: str, sub_id: str | None = None) -> None:
        """End one subscription (`sub_id`) or every one of this client on `topic`."""
        subs = self._subs.get(topic, {})
        ids = [sub_id] if sub_id is not None else list(subs)
        for rid in ids:
            if subs.pop(rid, None) is not None:
                await self._send({"op": "unsubscribe", "id": rid, "topic": topic})
        if not subs:
            self._subs.pop(topic, None)

    async def call_service(self, service: str, args: dict[str, Any] | None = None, timeout: float = 2.0) -> dict:
        """Call a ROS service through rosbridge; its `values`.  LinkError on failure or
        timeout."""
        rid = self._next_id("call_service")
        fut = asyncio.get_running_loop().create_future()
        self._pending[rid] = fut
        try:
            await self._send({"op": "call_service", "id": rid, "service": service, "args": args or {}})
            return await asyncio.wait_for(fut, timeout)
        except TimeoutError:
            raise LinkError(f"service {service} did not answer within {timeout:g} s") from None
        finally:
            self._pending.pop(rid, None)
