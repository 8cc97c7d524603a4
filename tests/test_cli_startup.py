"""The command line starts without heavy imports (pydrake is loaded only by components
that need it), so `relotamp --help` and validation stay fast."""

from __future__ import annotations

import subprocess
import sys

from cli_helpers import run_cli
from conftest import REPO


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys; print('\\n'.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
        cwd=REPO,
    )
    return set(out.stdout.split())


def test_help_does_not_import_pydrake():
    modules = _modules_after("from relotamp.cli.main import app")
    assert "pydrake" not in modules and "relotamp.planner.planner" not in modules


def test_validate_and_plugin_listing_do_not_import_pydrake():
    modules = _modules_after(
        "from typer.testing import CliRunner\nfrom relotamp.cli.main import app\n"
        "CliRunner().invoke(app, ['validate', 'examples/tasks/three_blocks.yaml'])\n"
        "CliRunner().invoke(app, ['plugins'])"
    )
    assert "pydrake" not in modules


def test_help_lists_the_commands():
    result = run_cli("--help")
    assert result.exit_code == 0
    for command in (
        "validate",
        "schema",
        "import-relopush",
        "plugins",
        "plan",
        "verify",
        "export",
        "methods",
        "bench-plan",
        "bench-primitives",
        "bench-graph",
    ):
        assert command in result.output
