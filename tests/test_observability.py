"""Where the planning time goes (per-phase statistics, `plan --profile`) and plan files of a
sensible size (optimiser records summarised; all of them only with `--records`)."""

from __future__ import annotations

import json
import pstats
import time

import pytest
from cli_helpers import run_cli
from conftest import DATA

from relotamp.errors import InputError
from relotamp.plan.io import load_plan
from relotamp.plan.model import PHASES, SearchStats
from relotamp.plan.verifier import verify_plan
from relotamp.planner.context import Stats
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task

ROOM = DATA / "rooms" / "needs_prerelocation.yaml"
#: a plan written before phases and the record summary existed (relopush-b, 16 records)
OLD_PLAN = DATA / "plans" / "old_needs_prerelocation.json"


def _spin(seconds: float) -> None:
    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


# ---------------------------------------------------------------- the phase clock
def test_phases_are_exclusive_by_stack_and_inclusive_once():
    stats = Stats()
    with stats.phase("outer") as outer:
        _spin(0.01)
        with stats.phase("inner"):
            _spin(0.02)
            with stats.phase("outer"):  # re-entered inside itself
                _spin(0.01)
    ph = stats.phases
    assert ph["outer"].calls == 2 and ph["inner"].calls == 1
    # exclusive: each second counted once, in the innermost phase
    assert ph["inner"].cpu_time == pytest.approx(0.02, abs=0.008)
    assert ph["outer"].cpu_time == pytest.approx(0.02, abs=0.008)
    total = ph["outer"].cpu_time + ph["inner"].cpu_time
    assert total == pytest.approx(outer.cpu, abs=1e-9)
    # inclusive: the outermost entry only, so the nested one is not counted twice
    assert ph["outer"].cpu_time_inclusive == pytest.approx(outer.cpu, abs=1e-9)
    assert ph["inner"].cpu_time_inclusive == pytest.approx(0.03, abs=0.008)
    assert outer.wall >= outer.cpu * 0.5 and not stats._stack
    # the frozen form validates (as the plan file's)
    frozen = SearchStats(**stats.model_dump())
    assert frozen.phases["inner"].calls == 1


def test_a_phase_is_closed_when_its_block_raises():
    stats = Stats()
    with pytest.raises(ValueError), stats.phase("graph"):
        raise ValueError("boom")
    assert stats.phases["graph"].calls == 1 and not stats._stack


# ---------------------------------------------------------------- one planning run, all outputs
@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """`relotamp plan ROOM --method relopush-boss` with every output of this issue."""
    d = tmp_path_factory.mktemp("obs")
    paths = {"plan": d / "p.json", "records": d / "r.jsonl", "profile": d / "p.pstats"}
    result = run_cli(
        "plan",
        ROOM,
        "--method",
        "relopush-boss",
        "-o",
        paths["plan"],
        "--records",
        paths["records"],
        "--profile",
        paths["profile"],
    )
    assert result.exit_code == 0, result.output
    return result, paths, load_plan(paths["plan"])


def test_phase_statistics_exist_and_add_up(planned):
    result, _, plan = planned
    s = plan.metrics.search
    expected = {"graph", "candidates", "forward_check", "optimizer", "realize", "transit", "verification"}
    assert expected <= set(s.phases) <= set(PHASES)
    for name, ph in s.phases.items():
        values = [ph.cpu_time, ph.wall_time, ph.cpu_time_inclusive, ph.wall_time_inclusive]
        assert ph.calls >= 1 and min(values) >= 0, name
        assert ph.cpu_time <= ph.cpu_time_inclusive + 1e-9 and ph.wall_time <= ph.wall_time_inclusive + 1e-9
    # the exclusive phases of the search never exceed the planning time they were measured in
    inside = [ph for name, ph in s.phases.items() if name != "verification"]
    assert sum(ph.cpu_time for ph in inside) <= plan.meta.cpu_time + 1e-6
    assert sum(ph.wall_time for ph in inside) <= plan.meta.wall_time + 1e-6
    # the counts agree with the older fields, which still hold the wall time of the same calls
    assert s.phases["graph"].calls == s.graph_builds
    assert s.phases["transit"].calls == s.transit_queries
    assert s.phases["optimizer"].calls == s.optimizer_calls
    assert s.graph_time == pytest.approx(s.phases["graph"].wall_time_inclusive)
    assert s.optimizer_time == pytest.approx(s.phases["optimizer"].wall_time_inclusive)
    # the forward check's own time excludes the solves it asks for
    fc = s.phases["forward_check"]
    assert fc.cpu_time_inclusive > fc.cpu_time
    # one optimiser, its calls split into successes and failures, with their statuses
    ((name, opt),) = s.optimizers.items()
    assert name == "drake-boss" and opt.calls == s.optimizer_calls == opt.successes + opt.failures
    assert sum(opt.statuses.values()) == opt.calls and opt.statuses.get("success") == opt.successes
    assert opt.cpu_time == pytest.approx(s.phases["optimizer"].cpu_time_inclusive)
    assert 0 <= opt.memoised <= opt.calls
    # the printed table
    text = result.stdout
    assert "where the time goes" in text and "drake-boss:" in text and "forward check" in text
    assert "planning total" in text and "verification" in text


def test_profile_writes_a_loadable_pstats_file(planned):
    result, paths, _ = planned
    stats = pstats.Stats(str(paths["profile"]))
    names = {func for (_, _, func) in stats.stats}
    assert "plan_task" in names and "solve_prerelocation" in names
    assert "cumulative time" in result.stdout and "plan_task" in result.stdout
    assert f"profile written to {paths['profile']}" in result.stdout


def test_records_file_has_one_line_per_call_and_the_plan_only_the_used(planned):
    result, paths, plan = planned
    lines = paths["records"].read_text(encoding="utf-8").splitlines()
    records = [json.loads(line) for line in lines]
    s = plan.metrics.search
    assert len(records) == s.optimizer_calls == sum(o.calls for o in s.optimizers.values())
    assert f"{len(records)} optimiser records written" in result.stdout
    assert all({"object", "start_face", "goal_face", "optimizer", "success"} <= set(r) for r in records)
    # the plan: one record per prerelocation action, the one whose solution it uses
    assert plan.meta.optimizer_records_kept == "used"
    pre = [(i, a) for i, a in enumerate(plan.actions) if a.kind == "prerelocation"]
    assert len(plan.meta.optimizer_records) == len(pre) == plan.metrics.n_prerelocations >= 1
    for rec, (i, act) in zip(plan.meta.optimizer_records, pre, strict=True):
        assert rec in records and rec["success"]
        assert rec["object"] == act.object and rec["start_face"] == act.face
        after = act.object_after
        depart = plan.actions[i + 2].face  # prerelocation, transit, the push from the departure face
        assert any(
            s["departure_face"] == depart and abs(s["o_pre"][0] - after.x) + abs(s["o_pre"][1] - after.y) < 1e-5
            for s in rec["solutions"]
        )


def test_outputs_are_not_overwritten_without_force(tmp_path):
    for flag in ("--records", "--profile"):
        target = tmp_path / f"x{flag}"
        target.write_text("mine")
        result = run_cli("plan", ROOM, "--method", "relopush-b", flag, target)
        assert result.exit_code == 2 and "exists" in result.output
        assert target.read_text() == "mine"


def test_plan_task_keeps_all_records_on_request():
    task = load_task(ROOM)
    result = plan_task(task, method="relopush-b", budget=30, optimizer_records="all")
    assert result.success
    meta = result.plan.meta
    assert meta.optimizer_records_kept == "all"
    assert meta.optimizer_records == result.context.optimizer_records
    assert len(meta.optimizer_records) == result.plan.metrics.search.optimizer_calls
    with pytest.raises(InputError, match="optimizer_records"):
        plan_task(task, method="relopush-b", budget=30, optimizer_records="some")


# ---------------------------------------------------------------- older plan files
def test_plans_of_older_versions_still_load_and_verify():
    plan = load_plan(OLD_PLAN)
    raw = json.loads(OLD_PLAN.read_text(encoding="utf-8"))
    assert "phases" not in raw["metrics"]["search"] and "optimizer_records_kept" not in raw["meta"]
    assert plan.metrics.search.phases == {} and plan.metrics.search.optimizers == {}
    assert plan.meta.optimizer_records_kept == "all"  # such a plan held every call's record
    assert len(plan.meta.optimizer_records) == plan.metrics.search.optimizer_calls == 16
    assert verify_plan(load_task(ROOM), plan).ok
    assert run_cli("verify", ROOM, OLD_PLAN).exit_code == 0


# ---------------------------------------------------------------- the bench report
def test_report_summarises_phase_cpu():
    from relotamp.bench.report import phase_cpu_table
    from relotamp.bench.summary import summarise

    def rec(i, graph, opt, cpu, phases=True):
        search = {"graph_builds": 1}
        if phases:
            search["phases"] = {
                "graph": {"calls": 1, "cpu_time": graph},
                "optimizer": {"calls": 4, "cpu_time": opt},
                "verification": {"calls": 1, "cpu_time": 9.0},  # after planning: not in cpu_time
            }
            search["optimizers"] = {"drake-boss": {"calls": 4, "failures": 3}}
        return {"scenario": "s", "instance": i, "method": "relopush-boss", "seed": 0, "status": "success"} | {
            "cpu_time": cpu,
            "search": search,
        }

    (s,) = summarise([rec(0, 1.0, 2.0, 4.0), rec(1, 3.0, 4.0, 8.0), rec(2, 0, 0, 1.0, phases=False)])
    pc = s.methods[0].phase_cpu
    assert pc.n == 2 and pc.seconds == {"graph": 2.0, "optimizer": 3.0, "other": 1.0, "total": 6.0}
    assert pc.optimizer_calls == 4 and pc.optimizer_failures == 3
    table = phase_cpu_table(s)
    assert "| graph | optimizer | other | total |" in table and "4 (3)" in table
