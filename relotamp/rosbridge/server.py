"""A rosbridge v2 routing server on asyncio + `websockets`, for the simulated MuSHR.

It does what rosbridge does between its websocket clients and ROS, with an in-process
"ROS side" instead of ROS: clients advertise, publish, subscribe and unsubscribe; a
message published by a client reaches every subscriber of the topic (other clients, the
same client, and local callbacks); a local node (the simulator) publishes with
`local_publish` and listens with `local_subscribe`.  Topic types are checked as ROS would:
a subscribe or advertise with another type than the topic's gets an error `status`.
`call_service` answers rosapi's `/rosapi/topics` and `/rosapi/topic_type`, which is how a
client lists topics on a real rosbridge (rosapi is launched with it by default).

Faults for tests: `drop_links("close")` closes every client socket; `drop_links("silent")`
stops reading and writing them without closing (a cable pulled), which a client notices
by its ping timeout.  Binds 127.0.0.1 by default; port 0 picks a free port.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

LocalCallback = Callable[[dict[str, Any]], None]


@dataclass(eq=False)
class _Session:
    ws: Any
    subs: dict[str, set[str]] = field(default_factory=dict)  # topic -> subscription ids
    adverts: dict[str, str] = field(default_factory=dict)  # topic -> type
    silent: bool = False


class RosbridgeServer:
    """Routes rosbridge JSON between websocket clients and local callbacks."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0):
        self.host = host
        self.port = port
        self.types: dict[str, str] = {}
        self._local_subs: dict[str, list[LocalCallback]] = {}
        self._local_pubs: set[str] = set()
        self._sessions: set[_Session] = set()
        self._server: Any = None
        self.received = 0  # client messages handled (for tests and stats)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    async def start(self) -> int:
        """Listen; the bound port."""
        from websockets.asyncio.server import serve

        self._server = await serve(
            self._handle, self.host, self.port, ping_interval=None, max_queue=256, close_timeout=1.0
        )
        self.port = int(next(iter(self._server.sockets)).getsockname()[1])
        return self.port

    async def stop(self) -> None:
        for session in list(self._sessions):  # a silenced link would never answer a close
            if session.silent:
                session.ws.transport.abort()
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None

    @property
    def n_clients(self) -> int:
        return len(self._sessions)

    # -- the local (ROS) side -----------------------------------------------------------
    def _declare(self, topic: str, msg_type: str) -> str | None:
        """Register `topic` as `msg_type`; the error text if it has another type."""
        known = self.types.setdefault(topic, msg_type)
        if known != msg_type:
            return f"topic {topic} already has type {known}, not {msg_type}"
        return None

    def local_subscribe(self, topic: str, msg_type: str, callback: LocalCallback) -> None:
        error = self._declare(topic, msg_type)
        if error:
            raise ValueError(error)
        self._local_subs.setdefault(topic, []).append(callback)

    def local_advertise(self, topic: str, msg_type: str) -> None:
        error = self._declare(topic, msg_type)
        if error:
            raise ValueError(error)
        self._local_pubs.add(topic)

    def local_publish(self, topic: str, msg: dict[str, Any]) -> None:
        """Publish from the local side (the simulator) to every subscriber."""
        self._route(topic, msg, None)

    def subscribers(self, topic: str) -> int:
        """Client subscriptions plus local callbacks on `topic`."""
        n = sum(len(s.subs.get(topic, ())) for s in self._sessions)
        return n + len(self._local_subs.get(topic, ()))

    def _route(self, topic: str, msg: dict[str, Any], sender: _Session | None) -> None:
        from websockets.asyncio.server import broadcast

        for callback in list(self._local_subs.get(topic, ())):
            callback(msg)
        targets = [s.ws for s in self._sessions if not s.silent and s.subs.get(topic)]
        if targets:
            broadcast(targets, json.dumps({"op": "publish", "topic": topic, "msg": msg}, separators=(",", ":")))

    # -- faults ---------------------------------------------------------------------------
    async def drop_links(self, mode: str = "close") -> None:
        """Cut every client: `close` the sockets, or go `silent` (no reads, no writes)."""
        if mode not in ("close", "silent"):
            raise ValueError(f"drop mode is 'close' or 'silent', got {mode!r}")
        for session in list(self._sessions):
            session.silent = True
            if mode == "close":
                session.ws.transport.abort()
            else:
                session.ws.transport.pause_reading()

    # -- the client side -------------------------------------------------------------------
    async def _handle(self, ws: Any) -> None:
        session = _Session(ws)
        self._sessions.add(session)
        try:
            async for raw in ws:
                if session.silent:
                    continue
                self.received += 1
                await self._on_message(session, raw)
        except Exception:  # a broken socket ends this client only
            pass
        finally:
            self._sessions.discard(session)

    async def _status(self, session: _Session, level: str, text: str, rid: Any = None) -> None:
        data: dict[str, Any] = {"op": "status", "level": level, "msg": text}
        if rid is not None:
            data["id"] = rid
        with contextlib.suppress(Exception):
            await session.ws.send(json.dumps(data))

    async def _on_message(self, session: _Session, raw: str | bytes) -> None:
        try:
            data = json.loads(raw)
        except ValueError:
            await self._status(session, "error", "message is not JSON")
            return
        if not isinstance(data, dict) or not isinstance(data.get("op"), str):
            await self._status(session, "error", "message has no 'op'")
            return
        op, rid, topic = data["op"], data.get("id"), data.get("topic")
        handler = {
            "advertise": self._advertise,
            "unadvertise": self._unadvertise,
            "publish": self._publish,
            "subscribe": self._subscribe,
            "unsubscribe": self._unsubscribe,
            "call_service": self._call_service,
        }.get(op)
        if handler is None:
            await self._status(session, "error", f"unknown or unsupported op {op!r}", rid)
            return
        if op != "call_service" and not (isinstance(topic, str) and topic.startswith("/")):
            await self._status(session, "error", f"{op}: 'topic' must be an absolute ROS name", rid)
            return
        error = handler(session, data)
        if error:
            await self._status(session, "error", f"{op} {topic}: {error}", rid)

    def _advertise(self, session: _Session, data: dict) -> str | None:
        msg_type = data.get("type")
        if not isinstance(msg_type, str) or not msg_type:
            return "'type' is required"
        error = self._declare(data["topic"], msg_type)
        if error is None:
            session.adverts[data["topic"]] = msg_type
        return error

    def _unadvertise(self, session: _Session, data: dict) -> str | None:
        if session.adverts.pop(data["topic"], None) is None:
            return "not advertised by this client"
        return None

    def _publish(self, session: _Session, data: dict) -> str | None:
        topic, msg = data["topic"], data.get("msg")
        if not isinstance(msg, dict):
            return "'msg' must be an object"
        if topic not in session.adverts:
            # rosbridge advertises on the fly when the topic's type is known
            if topic not in self.types:
                return "topic not advertised and its type is unknown"
            session.adverts[topic] = self.types[topic]
        self._route(topic, msg, session)
        return None

    def _subscribe(self, session: _Session, data: dict) -> str | None:
        topic, msg_type = data["topic"], data.get("type")
        if isinstance(msg_type, str) and msg_type:
            error = self._declare(topic, msg_type)
            if error:
                return error
        sub_id = str(data.get("id") or f"subscribe:{topic}")
        session.subs.setdefault(topic, set()).add(sub_id)
        return None

    def _unsubscribe(self, session: _Session, data: dict) -> str | None:
        ids = session.subs.get(data["topic"])
        if not ids:
            return "not subscribed"
        if data.get("id") is not None:
            ids.discard(str(data["id"]))
        else:
            ids.clear()
        if not ids:
            session.subs.pop(data["topic"], None)
        return None

    def _topics_in_use(self) -> list[str]:
        used = set(self._local_subs) | self._local_pubs
        for s in self._sessions:
            used |= set(s.adverts) | set(s.subs)
        return sorted(t for t in used if t in self.types)

    def _call_service(self, session: _Session, data: dict) -> str | None:
        service, rid = data.get("service"), data.get("id")
        if service == "/rosapi/topics":
            topics = self._topics_in_use()
            values: dict[str, Any] = {"topics": topics, "types": [self.types[t] for t in topics]}
        elif service == "/rosapi/topic_type":
            topic = (data.get("args") or {}).get("topic", "")
            values = {"type": self.types.get(topic, "")}
        else:
            return f"service {service!r} is not provided by this server"
        reply = {"op": "service_response", "service": service, "values": values, "result": True}
        if rid is not None:
            reply["id"] = rid
        asyncio.get_running_loop().create_task(session.ws.send(json.dumps(reply)))
        return None
