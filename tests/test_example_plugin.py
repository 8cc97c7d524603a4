"""The example third-party plugin (examples/plugins/relotamp-random-restart), installed as
its own distribution: discovered, listed, selectable from the CLI and a task file, and
conforming to the optimiser contract."""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES

from relotamp.plan.io import load_plan
from relotamp.plan.verifier import verify_plan
from relotamp.plugin_manager import reset_default_plugins
from relotamp.task.loader import load_task

PACKAGE = EXAMPLES / "plugins" / "relotamp-random-restart"
DIST = "relotamp-random-restart"
ROOM = DATA / "rooms" / "needs_prerelocation.yaml"
#: what pip prints when it cannot reach the package index (the isolated build needs one)
OFFLINE = (
    "NewConnectionError",
    "Temporary failure in name resolution",
    "Network is unreachable",
    "Failed to establish a new connection",
    "No matching distribution found for setuptools",
    "Could not find a version that satisfies the requirement setuptools",
    "ProxyError",
)


def _installed_from_here() -> bool:
    """Is the distribution installed, with its entry point, and importable from this
    checkout (not from another clone)?"""
    try:
        dist = importlib.metadata.distribution(DIST)
    except importlib.metadata.PackageNotFoundError:
        return False
    if not any(ep.group == "relotamp" and ep.name == "random-restart" for ep in dist.entry_points):
        return False
    spec = importlib.util.find_spec("relotamp_random_restart")
    return spec is not None and spec.origin is not None and Path(spec.origin).resolve().is_relative_to(PACKAGE)


def _activate_pth_files() -> None:
    """An editable install adds a .pth file, which Python reads only at start-up: apply
    it to this process too."""
    dist = importlib.metadata.distribution(DIST)
    for file in dist.files or []:
        if file.suffix != ".pth":
            continue
        for line in Path(file.locate()).read_text().splitlines():
            line = line.strip()
            if line.startswith(("import ", "import\t")):
                exec(line)  # noqa: S102 - exactly what site.py does with such a line
            elif line and not line.startswith("#") and line not in sys.path:
                sys.path.append(line)
    importlib.invalidate_caches()


def _pip_install(*flags: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "pip", "install", "--no-deps", *flags, "-e", str(PACKAGE)]
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module", autouse=True)
def installed():
    """Install the example (editable, into this interpreter's environment) unless it
    already is; then forget the cached plugin set so that it is discovered."""
    if not _installed_from_here():
        done = _pip_install("--no-build-isolation")
        if done.returncode != 0:
            # without build isolation pip needs setuptools and wheel in this environment;
            # with it pip fetches them from the package index
            done = _pip_install()
        if done.returncode != 0:
            output = done.stdout + done.stderr
            if any(marker in output for marker in OFFLINE):
                pytest.skip(f"cannot install {DIST}: pip cannot reach the package index for its build backend")
            pytest.fail(f"pip could not install {PACKAGE}:\n{output[-3000:]}")
        importlib.invalidate_caches()
        _activate_pth_files()
        assert _installed_from_here(), f"{DIST} was installed but is not importable from {PACKAGE}"
    reset_default_plugins()
    yield
    reset_default_plugins()


@pytest.fixture
def plugin_env(monkeypatch):
    for name in ("RELOTAMP_PLUGINS", "RELOTAMP_DISABLE_PLUGIN_AUTOLOAD", "RELOTAMP_STRICT_PLUGINS"):
        monkeypatch.delenv(name, raising=False)
    reset_default_plugins()
    yield
    reset_default_plugins()


def test_plugins_lists_it_with_its_distribution(plugin_env):
    result = run_cli("plugins", "--kind", "optimizer")
    assert result.exit_code == 0, result.output
    row = next(line for line in result.output.splitlines() if " random-restart " in line)
    assert "optimizer" in row and DIST in row and "0.1.0" in row


def test_restricting_autoload_to_it(plugin_env, monkeypatch):
    monkeypatch.setenv("RELOTAMP_PLUGINS", "random-restart")
    reset_default_plugins()
    result = run_cli("plugins")
    assert result.exit_code == 0, result.output
    assert "random-restart" in result.output and "sampled-best" not in result.output


def test_plan_with_optimizer_option(plugin_env, tmp_path):
    out = tmp_path / "plan.json"
    result = run_cli("plan", ROOM, "--optimizer", "random-restart", "-o", out)
    assert result.exit_code == 0, result.output
    plan = load_plan(out)
    assert verify_plan(load_task(ROOM), plan).ok
    assert [a.kind for a in plan.actions] == ["transit", "prerelocation", "transit", "push"]
    assert plan.meta.components["optimizer"].name == "random-restart"
    assert plan.meta.components["optimizer"].version == "0.1.0"  # the plugin's own version
    # the plan keeps the record of the prerelocation it uses, and a summary of every call
    assert plan.meta.optimizer_records and plan.meta.optimizer_records_kept == "used"
    assert all(r["optimizer"] == "random-restart" for r in plan.meta.optimizer_records)
    summary = plan.metrics.search.optimizers
    assert (
        list(summary) == ["random-restart"] and summary["random-restart"].calls == plan.metrics.search.optimizer_calls
    )
    assert run_cli("verify", ROOM, out).exit_code == 0


def test_selected_from_a_task_file(plugin_env, tmp_path):
    text = ROOM.read_text() + (
        "planner:\n"
        "  method: relopush\n"
        "  components: {optimizer: random-restart}\n"
        "  options:\n"
        "    random-restart: {n_restarts: 30, seed: 2}\n"
    )
    task_file = tmp_path / "task.yaml"
    task_file.write_text(text)
    out = tmp_path / "plan.json"
    result = run_cli("plan", task_file, "-o", out)
    assert result.exit_code == 0, result.output
    meta = json.loads(out.read_text())["meta"]
    assert meta["method"] == "relopush-v1" and meta["components"]["optimizer"]["name"] == "random-restart"
    assert meta["parameters"]["random-restart"] == {"n_restarts": 30, "seed": 2}
    assert run_cli("verify", task_file, out).exit_code == 0


def test_bad_option_is_an_input_error(plugin_env):
    result = run_cli("plan", ROOM, "--optimizer", "random-restart", "--option", "random-restart.n_restarts=0")
    assert result.exit_code == 2
    assert "optimizer 'random-restart': n_restarts must be an integer >= 1" in result.output


def test_it_passes_the_conformance_kit(plugin_env):
    from relotamp.testing import check_registered

    check_registered("optimizer", "random-restart")
