"""Entry point of the `relotamp` command.  Keep imports here light (no pydrake)."""

from __future__ import annotations

import warnings

import typer

from relotamp import __version__
from relotamp.cli import (
    bench_commands,
    bench_suite_commands,
    claims_commands,
    execute_commands,
    map_commands,
    mushr_sim_commands,
    plan_commands,
    plan_file_commands,
    plugin_commands,
    report_commands,
    scenario_commands,
    simulate_commands,
    task_commands,
    view_commands,
)

app = typer.Typer(
    name="relotamp",
    help="Plan, verify, view and execute rearrangement by a car-like pushing robot (ReloPush-BOSS).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (e.g. a broken plugin) as one readable line, without source context."""
    from rich.markup import escape

    from relotamp.cli.common import err

    err.print(f"[yellow]warning:[/] {escape(str(message))}", highlight=False, soft_wrap=True)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"relotamp {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="print the version"),
    debug: bool = typer.Option(False, "--debug", help="print the traceback of an error (or set RELOTAMP_DEBUG=1)"),
) -> None:
    """relotamp command line."""
    from relotamp.cli.common import set_debug

    set_debug(debug)
    warnings.showwarning = _show_warning


app.command("validate")(task_commands.validate)
app.command("schema")(task_commands.schema)
app.command("import-relopush")(task_commands.import_relopush)
app.command("import-map")(map_commands.import_map)
app.command("plugins")(plugin_commands.plugins)
app.command("plan")(plan_commands.plan)
app.command("methods")(plan_commands.methods)
app.command("verify")(plan_file_commands.verify)
app.command("export")(plan_file_commands.export)
app.command("simulate")(simulate_commands.simulate)
app.command("bench-sim")(simulate_commands.bench_sim)
app.command("view")(view_commands.view)
app.command("draw")(view_commands.draw)
app.command("bench")(bench_suite_commands.bench)
app.command("bench-plan")(bench_commands.bench_plan)
app.command("bench-primitives")(bench_commands.bench_primitives)
app.command("bench-graph")(bench_commands.bench_graph)
app.command("report")(report_commands.report)
app.add_typer(scenario_commands.app, name="scenarios")
app.command("bench-claims")(claims_commands.bench_claims)
app.command("execute")(execute_commands.execute)
app.command("mushr-sim")(mushr_sim_commands.mushr_sim)
