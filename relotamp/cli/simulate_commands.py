"""`simulate` and `bench-sim`: validating plans in physics (a registered Simulator)."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from relotamp.cli.common import err, out, progress_bar, reports_errors, write_new_file
from relotamp.cli.conventions import renamed
from relotamp.errors import InputError, UnknownComponentError

DEFAULT_SIMULATOR = "drake-sim"
DEFAULT_CONTROLLER = "pure-pursuit"


def parse_tolerance(text: str | None) -> dict[str, float]:
    """'0.03' or '0.03,0.1' -> position_tol (m) [, heading_tol (rad)]."""
    if text is None:
        return {}
    parts = [p.strip() for p in text.split(",")]
    if not 1 <= len(parts) <= 2:
        raise InputError(f"--tolerance {text!r}: expected METRES or METRES,RADIANS, e.g. 0.03,0.1")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"--tolerance {text!r}: expected numbers, e.g. 0.03,0.1") from None
    if not all(math.isfinite(v) and v >= 0 for v in values):
        raise InputError(f"--tolerance {text!r}: tolerances must be finite and non-negative")
    out_: dict[str, float] = {"position_tol": values[0]}
    if len(values) == 2:
        out_["heading_tol"] = values[1]
    return out_


def make_simulator(
    name: str, controller: str, dt: float | None, tolerance: str | None, option: list[str]
) -> tuple[Any, dict[str, Any]]:
    """The simulator `name` with its options (bad names and values are InputErrors); also
    returns the options it was built with, for the JSON output."""
    from relotamp.cli.plan_commands import parse_options
    from relotamp.plugin_manager import default_registry

    registry = default_registry()
    try:
        registry.get("controller", controller)
        entry = registry.get("simulator", name)
    except UnknownComponentError as exc:
        raise InputError(str(exc)) from None
    parsed = parse_options(option)
    unknown = sorted(set(parsed) - {name, controller})
    if unknown:
        raise InputError(
            f"--option for {', '.join(unknown)}: only the simulator ({name}) and the controller ({controller}) take options here"
        )
    options: dict[str, Any] = dict(parsed.get(name, {}))
    if dt is not None:
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"--dt must be a positive number of seconds, got {dt:g}")
        options["time_step"] = dt
    options.update(parse_tolerance(tolerance))
    options["controller"] = controller
    if parsed.get(controller):
        options["controller_options"] = parsed[controller]
    try:
        sim = entry.create(**options)
        if parsed.get(controller):  # build the controller once now, so bad options fail early
            from relotamp.plan.tracking import create_controller

            create_controller(controller, registry=registry, **parsed[controller])
    except (TypeError, ValueError) as exc:
        raise InputError(f"bad option: {exc}") from None
    return sim, options


def load_checked(task_source: str, plan_path: Path) -> tuple[Any, Any]:
    """The task and a plan the verifier accepts for it (InputError otherwise)."""
    from relotamp.plan.io import load_plan
    from relotamp.plan.verifier import verify_plan
    from relotamp.task.loader import load_task

    task = load_task(task_source)
    plan = load_plan(plan_path)
    report = verify_plan(task, plan)
    if not report.ok:
        first = report.violations[0]
        raise InputError(
            f"{plan_path}: the verifier rejects the plan ({report.summary()}); first: {first.rule}: "
            f"{first.message}. Run `relotamp verify` for every violation"
        )
    return task, plan


def run_one(
    sim: Any, task: Any, plan: Any, label: str, html: Path | None = None, force: bool = False, run: Any = None
) -> Any:
    """Simulate with a progress bar in simulated seconds (plain lines off a terminal);
    `run`, an executed run, is drawn in the `html` replay as a ghost."""
    kwargs: dict[str, Any] = {}
    if html is not None:
        if not getattr(sim, "supports_html", False):
            raise InputError("this simulator cannot write an --html replay")
        kwargs.update(html=html, overwrite=force)
        if run is not None:
            kwargs["run"] = run
    if not getattr(sim, "supports_html", False):
        return sim.simulate(task, plan)
    with progress_bar() as bar:
        state: dict[str, Any] = {"task": None, "done": 0}

        def progress(t: float, total: float) -> None:
            if state["task"] is None:
                state["total"] = max(1, math.ceil(total))
                state["task"] = bar.add_task(f"simulating {label} (s)", total=state["total"])
            now = min(int(t), state["total"])  # a lagging car runs past the plan's duration
            if now > state["done"]:
                bar.update(state["task"], advance=now - state["done"])
                state["done"] = now

        return sim.simulate(task, plan, progress=progress, **kwargs)


def _mm(v: float) -> str:
    return f"{1000 * v:.1f}" if math.isfinite(v) else "-"


def _yes(ok: bool) -> str:
    return "[green]yes[/]" if ok else "[red]no[/]"


def report_table(report: Any, title: str, executed: Any = None) -> Table:
    """Per object the simulated errors; with `executed` (`ObjectErrors` of an executed run
    that observed objects) the executed ones beside them."""
    table = Table(title=title, title_justify="left")
    cols = ["object", "position error (mm)", "heading error (rad)", "within tolerance", "max slip (mm, rad)"]
    if executed is not None and executed.final_poses:
        cols += ["executed: position (mm)", "heading (rad)", "within"]
    for i, col in enumerate(cols):
        table.add_column(col, justify="left" if i in (0, 3, 7) else "right")
    for name in report.final_poses:
        ok = report.within_tolerance.get(name, False)
        slip = report.max_slip.get(name)
        slipped = any(s.object == name for s in report.slips)
        row = [
            name,
            _mm(report.position_errors[name]),
            f"{report.heading_errors[name]:.3f}",
            _yes(ok),
            ("-" if slip is None else f"{_mm(slip[0])}, {slip[1]:.3f}") + (" [red]slipped[/]" if slipped else ""),
        ]
        if len(cols) > 5:
            seen = name in executed.final_poses
            row += [
                _mm(executed.position_errors[name]) if seen else "-",
                f"{executed.heading_errors[name]:.3f}" if seen else "-",
                _yes(executed.within_tolerance[name]) if seen else "not observed",
            ]
        table.add_row(*row)
    return table


def print_report(report: Any, label: str, run: Any = None, executed: Any = None) -> None:
    out.print(report_table(report, f"{label}: {report.message}", executed))
    for s in report.slips:
        out.print(
            f"slip: {s.object} left the bumper in action {s.action} at t = {s.time:.2f} s "
            f"({_mm(s.distance)} mm, {s.angle:.3f} rad)",
            highlight=False,
        )
    for c in report.contacts:
        room = "" if not math.isfinite(c.planned_clearance) else f"; the plan's clearance {_mm(c.planned_clearance)} mm"
        out.print(
            f"contact: {c.a} - {c.b} from t = {c.start:.2f} to {c.end:.2f} s "
            f"(action {c.action}, peak {c.max_force:.2f} N{room})",
            highlight=False,
        )
    if report.tipped:
        out.print(f"tipped over: {', '.join(report.tipped)}", highlight=False)
    out.print(
        f"max cross-track error {_mm(report.max_cross_track_error)} mm; simulated {report.sim_time:.1f} s "
        f"(plan {report.plan_duration:.1f} s) in {report.wall_time:.1f} s: real-time factor "
        f"{report.real_time_factor:.2f} (CPU {report.cpu_real_time_factor:.2f})"
        + ("" if report.tracking_finished else "; the car did NOT finish the plan"),
        highlight=False,
    )
    if run is not None:
        from relotamp.cli.simulate_run import print_executed

        print_executed(report, run, executed)


@reports_errors
def simulate(
    task: str = typer.Argument(..., help="task file (YAML/JSON), or FILE.txt#N for entry N of a ReloPush file"),
    plan: Path = typer.Argument(..., help="plan file (JSON) the verifier accepts for the task"),
    html: Path | None = typer.Option(None, "--html", help="write a Meshcat page replaying the simulation"),
    as_json: bool = typer.Option(False, "--json", help="print the report as one JSON document"),
    dt: float | None = typer.Option(None, "--dt", help="plant time step (s; default the simulator's, 4 ms)"),
    controller: str = typer.Option(
        DEFAULT_CONTROLLER, "--controller", help="registered controller that tracks the plan"
    ),
    tolerance: str | None = typer.Option(
        None, "--tolerance", help="goal tolerance METRES[,RADIANS] (default 0.03,0.1; heading modulo symmetry)"
    ),
    simulator: str = typer.Option(DEFAULT_SIMULATOR, "--simulator", help="registered simulator"),
    option: list[str] = typer.Option(
        [], "--option", help="simulator or controller option COMPONENT.NAME=VALUE, e.g. drake-sim.floor_friction=0.3"
    ),
    run_file: Path | None = typer.Option(
        None,
        "--run",
        metavar="RUN.jsonl",
        help="an executed run (`execute --record`) to report beside the simulation (and ghost in --html)",
    ),
    force: bool = typer.Option(False, "--force", help="overwrite an existing --html file"),
) -> None:
    """Simulate a plan in physics: exit 0 when every object ends within tolerance of its
    goal, 1 otherwise, 2 for bad input (unreadable files, a plan the verifier rejects, an
    unknown controller, a --run record of another task or plan).  The exit code is the
    simulation's; an executed run is reported beside it."""
    if html is not None:
        if html.is_dir():
            raise InputError(f"{html} is a directory; give a file name such as out/sim.html")
        if html.exists() and not force:
            raise InputError(f"{html} exists; pass --force to overwrite it")
    sim, options = make_simulator(simulator, controller, dt, tolerance, option)
    the_task, the_plan = load_checked(task, plan)
    run = None
    if run_file is not None:  # checked before the (long) simulation
        from relotamp.run_record import load_checked_run

        run = load_checked_run(run_file, the_task, the_plan)
    report = run_one(sim, the_task, the_plan, the_task.name or str(plan), html=html, force=force, run=run)
    executed = None
    if run is not None:
        from relotamp.cli.simulate_run import executed_errors

        executed = executed_errors(report, the_task, run)
    if as_json:
        from relotamp.cli.conventions import emit_json
        from relotamp.json_outputs import executed_doc, simulate_doc

        doc = simulate_doc(
            report,
            task=task,
            plan=str(plan),
            simulator=simulator,
            options=options,
            executed=executed_doc(run, executed) if run is not None else None,
        )
        emit_json(doc)
    else:
        print_report(report, the_task.name or str(plan), run, executed)
        if html is not None:
            err.print(f"wrote {html}", highlight=False)
    if not report.success:
        raise typer.Exit(1)


# ---------------------------------------------------------------------------- bench-sim
def _plan_files(sources: list[Path]) -> list[Path]:
    files: list[Path] = []
    for src in sources:
        if src.is_dir():
            found = sorted(p for p in src.rglob("*.json") if p.is_file())
            if not found:
                raise InputError(f"{src}: no plan files (*.json) in this directory")
            files += found
        elif src.is_file():
            files.append(src)
        else:
            raise InputError(f"{src}: no such file or directory")
    return files


def _task_for(plan_path: Path, tasks: list[str], index: int) -> str:
    """The task of a plan: --task given once (for every plan) or once per plan, else the
    plan's recorded task name resolved next to the plan or as a task source."""
    if len(tasks) == 1:
        return tasks[0]
    if tasks:
        return tasks[index]
    from relotamp.plan.io import load_plan

    name = load_plan(plan_path).meta.task_name
    if not name:
        raise InputError(f"{plan_path}: the plan records no task name; give --task")
    return name


def _quantiles(values: list[float]) -> str:
    if not values:
        return "-"
    v = sorted(values)
    med = statistics.median(v)
    p90 = v[min(len(v) - 1, math.ceil(0.9 * len(v)) - 1)]
    return f"{1000 * med:.1f} / {1000 * p90:.1f} / {1000 * v[-1]:.1f}"


@reports_errors
def bench_sim(
    plans: list[Path] = typer.Argument(..., help="plan files, or directories searched for *.json plans"),
    task: list[str] = typer.Option(
        [],
        "--task",
        help="the task of the plans (once for all, or once per plan in order); default: the plan's task name",
    ),
    dt: float | None = typer.Option(None, "--dt", help="plant time step (s)"),
    controller: str = typer.Option(DEFAULT_CONTROLLER, "--controller", help="registered controller"),
    tolerance: str | None = typer.Option(None, "--tolerance", help="goal tolerance METRES[,RADIANS]"),
    simulator: str = typer.Option(DEFAULT_SIMULATOR, "--simulator", help="registered simulator"),
    option: list[str] = typer.Option([], "--option", help="simulator or controller option COMPONENT.NAME=VALUE"),
    out_path: Path | None = typer.Option(None, "-o", "--output", help="write one JSON line per plan (JSONL)"),
    legacy_out: Path | None = typer.Option(None, "--out", hidden=True),
    force: bool = typer.Option(False, "--force", help="overwrite an existing -o file"),
) -> None:
    """Simulate many plans: per plan the objects within tolerance, the largest errors,
    slips, unforeseen contacts and real-time factor; then the distribution of final errors
    and the fraction of plans with every object within tolerance.  Exit 0 when every plan
    succeeds, 1 otherwise."""
    out_path = renamed(out_path, legacy_out, "-o/--output", "--out")
    if out_path is not None and out_path.exists() and not force:
        raise InputError(f"{out_path} exists; pass --force to overwrite it")
    sim, options = make_simulator(simulator, controller, dt, tolerance, option)
    files = _plan_files(plans)
    if len(task) > 1 and len(task) != len(files):
        raise InputError(f"--task given {len(task)} times for {len(files)} plans; give it once or once per plan")
    rows: list[dict[str, Any]] = []
    if out_path is not None:  # one line per plan as it finishes, so a long run keeps what it did
        write_new_file(out_path, "", force)
    # every input checked before the first (long) simulation
    checked = []
    for i, path in enumerate(files):
        source = _task_for(path, task, i)
        checked.append((path, source, *load_checked(source, path)))
    for i, (path, source, the_task, the_plan) in enumerate(checked):
        report = run_one(sim, the_task, the_plan, f"{path.name} ({i + 1}/{len(files)})")
        row = {"plan": str(path), "task": source, "n_objects": len(report.final_poses), **report.to_dict()}
        rows.append(row)
        if out_path is not None:
            with out_path.open("a", encoding="utf-8") as fh:
                fh.write(json.dumps(row) + "\n")

    table = Table(title=f"bench-sim: {len(rows)} plans, {simulator} / {controller}", title_justify="left")
    for col in (
        "plan",
        "ok",
        "max pos (mm)",
        "max head (rad)",
        "slips",
        "contacts",
        "max CTE (mm)",
        "RTF",
        "CPU RTF",
        "causes",
    ):
        table.add_column(col, justify="left" if col in ("plan", "causes") else "right")
    pos, head = [], []
    for row in rows:
        p = list(row["position_errors"].values())
        h = list(row["heading_errors"].values())
        pos += p
        head += h
        ok = sum(row["within_tolerance"].values())
        table.add_row(
            Path(row["plan"]).name,
            f"{ok}/{row['n_objects']}",
            _mm(max(p)) if p else "-",
            f"{max(h):.3f}" if h else "-",
            str(len(row["slips"])),
            str(len(row["contacts"])),
            _mm(row["max_cross_track_error"] or math.nan),
            f"{row['real_time_factor']:.2f}" if row["real_time_factor"] else "-",
            f"{row['cpu_real_time_factor']:.2f}" if row["cpu_real_time_factor"] else "-",
            ", ".join(row["failure_causes"]) or "-",
        )
    out.print(table)
    n_ok = sum(r["success"] for r in rows)
    rtf = [r["cpu_real_time_factor"] for r in rows if r["cpu_real_time_factor"]]
    out.print(
        f"{n_ok}/{len(rows)} plans ({100 * n_ok / max(1, len(rows)):.0f} %) with every object within tolerance; "
        f"object position error median / p90 / max {_quantiles(pos)} mm; heading max "
        f"{max(head) if head else math.nan:.3f} rad; slips in {sum(bool(r['slips']) for r in rows)} plans, "
        f"unforeseen contacts in {sum(bool(r['contacts']) for r in rows)}; CPU real-time factor min "
        f"{min(rtf) if rtf else math.nan:.2f}, median {statistics.median(rtf) if rtf else math.nan:.2f}",
        highlight=False,
    )
    if n_ok < len(rows):
        raise typer.Exit(1)
