"""`execute`: a plan on a MuSHR car through rosbridge, with a live progress line.

Exit codes: 0 completed (or a dry run whose checks passed); 1 stopped or refused (the
message says why and where; nothing moved when refused, and a refused connection counts
here: the inputs are fine, the car is not reachable); 2 bad input (files, options,
unknown controller, a URL that is not ws://HOST:PORT, a plan the verifier rejects).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import typer

from relotamp.cli.common import err, out, reports_errors
from relotamp.errors import InputError


def parse_pose(text: str, option: str) -> tuple[float, float, float]:
    """'X,Y[,THETA]' (m, m, rad) -> a pose; InputError naming the option."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{option} must be X,Y[,THETA] (m, m, rad), got {text!r}") from None
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} must be two or three finite numbers X,Y[,THETA], got {text!r}")
    return (values[0], values[1], values[2] if len(values) == 3 else 0.0)


class ProgressLine:
    """One line on stderr, redrawn in place on a terminal, every few seconds otherwise."""

    def __init__(self, every: float):
        self.every = every
        self.tty = err.is_terminal
        self._last = -math.inf
        self._shown = False

    def __call__(self, p: dict) -> None:
        now = time.monotonic()
        if now - self._last < self.every:
            return
        self._last = now
        plan = f" (re-plan {p['plan']})" if p["plan"] else ""
        line = (
            f"action {p['action'] + 1}/{p['n_actions']}{plan}  cross-track {p['cross_track'] * 100:5.1f} cm  "
            f"speed {p['speed']:+.2f} m/s  time left {p['time_left']:5.1f} s"
        )
        if self.tty:
            err.file.write("\r" + line + "\x1b[K")
            err.file.flush()
            self._shown = True
        else:
            err.print(line, highlight=False, markup=False)

    def close(self) -> None:
        if self._shown:
            err.file.write("\n")
            err.file.flush()


def _where(report, plan) -> str:
    parts = [] if report.outcome == "refused" else [f"t = {report.time:.2f} s"]
    if report.action is not None:
        label = ""
        if report.plan_index == 0 and 0 <= report.action < len(plan.actions):
            a = plan.actions[report.action]
            label = f" ({a.kind}{' ' + a.object if a.object else ''})"
        parts.append(
            f"action {report.action}{label}" + (f" of re-plan {report.plan_index}" if report.plan_index else "")
        )
    if report.pose is not None:
        x, y, th = report.pose
        parts.append(f"car at ({x:.3f}, {y:.3f}, {math.degrees(th):.1f} deg)")
    return ", ".join(parts)


@reports_errors
def execute(
    task: str = typer.Argument(..., help="task file (YAML/JSON), or FILE.txt#N"),
    plan: Path = typer.Argument(..., help="plan file (JSON) for that task"),
    url: str = typer.Option("ws://127.0.0.1:9090", "--url", help="the car's rosbridge websocket"),
    ros: int = typer.Option(1, "--ros", help="ROS version of the car: 1 or 2 (topic and type names)"),
    car: str = typer.Option("car", "--car", help="the car's name (topic prefix)"),
    controller: str = typer.Option("pure-pursuit", "--controller", help="path tracker (relotamp plugins)"),
    command_topic: str | None = typer.Option(None, "--command-topic", help="default: the mux's navigation input"),
    pose_topic: str | None = typer.Option(None, "--pose-topic", help="default: /vrpn_client_node/<car>/pose"),
    object_pattern: str = typer.Option(
        "/vrpn_client_node/{name}/pose", "--object-topics", help="object pose topics, {name} = object name"
    ),
    rate: float = typer.Option(30.0, "--rate", help="command rate (Hz, >= 20)"),
    min_pose_rate: float = typer.Option(10.0, "--min-pose-rate", help="poses per second needed to start"),
    pose_timeout: float = typer.Option(0.2, "--pose-timeout", help="stop after this long without a pose (s)"),
    start_tol: float = typer.Option(0.05, "--start-tol", help="largest start position error (m)"),
    start_heading_tol: float = typer.Option(0.1, "--start-heading-tol", help="largest start heading error (rad)"),
    max_cross_track: float = typer.Option(0.1, "--max-cross-track", help="stop above this cross-track error (m)"),
    bounds_margin: float = typer.Option(
        0.05, "--bounds-margin", help="stop when the footprint leaves the room by more (m)"
    ),
    frame: str = typer.Option("0,0,0", "--frame", help="pose frame origin in the room frame: X,Y,THETA (m, m, rad)"),
    time_scale: float = typer.Option(1.0, "--time-scale", help="clock scale: mushr-sim's --speedup; 1 on a car"),
    object_feedback: bool = typer.Option(False, "--object-feedback", help="watch object poses; re-plan when off"),
    object_tol: float = typer.Option(0.03, "--object-tol", help="object position tolerance before a re-plan (m)"),
    object_heading_tol: float = typer.Option(0.1, "--object-heading-tol", help="object heading tolerance (rad)"),
    max_replans: int = typer.Option(2, "--max-replans", help="re-plans allowed with --object-feedback"),
    replan_budget: float | None = typer.Option(None, "--replan-budget", help="planning budget of a re-plan (s)"),
    dry_run: bool = typer.Option(False, "--dry-run", help="connect, check topics and pose, send nothing"),
    record: Path | None = typer.Option(None, "--record", help="write the run (commands, poses) as JSON lines"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing --record file"),
    as_json: bool = typer.Option(False, "--json", help="print how the run ended as one JSON document"),
) -> None:
    """Execute a plan on a MuSHR car through rosbridge, stopping it safely on any fault.

    Refuses to start without fresh poses or away from the plan's start; stops on a lost
    link, a stale pose, a cross-track error, leaving the room, Ctrl-C or any error.
    Exit 0 completed, 1 stopped or refused (why and where), 2 bad input.
    """
    from relotamp.cli.view_commands import _load
    from relotamp.errors import UnknownComponentError
    from relotamp.plugin_manager import default_registry

    the_task, the_plan = _load(task, plan)
    registry = default_registry()
    try:
        registry.get("controller", controller)
    except UnknownComponentError as exc:
        raise InputError(f"--controller: {exc}") from None
    progress = ProgressLine(every=0.2 if err.is_terminal else 5.0)
    try:
        entry = registry.get("executor", "mushr")
    except UnknownComponentError as exc:
        raise InputError(str(exc)) from None
    executor = entry.create(
        registry=registry,
        progress=progress,
        url=url,
        ros=ros,
        car=car,
        command_topic=command_topic,
        pose_topic=pose_topic,
        object_pattern=object_pattern,
        controller=controller,
        command_rate=rate,
        min_pose_rate=min_pose_rate,
        pose_timeout=pose_timeout,
        start_position_tol=start_tol,
        start_heading_tol=start_heading_tol,
        max_cross_track=max_cross_track,
        bounds_margin=bounds_margin,
        frame=parse_pose(frame, "--frame"),
        time_scale=time_scale,
        object_feedback=object_feedback,
        object_position_tol=object_tol,
        object_heading_tol=object_heading_tol,
        max_replans=max_replans,
        replan_budget=replan_budget,
        dry_run=dry_run,
        record=record,
        force=force,
    )
    try:
        report = executor.run(the_task, the_plan)
    finally:
        progress.close()
    if as_json:
        from relotamp.cli.conventions import emit_json
        from relotamp.json_outputs import execute_doc

        written = record is not None and record.exists()
        emit_json(execute_doc(report, task, str(plan), str(record) if written else None))
    _tell(report, the_plan, record, err if as_json else out)
    if not (report.completed or report.outcome == "dry-run"):
        raise typer.Exit(1)


def _tell(report, plan, record: Path | None, human) -> None:
    """The run's end in words: `human` (stdout, or stderr under --json) for a completed or
    checked run, stderr for a stop or a refusal."""
    figures = (
        f"{report.commands_sent} commands, cross-track median {report.cross_track_median * 100:.1f} cm, "
        f"max {report.cross_track_max * 100:.1f} cm, command interval p99 {report.command_interval_p99 * 1000:.0f} ms"
    )
    if report.outcome == "dry-run":
        human.print(report.message, markup=False, highlight=False, soft_wrap=True)
        return
    if report.completed:
        replans = f", {report.replans} re-plan(s)" if report.replans else ""
        human.print(f"completed: {figures}{replans}", markup=False, highlight=False, soft_wrap=True)
        if record is not None:
            human.print(f"record written to {record}", markup=False, highlight=False)
        return
    what = "refused, the car was not moved" if report.outcome == "refused" else "stopped"
    err.print(
        f"{what} ({report.reason}): {report.message}; at {_where(report, plan)}"
        + (f"; {figures}" if report.commands_sent else ""),
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
