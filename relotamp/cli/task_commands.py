"""`validate`, `schema` and `import-relopush`: task files in and out."""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import Outputs, check_output_path, err, out, reports_errors, write_new_file
from relotamp.cli.conventions import emit_json, renamed
from relotamp.errors import InputError, RelotampError, TaskFileError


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
        f"workspace {task.workspace.width:g} x {task.workspace.height:g} m @ {task.workspace.resolution:g} m · "
        f"robot start ({r.start.x:.2f}, {r.start.y:.2f}, {r.start.theta:.2f}) · ρ_push {r.rho_push:.3f} m · "
        f"ρ_transit {r.rho_transit:.3f} m · method {escape(task.planner.method)}, budget {task.planner.budget:g} s, seed {task.planner.seed}"
    )
    table.caption_justify = "left"
    return table


@reports_errors
def validate(
    files: list[str] = typer.Argument(..., help="task files (YAML/JSON), or FILE.txt#N for entry N of a ReloPush file"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="print only errors and a count"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON document: each task's summary or error"),
) -> None:
    """Check task files and print a summary of each (exit 2 if any is invalid)."""
    from relotamp.json_outputs import ValidateDoc, task_summary_doc
    from relotamp.task.loader import load_task

    human = err if as_json else out
    docs = []
    for source in files:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                task = load_task(source)
            except RelotampError as exc:
                task, error = None, exc
        for w in caught:  # shown as they would have been, and kept for the JSON
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        notes = [str(w.message) for w in caught]
        if task is None:
            err.print(f"[bold red]invalid:[/] {escape(str(error))}", highlight=False, soft_wrap=True)
            docs.append(task_summary_doc(source, None, str(error), notes))
            continue
        docs.append(task_summary_doc(source, task, None, notes))
        if not quiet:
            human.print(summary_table(task, source))
    bad = sum(not d.valid for d in docs)
    if quiet or bad:
        (err if bad or as_json else out).print(f"{len(files) - bad} valid, {bad} invalid")
    if as_json:
        emit_json(ValidateDoc(valid=len(files) - bad, invalid=bad, tasks=docs))
    if bad:
        raise typer.Exit(2)


def _schemas() -> dict[str, dict]:
    """Every JSON Schema relotamp publishes: the task and plan files, and each `--json` output."""
    from relotamp.json_outputs import OUTPUT_MODELS
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task

    schemas = {"task": Task.model_json_schema(), "plan": Plan.model_json_schema()}
    for name, model in OUTPUT_MODELS.items():
        schemas[name] = model.model_json_schema()
    return schemas


def schema_file(kind: str) -> str:
    return f"{kind}.schema.json"


def schema_text(kind: str) -> str:
    return json.dumps(_schemas()[kind], indent=2, sort_keys=True) + "\n"


@reports_errors
def schema(
    name: str | None = typer.Argument(
        None,
        metavar="[NAME]",
        help="the schema to print: task, plan, or a --json output (default: all, in one document)",
    ),
    write: bool = typer.Option(False, "--write", help="regenerate the schema files"),
    check: bool = typer.Option(False, "--check", help="exit 1 if the committed schema files are stale"),
    directory: Path = typer.Option(Path("schemas"), "--dir", help="where the schema files live"),
) -> None:
    """Print, write or check the JSON Schemas of task and plan files and of the `--json` outputs.

    Prints one JSON document per call: the schema NAME, or an object mapping every name to
    its schema."""
    if write and check:
        raise InputError("use --write or --check, not both")
    schemas = _schemas()
    if name is not None and name not in schemas:
        raise InputError(f"unknown schema {name!r}; the schemas are {', '.join(schemas)}")
    kinds = [name] if name is not None else list(schemas)
    if not write and not check:
        emit_json(schemas[name] if name is not None else {k: schemas[k] for k in kinds})
        return
    stale = []
    for kind in kinds:
        path = directory / schema_file(kind)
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
    instances: str | None = typer.Option(
        None, "--instances", help="entries to convert: START:STOP or N (0-based; default: every entry)"
    ),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="directory for the task files"),
    force: bool = typer.Option(False, "--force", help="overwrite existing task files"),
    check: bool = typer.Option(True, "--check/--no-check", help="validate each converted task"),
    legacy_index: int | None = typer.Option(None, "--index", hidden=True),
    legacy_all: bool = typer.Option(False, "--all", hidden=True),
    legacy_output: Path | None = typer.Option(None, "-o", "--output", hidden=True),
) -> None:
    """Convert ReloPush benchmark lines into relotamp task files (YAML), FILE_000.yaml, …"""
    from relotamp.bench.planning import parse_range
    from relotamp.inputs import check_input_file
    from relotamp.task.loader import find_task_loader, task_from_document

    output = renamed(out_dir, legacy_output, "--out-dir", "-o/--output")
    if output is None:
        raise InputError("give --out-dir DIR, the directory for the task files")
    if legacy_index is not None and legacy_all:
        raise InputError("give --instances N or START:STOP (not both --index and --all)")
    legacy = str(legacy_index) if legacy_index is not None else ("all" if legacy_all else None)
    instances = renamed(instances, legacy, "--instances", "--index/--all")
    check_input_file(file, "ReloPush text file")
    loader = find_task_loader(file)
    count = loader.count(file)
    if count == 0:
        raise InputError(f"{file}: is empty; it holds no tasks")
    indices = range(count) if instances in (None, "all") else parse_range(instances)
    missing = [i for i in indices if not 0 <= i < count]
    if missing:
        raise InputError(f"{file}: entry {missing[0]} does not exist ({count} entries, 0 to {count - 1})")
    check_output_path(output, force, "--out-dir", directory=True)
    targets = [output / f"{file.stem}_{i:03d}.yaml" for i in indices]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise InputError(f"{existing[0]}{more} exist; pass --force to overwrite")
    outputs = Outputs(force)
    for target in targets:
        outputs.add(target, "--out-dir")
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
