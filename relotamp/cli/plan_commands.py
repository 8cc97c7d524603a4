"""`plan` and `methods`: running a method on a task and listing the presets."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from relotamp.cli.common import err, out, reports_errors
from relotamp.errors import InputError


def parse_options(items: list[str]) -> dict[str, dict]:
    """['hybrid-astar.max_expansions=5000'] -> {'hybrid-astar': {'max_expansions': 5000}}."""
    from ruamel.yaml import YAML

    options: dict[str, dict] = {}
    for item in items:
        key, sep, value = item.partition("=")
        component, dot, name = key.partition(".")
        if not sep or not dot or not component or not name:
            raise InputError(f"--option {item!r}: expected COMPONENT.NAME=VALUE, e.g. hybrid-astar.max_expansions=5000")
        options.setdefault(component, {})[name] = YAML(typ="safe").load(value) if value else None
    return options


def _check_writable(path: Path | None, force: bool) -> None:
    if path is not None and path.exists() and not force:
        raise InputError(f"{path} exists; pass --force to overwrite it")


@reports_errors
def plan(
    task_file: str = typer.Argument(..., metavar="TASK", help="task file, or FILE.txt#N"),
    method: str | None = typer.Option(None, "--method", "-m", help="method preset (default: the task file's)"),
    budget: float | None = typer.Option(None, "--budget", help="wall-clock budget in seconds"),
    seed: int | None = typer.Option(None, "--seed", help="random seed"),
    output: Path | None = typer.Option(None, "-o", "--output", help="write the plan (JSON)"),
    trajectory: Path | None = typer.Option(None, "--trajectory", help="write the robot trajectory (CSV)"),
    html: Path | None = typer.Option(None, "--html", help="write a self-contained HTML view of the plan"),
    viewer: str = typer.Option("meshcat", "--viewer", help="viewer plugin for --html"),
    optimizer: str | None = typer.Option(None, "--optimizer", help="override the prerelocation optimiser"),
    sequencer: str | None = typer.Option(None, "--sequencer", help="override the sequencer"),
    transit: str | None = typer.Option(None, "--transit-planner", help="override the transit planner"),
    clearing: str | None = typer.Option(None, "--clearing", help="override the obstacle-clearing strategy"),
    option: list[str] = typer.Option([], "--option", help="component option COMPONENT.NAME=VALUE (repeatable)"),
    force: bool = typer.Option(False, "--force", help="overwrite existing output files"),
) -> None:
    """Plan a task; exit 0 for a verified plan, 1 when none was found, 2 for bad input."""
    from relotamp.plan.io import save_plan
    from relotamp.plan.trajectory import trajectory_csv
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    for path in (output, trajectory, html):
        _check_writable(path, force)
    if html is not None:  # an unknown viewer fails before planning
        from relotamp.cli.view_commands import create_viewer

        the_viewer = create_viewer(viewer)
    task = load_task(task_file)
    components = {
        k: v
        for k, v in {
            "optimizer": optimizer,
            "sequencer": sequencer,
            "transit_planner": transit,
            "clearing": clearing,
        }.items()
        if v is not None
    }
    with err.status(f"planning {task.name or task_file} …", spinner="dots"):
        result = plan_task(
            task, method=method, budget=budget, seed=seed, components=components, options=parse_options(option)
        )
    if result.plan is not None and result.verification is not None:
        err.print(result.verification.summary() if hasattr(result.verification, "summary") else "")
    if not result.success:
        err.print(f"[bold red]no plan:[/] {result.message}", highlight=False)
        if result.verification is not None and not result.verification.ok:
            err.print(result.verification.format(), highlight=False)
        raise typer.Exit(1)
    p = result.plan
    out.print(summary_table(p, result))
    if output is not None:
        save_plan(p, output, force=True)
        out.print(f"plan written to {output}")
    if trajectory is not None:
        trajectory.parent.mkdir(parents=True, exist_ok=True)
        trajectory.write_text(trajectory_csv(p), encoding="utf-8")
        out.print(f"trajectory written to {trajectory}")
    if html is not None:
        the_viewer.export_html(task, p, html, overwrite=True)
        out.print(f"HTML view written to {html}")


def summary_table(p, result) -> Table:
    m = p.metrics
    s = m.search
    table = Table(
        title=f"verified plan · {p.meta.method} · seed {p.meta.seed}", title_justify="left", show_header=False
    )
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [
        ("total pushing length", f"{m.pushing_length:.3f} m"),
        ("total path length", f"{m.path_length:.3f} m"),
        ("actions", str(m.n_actions)),
        ("prerelocations", str(m.n_prerelocations)),
        ("obstacle relocations", str(m.n_obstacle_relocations)),
        ("planning time (wall / CPU)", f"{p.meta.wall_time:.2f} s / {p.meta.cpu_time:.2f} s"),
        ("graph builds / edges evaluated / reused", f"{s.graph_builds} / {s.edges_evaluated} / {s.edges_reused}"),
        ("DFS nodes / backtracks / backjumps", f"{s.dfs_nodes} / {s.backtracks} / {s.backjumps}"),
        ("transit queries (failed)", f"{s.transit_queries} ({s.transit_failures})"),
        ("optimiser calls", str(s.optimizer_calls)),
    ]
    for k, v in rows:
        table.add_row(k, v)
    return table


@reports_errors
def methods() -> None:
    """List the method presets and their components."""
    from relotamp.plugin_manager import default_registry

    registry = default_registry()
    table = Table(title="relotamp methods")
    for col in ("method", "id", "sequencer", "optimizer", "transit planner", "clearing", "primitive", "description"):
        table.add_column(col, overflow="fold")
    for name in registry.names("method"):
        p = registry.create("method", name)
        table.add_row(
            name,
            p.id,
            p.sequencer,
            p.optimizer or "-",
            p.transit_planner,
            p.clearing or "-",
            p.primitive,
            p.description,
        )
    out.print(table)
