"""`scenarios`: list the benchmark scenarios, draw a nominal room, export instances as task files."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import err, out, reports_errors, write_new_file
from relotamp.errors import InputError, TaskFileError

app = typer.Typer(
    name="scenarios",
    help="Benchmark scenarios: list them (the default), draw a nominal room, export instances as task files.",
    invoke_without_command=True,
    no_args_is_help=False,
)


@app.callback()
@reports_errors
def scenarios(ctx: typer.Context) -> None:
    """List the registered scenarios when no subcommand is given."""
    if ctx.invoked_subcommand is None:
        list_command()


@app.command("list")
@reports_errors
def list_command() -> None:
    """List the registered scenarios: name, objects m, instances, description."""
    from relotamp.bench.scenarios import list_scenarios

    table = Table(title="relotamp scenarios (also: any folder of task files or ReloPush .txt file)")
    table.add_column("name", no_wrap=True)
    table.add_column("m", justify="right")
    table.add_column("instances", justify="right")
    table.add_column("description", overflow="fold")
    for s in list_scenarios():
        table.add_row(s.name, str(s.n_objects), str(s.n_instances), s.description)
    out.print(table)


@app.command("draw")
@reports_errors
def draw_command(
    name: str = typer.Argument(..., help="scenario name, ReloPush .txt file, or folder of task files"),
    output: Path = typer.Option(..., "-o", "--output", help="figure file (.png, .pdf, .svg)"),
    instance: int | None = typer.Option(None, "--instance", help="draw instance N instead of the nominal room"),
    labels: bool = typer.Option(True, "--labels/--no-labels", help="object and goal names"),
    legend: bool = typer.Option(True, "--legend/--no-legend", help="a legend below the room"),
    dpi: int = typer.Option(150, "--dpi", help="resolution of raster formats"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
) -> None:
    """Draw a scenario's nominal room: objects, goals, an arrow from each object to its goal, robot start."""
    from relotamp.bench.scenarios import resolve_scenario
    from relotamp.figures import draw

    if output.exists() and not force:
        raise InputError(f"{output} exists; pass --force to overwrite it")
    if not 10 <= dpi <= 1200:
        raise InputError(f"--dpi must be between 10 and 1200, got {dpi}")
    scenario = resolve_scenario(name)
    if instance is None:
        task, title = scenario.nominal(), f"{scenario.name} (nominal, m = {scenario.n_objects})"
    else:
        task, title = scenario.task(instance), f"{scenario.name} #{instance}"
    draw(task, None, output, overwrite=force, labels=labels, legend=legend, title=title, dpi=dpi, arrows=True)
    out.print(f"figure written to {output}", markup=False, highlight=False)


@app.command("export")
@reports_errors
def export_command(
    name: str = typer.Argument(..., help="scenario name, ReloPush .txt file, or folder of task files"),
    output: Path = typer.Option(..., "-o", "--output", help="directory for the task files"),
    instances: str = typer.Option("0:100", "--instances", help="START:STOP or N (0-based; clipped to the scenario)"),
    force: bool = typer.Option(False, "--force", help="overwrite existing task files"),
) -> None:
    """Write a scenario's instances as task files NAME_000.yaml, … (invalid instances are skipped, with a warning)."""
    from relotamp.bench.planning import parse_range
    from relotamp.bench.scenarios import resolve_scenario
    from relotamp.cli.task_commands import document_yaml

    scenario = resolve_scenario(name)
    indices = [i for i in parse_range(instances) if 0 <= i < scenario.n_instances]
    if not indices:
        raise InputError(f"--instances {instances}: none of them exists; {scenario.name} has {scenario.n_instances}")
    if output.exists() and not output.is_dir():
        raise InputError(f"{output} exists and is not a directory")
    stem = Path(scenario.name).stem if not scenario.registered else scenario.name
    targets = {i: output / f"{stem}_{i:03d}.yaml" for i in indices}
    existing = [str(t) for t in targets.values() if t.exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise InputError(f"{existing[0]}{more} exist; pass --force to overwrite")
    written, invalid = 0, 0
    for i, target in targets.items():
        try:
            doc = scenario.document(i)
        except TaskFileError as exc:
            invalid += 1
            err.print(f"[yellow]warning:[/] skipped invalid instance: {escape(str(exc))}", highlight=False)
            continue
        write_new_file(target, document_yaml(doc), force)
        written += 1
    out.print(f"wrote {written} task file(s) to {output}" + (f" ({invalid} invalid, skipped)" if invalid else ""))
    if not written:
        raise typer.Exit(2)
