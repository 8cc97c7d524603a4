"""`verify` and `export`: checking a plan file against its task, and exporting its trajectory."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from relotamp.cli.common import check_output_path, err, out, reports_errors, write_new_file
from relotamp.cli.conventions import emit_json
from relotamp.errors import InputError


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise InputError(f"{name} must be a finite {need} number, got {value:g}")
    return value


def _action_label(plan, index: int | None) -> str:
    if index is None or not 0 <= index < len(plan.actions):
        return ""
    action = plan.actions[index]
    return f" ({action.kind}{' ' + action.object if action.object else ''})"


@reports_errors
def verify(
    task: str = typer.Argument(..., help="task file (YAML/JSON), or FILE.txt#N for entry N of a ReloPush file"),
    plan: Path = typer.Argument(..., help="plan file (JSON)"),
    position_tol: float = typer.Option(0.01, "--position-tol", help="goal position tolerance (m)"),
    heading_tol: float = typer.Option(
        0.02, "--heading-tol", help="goal heading tolerance (rad), modulo the object's symmetry"
    ),
    spacing: float = typer.Option(0.01, "--spacing", help="largest travel between checked samples (m)"),
    as_json: bool = typer.Option(False, "--json", help="print the verdict and every violation as one JSON document"),
) -> None:
    """Check a plan against its task, independently of the planner.

    Prints every violation with its action index and place; exit 0 if the plan is valid,
    1 if not, 2 if a file cannot be read.
    """
    from relotamp.plan.io import load_plan
    from relotamp.plan.trajectory import PlanTooLarge
    from relotamp.plan.verifier import verify_plan
    from relotamp.task.loader import load_task

    _positive("--position-tol", position_tol, allow_zero=True)
    _positive("--heading-tol", heading_tol, allow_zero=True)
    _positive("--spacing", spacing)
    the_task = load_task(task)
    the_plan = load_plan(plan)
    try:
        report = verify_plan(the_task, the_plan, position_tol, heading_tol, spacing)
    except PlanTooLarge as exc:  # a limit on input, not a verdict on the plan
        raise InputError(f"{plan}: {exc}") from None
    human = err if as_json else out
    for v in report.violations:
        where = v.place().replace(f"action {v.action}", f"action {v.action}{_action_label(the_plan, v.action)}", 1)
        more = f" ({v.count} consecutive {v.unit})" if v.count > 1 else ""
        human.print(f"{where}: {v.rule}: {v.message}{more}", markup=False, highlight=False, soft_wrap=True)
    human.print(f"{plan}: {report.summary()}", markup=False, highlight=False, soft_wrap=True)
    if as_json:
        from relotamp.json_outputs import verify_doc

        emit_json(verify_doc(report, task, str(plan)))
    if not report.ok:
        raise typer.Exit(1)


@reports_errors
def export(
    plan: Path = typer.Argument(..., help="plan file (JSON)"),
    trajectory: Path | None = typer.Option(
        None,
        "--trajectory",
        "-t",
        help="write the timed rear-axle trajectory as CSV: s,x,y,theta,gear,pushing,t,v,steering",
    ),
    task: str | None = typer.Option(
        None,
        "--task",
        help="the plan's task (YAML/JSON or FILE.txt#N), for the robot's speed and steering limits; "
        "default: the default robot's limits",
    ),
    spacing: float = typer.Option(0.01, "--spacing", help="largest travel between rows (m)"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
) -> None:
    """Export a plan's timed robot trajectory (sampled every <= 1 cm of travel by default).

    A plan file records its task's hash, not the task itself, so the speed profile uses
    the limits of the robot of `--task` (which must be the plan's task) or, without it,
    the default robot's, and says so.
    """
    from relotamp.plan.io import load_plan
    from relotamp.plan.model import task_hash
    from relotamp.plan.timing import time_plan
    from relotamp.task.loader import load_task
    from relotamp.task.model import Robot

    if trajectory is None:
        raise InputError("nothing to export; give --trajectory FILE.csv")
    _positive("--spacing", spacing)
    check_output_path(trajectory, force, "--trajectory")  # fail before the work
    the_plan = load_plan(plan)
    if task is not None:
        the_task = load_task(task)
        if the_plan.meta.task_hash != task_hash(the_task):
            raise InputError(f"{plan} was made for another task than {task} (its task_hash does not match)")
        robot, limits_from = the_task.robot, f"the robot of {task}"
    else:
        robot, limits_from = Robot(), "the default robot (no --task given)"
    try:
        timed = time_plan(the_plan, robot, spacing)
    except ValueError as exc:  # e.g. a corrupt piece length too long to sample
        raise InputError(f"{plan}: {exc}") from None
    write_new_file(trajectory, timed.to_csv(), force)
    out.print(
        f"wrote {len(timed)} rows ({timed.length:.3f} m of travel, {timed.duration:.2f} s) to {trajectory}; "
        f"speed limits of {limits_from}",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
