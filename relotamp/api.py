"""The Python API: what a notebook or a script needs, in a few calls (docs/python-api.md).

    import relotamp
    task = relotamp.load_task("examples/tasks/three_blocks.yaml")
    result = relotamp.solve(task, budget=5)
    result.verify()
    result.draw("fig.png")

(`solve`, not `plan`: `relotamp.plan` is the package of the plan model.)  The functions take what the command line takes (a path, `FILE.txt#N`, `scenario:NAME#N`,
or a dict of a task file's fields) and return small objects with readable reprs; in
Jupyter a task and a plan show their figure, and `view()` embeds the Meshcat page.  They
raise `relotamp.InputError` for bad input and never exit the interpreter.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from relotamp.errors import InputError

__all__ = ["MeshcatPage", "PlanResult", "Task", "load_plan", "load_task", "solve", "verify"]


def _figure_png(task: Any, plan: Any | None, **kwargs: Any) -> bytes:
    """The 2-D figure of a task (and plan) as PNG bytes, for Jupyter."""
    import matplotlib.pyplot as plt

    from relotamp.figures import figure

    fig, _ = figure(task, plan, **kwargs)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def _write(path: str | Path, force: bool, write: Any) -> Path:
    """Write one output file atomically with the CLI's rules (refuse an existing file
    unless `force`); `write(tmp)` writes the temporary file."""
    from relotamp.cli.common import Outputs

    path = Path(path)
    with Outputs(force) as outputs:
        outputs.add(path)
        with outputs.writing(path) as tmp:
            write(tmp)
        outputs.commit()
    return path


class Task:
    """A checked task (the `relotamp.task.model.Task` in `.model`) with the place it came
    from; its fields read through (`task.objects`, `task.robot`, `task.workspace`)."""

    def __init__(self, model: Any, source: str):
        self.model, self.source = model, source

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.model, name)

    def __repr__(self) -> str:
        t = self.model
        w = t.workspace
        return (
            f"<relotamp.Task {t.name or self.source!r}: {len(t.objects)} objects in a {w.width:g} x {w.height:g} m room, "
            f"method {t.planner.method}, budget {t.planner.budget:g} s, seed {t.planner.seed}>"
        )

    def figure(self, **options: Any) -> Any:
        """The matplotlib (Figure, Axes) of the room, objects, goals and robot start
        (options of `relotamp.figures.figure`: graph, labels, legend, grid, title, …)."""
        from relotamp.figures import figure

        return figure(self.model, None, **options)

    def draw(self, path: str | Path, force: bool = False, **options: Any) -> Path:
        """Write the figure to `path` (.png, .pdf, .svg); refuses an existing file unless `force`."""
        from relotamp.figures import draw

        return _write(path, force, lambda tmp: draw(self.model, None, tmp, overwrite=True, **options))

    def _repr_png_(self) -> bytes:
        return _figure_png(self.model, None)


class PlanResult:
    """The outcome of `solve`: `.success` (a plan the verifier accepts), `.plan` (the
    `relotamp.plan.model.Plan`, or None), `.message` (why not), `.verification`."""

    def __init__(self, task: Task, result: Any):
        self.task, self._result = task, result

    @property
    def success(self) -> bool:
        return bool(self._result.success)

    @property
    def plan(self) -> Any | None:
        return self._result.plan

    @property
    def message(self) -> str:
        return self._result.message

    @property
    def verification(self) -> Any | None:
        """The planner's own verification (the independent verifier, run on the plan)."""
        return self._result.verification

    @property
    def metrics(self) -> Any | None:
        return None if self.plan is None else self.plan.metrics

    @property
    def method(self) -> str:
        return self._result.preset.id

    def summary(self) -> dict[str, Any]:
        """The document `relotamp plan --json` prints (schemas/plan-summary.schema.json)."""
        from relotamp.json_outputs import plan_summary_doc

        return plan_summary_doc(self._result, self.task.model, self.task.source).model_dump(mode="json")

    def __repr__(self) -> str:
        if not self.success:
            return f"<relotamp.PlanResult no plan ({self.method}): {self.message}>"
        m = self.plan.metrics
        return (
            f"<relotamp.PlanResult verified plan ({self.method}, seed {self.plan.meta.seed}): {m.n_actions} actions, "
            f"{m.path_length:.3f} m path ({m.pushing_length:.3f} m pushing), {m.n_prerelocations} prerelocation(s), "
            f"planned in {self.plan.meta.wall_time:.2f} s>"
        )

    def _need_plan(self) -> Any:
        if self.plan is None:
            raise InputError(f"no plan to use: {self.message}")
        return self.plan

    def verify(self, **tolerances: Any) -> Any:
        """Re-check the plan independently (`relotamp.verify`); returns the report."""
        return verify(self.task, self._need_plan(), **tolerances)

    def save(self, path: str | Path, force: bool = False) -> Path:
        """Write the plan file (JSON, schemas/plan.schema.json); refuses an existing file unless `force`."""
        from relotamp.plan.io import plan_json

        text = plan_json(self._need_plan())
        return _write(path, force, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def trajectory(self, spacing: float = 0.01) -> Any:
        """The timed rear-axle trajectory (`relotamp.plan.timing.TimedTrajectory`): rows at
        <= `spacing` m with s, x, y, theta, gear, pushing, t, v, steering."""
        from relotamp.plan.timing import time_plan

        return time_plan(self._need_plan(), self.task.model.robot, spacing)

    def export_trajectory(self, path: str | Path, spacing: float = 0.01, force: bool = False) -> Path:
        """Write the timed trajectory as CSV (the columns of `relotamp export`)."""
        text = self.trajectory(spacing).to_csv()
        return _write(path, force, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def figure(self, **options: Any) -> Any:
        """The matplotlib (Figure, Axes) of the task and the plan's paths."""
        from relotamp.figures import figure

        return figure(self.task.model, self._need_plan(), **options)

    def draw(self, path: str | Path, force: bool = False, **options: Any) -> Path:
        """Write the figure to `path` (.png, .pdf, .svg); refuses an existing file unless `force`."""
        from relotamp.figures import draw

        plan = self._need_plan()
        return _write(path, force, lambda tmp: draw(self.task.model, plan, tmp, overwrite=True, **options))

    def view(self, serve: bool = False, viewer: str = "meshcat", **options: Any) -> MeshcatPage:
        """The Meshcat page of the task and plan: offline (self-contained) by default, or
        served live on localhost with `serve=True`.  In Jupyter the result displays itself."""
        return _view(self.task, self.plan, serve, viewer, options)

    def _repr_png_(self) -> bytes | None:
        return _figure_png(self.task.model, self.plan) if self.plan is not None else None


class MeshcatPage:
    """A Meshcat view: `.url` when served live, `.html` (the self-contained page) otherwise;
    `.save(path)` writes the page; in Jupyter it shows in an iframe."""

    def __init__(self, html: str | None = None, url: str | None = None, viewer: Any = None):
        self.html, self.url, self._viewer = html, url, viewer  # the viewer keeps a live server alive

    def save(self, path: str | Path, force: bool = False) -> Path:
        if self.html is None:
            raise InputError("a live view has no page to save; call view() without serve=True")
        html = self.html
        return _write(path, force, lambda tmp: tmp.write_text(html, encoding="utf-8"))

    def __repr__(self) -> str:
        return f"<relotamp.MeshcatPage {self.url}>" if self.url else f"<relotamp.MeshcatPage {len(self.html)} bytes>"

    def _repr_html_(self) -> str:
        import html

        if self.url:
            return f'<iframe src="{html.escape(self.url)}" style="width:100%;height:600px;border:0"></iframe>'
        return f'<iframe srcdoc="{html.escape(self.html)}" style="width:100%;height:600px;border:0"></iframe>'


def _view(task: Task, plan: Any | None, serve: bool, viewer: str, options: dict[str, Any]) -> MeshcatPage:
    import tempfile

    from relotamp.cli.view_commands import create_viewer

    v = create_viewer(viewer, **options)
    if serve:
        return MeshcatPage(url=v.show(task.model, plan), viewer=v)
    with tempfile.TemporaryDirectory() as tmp:
        page = v.export_html(task.model, plan, Path(tmp) / "view.html")
        return MeshcatPage(html=page.read_text(encoding="utf-8"))


def load_task(source: str | Path | Mapping[str, Any] | Task) -> Task:
    """A checked task from a file (YAML/JSON), `FILE.txt#N`, `scenario:NAME#N`, or a dict
    of a task file's fields (`{"objects": [...], "goals": [...]}`).  Raises
    `relotamp.TaskFileError` (an `InputError`) naming the field that is wrong."""
    if isinstance(source, Task):
        return source
    if isinstance(source, Mapping):
        from relotamp.task.loader import task_from_document

        return Task(task_from_document(dict(source), "<dict>"), "<dict>")
    from relotamp.task.model import Task as TaskModel

    if isinstance(source, TaskModel):
        return Task(source, source.name or "<task>")
    if not isinstance(source, str | Path):
        raise InputError(f"load_task takes a path, FILE.txt#N, scenario:NAME#N or a dict, got {type(source).__name__}")
    from relotamp.task.loader import load_task as load

    return Task(load(source), str(source))


def load_plan(path: str | Path) -> Any:
    """A plan file (JSON) as a `relotamp.plan.model.Plan`."""
    from relotamp.plan.io import load_plan as load

    return load(path)


def _options(options: Mapping[str, Any] | None) -> dict[str, dict[str, Any]]:
    """{"hybrid-astar": {"max_expansions": 5000}} or {"hybrid-astar.max_expansions": 5000}."""
    merged: dict[str, dict[str, Any]] = {}
    for key, value in (options or {}).items():
        if isinstance(value, Mapping):
            merged.setdefault(key, {}).update(value)
            continue
        component, dot, name = str(key).partition(".")
        if not dot or not component or not name:
            raise InputError(f"option {key!r}: expected 'COMPONENT.NAME' or {{COMPONENT: {{NAME: VALUE}}}}")
        merged.setdefault(component, {})[name] = value
    return merged


def solve(
    task: str | Path | Mapping[str, Any] | Task,
    method: str | None = None,
    *,
    budget: float | None = None,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    sequencer: str | None = None,
    optimizer: str | None = None,
    transit_planner: str | None = None,
    clearing: str | None = None,
    budget_clock: str = "wall",
) -> PlanResult:
    """Plan a task with a method preset (default: the task file's) and return the outcome;
    it counts as a success only when the independent verifier accepts the plan.

    `options` are component options, e.g. `{"hybrid-astar.max_expansions": 5000}`; the
    component names override the preset's (`sequencer="dfs"`)."""
    from relotamp.cli.common import check_budget
    from relotamp.planner.planner import plan_task

    the_task = load_task(task)
    check_budget(budget, budget_clock)
    overrides = {"sequencer": sequencer, "optimizer": optimizer, "transit_planner": transit_planner}
    overrides["clearing"] = clearing
    components = {k: v for k, v in overrides.items() if v is not None}
    result = plan_task(
        the_task.model,
        method=method,
        budget=budget,
        seed=seed,
        components=components,
        options=_options(options),
        budget_clock=budget_clock,
    )
    return PlanResult(the_task, result)


def verify(
    task: str | Path | Mapping[str, Any] | Task,
    plan: Any,
    position_tol: float = 0.01,
    heading_tol: float = 0.02,
    spacing: float = 0.01,
) -> Any:
    """Check a plan (a `Plan`, a `PlanResult` or a plan file) against its task with the
    independent verifier; returns the `VerificationReport` (`.ok`, `.violations`)."""
    from relotamp.plan.verifier import verify_plan

    the_task = load_task(task)
    if isinstance(plan, PlanResult):
        plan = plan._need_plan()
    elif isinstance(plan, str | Path):
        plan = load_plan(plan)
    return verify_plan(the_task.model, plan, position_tol, heading_tol, spacing)
