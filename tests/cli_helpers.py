"""Running the real `relotamp` CLI in-process for tests."""

from __future__ import annotations

from typer.testing import CliRunner

from relotamp.cli.main import app


def run_cli(*args: str):
    """Invoke `relotamp ARGS...`; returns the click Result (exit_code, stdout, stderr)."""
    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False)
