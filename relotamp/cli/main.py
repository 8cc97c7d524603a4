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
from relotamp.cli.conventions import CONTEXT_SETTINGS, Command, Group

app = typer.Typer(
    name="relotamp",
    help="Plan, verify, view and execute rearrangement by a car-like pushing robot (ReloPush-BOSS).",
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion (bash, zsh, fish, PowerShell)
    pretty_exceptions_enable=False,
    context_settings=CONTEXT_SETTINGS,
    cls=Group,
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


app.command("validate", cls=Command)(task_commands.validate)
app.command("schema", cls=Command)(task_commands.schema)
app.command("import-relopush", cls=Command)(task_commands.import_relopush)
app.command("plugins", cls=Command)(plugin_commands.plugins)
app.command("plan", cls=Command)(plan_commands.plan)
app.command("methods", cls=Command)(plan_commands.methods)
app.command("verify", cls=Command)(plan_file_commands.verify)
app.command("export", cls=Command)(plan_file_commands.export)
app.command("simulate", cls=Command)(simulate_commands.simulate)
app.command("bench-sim", cls=Command)(simulate_commands.bench_sim)
app.command("view", cls=Command)(view_commands.view)
app.command("draw", cls=Command)(view_commands.draw)
app.command("bench", cls=Command)(bench_suite_commands.bench)
app.command("bench-plan", cls=Command)(bench_commands.bench_plan)
app.command("bench-primitives", cls=Command)(bench_commands.bench_primitives)
app.command("bench-graph", cls=Command)(bench_commands.bench_graph)
app.command("report", cls=Command)(report_commands.report)
app.add_typer(scenario_commands.app, name="scenarios")
app.command("bench-claims", cls=Command)(claims_commands.bench_claims)
app.command("execute", cls=Command)(execute_commands.execute)
app.command("mushr-sim", cls=Command)(mushr_sim_commands.mushr_sim)
