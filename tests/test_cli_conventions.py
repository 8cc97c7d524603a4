"""One set of command-line conventions (docs/cli.md): -h on every command, help that names
values instead of Python types, --version, shell completion, -o a file and --out-dir a
directory with the old spellings kept (warning), plural options as one repeatable option,
and the scripting edges of issue 16 (unknown --kind, negative seeds, odd headings)."""

from __future__ import annotations

import os
import re
import subprocess

import pytest
from cli_helpers import run_cli
from conftest import EXAMPLES, SHARED_REFERENCE

from relotamp import __version__

TASK = EXAMPLES / "tasks" / "three_blocks.yaml"
DATA_3O = SHARED_REFERENCE / "relopush_testdata" / "data_3o_2.txt"


def _commands() -> list[list[str]]:
    import typer.main

    from relotamp.cli.main import app

    group = typer.main.get_command(app)
    found = []
    for name, cmd in group.commands.items():
        found.append([name])
        for sub in getattr(cmd, "commands", {}):
            found.append([name, sub])
    return found


COMMANDS = _commands()
PYTHON_TYPES = re.compile(r"<(bool|str|int|float|path|list\[\w+\])>")


def test_every_command_is_listed_for_the_help_test():
    names = {c[0] for c in COMMANDS}
    assert {"plan", "verify", "validate", "methods", "plugins", "scenarios", "bench", "report"} <= names
    assert ["scenarios", "generate"] in COMMANDS


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_dash_h_and_help_metavars_name_values(command):
    """`relotamp CMD -h` is the help, and no option shows a Python type such as <bool>."""
    result = run_cli(*command, "-h")
    assert result.exit_code == 0, result.output
    assert "Usage: relotamp" in result.output
    assert not PYTHON_TYPES.search(result.output), PYTHON_TYPES.search(result.output).group(0)


def test_metavars_say_what_the_value_is():
    text = run_cli("plan", "-h").output
    assert re.search(r"--budget\s+SECONDS", text) and re.search(r"--output\s+-o\s+FILE", text)
    assert re.search(r"--seed\s+SEED", text) and re.search(r"--method\s+-m\s+METHOD", text)
    assert re.search(r"--out-dir\s+DIR", run_cli("bench", "-h").output)


def test_version_and_top_level_dash_h():
    assert run_cli("--version").output.strip() == f"relotamp {__version__}"
    top = run_cli("-h")
    assert top.exit_code == 0 and "--install-completion" in top.output and "--show-completion" in top.output


def test_shell_completion_completes_commands():
    env = dict(os.environ, _RELOTAMP_COMPLETE="complete_bash", COMP_WORDS="relotamp pl", COMP_CWORD="1")
    exe = os.path.join(os.path.dirname(os.sys.executable), "relotamp")
    proc = subprocess.run([exe], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and set(proc.stdout.split()) == {"plan", "plugins"}


# ---------------------------------------------------------------------------- -o / --out-dir
@pytest.mark.skipif(not DATA_3O.is_file(), reason="shared reference data not found")
def test_import_relopush_out_dir_and_instances(tmp_path):
    result = run_cli("import-relopush", DATA_3O, "--out-dir", tmp_path / "t", "--instances", "1:3")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "t").iterdir()) == ["data_3o_2_001.yaml", "data_3o_2_002.yaml"]
    assert "deprecated" not in result.output
    every = run_cli("import-relopush", DATA_3O, "--out-dir", tmp_path / "all")
    assert every.exit_code == 0 and len(list((tmp_path / "all").iterdir())) > 3


@pytest.mark.skipif(not DATA_3O.is_file(), reason="shared reference data not found")
def test_import_relopush_old_spellings_warn_and_work(tmp_path):
    result = run_cli("import-relopush", DATA_3O, "--index", "2", "-o", tmp_path / "t")
    assert result.exit_code == 0, result.output
    assert [p.name for p in (tmp_path / "t").iterdir()] == ["data_3o_2_002.yaml"]
    assert "-o/--output is deprecated and will be removed; use --out-dir" in result.stderr
    assert "--index/--all is deprecated" in result.stderr
    both = run_cli("import-relopush", DATA_3O, "-o", tmp_path / "x", "--out-dir", tmp_path / "y")
    assert both.exit_code == 2 and "old spelling of --out-dir; give only --out-dir" in both.stderr
    none = run_cli("import-relopush", DATA_3O)
    assert none.exit_code == 2 and "give --out-dir DIR" in none.stderr


def test_scenarios_export_uses_out_dir(tmp_path):
    result = run_cli("scenarios", "export", "boss-m8-v1", "--out-dir", tmp_path / "s", "--instances", "0:2")
    assert result.exit_code == 0, result.output
    assert len(list((tmp_path / "s").glob("*.yaml"))) == 2
    old = run_cli("scenarios", "export", "boss-m8-v1", "-o", tmp_path / "o", "--instances", "3")
    assert old.exit_code == 0 and "deprecated" in old.stderr and len(list((tmp_path / "o").glob("*.yaml"))) == 1


def test_bench_plan_method_is_repeatable_and_takes_comma_lists(tmp_path):
    out = tmp_path / "runs.jsonl"
    result = run_cli(
        "bench-plan", TASK, "--method", "relopush,relopush-b", "-m", "relopush", "--budget", "5", "-o", out
    )
    assert result.exit_code == 0, result.output
    import json

    methods = [json.loads(line)["method"] for line in out.read_text().splitlines()]
    assert methods == ["relopush", "relopush-b"]


def test_bench_old_and_new_spellings_together_are_refused(tmp_path):
    result = run_cli("bench", "--methods", "relopush", "--method", "relopush-b", "--out-dir", tmp_path)
    assert result.exit_code == 2 and "--methods is the old spelling of --method" in result.stderr


def test_bench_seeds_unified(tmp_path):
    from relotamp.cli.conventions import parse_seeds

    assert parse_seeds(["0,2", "5:7", "2"]) == [0, 2, 5, 6]
    result = run_cli("bench", "--seed", "-1", "--out-dir", tmp_path)
    assert result.exit_code == 2 and "--seed must be a non-negative integer, got -1" in result.stderr


# ---------------------------------------------------------------------------- scripting edges
def test_unknown_plugin_kind_is_an_input_error():
    result = run_cli("plugins", "--kind", "nosuch")
    assert result.exit_code == 2 and "unknown kind" in result.stderr and "sequencer" in result.stderr
    assert "motion_primitive" in run_cli("plugins", "--kind", "motion_primitive").output


def test_negative_seed_is_refused_before_planning():
    result = run_cli("plan", TASK, "--seed", "-3", "--no-output")
    assert result.exit_code == 2 and "--seed must be a non-negative integer, got -3" in result.stderr


def test_the_planner_refuses_a_negative_seed_too():
    from relotamp.errors import InputError
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    with pytest.raises(InputError, match="non-negative"):
        plan_task(load_task(TASK), seed=-1)


def test_heading_outside_two_pi_warns(tmp_path):
    text = TASK.read_text().replace("pose: [1.2, 2.0, 0]", "pose: [1.2, 2.0, 400]")
    assert "400" in text
    task = tmp_path / "odd.yaml"
    task.write_text(text)
    result = run_cli("validate", task)
    assert result.exit_code == 0
    assert "objects[0].pose.theta = 400 rad lies outside [-2π, 2π]" in result.stderr
    assert 'write "400 deg"' in result.stderr
    quiet = run_cli("validate", TASK)
    assert "lies outside" not in quiet.stderr
