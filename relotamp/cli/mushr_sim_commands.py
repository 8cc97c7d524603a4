"""`mushr-sim`: a simulated MuSHR car behind a rosbridge websocket on 127.0.0.1."""

from __future__ import annotations

import asyncio
import json
import signal
from pathlib import Path

import typer

from relotamp.cli.common import err, out, reports_errors, write_new_file
from relotamp.errors import InputError


@reports_errors
def mushr_sim(
    task: str = typer.Argument(..., help="task file (YAML/JSON), or FILE.txt#N: the room, car and blocks"),
    port: int = typer.Option(9090, "--port", help="websocket port on 127.0.0.1 (0: any free port)"),
    physics: str = typer.Option("kinematic", "--physics", help="kinematic (blocks carried by the bumper) or drake"),
    contact: str = typer.Option(
        "point", "--contact", help="drake contact model: point, hydroelastic, hydroelastic_with_fallback"
    ),
    rate: float = typer.Option(50.0, "--rate", help="pose messages per simulated second"),
    speedup: float = typer.Option(1.0, "--speedup", help="simulated seconds per wall second (stamps are simulated)"),
    ros: int = typer.Option(1, "--ros", help="ROS version of the topic and type names: 1 or 2"),
    car: str = typer.Option("car", "--car", help="the car's name (topic prefix)"),
    pose_topic: str | None = typer.Option(None, "--pose-topic", help="default: /vrpn_client_node/<car>/pose"),
    object_pattern: str = typer.Option("/vrpn_client_node/{name}/pose", "--object-topics", help="{name}: object"),
    start: str | None = typer.Option(None, "--start", help="car start X,Y[,THETA] instead of the task's"),
    frame: str = typer.Option("0,0,0", "--frame", help="the published poses' frame origin in the room: X,Y,THETA"),
    noise: float = typer.Option(0.0, "--noise", help="position noise of the published poses (m, std)"),
    heading_noise: float = typer.Option(0.0, "--heading-noise", help="heading noise (rad, std)"),
    fault: list[str] = typer.Option([], "--fault", help="inject KIND[:ARGS]@[+]T, e.g. drop-link@+5 (repeatable)"),
    duration: float | None = typer.Option(None, "--duration", help="stop after this many simulated seconds"),
    record: Path | None = typer.Option(None, "--record", help="write the car's history and commands as JSON"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing --record file"),
) -> None:
    """Serve a simulated MuSHR: the task's car and blocks, the mux's navigation input,
    pose topics at --rate Hz, until Ctrl-C or --duration (docs/execution.md)."""
    from relotamp.cli.execute_commands import parse_pose
    from relotamp.mushrsim.faults import parse_fault
    from relotamp.mushrsim.sim import MushrSim, SimConfig
    from relotamp.mushrsim.world import KinematicWorld
    from relotamp.task.loader import load_task

    if physics not in ("kinematic", "drake"):
        raise InputError(f"--physics is kinematic or drake, got {physics!r}")
    if not 0 <= port <= 65535:
        raise InputError(f"--port must be in 0-65535, got {port}")
    if record is not None and record.exists() and not force:
        raise InputError(f"{record} exists; pass --force to overwrite it")
    try:
        faults = [parse_fault(f) for f in fault]
        config = SimConfig(
            ros=ros,
            car=car,
            pose_topic=pose_topic,
            object_pattern=object_pattern,
            rate=rate,
            speedup=speedup,
            noise=noise,
            heading_noise=heading_noise,
            frame=parse_pose(frame, "--frame"),
            step=0.02 if physics == "drake" else SimConfig.step,
        )
        config.topics()
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be positive, got {duration}")
    the_task = load_task(task)
    car_pose = parse_pose(start, "--start") if start else None
    if physics == "drake":
        from relotamp.mushrsim.drake_world import DrakeWorld

        try:
            world = DrakeWorld(the_task, car_pose, physics={"contact_model": contact})
        except ValueError as exc:
            raise InputError(f"--contact: {exc}") from None
    else:
        world = KinematicWorld.from_task(the_task, car_pose)
    names = {o.name for o in the_task.objects}
    for f in faults:
        if getattr(f.fault, "name", None) is not None and f.fault.name not in names:
            raise InputError(f"--fault: no object named {f.fault.name!r} in the task")
    sim = MushrSim(the_task, config, world=world, faults=faults)

    async def main() -> None:
        try:
            url = await sim.start(port=port)
        except OSError as exc:
            raise InputError(f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}") from None
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, sim.stop)
        top = sim.topics
        out.print(
            f"mushr-sim: {the_task.name or task} on {url} (ROS {ros}, {physics} physics, speedup {speedup:g}); "
            f"commands on {top.command}, car pose on {top.pose}, objects on {top.object_pattern}; Ctrl-C stops",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        await sim.run(duration)

    asyncio.run(main())
    final = sim.record.final
    err.print(f"mushr-sim stopped at t = {sim.t:.2f} s; car at {final.get('car')}", markup=False, highlight=False)
    if record is not None:
        data = {
            "history": sim.record.history,
            "commands": sim.record.commands,
            "faults": [(t, type(f).__name__, f.__dict__) for t, f in sim.record.faults],
            "final": final,
        }
        write_new_file(record, json.dumps(data), force)
