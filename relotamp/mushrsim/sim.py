"""The simulated MuSHR: a world, a rosbridge server, the clock, poses out, commands in.

Clock: simulated time runs at `speedup` times the event loop's clock from `start()`; the
loop advances the world in steps of at most `step` seconds up to that time, so a busy
machine makes steps coarser, never the clock slower, and a client that scales its own
clock by the same factor stays in step with the stamps.  Poses (car and blocks,
`geometry_msgs/PoseStamped`, stamped in simulated seconds, frame `frame_id`) go out at
`rate` Hz of simulated time; commands on the mux's navigation input are applied from the
step after they arrive, and the mux stops the car 0.2 s after the last one.  A world with
`step_in_thread` (drake) is stepped in a worker thread, so that commands are read, and
their arrival timed, while a slow physics step runs.

Everything the car did is kept for tests and reports: `history` (per step: time, the
speed the mux passes to the car, the car's speed and pose) and `commands` (per message:
arrival time, stamp, speed, steering).
"""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from relotamp.geometry.se2 import FloatArray, compose, inverse
from relotamp.mushrsim.faults import DropLink, Fault, Nudge, PoseOffset, StalePose, Timed
from relotamp.mushrsim.world import KinematicWorld
from relotamp.rosbridge import messages
from relotamp.rosbridge.server import RosbridgeServer
from relotamp.rosbridge.topics import DEFAULT_POSE_PATTERN, CarTopics


@dataclass(frozen=True)
class SimConfig:
    """How the simulated car is served (docs/execution.md, `mushr-sim`)."""

    ros: int = 1
    car: str = "car"
    pose_topic: str | None = None
    object_pattern: str = DEFAULT_POSE_PATTERN
    rate: float = 50.0  # pose messages per simulated second
    step: float = 0.01  # largest integration step (simulated s)
    speedup: float = 1.0
    noise: float = 0.0  # standard deviation of the published positions (m)
    heading_noise: float = 0.0  # ... and headings (rad)
    frame: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the pose frame's origin in the room
    frame_id: str = "world"
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("rate", "step", "speedup"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v}")
        for name in ("noise", "heading_noise"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {v}")

    def topics(self) -> CarTopics:
        return CarTopics.make(self.ros, self.car, pose=self.pose_topic, object_pattern=self.object_pattern)


@dataclass
class SimRecord:
    """What the simulated car did (see the module doc)."""

    history: list[tuple[float, float, float, float, float, float]] = field(default_factory=list)
    commands: list[tuple[float, float, float, float]] = field(default_factory=list)
    faults: list[tuple[float, Fault]] = field(default_factory=list)
    final: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # car and blocks at the end

    def arrays(self) -> dict[str, np.ndarray]:
        h = np.array(self.history, dtype=float).reshape(-1, 6)
        return {"t": h[:, 0], "mux_speed": h[:, 1], "speed": h[:, 2], "pose": h[:, 3:6]}

    def stop_time(self, after: float) -> float | None:
        """The first time >= `after` from which the mux passes speed 0 to the car for good
        (None if the car was still commanded to move at the end)."""
        a = self.arrays()
        t, v = a["t"], a["mux_speed"]
        moving = np.flatnonzero((t >= after) & (v != 0.0))
        later = t[t >= after]
        if len(later) == 0:
            return None
        if len(moving) == 0:
            return float(later[0])
        last = moving[-1]
        return float(t[last + 1]) if last + 1 < len(t) else None


class MushrSim:
    """A simulated MuSHR serving rosbridge; `await start()`, then `await run()`."""

    def __init__(
        self,
        task: Any,
        config: SimConfig | None = None,
        world: KinematicWorld | None = None,
        faults: list[Timed] | None = None,
    ):
        self.task = task
        self.config = config or SimConfig()
        self.topics = self.config.topics()
        self.world = world or KinematicWorld.from_task(task)
        self.record = SimRecord()
        self.server: RosbridgeServer | None = None
        faults = list(faults or [])
        self._pending = sorted(((f.t, f.fault) for f in faults if not f.after_motion), key=lambda f: f[0])
        self._after_motion = [(f.t, f.fault) for f in faults if f.after_motion]
        self.motion_started: float | None = None
        self._X_FR = inverse(np.array(self.config.frame, dtype=float))  # room -> pose frame
        self._offset = np.zeros(3)
        self._car_pose_on = True
        self._object_poses_on = True
        self._rng = np.random.default_rng(self.config.seed)
        self._seq = 0
        self._t0 = 0.0
        self._stopping = asyncio.Event()
        self.url = ""

    @property
    def t(self) -> float:
        return self.world.t

    # -- setup -------------------------------------------------------------------------------
    async def start(self, host: str = "127.0.0.1", port: int = 0) -> str:
        """Bind the rosbridge server and register the car's topics; the URL."""
        top = self.topics
        self.server = RosbridgeServer(host, port)
        self.server.local_subscribe(top.command, top.command_type, self._on_command)
        self.server.local_advertise(top.pose, top.pose_type)
        for name in self.world.blocks:
            self.server.local_advertise(top.object_pose(name), top.pose_type)
        await self.server.start()
        self.url = self.server.url
        return self.url

    def schedule(self, t: float, fault: Fault) -> None:
        """Inject `fault` at simulated time `t` (at once if `t` has passed)."""
        self._pending.append((float(t), fault))
        self._pending.sort(key=lambda f: f[0])

    def stop(self) -> None:
        self._stopping.set()

    # -- the loop ------------------------------------------------------------------------------
    async def run(self, duration: float | None = None) -> None:
        """Simulate until `stop()` or `duration` simulated seconds; then close the server."""
        loop = asyncio.get_running_loop()
        cfg = self.config
        self._t0 = loop.time() - self.world.t / cfg.speedup
        period = 1.0 / cfg.rate
        next_pub = self.world.t
        try:
            while not self._stopping.is_set():
                target = (loop.time() - self._t0) * cfg.speedup
                if duration is not None:
                    target = min(target, duration)
                fixed = getattr(self.world, "fixed_step", False)  # drake: whole steps only
                threaded = getattr(self.world, "step_in_thread", False)
                while self.world.t < target - (cfg.step if fixed else 0.0) - 1e-12:
                    await self._due_faults()
                    dt = cfg.step if fixed else min(cfg.step, target - self.world.t)
                    if threaded:
                        # A physics step takes milliseconds to a few tenths of a second of
                        # wall time; run on this loop it would leave the socket unread that
                        # long, and the commands sent meanwhile would be read in a burst
                        # after it, stamped with bunched arrival times (the executor's even
                        # stream recorded as uneven, and the mux's timeout judged late).
                        # In a worker thread (drake releases the interpreter lock while it
                        # integrates) the loop reads each command when it comes; it is
                        # applied from the next step, as documented.
                        await asyncio.to_thread(self.world.step, dt)
                    else:
                        self.world.step(dt)
                    self._log()
                    if fixed and not threaded:
                        await asyncio.sleep(0)  # a slow physics step must not starve the link
                    if self.world.t >= next_pub - 1e-9:
                        self._publish()
                        next_pub += period * max(1, math.floor((self.world.t - next_pub) / period) + 1)
                if duration is not None and self.world.t >= duration - 1e-12:
                    break
                wake = self._t0 + min(next_pub, self.world.t + cfg.step) / cfg.speedup
                await asyncio.sleep(max(0.0, wake - loop.time()))
        finally:
            self.record.final = {"car": tuple(float(v) for v in self.world.car.pose)}
            self.record.final.update({n: tuple(float(v) for v in b.pose) for n, b in self.world.blocks.items()})
            if self.server is not None:
                await self.server.stop()

    def _log(self) -> None:
        w = self.world
        speed, _ = w.mux.output(w.t - 1e-12)
        p = w.car.pose
        self.record.history.append((w.t, speed, w.car.speed, float(p[0]), float(p[1]), float(p[2])))

    async def _due_faults(self) -> None:
        while self._pending and self._pending[0][0] <= self.world.t + 1e-12:
            _, fault = self._pending.pop(0)
            self.record.faults.append((self.world.t, fault))
            await self._apply(fault)

    async def _apply(self, fault: Fault) -> None:
        if isinstance(fault, DropLink):
            assert self.server is not None
            await self.server.drop_links(fault.mode)
        elif isinstance(fault, StalePose):
            self._car_pose_on = False
            self._object_poses_on = self._object_poses_on and not fault.everything
        elif isinstance(fault, Nudge):
            if fault.name not in self.world.blocks:
                raise ValueError(f"nudge: no block named {fault.name!r}")
            self.world.nudge(fault.name, fault.dx, fault.dy, fault.dtheta)
        elif isinstance(fault, PoseOffset):
            self._offset = self._offset + np.array([fault.dx, fault.dy, fault.dtheta])

    # -- messages ------------------------------------------------------------------------------
    def _on_command(self, msg: dict[str, Any]) -> None:
        try:
            stamp, speed, steering = messages.parse_drive_stamped(msg)
        except ValueError:
            return  # a real mux would drop a malformed message too
        t = self.now()
        if self.motion_started is None and speed != 0.0:
            self.motion_started = t
            for dt, fault in self._after_motion:
                self.schedule(t + dt, fault)
        self.world.mux.command(speed, steering, t)
        self.record.commands.append((t, stamp, speed, steering))

    def now(self) -> float:
        """The simulated time now (between steps: the clock, not the last step)."""
        try:
            loop_time = asyncio.get_running_loop().time()
        except RuntimeError:
            return self.world.t
        return max(self.world.t, (loop_time - self._t0) * self.config.speedup)

    def _observed(self, X_WB: FloatArray) -> FloatArray:
        cfg = self.config
        X = compose(self._X_FR, X_WB)
        if cfg.noise > 0 or cfg.heading_noise > 0:
            X = X + self._rng.normal(0.0, [cfg.noise, cfg.noise, cfg.heading_noise])
        return X

    def _publish(self) -> None:
        assert self.server is not None
        top, ros, t = self.topics, self.config.ros, self.world.t
        self._seq += 1
        if self._car_pose_on:
            x, y, th = self._observed(compose(self.world.car.pose, self._offset))
            self.server.local_publish(
                top.pose, messages.pose_stamped(x, y, th, t, self.config.frame_id, ros, self._seq)
            )
        if self._object_poses_on:
            for name, block in self.world.blocks.items():
                x, y, th = self._observed(block.pose)
                msg = messages.pose_stamped(x, y, th, t, self.config.frame_id, ros, self._seq)
                self.server.local_publish(top.object_pose(name), msg)
