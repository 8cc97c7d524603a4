"""One run on the car: connect, check, track leg by leg, re-plan on object feedback, stop.

Every path out of `Run.execute` goes through `_stop` in its `finally`: zero-speed
commands for `stop_duration` seconds (while the link is up), then the command topic is
unadvertised and the socket closed, so the mux's 0.2 s timeout holds the car.  During the
motion each tick (at `command_rate`) checks, in this order: Ctrl-C, the link, the pose's
age, the footprint against the room, and the tracker's cross-track error; any failure
raises `Halt`, which the `finally` turns into the stop.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import re
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from relotamp.interfaces.controller import CarState, Controller, DriveCommand
from relotamp.interfaces.executor import ExecutionReport
from relotamp.plan.model import Plan, plan_hash, task_hash
from relotamp.rosbridge import messages
from relotamp.rosbridge.client import LinkError, RosbridgeClient
from relotamp.task.model import Task
from relotamp_mushr.config import ExecConfig
from relotamp_mushr.feed import Clock, PoseTrack
from relotamp_mushr.legs import Leg, split_legs
from relotamp_mushr.record import RunRecord
from relotamp_mushr.replanning import ReplanFailed, ReplanProcess
from relotamp_mushr.safety import Halt, RoomBounds, pose_text, start_error

Progress = Callable[[dict[str, Any]], None]

_FIRST_POSE_WAIT = 2.0  # s to wait for a first pose before refusing
_STAMP_RATIO = (0.67, 1.5)  # pose stamps / executor clock accepted at pre-flight


@dataclass
class _Stats:
    commands: int = 0
    cross_track: list[float] = field(default_factory=list)
    sent_at: list[float] = field(default_factory=list)
    last: DriveCommand = field(default_factory=lambda: DriveCommand(0.0, 0.0))
    moving: bool = False  # a non-zero command was sent
    t_motion: float | None = None
    action: int | None = None
    plan_index: int = 0


class Run:
    """The state of one execution (one `asyncio.run`)."""

    def __init__(self, task: Task, plan: Plan, config: ExecConfig, controller: Controller, progress: Progress | None):
        self.task, self.plan, self.config, self.controller = task, plan, config, controller
        self.progress = progress
        self.topics = config.topics()
        self.clock = Clock(config.time_scale)
        self.client = RosbridgeClient(config.url)
        self.car = PoseTrack(self.clock, config.frame)
        self.objects = {o.name: PoseTrack(self.clock, config.frame) for o in task.objects}
        self.bounds = RoomBounds(task, config.bounds_margin)
        self.limits = task.robot.car_limits()
        self.stats = _Stats()
        self.record = RunRecord(config.record, config.force)
        self.period = 1.0 / config.command_rate
        self._advertised = False
        self.topics_checked = ""
        self._interrupted = False
        self._seq = 0
        #: the re-plan function (module level: it runs in a spawned child); None is
        #: `relotamp.replan.replan`
        self.replanner: Callable[..., tuple[Task, Plan]] | None = None

    # -- the whole run -----------------------------------------------------------------
    async def execute(self) -> ExecutionReport:
        report: ExecutionReport | None = None
        restore = self._catch_sigint()
        try:
            self.record.write("meta", **self._meta())
            report = await self._main()
        except Halt as halt:
            report = self._report(halt.outcome, halt.reason, halt.message)
        except LinkError as exc:
            report = self._report(self._outcome(), "link-lost" if self._advertised else "link", str(exc))
        except asyncio.CancelledError:
            report = self._report(self._outcome(), "interrupted", "interrupted")
        except Exception as exc:  # any bug or surprise stops the car like a fault would
            report = self._report(self._outcome(), "error", f"internal error: {type(exc).__name__}: {exc}")
        finally:
            await self._stop()
            restore()
            if report is None:
                report = self._report(self._outcome(), "interrupted", "interrupted")
            self.record.write("end", **report.__dict__)
            self.record.close()
        return report

    def _outcome(self) -> str:
        return "stopped" if self.stats.moving else "refused"

    def _meta(self) -> dict[str, Any]:
        return {
            "task": self.task.name,
            "task_hash": task_hash(self.task),
            "plan_hash": plan_hash(self.plan),
            "url": self.config.url,
            "ros": self.topics.ros,
            "command_topic": self.topics.command,
            "pose_topic": self.topics.pose,
            "time_scale": self.config.time_scale,
            "controller": self.config.controller,
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "n_actions": len(self.plan.actions),
        }

    async def _main(self) -> ExecutionReport:
        try:
            await self.client.connect()
        except LinkError as exc:
            raise Halt("refused", "link", str(exc)) from None
        await self._subscribe()
        await self._check_topics()
        await self.preflight(self.plan, self.task)
        if self.config.dry_run:
            return self._report("dry-run", "dry-run", self._dry_run_summary())
        await self.client.advertise(self.topics.command, self.topics.command_type)
        self._advertised = True
        task, plan, replans = self.task, self.plan, 0
        self.record.write("event", t=self.clock.now(), what="start", message="motion starts")
        while True:
            off = await self._run_plan(task, plan)
            if off is None:
                break
            if replans >= self.config.max_replans:
                raise Halt("stopped", "object-off", f"{off}; no re-plan left (--max-replans {self.config.max_replans})")
            replans += 1
            task, plan = await self._replan(off, task, plan)
            self.stats.plan_index = replans
            await self.preflight(plan, task)
        report = self._report("completed", "completed", "the plan was executed to its end")
        report.replans = replans
        return report

    # -- setup and checks ------------------------------------------------------------------
    async def _subscribe(self) -> None:
        top = self.topics

        def car_pose(msg: dict[str, Any], received: float) -> None:
            self.car.on_message(msg, received)
            s = self.car.last
            if s is not None:
                self.record.pose("car", s.t, s.stamp, s.pose)

        await self.client.subscribe(top.pose, top.pose_type, car_pose)
        if self.config.object_feedback:
            for name, track in self.objects.items():
                await self.client.subscribe(top.object_pose(name), top.pose_type, self._object_callback(name, track))

    def _object_callback(self, name: str, track: PoseTrack) -> Callable[[dict[str, Any], float], None]:
        def on_pose(msg: dict[str, Any], received: float) -> None:
            track.on_message(msg, received)
            s = track.last
            if s is not None:
                self.record.pose(name, s.t, s.stamp, s.pose)

        return on_pose

    async def _check_topics(self) -> None:
        """Through rosapi (launched with rosbridge), is anyone listening for commands?"""
        try:
            values = await self.client.call_service("/rosapi/topics", timeout=1.0)
        except LinkError as exc:
            if not self.client.connected:
                raise
            self.record.write("event", t=self.clock.now(), what="no-rosapi", message=str(exc))
            self.topics_checked = f"topics not listed ({exc})"
            return
        topics = dict(zip(values.get("topics", []), values.get("types", []), strict=False))
        cmd = self.topics.command
        if cmd not in topics:
            raise Halt("refused", "topics", f"no topic {cmd} on the car: is the MuSHR stack (mux) running?")
        if topics[cmd] and topics[cmd] != self.topics.command_type:
            raise Halt("refused", "topics", f"{cmd} has type {topics[cmd]}, expected {self.topics.command_type}")
        self.topics_checked = f"{cmd} is {topics[cmd] or 'listed'}"

    async def _wait(self, seconds: float) -> None:
        """Sleep `seconds` of executor time, watching Ctrl-C and the link; once the
        command topic is advertised (a pre-flight after a re-plan), feeding the mux zero
        speed so that the car is held at rest rather than left to the mux's timeout."""
        end = self.clock.now() + seconds
        while (left := end - self.clock.now()) > 0:
            self._check_alive()
            if self._advertised:
                await self._send(DriveCommand(0.0, self.stats.last.steering), self.clock.now())
            await asyncio.sleep(min(left, self.period) / self.clock.scale)
        self._check_alive()

    def _check_alive(self) -> None:
        if self._interrupted:
            raise Halt(self._outcome(), "interrupted", "interrupted (Ctrl-C)")
        if not self.client.connected:
            raise Halt(self._outcome(), "link-lost", f"rosbridge link lost: {self.client.lost_reason}")

    async def preflight(self, plan: Plan, task: Task) -> None:
        """Refuse unless fresh poses arrive at the needed rate, the clock matches their
        stamps, and the car (and, with feedback, each object) is where the plan starts."""
        cfg, top = self.config, self.topics
        waited = 0.0
        while self.car.last is None and waited < _FIRST_POSE_WAIT:
            await self._wait(self.period)
            waited += self.period
        if self.car.last is None:
            raise Halt(self._outcome(), "no-pose", f"no pose on {top.pose} within {_FIRST_POSE_WAIT:g} s")
        await self._wait(cfg.preflight_time)
        now = self.clock.now()
        rate = self.car.rate(now, cfg.preflight_time)
        if rate < cfg.min_pose_rate:
            raise Halt(
                self._outcome(),
                "pose-rate",
                f"poses on {top.pose} arrive at {rate:.1f} Hz; need >= {cfg.min_pose_rate:g}",
            )
        ratio = self.car.stamp_ratio(cfg.preflight_time)
        if ratio is not None and not (_STAMP_RATIO[0] <= ratio <= _STAMP_RATIO[1]):
            raise Halt(
                self._outcome(),
                "clock",
                f"pose stamps advance {ratio:.2f} times as fast as this executor's clock (--time-scale "
                f"{cfg.time_scale:g}); against mushr-sim --speedup X, pass --time-scale X",
            )
        now = await self._fresh_now()
        observed = self.car.last.pose
        planned = np.array(plan.robot_start.as_tuple())
        dist, head = start_error(observed, planned)
        if dist > cfg.start_position_tol or head > cfg.start_heading_tol:
            raise Halt(
                self._outcome(),
                "start",
                f"the car is at {pose_text(observed)}, {dist:.3f} m / {math.degrees(head):.1f} deg from the plan's start "
                f"{pose_text(planned)} (tolerance {cfg.start_position_tol:g} m / {math.degrees(cfg.start_heading_tol):.1f} deg)",
            )
        self.bounds.check(observed, self._outcome())
        if cfg.object_feedback:
            expected = {o.name: np.array(o.pose.as_tuple()) for o in task.objects}
            off = self._objects_off(expected, now)
            if off:
                raise Halt(self._outcome(), "objects", f"before the start: {off}")

    async def _fresh_now(self) -> float:
        """The stale-pose check on what has arrived, not only on what was read: a pose
        that looks too old is judged again after the reader has caught up with the
        socket (after a stall of this process, poses wait unread).  The time of the check."""
        now = self.clock.now()
        if self.car.age(now) > self.config.pose_timeout:
            await self.client.catch_up()
            self._check_alive()
            now = self.clock.now()
            self._check_stale(now)
        return now

    def _check_stale(self, now: float) -> None:
        age = self.car.age(now)
        if age > self.config.pose_timeout:
            raise Halt(
                self._outcome(),
                "stale-pose",
                f"no pose on {self.topics.pose} for {age:.2f} s (limit {self.config.pose_timeout:g} s)",
            )

    def _objects_off(self, expected: dict[str, np.ndarray], now: float) -> str | None:
        """A description of the first object that is stale or off its expected pose."""
        from relotamp.geometry.se2 import angle_distance

        cfg = self.config
        for name, want in expected.items():
            track = self.objects[name]
            if track.age(now) > max(cfg.pose_timeout, 2.0 / cfg.min_pose_rate):
                raise Halt(
                    self._outcome(),
                    "stale-object",
                    f"no fresh pose of object {name} on {self.topics.object_pose(name)}",
                )
            got = track.last.pose
            period = self.task.object(name).shape.polygon().symmetry_period
            dist = float(np.hypot(*(got[:2] - want[:2])))
            head = float(angle_distance(got[2], want[2], period))
            if dist > cfg.object_position_tol or head > cfg.object_heading_tol:
                return (
                    f"object {name} is at {pose_text(got)}, {dist:.3f} m / {math.degrees(head):.1f} deg from where the "
                    f"plan puts it {pose_text(want)}"
                )
        return None

    def _dry_run_summary(self) -> str:
        s = self.car.last
        rate = self.car.rate(self.clock.now(), self.config.preflight_time)
        return (
            f"dry run: connected to {self.config.url}; {self.topics_checked}; poses on {self.topics.pose} "
            f"at {rate:.0f} Hz; the car at {pose_text(s.pose)} matches the plan's start; nothing was sent"
        )

    # -- motion -----------------------------------------------------------------------------
    async def _run_plan(self, task: Task, plan: Plan) -> str | None:
        """Track every leg; None when done, or why the objects call for a re-plan."""
        legs = split_legs(task, plan)
        durations = [leg.trajectory.duration for leg in legs]
        for i, leg in enumerate(legs):
            await self._track(leg, sum(durations[i + 1 :]), len(plan.actions))
            if self.config.object_feedback and leg.ends_push:
                await self._hold(0.1)  # at rest: let fresh object poses arrive
                off = self._objects_off(leg.expected, self.clock.now())
                if off:
                    self.record.write("event", t=self.clock.now(), what="object-off", message=off)
                    return off
        return None

    async def _track(self, leg: Leg, after: float, n_actions: int) -> None:
        traj = leg.trajectory
        tracker = self.controller.start(traj, self.limits)
        t0 = self.clock.now()
        if self.stats.t_motion is None:
            self.stats.t_motion = t0
        deadline = t0 + 2.0 * traj.duration + 10.0
        tick = t0
        while True:
            await asyncio.sleep(0)  # let the reader take the poses that arrived with the tick
            self._check_alive()
            now = await self._fresh_now()
            pose = self.car.last.pose
            self.bounds.check(pose, "stopped" if self.stats.moving else "refused")
            state = self._predicted(now)
            cmd = tracker.command(now - t0, state)
            xte = float(tracker.cross_track_error)
            self.stats.cross_track.append(xte)
            self.stats.action = leg.first + self._action_at(traj, tracker, now - t0)
            if xte > self.config.max_cross_track:
                raise Halt(
                    "stopped", "cross-track", f"cross-track error {xte:.3f} m > {self.config.max_cross_track:g} m"
                )
            if now > deadline:
                raise Halt(
                    "stopped", "timeout", f"the leg took over {deadline - t0:.0f} s (planned {traj.duration:.1f} s)"
                )
            await self._send(cmd, now)
            if self.progress is not None:
                self.progress(
                    {
                        "plan": self.stats.plan_index,
                        "action": self.stats.action,
                        "n_actions": n_actions,
                        "cross_track": xte,
                        "time_left": max(0.0, traj.duration - (now - t0)) + after,
                        "speed": cmd.speed,
                    }
                )
            if tracker.finished:
                return
            tick = await self._next_tick(tick)

    def _predicted(self, now: float) -> CarState:
        """The car's state when the next command takes effect: the last pose advanced by
        its age plus `latency` with the last command, on the core bicycle model (latency
        compensation; without it the car overshoots each stop by about speed x delay)."""
        from relotamp.geometry.bicycle import bicycle_step

        sample, last = self.car.last, self.stats.last
        speed = self.car.speed()
        horizon = max(0.0, now - sample.t) + self.config.latency
        pose = sample.pose
        if horizon > 0:
            pose, v, _ = bicycle_step(self.limits, pose, speed, last.steering, last.speed, last.steering, horizon)
            speed = float(v)
        return CarState(float(pose[0]), float(pose[1]), float(pose[2]), speed, last.steering)

    @staticmethod
    def _action_at(traj: Any, tracker: Any, t: float) -> int:
        progress = getattr(tracker, "progress", None)  # RunTracker's; else by the clock
        if progress is not None and hasattr(progress, "index"):
            index = int(progress.index)
        else:
            index = int(np.clip(np.searchsorted(traj.t, t), 0, len(traj) - 1))
        return max(0, int(traj.action[index]))

    async def _next_tick(self, tick: float) -> float:
        tick += self.period
        now = self.clock.now()
        if tick < now - self.period:  # fell behind (a busy machine): do not burst
            tick = now
        await asyncio.sleep(max(0.0, tick - now) / self.clock.scale)
        return tick

    async def _send(self, cmd: DriveCommand, now: float) -> None:
        self._seq += 1
        msg = messages.drive_stamped(cmd.speed, cmd.steering, now, self.topics.ros, seq=self._seq)
        await self.client.publish(self.topics.command, msg)
        st = self.stats
        st.commands += 1
        st.sent_at.append(now)
        st.last = cmd
        st.moving = st.moving or cmd.speed != 0.0
        self.record.write(
            "command", t=round(now, 6), speed=cmd.speed, steering=cmd.steering, action=st.action, plan=st.plan_index
        )

    async def _hold(self, seconds: float) -> None:
        """Keep commanding speed 0 for `seconds` (the car at rest, the mux fed)."""
        end = self.clock.now() + seconds
        tick = self.clock.now()
        while self.clock.now() < end:
            self._check_alive()
            await self._send(DriveCommand(0.0, self.stats.last.steering), self.clock.now())
            tick = await self._next_tick(tick)

    async def _replan(self, off: str, task: Task, plan: Plan) -> tuple[Task, Plan]:
        """Stop, plan the rest from the observed state (in a child process, so the
        planner cannot starve this loop), verify, go on."""
        from relotamp.replan import replan

        cfg = self.config
        await self._hold(cfg.stop_duration)
        now = await self._fresh_now()
        robot = tuple(float(v) for v in self.car.last.pose)
        objects = {n: tuple(float(v) for v in tr.last.pose) for n, tr in self.objects.items()}
        self.record.write("event", t=now, what="replan", message=off, robot=robot, objects=objects)
        budget = cfg.replan_budget if cfg.replan_budget is not None else self.task.planner.budget
        options = {
            "method": re.sub(r"-v\d+$", "", plan.meta.method),  # the preset id names its version
            "budget": budget,
            "position_tol": cfg.object_position_tol,
            "heading_tol": cfg.object_heading_tol,
        }
        target = self.replanner or replan
        try:
            # the car is held at rest, the link and the pose watched, while the child plans
            async with ReplanProcess(target, self.task, robot, objects, **options) as job:
                new_task, new_plan = await job.wait(self._hold_tick, self.period / self.clock.scale)
        except ReplanFailed as exc:
            if exc.kind != "expected":  # a bug or a dead planner: stopped like any error
                self.record.write("event", t=self.clock.now(), what="replan-error", message=str(exc), detail=exc.detail)
                raise Halt("stopped", "error", f"{off}; internal error while re-planning: {exc}") from None
            raise Halt("stopped", "replan-failed", f"{off}; re-planning failed: {exc}") from None
        self.record.write("event", t=self.clock.now(), what="replanned", message=f"{len(new_plan.actions)} actions")
        return new_task, new_plan

    async def _hold_tick(self) -> None:
        """One tick at rest: the checks of a moving tick that apply to a car at rest, then
        a zero-speed command (the mux stays fed, the car stays put)."""
        self._check_alive()
        now = await self._fresh_now()
        await self._send(DriveCommand(0.0, self.stats.last.steering), now)

    # -- the one stop ---------------------------------------------------------------------------
    async def _stop(self) -> None:
        """Zero speed for `stop_duration`, then silence (unadvertise, close); never raises."""
        with contextlib.suppress(Exception):
            if self._advertised and self.client.connected:
                end = self.clock.now() + self.config.stop_duration
                tick = self.clock.now()
                while self.clock.now() < end and self.client.connected:
                    await self._send(DriveCommand(0.0, self.stats.last.steering), self.clock.now())
                    tick += self.period
                    await asyncio.sleep(max(0.0, tick - self.clock.now()) / self.clock.scale)
                self.record.write("event", t=self.clock.now(), what="stop", message="zero speed sent; now silent")
        with contextlib.suppress(Exception):
            await self.client.close()
        self._advertised = False

    def _catch_sigint(self) -> Callable[[], None]:
        """Ctrl-C (and SIGTERM) set a flag the loop checks every tick (main thread only)."""
        if threading.current_thread() is not threading.main_thread():
            return lambda: None
        loop = asyncio.get_running_loop()

        def interrupt() -> None:
            self._interrupted = True

        installed = []
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, interrupt)
                installed.append(sig)
            except (NotImplementedError, RuntimeError, ValueError):
                pass

        def restore() -> None:
            for sig in installed:
                loop.remove_signal_handler(sig)

        return restore

    # -- report --------------------------------------------------------------------------------
    def _report(self, outcome: str, reason: str, message: str) -> ExecutionReport:
        st = self.stats
        xte = np.array(st.cross_track) if st.cross_track else np.zeros(1)
        gaps = np.diff(st.sent_at) if len(st.sent_at) > 1 else np.zeros(1)
        last = self.car.last
        t = self.clock.now() - st.t_motion if st.t_motion is not None else 0.0
        return ExecutionReport(
            outcome=outcome,
            reason=reason,
            message=message,
            time=t,
            action=st.action,
            plan_index=st.plan_index,
            pose=tuple(float(v) for v in last.pose) if last is not None else None,
            commands_sent=st.commands,
            cross_track_median=float(np.median(xte)),
            cross_track_max=float(np.max(xte)),
            command_interval_p99=float(np.percentile(gaps, 99)),
            replans=st.plan_index,
            object_poses={n: tuple(float(v) for v in tr.last.pose) for n, tr in self.objects.items() if tr.last},
        )
