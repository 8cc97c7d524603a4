"""`scenarios`: list the benchmark scenarios, draw a nominal room, export instances as task files,
generate new rooms."""

from __future__ import annotations

import statistics
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import Outputs, check_output_path, err, out, progress_bar, reports_errors
from relotamp.cli.conventions import CONTEXT_SETTINGS, Command, Group, check_seed, emit_json, renamed
from relotamp.errors import InputError, TaskFileError

app = typer.Typer(
    name="scenarios",
    help="Benchmark scenarios: list them (the default), draw a nominal room, export instances as task files, "
    "generate new rooms.",
    invoke_without_command=True,
    no_args_is_help=False,
    cls=Group,
    context_settings=CONTEXT_SETTINGS,
)


@app.callback()
@reports_errors
def scenarios(
    ctx: typer.Context,
    as_json: bool = typer.Option(False, "--json", help="print the list as one JSON document"),
) -> None:
    """List the registered scenarios when no subcommand is given."""
    if ctx.invoked_subcommand is None:
        list_command(as_json)


@app.command("list", cls=Command)
@reports_errors
def list_command(
    as_json: bool = typer.Option(False, "--json", help="print the list as one JSON document"),
) -> None:
    """List the registered scenarios: name, objects m, instances, description."""
    from relotamp.bench.scenarios import list_scenarios

    if as_json:
        from relotamp.json_outputs import scenarios_doc

        emit_json(scenarios_doc(list_scenarios()))
        return
    table = Table(title="relotamp scenarios (also: any folder of task files or ReloPush .txt file)")
    table.add_column("name", no_wrap=True)
    table.add_column("m", justify="right")
    table.add_column("instances", justify="right")
    table.add_column("description", overflow="fold")
    for s in list_scenarios():
        table.add_row(s.name, str(s.n_objects), str(s.n_instances), s.description)
    out.print(table)


@app.command("draw", cls=Command)
@reports_errors
def draw_command(
    name: str = typer.Argument(..., help="scenario name, ReloPush .txt file, or folder of task files"),
    output: Path = typer.Option(..., "-o", "--output", help="figure file (.png, .pdf, .svg)"),
    instance: int | None = typer.Option(None, "--instance", help="draw instance N instead of the nominal room"),
    layout: int | None = typer.Option(None, "--layout", help="a generated family's base layout L (default 0)"),
    labels: bool = typer.Option(True, "--labels/--no-labels", help="object and goal names"),
    legend: bool = typer.Option(True, "--legend/--no-legend", help="a legend below the room"),
    dpi: int = typer.Option(150, "--dpi", help="resolution of raster formats"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
) -> None:
    """Draw a scenario's nominal room: objects, goals, an arrow from each object to its goal, robot start."""
    from relotamp.bench.scenarios import resolve_scenario
    from relotamp.figures import draw

    outputs = Outputs(force)
    outputs.add(output, "-o")
    if not 10 <= dpi <= 1200:
        raise InputError(f"--dpi must be between 10 and 1200, got {dpi}")
    scenario = resolve_scenario(name)
    if layout is not None and (instance is not None or scenario.kind != "layouts"):
        raise InputError("--layout is for generated families (layouts-*) and not with --instance")
    if layout is not None:
        task, title = scenario.nominal(layout), f"{scenario.name} layout {layout} (m = {scenario.n_objects})"
    elif instance is None:
        task, title = scenario.nominal(), f"{scenario.name} (nominal, m = {scenario.n_objects})"
    else:
        task, title = scenario.task(instance), f"{scenario.name} #{instance}"
    with outputs, outputs.writing(output) as tmp:
        draw(task, None, tmp, overwrite=True, labels=labels, legend=legend, title=title, dpi=dpi, arrows=True)
        outputs.commit()
    out.print(f"figure written to {output}", markup=False, highlight=False)


@app.command("export", cls=Command)
@reports_errors
def export_command(
    name: str = typer.Argument(..., help="scenario name, ReloPush .txt file, or folder of task files"),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="directory for the task files"),
    instances: str = typer.Option("0:100", "--instances", help="START:STOP or N (0-based; clipped to the scenario)"),
    force: bool = typer.Option(False, "--force", help="overwrite existing task files"),
    legacy_output: Path | None = typer.Option(None, "-o", "--output", hidden=True),
) -> None:
    """Write a scenario's instances as task files NAME_000.yaml, … (invalid instances are skipped, with a warning)."""
    from relotamp.bench.planning import parse_range
    from relotamp.bench.scenarios import resolve_scenario
    from relotamp.cli.task_commands import document_yaml

    output = _out_dir(out_dir, legacy_output)
    scenario = resolve_scenario(name)
    indices = [i for i in parse_range(instances) if 0 <= i < scenario.n_instances]
    if not indices:
        raise InputError(f"--instances {instances}: none of them exists; {scenario.name} has {scenario.n_instances}")
    check_output_path(output, force, "--out-dir", directory=True)
    stem = Path(scenario.name).stem if not scenario.registered else scenario.name
    targets = {i: output / f"{stem}_{i:03d}.yaml" for i in indices}
    existing = [str(t) for t in targets.values() if t.exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise InputError(f"{existing[0]}{more} exist; pass --force to overwrite")
    written, invalid = 0, 0
    with Outputs(force) as outputs:  # every file or none
        for target in targets.values():
            outputs.add(target, "--out-dir")
        for i, target in targets.items():
            try:
                doc = scenario.document(i)
            except TaskFileError as exc:
                invalid += 1
                err.print(f"[yellow]warning:[/] skipped invalid instance: {escape(str(exc))}", highlight=False)
                continue
            outputs.write_text(target, document_yaml(doc))
            written += 1
        outputs.commit()
    out.print(
        f"wrote {written} task file(s) to {output}" + (f" ({invalid} invalid, skipped)" if invalid else ""),
        markup=False,
    )
    if not written:
        raise typer.Exit(2)


@app.command("generate", cls=Command)
@reports_errors
def generate_command(
    objects: int = typer.Option(..., "--objects", "-m", help="objects per room (m)"),
    layouts: int = typer.Option(..., "--layouts", "-k", help="base layouts K"),
    perturbations: int = typer.Option(5, "--perturbations", "-n", help="perturbed instances N of each layout"),
    seed: int = typer.Option(0, "--seed", help="generator seed S (same seed, same files)"),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="directory for the task files and manifest.json"),
    legacy_output: Path | None = typer.Option(None, "-o", "--output", hidden=True),
    name: str | None = typer.Option(None, "--name", help="file and task name stem (default layouts-mM-sS)"),
    check: str | None = typer.Option(
        None, "--check", help="METHOD[,METHOD]: plan each instance with these in turn until one verifies"
    ),
    budget: float = typer.Option(60.0, "--budget", help="seconds per planning run of --check"),
    jobs: int = typer.Option(1, "--jobs", "-j", help="planning processes of --check"),
    force: bool = typer.Option(False, "--force", help="overwrite existing task files and manifest"),
) -> None:
    """Draw K rooms in the style of the paper's benchmark and N perturbed instances of each;
    write them as task files NAME_000.yaml, … (instance i = layout i // N, perturbation i % N)
    and DIR/manifest.json (seed, parameters, per file its layout, perturbation, validity and,
    with --check, the methods tried, solved or flagged, CPU time)."""
    from relotamp.bench import generate as gen
    from relotamp.bench.layouts import LayoutParams
    from relotamp.cli.task_commands import document_yaml
    from relotamp.task.checks import task_issues

    output = _out_dir(out_dir, legacy_output)
    check_seed(seed)
    params = LayoutParams(objects, layouts, perturbations, seed)
    checking = _parse_check(check, budget, jobs)
    scenario = gen.generated_scenario(params, name or gen.default_name(params))
    check_output_path(output, force, "--out-dir", directory=True)
    files, manifest_file = gen.instance_files(scenario, output), gen.manifest_path(output)
    existing = [str(p) for p in (*files.values(), manifest_file) if p.exists()]
    if existing and not force:
        more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
        raise InputError(f"{existing[0]}{more} exist; pass --force to overwrite")
    with progress_bar() as progress:
        bar = progress.add_task("generating", total=scenario.n_instances)
        texts, valid = {}, {}
        for i in files:  # every instance is drawn before anything is written
            texts[i] = document_yaml(scenario.document(i))
            valid[i] = not task_issues(scenario.task(i))
            progress.update(bar, advance=1)
    with Outputs(force) as outputs:  # every file and the manifest, or none
        for i, path in files.items():
            outputs.add(path, "--out-dir")
            outputs.write_text(path, texts[i])
        doc = gen.manifest(scenario, files, valid, checking)
        outputs.add(manifest_file, "--out-dir")
        with outputs.writing(manifest_file) as tmp:
            gen.write_manifest(tmp, doc)
        outputs.commit()
    out.print(
        f"wrote {len(files)} task file(s) and {manifest_file.name} to {output} ({layouts} layout(s) x "
        f"{perturbations} perturbation(s), m = {objects}, seed {seed}; {sum(valid.values())} valid)",
        markup=False,
        highlight=False,
    )
    if checking is not None:
        _run_checks(doc, files, manifest_file, checking, jobs)


def _out_dir(out_dir: Path | None, legacy_output: Path | None) -> Path:
    """--out-dir, or the old -o/--output (deprecated); one is required."""
    output = renamed(out_dir, legacy_output, "--out-dir", "-o/--output")
    if output is None:
        raise InputError("give --out-dir DIR, the directory to write into")
    return output


def _parse_check(check: str | None, budget: float, jobs: int):
    from relotamp.bench.generate import Check
    from relotamp.cli.bench_suite_commands import _check_methods

    if not budget > 0:
        raise InputError(f"--budget must be positive, got {budget:g}")
    if jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}")
    if check is None:
        return None
    methods = tuple(dict.fromkeys(m.strip() for m in check.split(",") if m.strip()))
    if not methods:
        raise InputError("--check: give at least one method, e.g. --check relopush-b")
    _check_methods(list(methods))
    return Check(methods, budget)


def _run_checks(doc: dict, files: dict, manifest_file: Path, checking, jobs: int) -> None:
    """Plan every instance (rewriting the manifest after each) and print the flagged ones."""
    from relotamp.bench import generate as gen
    from relotamp.bench.planning import run_pool

    work = [(i, str(path), checking.methods, checking.budget, checking.seed) for i, path in files.items()]
    solved = 0
    with progress_bar() as progress:
        bar = progress.add_task(f"checking with {','.join(checking.methods)}", total=len(work))
        for result in run_pool(gen.check_instance, work, jobs):
            gen.record_result(doc, result)
            gen.write_manifest(manifest_file, doc)
            solved += result["solved"]
            progress.update(bar, advance=1, description=f"checking ({solved} solved)")
    flagged = [e["index"] for e in doc["instances"] if not e["solved"]]
    times = sorted(e["cpu_time"] for e in doc["instances"] if e["solved"])
    median = f"; median CPU of the solving run {statistics.median(times):.1f} s" if times else ""
    out.print(f"checked: {solved}/{len(work)} solved within {checking.budget:g} s{median}", highlight=False)
    if flagged:
        shown = ", ".join(map(str, flagged[:20])) + (" …" if len(flagged) > 20 else "")
        err.print(f"[yellow]flagged[/] (no method solved): {shown} — see {escape(str(manifest_file))}", highlight=False)
