"""Run a `MushrSim` in a child process (tests, scripts, measurements).

A process, not a thread: the simulator and the executor then do not share one
interpreter lock, so neither delays the other's messages (at a speedup of 5, a 10 ms
stall is 50 ms of simulated time).  The child is forked (Linux), so it starts at once
with the parent's modules; it reports its URL, runs until `stop()`, and sends back its
`SimRecord`.
"""

from __future__ import annotations

import asyncio
import multiprocessing as mp
from typing import Any

from relotamp.mushrsim.faults import Timed
from relotamp.mushrsim.sim import MushrSim, SimConfig, SimRecord


def _child(
    conn: Any,
    task: Any,
    config: SimConfig,
    faults: list[Timed],
    car_pose: Any,
    port: int,
    physics: str,
    contact: str | None,
) -> None:
    async def main() -> None:
        from relotamp.mushrsim.world import KinematicWorld

        if physics == "drake":
            from relotamp.mushrsim.drake_world import DrakeWorld

            world = DrakeWorld(task, car_pose, physics={"contact_model": contact} if contact else None)
        else:
            world = KinematicWorld.from_task(task, car_pose)
        sim = MushrSim(task, config, world=world, faults=faults)
        try:
            url = await sim.start(port=port)
        except OSError as exc:
            conn.send(("error", str(exc)))
            return
        conn.send(("url", url))
        loop = asyncio.get_running_loop()
        loop.add_reader(conn.fileno(), sim.stop)
        await sim.run()
        conn.send(("record", sim.record))

    asyncio.run(main())


class SimProcess:
    """`with SimProcess(task, config) as sim:` serves on `sim.url`; `sim.record` after."""

    def __init__(
        self,
        task: Any,
        config: SimConfig | None = None,
        faults: list[Timed] | None = None,
        car_pose: Any = None,
        port: int = 0,
        physics: str = "kinematic",
        contact: str | None = None,
    ):
        self.task, self.config = task, config or SimConfig()
        self.faults, self.car_pose, self.port = list(faults or []), car_pose, port
        self.physics, self.contact = physics, contact
        self.url = ""
        self.record: SimRecord | None = None
        self._conn: Any = None
        self._proc: Any = None

    def start(self) -> str:
        ctx = mp.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(
            target=_child,
            args=(child, self.task, self.config, self.faults, self.car_pose, self.port, self.physics, self.contact),
            daemon=True,
        )
        self._proc.start()
        if not self._conn.poll(60.0):
            self._proc.kill()
            raise RuntimeError("mushr-sim did not start within 60 s")
        kind, value = self._conn.recv()
        if kind != "url":
            raise RuntimeError(f"mushr-sim failed to start: {value}")
        self.url = value
        return value

    def stop(self) -> SimRecord | None:
        """Stop the child and collect its record."""
        if self._proc is None:
            return self.record
        try:
            self._conn.send("stop")
            if self._conn.poll(20.0):
                kind, value = self._conn.recv()
                if kind == "record":
                    self.record = value
        except (EOFError, OSError):
            pass
        self._proc.join(5.0)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
        self._proc = None
        return self.record

    def __enter__(self) -> SimProcess:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
