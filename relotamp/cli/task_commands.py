"""`validate`, `schema` and `import-relopush`: task files in and out."""

from __future__ import annotations

import io
import json
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import Outputs, check_output_path, err, out, reports_errors, write_new_file
from relotamp.errors import InputError, RelotampError, TaskFileError

SCHEMA_FILES = {"task": "task.schema.json", "plan": "plan.schema.json"}


def summary_table(task, source: str) -> Table:
    """A one-screen summary of a task."""
    r = task.robot
    title = f"{escape(source)}  ({escape(task.name) if task.name else 'unnamed task'})"
    table = Table(title=title, title_justify="left", show_lines=False)
    table.add_column("object")
    table.add_column("shape")
    table.add_column("start (x, y, θ)")
    table.add_column("goal")
    table.add_column("goal (x, y, θ)")
    assignment = task.resolved_assignment()
    for o in task.objects:
        g = task.goal(assignment[o.name])
        shape = f"square {o.shape.square:g} m" if o.shape.square else f"{len(o.shape.vertices)}-gon"
        table.add_row(
            escape(o.name),
            shape,
            f"{o.pose.x:.3f}, {o.pose.y:.3f}, {o.pose.theta:.3f}",
            escape(g.name),
            f"{g.pose.x:.3f}, {g.pose.y:.3f}, {g.pose.theta:.3f}",
        )
    table.caption = (
        f"workspace {task.workspace.width:g} x {task.workspace.height:g} m{_room_extras(task)} @ {task.workspace.resolution:g} m · "
        f"robot start ({r.start.x:.2f}, {r.start.y:.2f}, {r.start.theta:.2f}) · ρ_push {r.rho_push:.3f} m · "
        f"ρ_transit {r.rho_transit:.3f} m · method {escape(task.planner.method)}, budget {task.planner.budget:g} s, seed {task.planner.seed}"
    )
    table.caption_justify = "left"
    return table


def _room_extras(task) -> str:
    """What a room has beyond the plain rectangle, for the summary line ("" for none)."""
    ws, extras = task.workspace, []
    if ws.map is not None:
        extras.append(f"map {escape(ws.map)}: {len(ws.occupancy.rectangles)} occupied rectangle(s)")
    elif ws.boundary is not None:
        extras.append(f"{len(ws.boundary)}-vertex boundary")
    if task.obstacles:
        extras.append(f"{len(task.obstacles)} fixed obstacle(s)")
    return f" ({', '.join(extras)})" if extras else ""


@reports_errors
def validate(
    files: list[str] = typer.Argument(..., help="task files (YAML/JSON), or FILE.txt#N for entry N of a ReloPush file"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="print only errors and a count"),
) -> None:
    """Check task files and print a summary of each (exit 2 if any is invalid)."""
    from relotamp.task.loader import load_task

    bad = 0
    for source in files:
        try:
            task = load_task(source)
        except RelotampError as exc:
            bad += 1
            err.print(f"[bold red]invalid:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            continue
        if quiet:
            continue
        out.print(summary_table(task, source))
    if quiet or bad:
        (err if bad else out).print(f"{len(files) - bad} valid, {bad} invalid")
    if bad:
        raise typer.Exit(2)


def _schemas() -> dict[str, dict]:
    from relotamp.task.model import Task

    schemas = {"task": Task.model_json_schema()}
    try:
        from relotamp.plan.model import Plan
    except ImportError:
        Plan = None
    if Plan is not None:
        schemas["plan"] = Plan.model_json_schema()
    return schemas


def schema_text(kind: str) -> str:
    return json.dumps(_schemas()[kind], indent=2, sort_keys=True) + "\n"


@reports_errors
def schema(
    write: bool = typer.Option(False, "--write", help="regenerate the schema files"),
    check: bool = typer.Option(False, "--check", help="exit 1 if the committed schema files are stale"),
    directory: Path = typer.Option(Path("schemas"), "--dir", help="where the schema files live"),
) -> None:
    """Print, write or check the JSON Schemas of task and plan files."""
    if write and check:
        raise InputError("use --write or --check, not both")
    kinds = list(_schemas())
    if not write and not check:
        for kind in kinds:
            out.print_json(schema_text(kind))
        return
    stale = []
    for kind in kinds:
        path = directory / SCHEMA_FILES[kind]
        text = schema_text(kind)
        if write:
            write_new_file(path, text, force=True)  # atomic
            out.print(f"wrote {path}", markup=False)
        elif not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(str(path))
    if stale:
        err.print(f"stale schema file(s): {', '.join(stale)}; run `relotamp schema --write`")
        raise typer.Exit(1)
    if check:
        out.print("schemas are up to date")


def document_yaml(doc: dict) -> str:
    """A task document as readable YAML (poses in flow style)."""
    from ruamel.yaml import YAML
    from ruamel.yaml.comments import CommentedSeq

    def flow(node):
        if isinstance(node, dict):
            return {k: flow(v) for k, v in node.items()}
        if isinstance(node, list):
            if (
                all(isinstance(v, int | float) for v in node)
                or all(isinstance(v, list) for v in node)
                and node
                and all(all(isinstance(x, int | float) for x in v) for v in node)
            ):
                seq = CommentedSeq([flow(v) for v in node])
                seq.fa.set_flow_style()
                return seq
            return [flow(v) for v in node]
        return node

    yaml = YAML()
    yaml.default_flow_style = False
    buf = io.StringIO()
    yaml.dump(flow(doc), buf)
    return buf.getvalue()


@reports_errors
def import_relopush(
    file: Path = typer.Argument(..., help="a ReloPush-format text file (one instance per line)"),
    index: int | None = typer.Option(None, "--index", help="convert only entry N (0-based)"),
    all_: bool = typer.Option(False, "--all", help="convert every entry"),
    output: Path = typer.Option(..., "-o", "--output", help="directory for the task files"),
    force: bool = typer.Option(False, "--force", help="overwrite existing task files"),
    check: bool = typer.Option(True, "--check/--no-check", help="validate each converted task"),
) -> None:
    """Convert ReloPush benchmark lines into relotamp task files (YAML)."""
    from relotamp.inputs import check_input_file
    from relotamp.task.loader import find_task_loader, task_from_document

    if (index is None) == (not all_):
        raise InputError("give exactly one of --index N or --all")
    check_input_file(file, "ReloPush text file")
    loader = find_task_loader(file)
    count = loader.count(file)
    if count == 0:
        raise InputError(f"{file}: is empty; it holds no tasks")
    indices = range(count) if all_ else [index]
    if not all_ and not 0 <= index < count:
        raise InputError(f"{file}: entry {index} does not exist ({count} entries, 0 to {count - 1})")
    check_output_path(output, force, "-o", directory=True)
    targets = [output / f"{file.stem}_{i:03d}.yaml" for i in indices]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise InputError(f"{existing[0]}{more} exist; pass --force to overwrite")
    outputs = Outputs(force)
    for target in targets:
        outputs.add(target, "-o")
    written, invalid = 0, 0
    with outputs:  # every file or none
        for i in indices:
            doc, _ = loader.load(file, i)
            target = output / f"{file.stem}_{i:03d}.yaml"
            if check:
                try:
                    task_from_document(doc, f"{file}#{i}", None, base_line=i + 1)
                except TaskFileError as exc:
                    invalid += 1
                    err.print(
                        f"[yellow]warning:[/] converted, but the task is invalid: {escape(str(exc))}", highlight=False
                    )
            outputs.write_text(target, document_yaml(doc))
            written += 1
        outputs.commit()
    out.print(f"wrote {written} task file(s) to {output}" + (f" ({invalid} invalid)" if invalid else ""), markup=False)
