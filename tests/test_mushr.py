"""The MuSHR executor against `mushr-sim` over a real websocket on 127.0.0.1 (no ROS).

The simulator runs in a child process (`SimProcess`), faster than real time; the executor
runs here with its clock scaled by the same factor.  Stop times are read from the
simulator's record: the first simulated time from which the mux passes speed 0 to the car
for good.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from conftest import ONE_BLOCK, REPO
from relotamp_mushr.executor import MushrExecutor
from relotamp_mushr.record import read_record
from typer.testing import CliRunner

from relotamp.cli.main import app
from relotamp.interfaces.controller import Controller, Tracker
from relotamp.mushrsim.faults import DropLink, Nudge, PoseOffset, StalePose, Timed, parse_fault
from relotamp.mushrsim.runner import SimProcess
from relotamp.mushrsim.sim import MushrSim, SimConfig
from relotamp.mushrsim.world import MUX_TIMEOUT, KinematicWorld
from relotamp.plan.io import save_plan
from relotamp.plan.model import Action, PathSegment, Piece, Plan, PlanMeta, compute_metrics, task_hash
from relotamp.plan.tracking import create_controller
from relotamp.plan.verifier import verify_plan
from relotamp.planner.planner import plan_task
from relotamp.plugin_manager import default_registry
from relotamp.registry import ComponentEntry, Registry
from relotamp.replan import goal_error, observed_task
from relotamp.rosbridge import messages
from relotamp.rosbridge.client import LinkError, RosbridgeClient
from relotamp.rosbridge.server import RosbridgeServer
from relotamp.task.loader import load_task
from relotamp.task.model import Pose2, Task

SPEEDUP = 2.0
STEP = SimConfig().step
# The executor's limits are in its own clock, which runs SPEEDUP times as fast as the
# wall: its default 0.2 s without a pose would be 0.1 s of real time here, half of a real
# car's margin against a busy scheduler.  The runs keep the car's real-time margin.
POSE_TIMEOUT = 0.2 * SPEEDUP

ONE = ONE_BLOCK

TWO = """
version: 1
name: two-blocks
robot: {start: [0.6, 1.0, 0]}
objects: [{name: a, pose: [1.5, 1.0, 0]}, {name: b, pose: [1.5, 3.2, 0]}]
goals: [{name: a, pose: [2.5, 1.0, 0]}, {name: b, pose: [2.5, 3.2, 0]}]
planner: {method: relopush-b, budget: 30}
"""


def _planned(tmp_path_factory, text: str, name: str):
    d = tmp_path_factory.mktemp(name)
    (d / "task.yaml").write_text(text)
    task = load_task(d / "task.yaml")
    result = plan_task(task)
    assert result.success, result.message
    save_plan(result.plan, d / "plan.json")
    return task, result.plan, d


@pytest.fixture(scope="module")
def one(tmp_path_factory):
    return _planned(tmp_path_factory, ONE, "one")


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    return _planned(tmp_path_factory, TWO, "two")


def _run(task, plan, faults=(), ros=1, car_pose=None, sim_ros=None, physics="kinematic", speedup=SPEEDUP, **options):
    step = 0.02 if physics == "drake" else STEP
    config = SimConfig(speedup=speedup, ros=sim_ros or ros, step=step)
    options.setdefault("pose_timeout", 0.2 * max(speedup, 1.0))
    with SimProcess(task, config, faults=list(faults), car_pose=car_pose, physics=physics) as sim:
        report = MushrExecutor(url=sim.url, ros=ros, time_scale=speedup, **options).run(task, plan)
        time.sleep(0.6 / speedup)  # let the simulated car run on past the mux timeout
    return report, sim.record


def _moving(sim) -> bool:
    """Has the simulated car left its start? (asked through a throwaway client)"""

    async def probe() -> bool:
        poses = []
        async with RosbridgeClient(sim.url) as c:
            await c.subscribe("/vrpn_client_node/car/pose", messages.pose_type(1), lambda m, t: poses.append(m))
            await asyncio.sleep(0.1)
        return bool(poses) and messages.parse_pose_stamped(poses[-1])[1] != 0.6

    return asyncio.run(probe())


def _fault_time(record, kind) -> float:
    return next(t for t, f in record.faults if isinstance(f, kind))


# -- the protocol -------------------------------------------------------------------------
def test_rosbridge_routes_between_clients_and_reports_type_errors():
    async def main():
        server = RosbridgeServer()
        await server.start()
        local = []
        server.local_subscribe("/car/cmd", messages.drive_type(2), local.append)
        got = []
        async with RosbridgeClient(server.url) as a, RosbridgeClient(server.url) as b:
            sub = await b.subscribe("/car/cmd", messages.drive_type(2), lambda m, t: got.append(m))
            await a.advertise("/car/cmd", messages.drive_type(2))
            await asyncio.sleep(0.05)
            await a.publish("/car/cmd", messages.drive_stamped(0.25, -0.1, 3.5, 2))
            await asyncio.sleep(0.05)
            assert messages.parse_drive_stamped(got[0]) == (3.5, 0.25, -0.1)
            assert got[0]["header"]["stamp"] == {"sec": 3, "nanosec": 500000000}
            assert local and local[0] == got[0]
            listed = await b.call_service("/rosapi/topics")
            assert listed == {"topics": ["/car/cmd"], "types": ["ackermann_msgs/msg/AckermannDriveStamped"]}
            await b.unsubscribe("/car/cmd", sub)
            await a.publish("/car/cmd", messages.drive_stamped(0.0, 0.0, 4.0, 2))
            await asyncio.sleep(0.05)
            assert len(got) == 1 and len(local) == 2
            await b.subscribe("/car/cmd", "std_msgs/String", lambda m, t: None)
            await asyncio.sleep(0.05)
            assert b.statuses and b.statuses[-1].level == "error" and "already has type" in b.statuses[-1].msg
            await server.drop_links("close")
            await asyncio.wait_for(a.wait_lost(), 1.0)
            with pytest.raises(LinkError):
                await a.publish("/car/cmd", {})
        await server.stop()

    asyncio.run(main())


def test_messages_ros1_and_ros2_shapes():
    m1 = messages.pose_stamped(1.0, 2.0, math.pi / 2, 12.25, "world", 1, seq=7)
    assert m1["header"] == {"seq": 7, "stamp": {"secs": 12, "nsecs": 250000000}, "frame_id": "world"}
    t, x, y, th = messages.parse_pose_stamped(m1)
    assert (t, x, y) == (12.25, 1.0, 2.0) and th == pytest.approx(math.pi / 2)
    assert messages.drive_type(1) == "ackermann_msgs/AckermannDriveStamped"
    assert messages.pose_type(2) == "geometry_msgs/msg/PoseStamped"
    with pytest.raises(ValueError):
        messages.parse_pose_stamped({"header": {}, "pose": {}})


def test_fault_parsing():
    assert parse_fault("drop-link:silent@+2.5") == Timed(2.5, DropLink("silent"), True)
    assert parse_fault("nudge:b:0.1,0@4") == Timed(4.0, Nudge("b", 0.1, 0.0), False)
    with pytest.raises(ValueError, match="forms"):
        parse_fault("explode@1")


# -- runs -----------------------------------------------------------------------------------
def test_plan_executed_to_the_end(one):
    task, plan, _ = one
    report, record = _run(task, plan, ros=1)
    assert report.completed, report.message
    end = np.array(plan.actions[-1].segments[-1].start.as_tuple())
    from relotamp.plan.timing import time_plan

    end = time_plan(plan, task.robot).pose[-1]
    car = np.array(record.final["car"])
    assert np.hypot(*(car[:2] - end[:2])) < 0.03
    dist, head = goal_error(task, "a", record.final["a"])
    assert dist < 0.03 and head < 0.1
    stamps = np.array([c[0] for c in record.commands])
    # the stream never left a real car's mux without a command for its 0.2 s timeout of
    # wall time (here SPEEDUP times that in simulated time, as POSE_TIMEOUT); the typical
    # interval is the command period, and the p99 jitter figure of docs/execution.md is
    # measured at real time by scripts/mushr_e2e.py
    gaps = np.diff(stamps)
    assert gaps.max() < MUX_TIMEOUT * SPEEDUP and np.median(gaps) < 0.05 * SPEEDUP
    assert report.cross_track_max < 0.05


@pytest.fixture(scope="module")
def straight():
    """A hand-made plan: 1 cm to the block, then a 0.4 m straight push."""
    task = Task.model_validate(
        {
            "name": "straight-push",
            "robot": {"start": Pose2(x=1.04, y=1.0, theta=0.0)},
            "objects": [{"name": "a", "pose": Pose2(x=1.5, y=1.0, theta=0.0)}],
            "goals": [{"name": "a", "pose": Pose2(x=1.9, y=1.0, theta=0.0)}],
        },
        strict=False,
    )

    def straight_segment(x: float, length: float) -> PathSegment:
        return PathSegment(
            primitive="straight",
            start=Pose2(x=x, y=1.0, theta=0.0),
            pieces=[Piece(curvature=0.0, gear=1, length=length)],
        )

    actions = [
        Action(kind="transit", segments=[straight_segment(1.04, 0.01)]),
        Action(
            kind="push",
            object="a",
            face=2,  # the square's -x face
            segments=[straight_segment(1.05, 0.4)],
            object_before=Pose2(x=1.5, y=1.0, theta=0.0),
            object_after=Pose2(x=1.9, y=1.0, theta=0.0),
        ),
    ]
    meta = PlanMeta(
        task_hash=task_hash(task), method="hand-made", seed=0, wall_time=0.0, cpu_time=0.0, relotamp_version="0"
    )
    plan = Plan(
        robot_start=Pose2(x=1.04, y=1.0, theta=0.0), actions=actions, metrics=compute_metrics(actions), meta=meta
    )
    assert verify_plan(task, plan).ok
    return task, plan


def test_plan_executed_with_drake_physics(straight):
    """The block in the drake-sim plugin's plant (hydroelastic contact, half real time:
    its steps are uneven, docs/execution.md)."""
    task, plan = straight
    report, record = _run(task, plan, physics="drake", speedup=0.5)
    assert report.completed, report.message
    dist, head = goal_error(task, "a", record.final["a"])
    assert dist < 0.03 and head < 0.1, (dist, head)


class _SlowWorld(KinematicWorld):
    """A world whose steps take 80 ms of wall time each, with the interpreter lock released
    (as drake's integrator does): the simulator must read commands meanwhile."""

    fixed_step = True
    step_in_thread = True

    def step(self, dt: float) -> None:
        time.sleep(0.08)
        super().step(dt)


def test_commands_are_read_while_a_slow_physics_step_runs(straight):
    """Commands sent every 20 ms arrive every 20 ms although each physics step takes 80 ms
    of wall time: on the simulator's event loop the steps left the socket unread and the
    commands were read, and timed, in bursts (docs/execution.md, the drake figures)."""
    task, _ = straight
    sent: list[float] = []

    def sender(url: str) -> None:  # its own thread and loop, like a separate process
        async def main() -> None:
            topics = SimConfig().topics()
            async with RosbridgeClient(url) as c:
                await c.advertise(topics.command, topics.command_type)
                for i in range(40):
                    sent.append(time.monotonic())
                    await c.publish(topics.command, messages.drive_stamped(0.0, 0.0, 0.02 * i, 1))
                    await asyncio.sleep(0.02)

        asyncio.run(main())

    async def main() -> list[tuple]:
        sim = MushrSim(task, SimConfig(step=0.1, speedup=1.0), world=_SlowWorld.from_task(task))
        url = await sim.start()
        running = asyncio.create_task(sim.run())
        await asyncio.to_thread(sender, url)
        await asyncio.sleep(0.2)
        sim.stop()
        await running
        return sim.record.commands

    commands = asyncio.run(main())
    assert len(commands) == 40
    arrived = np.diff([c[0] for c in commands])
    period = np.diff(sent)
    # the arrivals keep the sender's spacing: without the thread, 3 of 4 came within
    # milliseconds of each other and every 4th after an 80 ms step
    assert np.median(arrived) > 0.6 * np.median(period), (np.median(arrived), np.median(period))
    assert np.percentile(arrived, 90) < 0.06, np.percentile(arrived, 90)


@pytest.mark.parametrize("mode", ["close", "silent"])
def test_stop_after_the_link_drops(one, mode):
    task, plan, _ = one
    report, record = _run(task, plan, faults=[Timed(3.0, DropLink(mode), True)], ros=2)
    assert report.outcome == "stopped" and report.reason in ("link-lost", "stale-pose"), report
    # the link is gone once the last command is through: a busy simulator may handle a
    # command sent before the fault after it (silent: the mux's timeout runs from there)
    t_fault = _fault_time(record, DropLink)
    t_lost = max(t_fault, max(c[0] for c in record.commands))
    assert t_lost - t_fault < 0.1  # only commands already on their way got through
    stop = record.stop_time(t_lost)
    assert stop is not None and stop - t_lost <= 0.2 + 2 * STEP


def test_stop_after_the_pose_goes_stale(one):
    task, plan, _ = one
    report, record = _run(task, plan, faults=[Timed(3.0, StalePose(), True)])
    assert (report.outcome, report.reason) == ("stopped", "stale-pose"), report
    t_stale = _fault_time(record, StalePose) + POSE_TIMEOUT  # no pose for this long: stale from here
    stop = record.stop_time(t_stale)
    assert stop is not None and stop - t_stale <= 0.2
    assert any(c[2] == 0.0 for c in record.commands if c[0] >= t_stale)  # the executor sent the stop


def test_stop_after_a_cross_track_fault(one):
    task, plan, _ = one
    report, record = _run(task, plan, faults=[Timed(3.0, PoseOffset(0.0, 0.3), True)])
    assert (report.outcome, report.reason) == ("stopped", "cross-track"), report
    t_fault = _fault_time(record, PoseOffset)
    stop = record.stop_time(t_fault)
    assert stop is not None and stop - t_fault <= 0.2


def test_refuses_without_pose(one):
    task, plan, _ = one
    report, record = _run(task, plan, faults=[Timed(0.0, StalePose())])
    assert (report.outcome, report.reason) == ("refused", "no-pose"), report
    assert record.commands == []


def test_refuses_a_far_off_start(one):
    task, plan, _ = one
    report, record = _run(task, plan, car_pose=(0.9, 1.0, 0.0))
    assert (report.outcome, report.reason) == ("refused", "start"), report
    assert "0.300 m" in report.message and record.commands == []


def test_refuses_when_the_car_speaks_another_ros(one):
    task, plan, _ = one
    report, record = _run(task, plan, ros=1, sim_ros=2)
    assert (report.outcome, report.reason) == ("refused", "topics") and "/car/mux/ackermann_cmd_mux" in report.message
    assert record.commands == []


def test_dry_run_sends_no_command(one):
    task, plan, _ = one
    report, record = _run(task, plan, dry_run=True, ros=2)
    assert report.outcome == "dry-run" and "nothing was sent" in report.message
    assert record.commands == [] and report.commands_sent == 0


def test_replan_after_a_nudged_block(two):
    task, plan, _ = two
    # b is pushed in the second half of the plan; kick it 10 cm while a is being moved
    report, record = _run(task, plan, faults=[Timed(5.0, Nudge("b", 0.1, 0.0), True)], object_feedback=True)
    assert report.completed, report.message
    assert report.replans >= 1
    for name in ("a", "b"):
        dist, head = goal_error(task, name, record.final[name])
        assert dist < 0.03 and head < 0.1, (name, dist, head)


def _hold_the_lock(seconds: float) -> None:
    """Spend about `seconds` in single C calls that never release the interpreter lock
    (as the optimiser's C++ or a large numpy call may)."""
    t0 = time.perf_counter()
    sum(range(100_000))
    n = int(100_000 * seconds / max(time.perf_counter() - t0, 1e-6))
    sum(range(n))


def _replan_holding_the_lock(task, robot, objects, **options):
    """The real re-plan, after a second in which this interpreter runs nothing else."""
    from relotamp.replan import replan

    _hold_the_lock(1.0)
    return replan(task, robot, objects, **options)


def _replan_that_dies(task, robot, objects, **options):
    os._exit(9)


def test_a_replan_that_holds_the_lock_does_not_starve_the_executor(two):
    """In a thread of the executor this re-plan stalls the pose feed for a second and the
    car stops on a stale pose; in the re-plan's child process the executor keeps reading
    poses and feeding the mux throughout."""
    task, plan, _ = two
    report, record = _run(
        task,
        plan,
        faults=[Timed(5.0, Nudge("b", 0.1, 0.0), True)],
        object_feedback=True,
        replanner=_replan_holding_the_lock,
    )
    assert report.completed, report.message
    assert report.replans >= 1  # a re-planned push may end off too (a busy machine tracks worse)
    stamps = np.array([c[0] for c in record.commands])
    # in a thread the command stream would stop for the whole second (2 s simulated);
    # half of that leaves room for a busy machine's scheduling
    assert np.diff(stamps).max() < 1.0


def test_a_dead_replan_stops_the_car(two):
    task, plan, _ = two
    report, record = _run(
        task, plan, faults=[Timed(5.0, Nudge("b", 0.1, 0.0), True)], object_feedback=True, replanner=_replan_that_dies
    )
    assert (report.outcome, report.reason) == ("stopped", "error"), report
    assert "exit code 9" in report.message
    moving = [c for c in record.commands if c[2] != 0.0]
    assert moving and record.commands[-1][2] == 0.0


def _replan_that_takes_long(task, robot, objects, **options):
    time.sleep(60)


def _replan_children() -> list[int]:
    """Processes running the re-plan's child module (from /proc: Linux)."""
    found = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and b"relotamp_mushr.replanning" in (proc / "cmdline").read_bytes():
                found.append(int(proc.name))
        except OSError:
            continue
    return found


def test_a_fault_during_a_replan_stops_the_car_and_ends_the_planner(two, tmp_path):
    """The pose goes stale while the planner works: the run stops on it at once, and the
    planning child does not outlive the run."""
    task, plan, _ = two
    before = set(_replan_children())
    report, record = _run(
        task,
        plan,
        faults=[Timed(5.0, Nudge("b", 0.1, 0.0), True), Timed(9.0, StalePose(), True)],
        object_feedback=True,
        replanner=_replan_that_takes_long,
        record=tmp_path / "run.jsonl",
    )
    assert (report.outcome, report.reason) == ("stopped", "stale-pose"), report
    events = [e["what"] for e in read_record(tmp_path / "run.jsonl") if e["type"] == "event"]
    assert "replan" in events and "replanned" not in events  # stopped mid re-plan
    assert report.time < 15.0  # at once, not after the planner's 60 s
    assert record.commands[-1][2] == 0.0
    assert set(_replan_children()) <= before


def test_replan_process_reports_failures_and_ends_its_child(one):
    from relotamp_mushr.replanning import ReplanFailed, ReplanProcess

    from relotamp.replan import replan

    ticks = []

    async def tick():
        ticks.append(time.monotonic())

    async def outcome(target, *args):
        async with ReplanProcess(target, *args) as job:
            try:
                return await job.wait(tick, 0.01)
            except ReplanFailed as exc:
                return exc

    task = one[0]
    assert asyncio.run(outcome(math.hypot, 3.0, 4.0)) == 5.0
    expected = asyncio.run(outcome(replan, task, (0.6, 1.0, 0.0), {}))
    assert expected.kind == "expected" and "no observed pose for object(s) a" in str(expected)
    crash = asyncio.run(outcome(math.sqrt, -1.0))
    assert crash.kind == "crash" and str(crash).startswith("ValueError") and "Traceback" in crash.detail
    died = asyncio.run(outcome(os._exit, 3))
    assert died.kind == "died" and "exit code 3" in str(died)

    async def left_early():
        async with ReplanProcess(time.sleep, 60) as job:
            await asyncio.sleep(0.5)
            assert job.running
        return job

    job = asyncio.run(left_early())
    assert not job.running
    assert ticks  # the caller's loop ran while the children planned


def test_observed_task_marks_placed_objects(two):
    task, _, _ = two
    new, placed = observed_task(task, (0.6, 1.0, 0.0), {"a": (2.51, 1.0, 0.02), "b": (1.6, 3.2, 0.0)})
    assert placed == ["a"]
    assert new.goal("a").pose.as_tuple() == (2.51, 1.0, 0.02)
    assert new.object("b").pose.as_tuple() == (1.6, 3.2, 0.0) and new.robot.start.x == 0.6


# -- the CLI --------------------------------------------------------------------------------
def test_cli_exit_codes_and_record(one, tmp_path):
    task, plan, d = one
    runner = CliRunner()
    base = ["execute", str(d / "task.yaml"), str(d / "plan.json"), "--time-scale", str(SPEEDUP)]
    base += ["--pose-timeout", str(POSE_TIMEOUT)]
    assert runner.invoke(app, [*base, "--url", "http://x"]).exit_code == 2
    assert runner.invoke(app, [*base, "--controller", "nope"]).exit_code == 2
    assert runner.invoke(app, ["execute", str(d / "task.yaml"), str(tmp_path / "missing.json")]).exit_code == 2
    refused = runner.invoke(app, [*base, "--url", "ws://127.0.0.1:9"])  # nothing listens on port 9
    assert refused.exit_code == 1 and "cannot connect" in refused.output
    rec = tmp_path / "run.jsonl"
    with SimProcess(task, SimConfig(speedup=SPEEDUP)) as sim:
        ok = runner.invoke(app, [*base, "--url", sim.url, "--dry-run", "--record", str(rec)])
        assert ok.exit_code == 0, ok.output
        checked = runner.invoke(app, [*base, "--url", sim.url, "--dry-run", "--json"])
        assert checked.exit_code == 0, checked.output
        doc = json.loads(checked.stdout)  # one document, valid against the committed schema
        jsonschema.validate(doc, json.loads((REPO / "schemas" / "execute-result.schema.json").read_text()))
        assert doc["outcome"] == "dry-run" and doc["commands_sent"] == 0 and doc["record"] is None
        assert runner.invoke(app, [*base, "--url", sim.url, "--record", str(rec)]).exit_code == 2  # no --force
    with SimProcess(task, SimConfig(speedup=SPEEDUP), car_pose=(0.6, 1.3, 0.0)) as sim:
        far = runner.invoke(app, [*base, "--url", sim.url])
        assert far.exit_code == 1 and "refused" in far.output and "from the plan's start" in far.output
        far_json = runner.invoke(app, [*base, "--url", sim.url, "--json"])
        assert far_json.exit_code == 1 and json.loads(far_json.stdout)["outcome"] == "refused"
    lines = read_record(rec)
    assert lines[0]["type"] == "meta" and lines[-1]["type"] == "end" and lines[-1]["outcome"] == "dry-run"
    assert any(line["type"] == "pose" for line in lines) and not any(line["type"] == "command" for line in lines)
    json.dumps(lines)


def test_ctrl_c_stops_the_car(one):
    task, plan, d = one
    with SimProcess(task, SimConfig(speedup=SPEEDUP)) as sim:
        cmd = [str(Path(sys.executable).parent / "relotamp"), "execute", str(d / "task.yaml"), str(d / "plan.json")]
        proc = subprocess.Popen(
            [*cmd, "--url", sim.url, "--time-scale", str(SPEEDUP), "--pose-timeout", str(POSE_TIMEOUT)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not _moving(sim):
            time.sleep(0.2)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=30)
        time.sleep(0.6 / SPEEDUP)
    record = sim.record
    assert proc.returncode == 1 and b"interrupted" in stderr and b"Traceback" not in stderr, stderr
    moving = [c for c in record.commands if c[2] != 0.0]
    assert moving and record.commands[-1][2] == 0.0  # zero speed was the last word
    assert record.stop_time(moving[-1][0]) - moving[-1][0] <= 0.2  # it reached the car at once


class _Exploding(Controller):
    """A controller whose tracker fails after `after` commands (a bug mid-run)."""

    def __init__(self, after: int = 60):
        self.after = after

    def start(self, trajectory, limits):
        inner = create_controller("pure-pursuit").start(trajectory, limits)
        outer = self

        class T(Tracker):
            n = 0

            def command(self, t, state):
                T.n += 1
                if T.n > outer.after:
                    raise ZeroDivisionError("a bug in a controller")
                return inner.command(t, state)

            finished = property(lambda self: inner.finished)
            cross_track_error = property(lambda self: inner.cross_track_error)

        return T()


def _with_controller(name: str, factory) -> Registry:
    fresh = Registry()
    for entry in default_registry():
        fresh.add(entry)
    fresh.add(ComponentEntry("controller", name, factory, "", "tests", "tests", "0"))
    return fresh


def test_an_exception_stops_the_car(one):
    task, plan, _ = one
    report, record = _run(task, plan, controller="exploding", registry=_with_controller("exploding", _Exploding))
    assert (report.outcome, report.reason) == ("stopped", "error") and "ZeroDivisionError" in report.message
    moving = [c for c in record.commands if c[2] != 0.0]
    assert moving and record.commands[-1][2] == 0.0
    assert record.stop_time(moving[-1][0]) - moving[-1][0] <= 0.2


class _Stalling(Controller):
    """Pure pursuit whose tracker blocks the executor's loop once, for 0.3 s of wall time
    (0.6 s of the executor's clock at 2x, past POSE_TIMEOUT), as a busy machine may."""

    def start(self, trajectory, limits):
        inner = create_controller("pure-pursuit").start(trajectory, limits)

        class T(Tracker):
            n = 0

            def command(self, t, state):
                T.n += 1
                if T.n == 40:
                    time.sleep(0.3)  # longer than POSE_TIMEOUT in executor seconds
                return inner.command(t, state)

            finished = property(lambda self: inner.finished)
            cross_track_error = property(lambda self: inner.cross_track_error)

        return T()


def test_a_stall_of_the_executor_is_not_a_stale_pose(one):
    """The poses kept arriving while the executor's loop was blocked: they wait in the
    socket, and the stale-pose check reads them before judging (a silent pose source is
    still a stop: test_stop_after_the_pose_goes_stale)."""
    task, plan, _ = one
    report, record = _run(task, plan, controller="stalling", registry=_with_controller("stalling", _Stalling))
    assert report.completed, report.message
    stamps = np.array([c[0] for c in record.commands])
    assert np.diff(stamps).max() > POSE_TIMEOUT  # the stall happened (simulated seconds)


def test_room_bounds_measure_the_footprint(one):
    from relotamp_mushr.safety import Halt, RoomBounds

    task, _, _ = one
    bounds = RoomBounds(task, margin=0.05)
    assert bounds.outside_by(np.array([0.6, 1.0, 0.0])) < 0
    assert bounds.outside_by(np.array([0.08, 1.0, 0.0])) == pytest.approx(0.04)  # the rear 0.12 m behind
    with pytest.raises(Halt, match="outside the room"):
        bounds.check(np.array([3.7, 1.0, 0.0]), "stopped")  # the bumper 0.075 m past x = 4


def test_frame_offset_between_the_pose_frame_and_the_room(one):
    """The simulated motion capture publishes in a frame whose origin is at (1, 2, 0.5) in
    the room: the executor finds the start only when told that offset."""
    task, plan, _ = one
    frame = (1.0, 2.0, 0.5)
    with SimProcess(task, SimConfig(speedup=SPEEDUP, frame=frame)) as sim:
        run = dict(url=sim.url, time_scale=SPEEDUP, pose_timeout=POSE_TIMEOUT, dry_run=True)
        right = MushrExecutor(frame=frame, **run).run(task, plan)
        wrong = MushrExecutor(**run).run(task, plan)
    assert right.outcome == "dry-run", right.message
    assert (wrong.outcome, wrong.reason) == ("refused", "start")
