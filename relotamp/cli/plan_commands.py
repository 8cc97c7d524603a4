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
    trajectory: Path | None = typer.Option(
        None, "--trajectory", help="write the timed robot trajectory (CSV: s,x,y,theta,gear,pushing,t,v,steering)"
    ),
    html: Path | None = typer.Option(None, "--html", help="write a self-contained HTML view of the plan"),
    viewer: str = typer.Option("meshcat", "--viewer", help="viewer plugin for --html"),
    optimizer: str | None = typer.Option(None, "--optimizer", help="override the prerelocation optimiser"),
    sequencer: str | None = typer.Option(None, "--sequencer", help="override the sequencer"),
    transit: str | None = typer.Option(None, "--transit-planner", help="override the transit planner"),
    clearing: str | None = typer.Option(None, "--clearing", help="override the obstacle-clearing strategy"),
    option: list[str] = typer.Option([], "--option", help="component option COMPONENT.NAME=VALUE (repeatable)"),
    records: Path | None = typer.Option(
        None, "--records", help="write every optimiser call's record (JSON lines; the plan keeps only the used ones)"
    ),
    profile: Path | None = typer.Option(
        None, "--profile", help="plan under cProfile: write the pstats file, print the top entries"
    ),
    force: bool = typer.Option(False, "--force", help="overwrite existing output files"),
) -> None:
    """Plan a task; exit 0 for a verified plan, 1 when none was found, 2 for bad input."""
    from relotamp.plan.io import save_plan
    from relotamp.plan.trajectory import trajectory_csv
    from relotamp.planner.planner import plan_task
    from relotamp.planner.records import write_records
    from relotamp.task.loader import load_task

    for path in (output, trajectory, html, records, profile):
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
    options = parse_options(option)
    profiler = None
    if profile is not None:
        import cProfile

        profiler = cProfile.Profile()
    with err.status(f"planning {task.name or task_file} …", spinner="dots"):
        if profiler is not None:
            profiler.enable()
        try:
            result = plan_task(task, method=method, budget=budget, seed=seed, components=components, options=options)
        finally:
            if profiler is not None:
                profiler.disable()
    if profiler is not None:
        profile.parent.mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(profile))
    if records is not None:
        write_records(result.context.optimizer_records, records)
        n = len(result.context.optimizer_records)
        out.print(f"{n} optimiser record{'s' if n != 1 else ''} written to {records}")
    if result.plan is not None and result.verification is not None:
        err.print(result.verification.summary() if hasattr(result.verification, "summary") else "")
    if not result.success:
        err.print(f"[bold red]no plan:[/] {result.message}", highlight=False)
        if result.verification is not None and not result.verification.ok:
            err.print(result.verification.format(), highlight=False)
        _print_profile(profile)
        raise typer.Exit(1)
    p = result.plan
    out.print(summary_table(p, result))
    out.print(phase_table(p))
    _print_profile(profile)
    if output is not None:
        save_plan(p, output, force=True)
        out.print(f"plan written to {output}")
    if trajectory is not None:
        trajectory.parent.mkdir(parents=True, exist_ok=True)
        trajectory.write_text(trajectory_csv(p, robot=task.robot), encoding="utf-8")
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
    if s.prerelocations_screened or s.prerelocation_memo_hits:
        rows.append(
            (
                "prerelocations skipped: goal blocked / remembered",
                f"{s.prerelocations_screened} / {s.prerelocation_memo_hits}",
            )
        )
    for k, v in rows:
        table.add_row(k, v)
    return table


#: how the phases of `SearchStats.phases` are named in the phase table
PHASE_LABELS = {
    "graph": "PT-graph builds",
    "candidates": "candidates",
    "forward_check": "forward check",
    "screens": "prerelocation screens",
    "optimizer": "optimiser",
    "realize": "realise (exact checks)",
    "transit": "transit",
    "clearing": "obstacle clearing",
    "verification": "verification",
}


def phase_table(p) -> Table:
    """Where the planning time went: CPU and wall time per phase (exclusive), the calls of
    each optimiser, the remainder, and the verifier's time after planning."""
    from relotamp.plan.model import PHASES

    s = p.metrics.search
    cpu_total, wall_total = p.meta.cpu_time, p.meta.wall_time
    table = Table(title="where the time goes (exclusive CPU per phase)", title_justify="left")
    for col in ("phase", "calls", "CPU s", "CPU %", "incl. CPU s", "wall s"):
        table.add_column(col, justify="left" if col == "phase" else "right")

    def pct(x: float) -> str:
        return f"{100 * x / cpu_total:.1f}" if cpu_total > 0 else "–"

    names = [n for n in PHASES if n in s.phases and n != "verification"]
    names += sorted(n for n in s.phases if n not in PHASES)
    for name in names:
        ph = s.phases[name]
        label = PHASE_LABELS.get(name, name)
        table.add_row(
            label,
            str(ph.calls),
            f"{ph.cpu_time:.2f}",
            pct(ph.cpu_time),
            f"{ph.cpu_time_inclusive:.2f}",
            f"{ph.wall_time:.2f}",
        )
        if name == "optimizer":
            for kind, o in sorted(s.optimizers.items()):
                table.add_row(
                    f"  {kind}: {o.successes} ok / {o.failures} failed / {o.memoised} memo",
                    str(o.calls),
                    f"{o.cpu_time:.2f}",
                    pct(o.cpu_time),
                    "",
                    f"{o.wall_time:.2f}",
                )
    cpu_in = sum(s.phases[n].cpu_time for n in names)
    wall_in = sum(s.phases[n].wall_time for n in names)
    table.add_row(
        "other (search, bookkeeping)",
        "",
        f"{cpu_total - cpu_in:.2f}",
        pct(cpu_total - cpu_in),
        "",
        f"{wall_total - wall_in:.2f}",
    )
    table.add_row("planning total", "", f"{cpu_total:.2f}", pct(cpu_total), "", f"{wall_total:.2f}", end_section=True)
    if "verification" in s.phases:
        v = s.phases["verification"]
        table.add_row("verification (after planning)", str(v.calls), f"{v.cpu_time:.2f}", "", "", f"{v.wall_time:.2f}")
    return table


#: entries `plan --profile` prints
PROFILE_TOP = 15


def profile_top(path: Path, n: int = PROFILE_TOP) -> str:
    """The `n` entries of a pstats file with the largest cumulative time."""
    import io
    import pstats

    buf = io.StringIO()
    stats = pstats.Stats(str(path), stream=buf)
    stats.sort_stats("cumulative").print_stats(n)
    lines = buf.getvalue().strip("\n").splitlines()
    start = next((i for i, line in enumerate(lines) if "function calls" in line), 0)  # past the file name
    return "\n".join(lines[start:]).strip("\n")


def _print_profile(path: Path | None) -> None:
    if path is not None:
        out.print(f"top {PROFILE_TOP} by cumulative time (cProfile slows planning down; see the CPU above):")
        out.print(profile_top(path, PROFILE_TOP), markup=False, highlight=False, soft_wrap=True)
        out.print(f"profile written to {path} (python -m pstats {path})")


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
