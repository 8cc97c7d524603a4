"""`plan` and `methods`: running a method on a task and listing the presets."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import Outputs, check_budget, err, out, reports_errors
from relotamp.cli.conventions import check_seed, emit_json
from relotamp.cli.plan_progress import PlanProgress
from relotamp.errors import InputError
from relotamp.files import readable_stem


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


@reports_errors
def plan(
    task_file: str = typer.Argument(..., metavar="TASK", help="task file, or FILE.txt#N"),
    method: str | None = typer.Option(None, "--method", "-m", help="method preset (default: the task file's)"),
    budget: float | None = typer.Option(None, "--budget", help="budget in seconds (wall time; see --budget-clock)"),
    budget_clock: str = typer.Option(
        "wall",
        "--budget-clock",
        help="what --budget measures: 'wall' time, or 'cpu' time of the process (the same plan on a busy machine)",
    ),
    seed: int | None = typer.Option(None, "--seed", help="random seed (a non-negative integer)"),
    output: Path | None = typer.Option(
        None, "-o", "--output", help="write the plan (JSON); default TASK.plan.json in the current folder"
    ),
    no_output: bool = typer.Option(False, "--no-output", help="keep no plan file (only the summary)"),
    as_json: bool = typer.Option(
        False, "--json", help="print the summary as one JSON document (schemas/plan-summary.schema.json)"
    ),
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
    """Plan a task; exit 0 for a verified plan, 1 when none was found, 2 for bad input.

    Every output is checked before planning and written only at the end, atomically: the
    plan's outputs (-o, --trajectory, --html) only for a verified plan, --records and
    --profile also when no plan was found.  Without -o the plan goes to TASK.plan.json
    (TASK.plan-2.json, … if that exists), and the command says where."""
    from relotamp.json_outputs import plan_summary_doc
    from relotamp.plan.io import plan_json
    from relotamp.plan.trajectory import trajectory_csv
    from relotamp.planner.planner import plan_task
    from relotamp.planner.records import write_records
    from relotamp.task.loader import load_task

    check_budget(budget, budget_clock)
    check_seed(seed)
    if no_output and output is not None:
        raise InputError("give -o FILE or --no-output, not both")
    if output is None and not no_output:
        output = default_plan_path(task_file)
    human = err if as_json else out
    outputs = Outputs(force)
    flags = (
        (output, "-o"),
        (trajectory, "--trajectory"),
        (html, "--html"),
        (records, "--records"),
        (profile, "--profile"),
    )
    for path, flag in flags:
        outputs.add(path, flag)
    if html is not None:  # an unknown viewer fails before planning
        from relotamp.cli.view_commands import create_viewer

        the_viewer = create_viewer(viewer)
    task = load_task(task_file)
    chosen = {"optimizer": optimizer, "sequencer": sequencer, "transit_planner": transit, "clearing": clearing}
    components = {k: v for k, v in chosen.items() if v is not None}
    options = parse_options(option)
    profiler = None
    if profile is not None:
        import cProfile

        profiler = cProfile.Profile()
    with outputs:
        the_budget = task.planner.budget if budget is None else budget
        with PlanProgress(task.name or readable_stem(task_file), the_budget) as watch:
            kwargs = {"components": components, "options": options, "budget_clock": budget_clock, "progress": watch}
            result = _profiled(profiler, plan_task, task, method=method, budget=budget, seed=seed, **kwargs)
        profile_file = None
        if profiler is not None:
            with outputs.writing(profile) as profile_file:
                profiler.dump_stats(str(profile_file))
        if records is not None:
            with outputs.writing(records) as tmp:
                write_records(result.context.optimizer_records, tmp)
        if result.plan is not None and result.verification is not None:
            err.print(result.verification.summary() if hasattr(result.verification, "summary") else "", markup=False)
        if not result.success:
            err.print(f"[bold red]no plan:[/] {escape(result.message)}", highlight=False)
            if result.verification is not None and not result.verification.ok:
                err.print(result.verification.format(), markup=False, highlight=False)
            _print_profile(profile, profile_file, human)
            outputs.commit()
            _print_records(records, result, human)
            if as_json:
                written = _written({"records": records, "profile": profile}, human)
                emit_json(plan_summary_doc(result, task, task_file, budget, written))
            raise typer.Exit(1)
        p = result.plan
        human.print(summary_table(p, result))
        human.print(phase_table(p))
        _print_profile(profile, profile_file, human)
        if output is not None:
            outputs.write_text(output, plan_json(p))
        if trajectory is not None:
            outputs.write_text(trajectory, trajectory_csv(p, robot=task.robot))
        if html is not None:
            with outputs.writing(html) as tmp:
                the_viewer.export_html(task, p, tmp, overwrite=True)
        outputs.commit()
    _print_records(records, result, human)
    paths = {"plan": output, "trajectory": trajectory, "html": html, "records": records, "profile": profile}
    written = _written(paths, human)
    if as_json:
        emit_json(plan_summary_doc(result, task, task_file, budget, written))


#: how `plan` announces each file it wrote (records and the profile say so themselves)
WRITTEN_LABELS = {"plan": "plan", "trajectory": "trajectory", "html": "HTML view"}


def _written(paths: dict[str, Path | None], console) -> dict[str, str]:
    """The files written, by key, for the JSON summary; each announced on `console`."""
    done = {key: str(path) for key, path in paths.items() if path is not None}
    for key, path in done.items():
        if key in WRITTEN_LABELS:
            console.print(f"{WRITTEN_LABELS[key]} written to {path}", markup=False)
    return done


def default_plan_path(task_file: str, folder: Path | None = None) -> Path:
    """Where `plan` keeps a plan when no -o is given: TASK.plan.json in the current folder,
    or TASK.plan-2.json, … when that exists (a plan a user kept is never overwritten)."""
    folder = Path.cwd() if folder is None else folder
    stem = readable_stem(task_file)
    path, n = folder / f"{stem}.plan.json", 2
    while path.exists() or path.is_symlink():
        path, n = folder / f"{stem}.plan-{n}.json", n + 1
    return Path(path.name) if folder == Path.cwd() else path


def _profiled(profiler, fn, *args, **kwargs):
    """`fn(*args, **kwargs)`, under `profiler` when there is one."""
    if profiler is None:
        return fn(*args, **kwargs)
    profiler.enable()
    try:
        return fn(*args, **kwargs)
    finally:
        profiler.disable()


def _print_records(records: Path | None, result, console=out) -> None:
    if records is not None:
        n = len(result.context.optimizer_records)
        console.print(f"{n} optimiser record{'s' if n != 1 else ''} written to {records}", markup=False)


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
    if "transit_refinement" in s.phases:
        rows.append(("transits refined / offered", f"{s.transits_refined} / {s.phases['transit_refinement'].calls}"))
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
    "transit_refinement": "transit refinement",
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


def _print_profile(path: Path | None, written: Path | None = None, console=out) -> None:
    """The top entries of the profile at `written` (its temporary name), saved as `path`."""
    if path is not None:
        console.print(f"top {PROFILE_TOP} by cumulative time (cProfile slows planning down; see the CPU above):")
        console.print(profile_top(written or path, PROFILE_TOP), markup=False, highlight=False, soft_wrap=True)
        console.print(f"profile written to {path} (python -m pstats {path})", markup=False)


@reports_errors
def methods(
    as_json: bool = typer.Option(False, "--json", help="print the presets as one JSON document"),
) -> None:
    """List the method presets and their components."""
    from relotamp.json_outputs import methods_doc
    from relotamp.plugin_manager import default_registry

    doc = methods_doc(default_registry())
    if as_json:
        emit_json(doc)
        return
    table = Table(title="relotamp methods")
    for col in ("method", "id", "sequencer", "optimizer", "transit planner", "clearing", "primitive", "description"):
        table.add_column(col, overflow="fold")
    for m in doc.methods:
        if m.latest:
            row = (m.name, m.id, m.sequencer, m.optimizer or "-", m.transit_planner, m.clearing or "-", m.primitive)
            table.add_row(*row, m.description)
    out.print(table)
    older = [m for m in doc.methods if not m.latest]
    if older:
        out.print(
            "older versions, kept so that a recorded method id can be planned again (--method ID): "
            + ", ".join(f"{m.id} ({m.description})" for m in older),
            markup=False,
        )
