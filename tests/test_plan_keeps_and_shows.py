"""Nothing lost, nothing silent: `relotamp plan TASK` keeps its plan (TASK.plan.json, never
over a file that exists) and says where; while it searches, stderr shows the elapsed time
and the objects placed (a line every few seconds when stderr is not a terminal)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from cli_helpers import run_cli
from conftest import EXAMPLES

from relotamp.cli.plan_progress import PlanProgress, progress_text
from relotamp.planner.progress import SearchProgress

TASK = EXAMPLES / "tasks" / "three_blocks.yaml"


def test_plan_without_o_keeps_the_plan_and_never_overwrites():
    """The working directory is the test's own (conftest)."""
    Path("three_blocks.plan.json").write_text("my notes")
    result = run_cli("plan", TASK, "--budget", "10")
    assert result.exit_code == 0, result.output
    assert Path("three_blocks.plan.json").read_text() == "my notes"
    assert "plan written to three_blocks.plan-2.json" in result.output
    plan = json.loads(Path("three_blocks.plan-2.json").read_text())
    assert plan["version"] == 1 and plan["actions"]


def test_no_output_keeps_nothing_and_o_with_no_output_is_refused():
    result = run_cli("plan", TASK, "--budget", "10", "--no-output")
    assert result.exit_code == 0 and not list(Path().glob("*.json")) and "written" not in result.output
    both = run_cli("plan", TASK, "-o", "p.json", "--no-output")
    assert both.exit_code == 2 and "not both" in both.stderr


def test_default_name_of_a_benchmark_line_or_scenario():
    from relotamp.cli.plan_commands import default_plan_path
    from relotamp.files import readable_stem

    assert readable_stem("scenario:boss-m10-v1#3") == "boss-m10-v1_3"
    assert readable_stem("../shared/reference/relopush_testdata/data_4o.txt#2") == "data_4o_2"
    assert readable_stem("tasks/three_blocks.yaml") == "three_blocks"
    assert default_plan_path("scenario:boss-m8-v1#0") == Path("boss-m8-v1_0.plan.json")


def test_progress_text_has_elapsed_time_and_objects_placed():
    from relotamp.plan.model import SearchStats

    p = SearchProgress(n_objects=8, placed=3, best=5, steps=9, stats=SearchStats(dfs_nodes=40, backtracks=5))
    text = progress_text("boss-m8-v1_0", 12.4, p, 60)
    assert text == "planning boss-m8-v1_0: 12 s of 60 s · placed 3/8 (best 5) · 40 DFS nodes, 5 backtracks"
    assert progress_text("t", 0.2, None, None) == "planning t: 0 s"


def test_piped_progress_prints_a_line_every_few_seconds(capsys):
    """Off a terminal: one plain line per `every` seconds, with the latest progress."""
    with PlanProgress("three_blocks", 60, every=0.2) as watch:
        watch(SearchProgress(n_objects=3, placed=1, best=2))
        time.sleep(0.7)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("planning")]
    assert 2 <= len(lines) <= 4
    assert all("placed 1/3 (best 2)" in line for line in lines)


def test_the_planner_reports_each_step_to_the_progress_callback():
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    seen = []
    result = plan_task(load_task(TASK), budget=10, progress=lambda p: seen.append((p.placed, p.best)))
    assert result.success and seen and seen[-1] == (3, 3)
    assert all(best >= placed for placed, best in seen)
