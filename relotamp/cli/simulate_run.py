"""`simulate --run`: an executed run's lines in the simulation's report (the table's
columns are `report_table`'s; the JSON's `executed` is `relotamp.json_outputs.executed_doc`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from relotamp.cli.common import out
from relotamp.cli.simulate_commands import _mm

if TYPE_CHECKING:
    from relotamp.interfaces.simulator import SimulationReport
    from relotamp.run_record import ExecutedRun, ObjectErrors
    from relotamp.task.model import Task


def _pose(p: Sequence[float]) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f})"


def print_executed(report: SimulationReport, run: ExecutedRun, executed: ObjectErrors) -> None:
    """The executed run's lines under the table: how it ended, where the car ended
    against the simulated car, and whether the record observed objects."""
    out.print(f"executed run {run.path}: {run.summary()}", markup=False, highlight=False)
    sim_car = report.extra.get("car_final_pose")
    car = f"the executed car ended at {_pose(run.final_car)}"
    if sim_car is not None and len(sim_car) == 3:
        gap = math.hypot(run.final_car[0] - sim_car[0], run.final_car[1] - sim_car[1])
        car += f", the simulated one at {_pose(sim_car)} ({_mm(gap)} mm apart)"
    out.print(car, markup=False, highlight=False)
    if not executed.final_poses:
        out.print(
            "the record has no object poses (execute with --object-feedback to record them)",
            markup=False,
            highlight=False,
        )


def executed_errors(report: SimulationReport, task: Task, run: ExecutedRun) -> ObjectErrors:
    """The run's object errors with the simulation's tolerances (the defaults when the
    simulator reports none)."""
    from relotamp.run_record import object_errors

    pos = report.position_tol if math.isfinite(report.position_tol) else 0.03
    head = report.heading_tol if math.isfinite(report.heading_tol) else 0.1
    return object_errors(run, task, pos, head)
