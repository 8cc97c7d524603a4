"""Run a `MushrSim` in a background thread with its own event loop (tests, scripts)."""

from __future__ import annotations

import asyncio
import threading
from typing import Any

from relotamp.mushrsim.faults import Fault
from relotamp.mushrsim.sim import MushrSim


class SimThread:
    """`with SimThread(sim) as url:` serves the simulator until the block ends."""

    def __init__(self, sim: MushrSim, host: str = "127.0.0.1", port: int = 0):
        self.sim = sim
        self.host, self.port = host, port
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._main, name="mushr-sim", daemon=True)
        self._ready = threading.Event()
        self._error: BaseException | None = None

    def _main(self) -> None:
        asyncio.set_event_loop(self.loop)
        try:
            self.loop.run_until_complete(self._serve())
        except BaseException as exc:  # reported to the caller by start()/stop()
            self._error = exc
            self._ready.set()
        finally:
            self.loop.close()

    async def _serve(self) -> None:
        await self.sim.start(self.host, self.port)
        self._ready.set()
        await self.sim.run()

    def start(self) -> str:
        self._thread.start()
        self._ready.wait(10.0)
        if self._error is not None:
            raise self._error
        return self.sim.url

    def call(self, fn: Any, *args: Any) -> None:
        """Run `fn(*args)` in the simulator's thread."""
        self.loop.call_soon_threadsafe(fn, *args)

    def schedule(self, t: float, fault: Fault) -> None:
        self.call(self.sim.schedule, t, fault)

    def stop(self) -> None:
        if self._thread.is_alive():
            self.loop.call_soon_threadsafe(self.sim.stop)
            self._thread.join(10.0)

    def __enter__(self) -> str:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
