"""The planner end to end on small hand-made rooms; every returned plan is verified."""

from __future__ import annotations

import json

import pytest
from cli_helpers import run_cli
from conftest import DATA

from relotamp.plan.verifier import verify_plan
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task

ROOMS = DATA / "rooms"


def plan(name: str, method: str, **kw):
    task = load_task(ROOMS / name)
    result = plan_task(task, method=method, budget=kw.pop("budget", 30), **kw)
    if result.plan is not None:  # an independent re-check, whatever the planner said
        assert verify_plan(task, result.plan).ok == result.success
    return result


def kinds(result):
    return [(a.kind, a.object) for a in result.plan.actions]


@pytest.mark.parametrize("method", ["relopush", "relopush-b"])
def test_blocked_push_needs_an_obstacle_relocation(method):
    result = plan("blocked_push.yaml", method)
    assert result.success, result.message
    assert result.plan.metrics.n_obstacle_relocations == 1
    relocation = next(a for a in result.plan.actions if a.kind == "obstacle_relocation")
    assert relocation.note.startswith("clears the way of")
    # the relocated object is later pushed to its own goal
    assert kinds(result)[-1][0] == "push"


def test_plrs_moves_the_blocker_to_a_buffer_pose():
    result = plan("blocked_push.yaml", "plrs-push")
    assert result.success, result.message
    assert result.plan.metrics.n_obstacle_relocations >= 1


@pytest.mark.parametrize("method", ["relopush", "relopush-b"])
def test_goal_reachable_only_through_a_prerelocation(method):
    result = plan("needs_prerelocation.yaml", method)
    assert result.success, result.message
    assert [k for k, _ in kinds(result)] == ["transit", "prerelocation", "transit", "push"]
    pre, _, final = result.plan.actions[1:]
    assert pre.face != final.face  # the robot changed faces between the two pushes


def test_plrs_cannot_prerelocate():
    result = plan("needs_prerelocation.yaml", "plrs-push", budget=5)
    assert not result.success
    assert "no direct push of A" in result.message


def test_greedy_dead_end_and_dfs_backtracks():
    greedy = plan("greedy_dead_end.yaml", "relopush-b", components={"sequencer": "greedy"})
    assert not greedy.success
    assert "unarranged: B" in greedy.message
    dfs = plan("greedy_dead_end.yaml", "relopush-b", budget=60)
    assert dfs.success, dfs.message
    assert dfs.plan.metrics.search.backtracks >= 1
    pushed = [o for k, o in kinds(dfs) if k == "push"]
    assert pushed == ["B", "A"]


def test_same_task_method_and_seed_give_the_same_plan():
    a = plan("blocked_push.yaml", "relopush-b")
    b = plan("blocked_push.yaml", "relopush-b")
    assert a.plan.actions == b.plan.actions
    assert a.plan.metrics.pushing_length == b.plan.metrics.pushing_length


def test_plrs_orders_depend_on_the_seed_only():
    a = plan("blocked_push.yaml", "plrs-push", seed=3)
    b = plan("blocked_push.yaml", "plrs-push", seed=3)
    assert a.plan.actions == b.plan.actions


def test_metrics_add_up():
    result = plan("blocked_push.yaml", "relopush-b")
    m = result.plan.metrics
    push = sum(a.length for a in result.plan.actions if a.kind != "transit")
    transit = sum(a.length for a in result.plan.actions if a.kind == "transit")
    assert m.pushing_length == pytest.approx(push) and m.path_length == pytest.approx(push + transit)
    assert m.search.graph_builds >= 2 and m.search.transit_queries >= 2
    assert result.plan.meta.method == "relopush-b-v1"
    assert result.plan.meta.components["sequencer"].name == "dfs"


# --- the CLI --------------------------------------------------------------------------


def test_plan_cli_writes_a_verified_plan_and_trajectory(tmp_path):
    task = ROOMS / "needs_prerelocation.yaml"
    out, traj = tmp_path / "plan.json", tmp_path / "traj.csv"
    result = run_cli("plan", task, "--method", "relopush-b", "-o", out, "--trajectory", traj)
    assert result.exit_code == 0, result.output
    assert "total pushing length" in result.output and "prerelocations" in result.output
    assert json.loads(out.read_text())["meta"]["method"] == "relopush-b-v1"
    # the six original columns first, then the timed ones (with the task's robot limits)
    assert traj.read_text().splitlines()[0] == "s,x,y,theta,gear,pushing,t,v,steering"
    assert run_cli("verify", task, out).exit_code == 0


def test_plan_cli_exit_1_says_why(tmp_path):
    result = run_cli("plan", ROOMS / "needs_prerelocation.yaml", "--method", "plrs-push", "--budget", "5")
    assert result.exit_code == 1
    assert "no plan" in result.output and "no direct push of A" in result.output


def test_plan_cli_refuses_to_overwrite(tmp_path):
    out = tmp_path / "plan.json"
    out.write_text("mine")
    result = run_cli("plan", ROOMS / "needs_prerelocation.yaml", "-o", out)
    assert result.exit_code == 2 and "--force" in result.output
    assert out.read_text() == "mine"


@pytest.mark.parametrize(
    "args,words",
    [
        (["--method", "relopush-x"], "no method named 'relopush-x'; available: plrs-push, relopush, relopush-b"),
        (["--optimizer", "nope"], "no optimizer named 'nope'"),
        (["--option", "hybrid-astar.no_such_option=1"], "hybrid-astar' rejected its options"),
        (["--option", "oops"], "expected COMPONENT.NAME=VALUE"),
        (["--budget", "-1"], "budget must be positive"),
    ],
)
def test_plan_cli_bad_input_exit_2(args, words):
    result = run_cli("plan", ROOMS / "needs_prerelocation.yaml", *args)
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output


def test_methods_lists_presets_with_components():
    result = run_cli("methods")
    assert result.exit_code == 0
    for word in ("plrs-push", "relopush", "relopush-b", "greedy", "dfs", "plrs", "sampled-best", "sampled-nearest"):
        assert word in result.output
