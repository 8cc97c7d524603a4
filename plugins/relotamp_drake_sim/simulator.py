"""The `drake-sim` Simulator: options in, a `SimulationReport` out."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from relotamp.errors import InputError
from relotamp.interfaces.simulator import SimulationReport, Simulator
from relotamp.physics.plant import PhysicsParams
from relotamp_drake_sim.run import RunParams

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.run_record import ExecutedRun
    from relotamp.task.model import Task

_PHYSICS = set(PhysicsParams.__dataclass_fields__)
_RUN = set(RunParams.__dataclass_fields__)


class DrakeSimulator(Simulator):
    """A discrete Drake MultibodyPlant of the task, the car driven by a registered
    controller through the kinematic bicycle model (docs/simulation.md).

    Options: every field of `PhysicsParams` (time_step, contact_model, floor_friction, ...)
    and of `RunParams` (control_period, position_tol, heading_tol, slip_distance, lock_far,
    ...), plus `controller` (a registered controller name) and `controller_options`.
    """

    def __init__(
        self, controller: str = "pure-pursuit", controller_options: dict[str, Any] | None = None, **options: Any
    ):
        unknown = sorted(set(options) - _PHYSICS - _RUN)
        if unknown:
            known = ", ".join(sorted(_PHYSICS | _RUN))
            raise ValueError(
                f"unknown drake-sim option(s) {', '.join(unknown)}; known: controller, controller_options, {known}"
            )
        self.physics = PhysicsParams(**{k: v for k, v in options.items() if k in _PHYSICS})
        self.params = RunParams(**{k: v for k, v in options.items() if k in _RUN})
        self.controller_name = controller
        self.controller_options = dict(controller_options or {})

    def _controller(self):
        from relotamp.plan.tracking import create_controller

        return create_controller(self.controller_name, **self.controller_options)

    supports_html = True

    def simulate(
        self,
        task: Task,
        plan: Plan,
        *,
        progress: Callable[[float, float], None] | None = None,
        html: Path | None = None,
        overwrite: bool = False,
        run: ExecutedRun | None = None,
    ) -> SimulationReport:
        """Simulate `plan`; `progress(t_sim, t_plan)` is called about once per simulated
        second; `html` writes a Meshcat page replaying the run (refusing to replace an
        existing file unless `overwrite`), with `run`, an executed run, as a second ghost."""
        if html is not None and Path(html).exists() and not overwrite:
            raise InputError(f"{html} exists; pass --force to overwrite it")
        from relotamp_drake_sim.report import make_report
        from relotamp_drake_sim.run import simulate_plan

        # The plan is simulated in the task as given (a task edited after planning shows
        # what the plan does there); only names it pushes must exist.  Gatekeeping on the
        # verifier is the caller's (`relotamp simulate` refuses a rejected plan).
        names = {o.name for o in task.objects}
        missing = sorted({a.object for a in plan.actions if a.object is not None and a.object not in names})
        if missing:
            raise InputError(f"the plan pushes object(s) the task does not have: {', '.join(missing)}")
        controller = self._controller()  # UnknownComponentError names the installed ones
        meshcat = None
        if html is not None:
            from relotamp_drake_sim.replay import draw_ghost, new_meshcat

            meshcat = new_meshcat()
            draw_ghost(meshcat, task, plan, run)
        try:
            result = simulate_plan(
                task, plan, controller, self.physics, self.params, meshcat=meshcat, progress=progress
            )
        except ValueError as exc:  # e.g. a plan whose path cannot be sampled or timed
            raise InputError(f"cannot simulate the plan: {exc}") from None
        if html is not None:
            from relotamp_drake_sim.replay import set_camera, write_page

            set_camera(meshcat, task)
            write_page(meshcat, Path(html), f"relotamp simulate · {task.name or 'task'}", overwrite)
        return make_report(result, self.params, self.physics, self.controller_name)
