"""The `mushr` executor component: options in the constructor, one `asyncio.run` per run."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import fields
from typing import Any

from relotamp.errors import InputError, UnknownComponentError
from relotamp.interfaces.executor import ExecutionReport, Executor
from relotamp.plan.model import Plan
from relotamp.task.model import Task
from relotamp_mushr.config import ExecConfig
from relotamp_mushr.run import Progress, Run


class MushrExecutor(Executor):
    """Tracks a plan on a MuSHR car through rosbridge, closed loop on a pose topic, safe
    by default (docs/execution.md).  Options: the fields of `ExecConfig`."""

    def __init__(
        self,
        registry: Any = None,
        progress: Progress | None = None,
        replanner: Callable[..., tuple[Task, Plan]] | None = None,
        **options: Any,
    ):
        names = {f.name for f in fields(ExecConfig)}
        unknown = sorted(set(options) - names)
        if unknown:
            raise InputError(
                f"mushr executor: unknown option(s) {', '.join(unknown)}; options are {', '.join(sorted(names))}"
            )
        self.config = ExecConfig(**options)
        self.registry = registry
        self.progress = progress
        #: the re-plan (default `relotamp.replan.replan`, with its signature); it runs in a
        #: spawned child, so it must be a module-level function (picklable by name)
        self.replanner = replanner

    def _controller(self):
        from relotamp.plan.tracking import create_controller

        try:
            return create_controller(self.config.controller, self.registry, **self.config.controller_options)
        except UnknownComponentError as exc:
            raise InputError(str(exc)) from None
        except (TypeError, ValueError) as exc:
            raise InputError(f"controller '{self.config.controller}': {exc}") from None

    def run(self, task: Task, plan: Plan) -> ExecutionReport:
        """Verify, then execute; refuses (InputError) a plan the verifier rejects."""
        from relotamp.plan.verifier import verify_plan

        report = verify_plan(task, plan)
        if not report.ok:
            raise InputError(f"the verifier rejects this plan for this task, so it is not executed: {report.summary()}")
        controller = self._controller()
        run = Run(task, plan, self.config, controller, self.progress)
        run.replanner = self.replanner
        return asyncio.run(run.execute())

    def execute(self, task: Task, plan: Plan) -> bool:
        return self.run(task, plan).completed
