"""`relotamp bench-claims`: BOSS against the sampled best and BO on the edges a plan meets."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA

from relotamp.bench.claims import TOL, compare, diagnose, run_instance, seed_rows
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task

ROOM = DATA / "rooms" / "needs_prerelocation.yaml"
BUDGET = "30"


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims") / "edges.jsonl"
    result = run_cli("bench-claims", ROOM, "--budget", BUDGET, "--out", out)
    records = [json.loads(line) for line in out.read_text().splitlines()]
    return result, records


def test_writes_edge_records_with_all_three_costs(cli_run):
    result, records = cli_run
    assert result.exit_code == 0, result.output
    edges = [r for r in records if r["record"] == "edge"]
    [instance] = [r for r in records if r["record"] == "instance"]
    assert instance["status"] == "success" and instance["n_edges"] == len(edges) > 0
    for e in edges:
        assert e["instance"] == str(ROOM) and e["object"] == "A"
        for key in ("b", "boss", "bo"):
            a = e[key]
            assert a["success"] == (a["cost"] is not None)
            assert a["success"] or a["reason"]
            assert a["wall_time"] >= 0 and a["cpu_time"] >= 0
    # the room's prerelocation exists: B and BOSS both solve some edge, with BOSS's seeds
    solved = [e for e in edges if e["b"]["success"] and e["boss"]["success"]]
    assert solved
    for e in solved:
        assert e["rel_gap"] == pytest.approx((e["boss"]["cost"] - e["b"]["cost"]) / e["b"]["cost"])
        kinds = {"sc-s", "s-cs", "sc-s-virtual", "s-cs-virtual", "s-cs-clipped-virtual"}
        assert e["seeds"] and {s["seed"] for s in e["seeds"]} <= kinds
        assert all(s["virtual"] == s["seed"].endswith("-virtual") for s in e["seeds"])
        for s in e["seeds"]:
            if s["virtual"]:  # no construction: the theorem does not apply
                assert s["theorem_bound"] is None and s["within_bound"] is None and s["theorem_applies"] is None
                continue
            if s["excess"] is not None:
                assert s["excess"] == pytest.approx(s["seed_cost"] - s["optimum_cost"])
                assert s["within_bound"] == (s["excess"] <= s["theorem_bound"] + 1e-9)
            assert s["theorem_applies"] == (s["seed_arc"] <= s["rotation_lower_bound"] + 1e-6)


def _row(output: str, label: str) -> str:
    [line] = [ln for ln in output.splitlines() if label in ln]
    return line


def test_summary_agrees_with_the_records(cli_run):
    result, records = cli_run
    edges = [r for r in records if r["record"] == "edge"]
    both = [e for e in edges if e["b"]["success"] and e["boss"]["success"]]
    le = sum(e["boss"]["cost"] <= e["b"]["cost"] + TOL for e in both)
    boss_ok = [e for e in edges if e["boss"]["success"]]
    trapped = sum((not e["bo"]["success"]) or e["bo"]["cost"] > e["boss"]["cost"] + TOL for e in boss_ok)
    seeds = [s for e in edges for s in e["seeds"] if s["verified"] and s["excess"] is not None]
    short = [s for s in seeds if s["theorem_applies"]]
    assert short  # the room's seeds turn the short way
    text = result.stdout
    assert re.search(rf"infeasible edges \(distinct problems\)\s*│\s*{len(edges)}\s", text)
    assert re.search(rf"B and BOSS both verified\s*│\s*{len(both)}\s", text)
    assert f"{le}/{len(both)} " in _row(text, "BOSS ≤ B")
    assert f"{trapped}/{len(boss_ok)} " in _row(text, "BO trapped")
    assert f"{sum(s['within_bound'] for s in short)}/{len(short)} " in _row(text, "excess ≤ L(S1)+L(S2)")
    gaps = [e["rel_gap"] for e in both]
    median = f"{100 * float(np.median(gaps)):+.1f} %"
    assert median in _row(text, "(BOSS − B)/B")
    only_b = sum(e["b"]["success"] and not e["boss"]["success"] for e in edges)
    assert re.search(rf"only B verified\s*│\s*{only_b}\s", text)
    mean_b = 1e3 * float(np.mean([e["b"]["cpu_time"] for e in edges]))
    assert f"B {mean_b:.1f} ms" in _row(text, "mean CPU per edge")


def test_from_summarises_an_earlier_file(cli_run, tmp_path):
    result, records = cli_run
    path = tmp_path / "edges.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records) + '{"record": "ed')  # truncated last line
    again = run_cli("bench-claims", "--from", path)
    assert again.exit_code == 0, again.output
    table = lambda text: [ln for ln in text.splitlines() if "│" in ln]  # noqa: E731
    # the same numbers but the times (the progress line and title differ)
    assert [ln for ln in table(again.stdout) if "time" not in ln] == [
        ln for ln in table(result.stdout) if "time" not in ln
    ]
    assert "truncated" in again.stderr
    path.write_text('{"a": 1}\n')
    bad = run_cli("bench-claims", "--from", path)
    assert bad.exit_code == 2 and "not a bench-claims record" in bad.stderr


def test_the_plan_is_the_plain_relopush_boss_plan():
    recorded = run_instance(str(ROOM), float(BUDGET), 0)
    assert recorded["status"] == "success" and recorded["edges"]
    plain = plan_task(load_task(ROOM), method="relopush-boss", budget=float(BUDGET), seed=0)
    assert plain.success
    assert [a.model_dump() for a in recorded["plan"].actions] == [a.model_dump() for a in plain.plan.actions]
    assert recorded["plan"].meta.components["optimizer"].name == "drake-boss"


def test_verdicts():
    ok = {"success": True}
    assert compare({**ok, "cost": 2.0}, {**ok, "cost": 1.5}, {**ok, "cost": 1.5 + TOL / 2}) == {
        "rel_gap": pytest.approx(-0.25),
        "bo_trapped": False,
    }
    assert compare({**ok, "cost": 2.0}, {**ok, "cost": 1.5}, {**ok, "cost": 1.6})["bo_trapped"] is True
    assert compare({"success": False, "cost": None}, {**ok, "cost": 1.5}, {"success": False, "cost": None}) == {
        "rel_gap": None,
        "bo_trapped": True,
    }
    assert compare({**ok, "cost": 2.0}, {"success": False, "cost": None}, {**ok, "cost": 1.0})["bo_trapped"] is None


def _edge(b_cost, boss_cost, seeds, b_face=1):
    answer = lambda cost, face=None: {"success": cost is not None, "cost": cost, "departure_face": face}  # noqa: E731
    return {"b": answer(b_cost, b_face), "boss": answer(boss_cost, 2), "seeds": seeds}


def test_diagnose_names_why_boss_is_worse_than_b():
    ran = {"departure_face": 1, "status": "kSolutionFound"}
    assert diagnose(_edge(2.0, 1.9, [])) is None  # BOSS better
    assert diagnose(_edge(None, 1.9, [])) is None  # B failed
    assert diagnose(_edge(2.0, 2.5, [{"departure_face": 2, "status": "kSolutionFound"}])) == "no-seed"
    assert diagnose(_edge(2.0, None, [{"departure_face": 1, "status": "not run: too far"}])) == "not-optimised"
    assert diagnose(_edge(2.0, 2.5, [{**ran, "verified": False}])) == "rejected"
    assert diagnose(_edge(2.0, 2.5, [{**ran, "verified": True, "verified_cost": 2.4}])) == "other-minimum"
    cut = {**ran, "status": "kIterationLimit", "verified": True, "verified_cost": 2.4}
    assert diagnose(_edge(2.0, 2.5, [cut, {**ran, "verified": True, "verified_cost": 2.6}])) == "iteration-limit"


def test_seed_rows_read_missing_fields_as_none():
    [row] = seed_rows([{"seed": "sc-s", "seed_cost": 3.0, "optimum_cost": 2.5, "theorem_bound": 0.4}, "junk"])
    assert row["excess"] == pytest.approx(0.5) and row["within_bound"] is False
    [row] = seed_rows([{"seed": "s-cs", "optimum_cost": None}])
    assert row["excess"] is None and row["within_bound"] is None and row["verified"] is None
    assert seed_rows(None) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["no/such/room.yaml"], "no such file"),
        ([str(ROOM), "--instances", "a:b"], "--instances"),
        ([f"{ROOM}#x"], "after '#'"),
        (["no/such/file.txt#3"], "no such file"),
        (["--from", "no/such/edges.jsonl"], "no such file"),
        ([str(ROOM), "--from", str(ROOM)], "not both"),
        ([str(ROOM), "--budget", "0"], "--budget"),
    ],
)
def test_bad_input_is_a_clear_error(args, message):
    result = run_cli("bench-claims", *args)
    assert result.exit_code == 2
    assert message in result.stderr
