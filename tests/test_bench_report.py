"""`relotamp report DIR`: statistics, ledger reading, the report files and the OMPL logs.

The ledgers are synthetic but follow the agreed record format (notes: benchmark record),
so the report is tested without running planners.
"""

from __future__ import annotations

import csv
import json
import math
import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA

from relotamp.bench.ledger_read import read_ledger, read_ledger_dir
from relotamp.bench.ompl_log import ompl_log_text
from relotamp.bench.planning import summarise as bench_plan_summarise
from relotamp.bench.stats import mean_sd, quartiles, wilson_interval
from relotamp.bench.summary import summarise
from relotamp.errors import InputError

OMPL_STATS = DATA / "ompl_benchmark_statistics.py"


# ---------------------------------------------------------------- synthetic ledgers
def record(
    scenario: str,
    instance: int,
    method: str,
    status: str,
    *,
    seed: int = 0,
    n_objects: int = 4,
    time: float = 1.0,
    push: float = 3.0,
    path: float = 9.0,
    budget: float = 60.0,
) -> dict[str, Any]:
    """One record in the agreed format, with realistic optional fields."""
    ok = status == "success"
    return {
        "format": "relotamp-bench-record/1",
        "key": f"{scenario}|{instance}|{method}|{seed}",
        "scenario": scenario,
        "n_objects": n_objects,
        "instance": instance,
        "method": method,
        "seed": seed,
        "budget": budget,
        "status": status,
        "message": None if ok else f"{status} on instance {instance}",
        "planning_time": None if status == "crash" else (budget if status == "timeout" else time),
        "cpu_time": None if status == "crash" else 0.9 * time,
        "wall_time": time + 0.4,
        "pushing_length": push if ok else None,
        "path_length": path if ok else None,
        "n_actions": 2 * n_objects if ok else None,
        "n_prerelocations": instance % 3 if ok else None,
        "n_obstacle_relocations": 0 if ok else None,
        "search": {
            "graph_builds": 1 + instance,
            "dfs_nodes": 10 + instance,
            "backtracks": instance % 2,
            "graph_time": 0.25 * time,
        },
        "versions": {"relotamp": "0.1.0", "python": "3.11.2", "plugins": {"relotamp-methods": "0.1.0"}},
        "machine": {"node": "bench-host", "platform": "Linux-x86_64", "cpu": "x86_64", "cores": 2},
        "runner": "local",
        "started": f"2026-12-13T09:{instance:02d}:00+00:00",
        "finished": f"2026-12-13T09:{instance:02d}:30+00:00",
        "an_unknown_field": [1, 2, 3],
    }


def write_ledger(directory: Path, records: list[dict[str, Any]], tail: str = "") -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "ledger.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records) + tail, encoding="utf-8")
    return path


def paper_like_records() -> list[dict[str, Any]]:
    """Three scenarios (m = 4, 8, 12) × three methods × 6 instances, seeded and varied;
    `plrs-push` solves nothing at m = 12 (a method with zero successes)."""
    rng = np.random.default_rng(7)
    statuses = ("no_plan", "timeout", "crash", "rejected")
    out = []
    for m in (4, 8, 12):
        for k, method in enumerate(("plrs-push", "relopush-b", "relopush-boss")):
            for i in range(6):
                p_ok = 0.0 if (method == "plrs-push" and m == 12) else 0.95 - 0.05 * m / (k + 1)
                status = "success" if rng.random() < p_ok else statuses[int(rng.integers(4))]
                out.append(
                    record(
                        f"boss-m{m}-v1",
                        i,
                        method,
                        status,
                        n_objects=m,
                        time=float(rng.uniform(0.1, 2.0) * m),
                        push=float(rng.uniform(1, 2) * m),
                        path=float(rng.uniform(3, 4) * m),
                    )
                )
    return out


@pytest.fixture
def bench_dir(tmp_path: Path) -> Path:
    d = tmp_path / "bench"
    write_ledger(d, paper_like_records())
    invocation = {"time": "2026-12-13T09:00:00Z", "argv": ["bench", "boss-m4-v1", "--budget", "60", "--out", str(d)]}
    config = {"format": "relotamp-bench-config/1", "invocations": [invocation | {"runs": 54, "to_run": 54}]}
    (d / "config.json").write_text(json.dumps(config))
    return d


# ---------------------------------------------------------------- statistics
@pytest.mark.parametrize(
    "k, n, low, high",
    [
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
        (81, 263, 0.2553, 0.3662),
        (1, 1, 0.2065, 1.0),
    ],
)
def test_wilson_interval_known_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert (round(lo, 4), round(hi, 4)) == (low, high)


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)  # no runs: no information
    assert wilson_interval(0, 3)[0] == 0.0 and wilson_interval(3, 3)[1] == 1.0
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


def test_quartiles_and_mean_sd():
    q = quartiles([4.0, 1.0, None, 3.0, 2.0, float("nan")])
    assert (q.n, q.median, q.q1, q.q3) == (4, 2.5, 1.75, 3.25)
    m = mean_sd([1.0, 2.0, 3.0, 4.0])
    assert m.mean == 2.5 and m.sd == pytest.approx(1.2909944, abs=1e-7)  # ddof = 1
    one = mean_sd([5.0])
    assert one.mean == 5.0 and math.isnan(one.sd)  # a single run says nothing about spread
    assert quartiles([]).n == 0 and math.isnan(quartiles([]).median) and math.isnan(mean_sd([]).mean)


# ---------------------------------------------------------------- ledger reading
def test_truncated_last_line_is_skipped_with_a_warning(tmp_path):
    recs = [record("s", i, "relopush-b", "success") for i in range(3)]
    path = write_ledger(tmp_path, recs, tail='{"format": "relotamp-bench-record/1", "key": "s|3|rel')
    with pytest.warns(UserWarning, match=r"ledger.jsonl:4: skipped a truncated last line"):
        ledger = read_ledger(path)
    assert [r["instance"] for r in ledger.records] == [0, 1, 2] and ledger.skipped == [4]


def test_a_last_line_cut_inside_a_character_is_a_truncated_line(tmp_path):
    path = write_ledger(tmp_path, [record("s", 0, "relopush-b", "success")])
    with path.open("ab") as fh:
        fh.write('{"message": "µ'.encode()[:-1])  # half of a two-byte character
    with pytest.warns(UserWarning, match=r"ledger.jsonl:2: skipped a truncated last line \(not UTF-8\)"):
        assert len(read_ledger(path).records) == 1


def test_malformed_middle_line_names_the_line(tmp_path):
    lines = [json.dumps(record("s", 0, "relopush-b", "success")), "{not json", json.dumps(record("s", 1, "x", "crash"))]
    (tmp_path / "ledger.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"ledger.jsonl:2: malformed record"):
        read_ledger(tmp_path / "ledger.jsonl")


def test_records_that_are_not_records_are_errors(tmp_path):
    bad = record("s", 0, "relopush-b", "success")
    bad["status"] = "maybe"
    write_ledger(tmp_path, [record("s", 1, "relopush-b", "success"), bad])
    with pytest.raises(InputError, match=r"ledger.jsonl:2: status 'maybe'"):
        read_ledger(tmp_path / "ledger.jsonl")
    partial = {k: v for k, v in record("s", 0, "m", "success").items() if k != "method"}
    write_ledger(tmp_path, [partial])
    with pytest.raises(InputError, match=r"ledger.jsonl:1: record lacks method"):
        read_ledger(tmp_path / "ledger.jsonl")


def test_the_last_record_of_a_key_wins(tmp_path):
    first = record("s", 0, "relopush-b", "timeout")
    again = record("s", 0, "relopush-b", "success", push=7.5)
    write_ledger(tmp_path, [first, record("s", 1, "relopush-b", "success"), again])
    ledger = read_ledger(tmp_path / "ledger.jsonl")
    assert ledger.replaced == 1 and len(ledger.records) == 2
    assert ledger.records[0]["status"] == "success" and ledger.records[0]["pushing_length"] == 7.5


def test_missing_or_empty_ledger_is_a_clear_error(tmp_path):
    with pytest.raises(InputError, match="no such directory"):
        read_ledger_dir(tmp_path / "nowhere")
    with pytest.raises(InputError, match="no ledger.jsonl"):
        read_ledger_dir(tmp_path)
    write_ledger(tmp_path, [])
    with pytest.raises(InputError, match="no benchmark records"):
        read_ledger_dir(tmp_path)


# ---------------------------------------------------------------- summaries
def test_common_successes_are_the_instances_every_method_solved():
    recs = [
        record("s", 0, "relopush", "success", push=1.0, time=1.0),
        record("s", 1, "relopush", "success", push=2.0, time=2.0),
        record("s", 2, "relopush", "success", push=3.0, time=3.0),
        record("s", 3, "relopush", "no_plan"),
        record("s", 0, "relopush-boss", "timeout"),
        record("s", 1, "relopush-boss", "success", push=4.0, time=10.0),
        record("s", 2, "relopush-boss", "success", push=6.0, time=20.0),
        record("s", 3, "relopush-boss", "success", push=8.0, time=30.0),
        # the same instance with another seed is another comparison unit
        record("s", 1, "relopush", "success", seed=1, push=50.0),
        record("other", 0, "relopush", "success", push=99.0),  # other scenarios do not mix in
    ]
    (s,) = [s for s in summarise(recs) if s.name == "s"]
    assert s.common_instances == ((1, 0), (2, 0))
    a, b = s.methods  # paper order: relopush before relopush-boss
    assert (a.method, b.method) == ("relopush", "relopush-boss")
    assert (a.runs, a.successes, b.runs, b.successes) == (5, 4, 4, 3)
    assert a.quality.pushing_length.mean == pytest.approx((1 + 2 + 3 + 50) / 4)
    assert a.common.n == 2 and a.common.pushing_length.mean == 2.5
    assert b.common.n == 2 and b.common.pushing_length.mean == 5.0
    assert b.common.planning_time.median == 15.0 and b.quality.planning_time.median == 20.0
    assert a.statuses == {"success": 4, "no_plan": 1, "timeout": 0, "crash": 0, "rejected": 0}
    assert b.success_ci == wilson_interval(3, 4)


def test_bench_plan_table_uses_the_same_summary():
    recs = [
        {"source": "set.txt#0", "set": "set.txt", "method": "relopush-b", "seed": 0, "status": "success"}
        | {"planning_time": 1.0, "pushing_length": 2.0, "path_length": 5.0},
        {"source": "set.txt#1", "set": "set.txt", "method": "relopush-b", "seed": 0, "status": "success"}
        | {"planning_time": 3.0, "pushing_length": 4.0, "path_length": 7.0},
        {"source": "set.txt#2", "set": "set.txt", "method": "relopush-b", "seed": 0, "status": "timeout"},
    ]
    (row,) = bench_plan_summarise(recs)
    assert (row.set_name, row.runs, row.successes, row.median_time, row.iqr_time) == ("set.txt", 3, 2, 2.0, (1.5, 2.5))
    assert (row.mean_push, row.mean_path) == (3.0, 6.0)


# ---------------------------------------------------------------- the command
def test_report_writes_tables_csv_plots_and_logs(bench_dir):
    result = run_cli("report", bench_dir)
    assert result.exit_code == 0, result.output
    assert "relopush-boss" in result.stdout and "wrote" in result.stdout
    for name in ("report.md", "summary.csv", "comparison.png", "comparison_common.png"):
        assert (bench_dir / name).is_file(), name
    assert (bench_dir / "comparison.png").read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in (bench_dir / "ompl").iterdir()) == [f"boss-m{m}-v1.log" for m in (12, 4, 8)]

    records = paper_like_records()
    rows = list(csv.DictReader((bench_dir / "summary.csv").open()))
    assert len(rows) == 9
    for row in rows:
        mine = [r for r in records if r["scenario"] == row["scenario"] and r["method"] == row["method"]]
        ok = [r for r in mine if r["status"] == "success"]
        assert int(row["runs"]) == len(mine) and int(row["successes"]) == len(ok)
        assert int(row["timeout"]) == sum(r["status"] == "timeout" for r in mine)
        if ok:
            assert float(row["pushing_length_mean_m"]) == pytest.approx(np.mean([r["pushing_length"] for r in ok]))
            assert float(row["planning_time_median_s"]) == pytest.approx(np.median([r["planning_time"] for r in ok]))
        else:
            assert row["pushing_length_mean_m"] == "" and row["planning_time_median_s"] == ""
        lo, hi = wilson_interval(len(ok), len(mine))
        assert float(row["success_ci95_low"]) == pytest.approx(lo) and float(row["success_ci95_high"]) == pytest.approx(
            hi
        )
    zero = next(r for r in rows if r["scenario"] == "boss-m12-v1" and r["method"] == "plrs-push")
    assert zero["successes"] == "0" and zero["common_successes"] == "0"

    md = (bench_dir / "report.md").read_text()
    for m in (4, 8, 12):
        assert f"## Scenario `boss-m{m}-v1` (m = {m})" in md
    assert "## Overall" in md and "common successes" in md and "bench-host" in md and "relotamp: 0.1.0" in md
    assert "`relotamp bench boss-m4-v1 --budget 60 --out " in md  # the command, from config.json
    assert "(Empty because plrs-push solved no instance.)" in md

    again = run_cli("report", bench_dir)  # its own outputs are replaced
    assert again.exit_code == 0, again.output


def test_report_never_overwrites_a_users_file(bench_dir):
    (bench_dir / "summary.csv").write_text("my own notes\n")
    result = run_cli("report", bench_dir)
    assert result.exit_code == 2
    assert "summary.csv exists and was not written by `relotamp report`" in result.stderr
    assert (bench_dir / "summary.csv").read_text() == "my own notes\n"
    assert not (bench_dir / "report.md").exists()  # nothing written when refusing


def test_report_out_dir_and_no_plots(bench_dir, tmp_path):
    """The old spelling --out still works, with a deprecation warning (--out-dir is new)."""
    out = tmp_path / "elsewhere"
    result = run_cli("report", bench_dir, "--out", out, "--no-plots")
    assert result.exit_code == 0, result.output
    assert "--out is deprecated and will be removed; use --out-dir" in result.stderr
    assert (out / "report.md").is_file() and (out / "ompl" / "boss-m4-v1.log").is_file()
    assert not list(out.glob("*.png")) and not (bench_dir / "report.md").exists()


@pytest.mark.parametrize(
    "setup, message",
    [("missing", "no such directory"), ("no-ledger", "no ledger.jsonl"), ("empty", "no benchmark records")],
)
def test_report_errors_exit_2(tmp_path, setup, message):
    d = tmp_path / "b"
    if setup != "missing":
        d.mkdir()
    if setup == "empty":
        (d / "ledger.jsonl").write_text("\n")
    result = run_cli("report", d)
    assert result.exit_code == 2 and message in result.stderr and "Traceback" not in result.output


def test_report_survives_a_truncated_ledger(bench_dir):
    with (bench_dir / "ledger.jsonl").open("a") as fh:
        fh.write('{"format": "relotamp-bench-record/1", "sce')
    result = run_cli("report", bench_dir, "--no-plots")
    assert result.exit_code == 0 and "truncated last line" in result.stderr
    assert "truncated line 55 skipped" in (bench_dir / "report.md").read_text()


# ---------------------------------------------------------------- OMPL benchmark logs
def test_ompl_logs_load_with_ompl_benchmark_statistics(bench_dir, tmp_path):
    """OMPL's own parser (vendored from OMPL 2.0.1) builds the Planner Arena database."""
    assert run_cli("report", bench_dir, "--no-plots").exit_code == 0
    db = tmp_path / "bench.db"
    logs = sorted(str(p) for p in (bench_dir / "ompl").glob("*.log"))
    proc = subprocess.run([sys.executable, str(OMPL_STATS), *logs, "-d", str(db)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    records = paper_like_records()
    with sqlite3.connect(db) as conn:
        exps = dict(conn.execute("SELECT name, n_objects FROM experiments").fetchall())
        assert exps == {"boss-m4-v1": 4, "boss-m8-v1": 8, "boss-m12-v1": 12}
        host, timelimit, version = conn.execute("SELECT hostname, timelimit, version FROM experiments").fetchone()
        assert (host, timelimit, version) == ("bench-host", 60.0, "relotamp 0.1.0")
        assert conn.execute("SELECT count(*) FROM runs").fetchone()[0] == len(records)
        enums = [d for (d,) in conn.execute("SELECT description FROM enums WHERE name='status' ORDER BY value")]
        assert enums == ["success", "no_plan", "timeout", "crash", "rejected"]
        query = """SELECT e.name, p.name, r.instance, r.solved, r.status, r.pushing_length, r.path_length,
                   r.time, r.prerelocations, r.search_dfs_nodes FROM runs r
                   JOIN experiments e ON r.experimentid = e.id JOIN plannerConfigs p ON r.plannerid = p.id"""
        got = {(e, p, i): rest for e, p, i, *rest in conn.execute(query)}
        # the views Planner Arena uses are computed from `solved` and `time`
        assert conn.execute("SELECT count(*) FROM bestPlannerConfigs").fetchone()[0] == 3
    for r in records:
        solved, status, push, path, time, prerel, nodes = got[(r["scenario"], r["method"], r["instance"])]
        assert solved == (r["status"] == "success") and enums[status] == r["status"]
        assert push == r["pushing_length"] and path == r["path_length"]  # None (NULL) unless success
        assert time == pytest.approx(r["planning_time"] if r["planning_time"] is not None else r["wall_time"])
        assert prerel == r["n_prerelocations"] and nodes == r["search"]["dfs_nodes"]


def test_ompl_log_keeps_names_and_blocks_parseable(tmp_path):
    """A scenario path with spaces and a setup line that looks like the block terminator."""
    recs = [record("my tasks/room A", 0, "relopush-b", "success") | {"runner": "|>>> odd"}]
    text = ompl_log_text("my tasks/room A", recs, n_objects=4)
    log = tmp_path / "x.log"
    log.write_text(text)
    db = tmp_path / "x.db"
    proc = subprocess.run(
        [sys.executable, str(OMPL_STATS), str(log), "-d", str(db)], capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 0, proc.stderr
    with sqlite3.connect(db) as conn:
        name, scenario, setup = conn.execute("SELECT name, scenario, setup FROM experiments").fetchone()
    assert name == "room_A" and scenario == "my tasks/room A" and " |>>> odd" in setup


def test_plots_with_scenarios_of_equal_m_and_unknown_m(tmp_path):
    """Same m twice (or m missing): one labelled slot per scenario instead of an m axis."""
    from relotamp.bench.plots import _x_positions, comparison_figure

    recs = [record("boss-m8-v1", i, "relopush-b", "success", n_objects=8, push=5.0 + i) for i in range(3)]
    recs += [record("relopush-8o", 0, "relopush-b", "success", n_objects=8)]  # one success: no sd bar
    recs += [record("relopush-8o", 0, "relopush", "crash", n_objects=8)]  # zero successes: no point
    recs += [{k: v for k, v in record("folder", 0, "relopush", "success").items() if k != "n_objects"}]
    scenarios = summarise(recs)
    xs, labels, xlabel = _x_positions(scenarios)
    assert xs == [0.0, 1.0, 2.0] and xlabel == "scenario"
    assert labels == ["boss-m8-v1\n(m = 8)", "relopush-8o\n(m = 8)", "folder"]
    out = comparison_figure(scenarios, tmp_path / "c.png")
    assert out.read_bytes().startswith(b"\x89PNG") and b"relotamp report" in out.read_bytes()[:4096]


def test_stale_logs_of_our_own_are_removed_but_a_users_are_kept(bench_dir):
    ompl = bench_dir / "ompl"
    ompl.mkdir()
    (ompl / "gone-scenario.log").write_text("relotamp version 0.0.1\nExperiment gone-scenario\n")
    (ompl / "mine.log").write_text("OMPL version 1.6.0\nExperiment mine\n")
    assert run_cli("report", bench_dir, "--no-plots").exit_code == 0
    assert not (ompl / "gone-scenario.log").exists() and (ompl / "mine.log").is_file()


def test_scenarios_whose_names_clean_up_alike_get_distinct_logs(tmp_path):
    write_ledger(tmp_path, [record("room A", 0, "relopush", "success"), record("room_A", 0, "relopush", "no_plan")])
    assert run_cli("report", tmp_path, "--no-plots").exit_code == 0
    logs = sorted((tmp_path / "ompl").glob("*.log"))
    assert [p.name for p in logs] == ["room_A-2.log", "room_A.log"]
    db = tmp_path / "x.db"
    subprocess.run([sys.executable, str(OMPL_STATS), *map(str, logs), "-d", str(db)], check=True, capture_output=True)
    with sqlite3.connect(db) as conn:
        rows = sorted(
            conn.execute("SELECT e.name, e.scenario, r.solved FROM runs r JOIN experiments e ON r.experimentid = e.id")
        )
    assert rows == [("room_A", "room A", 1), ("room_A-2", "room_A", 0)]


def test_a_partial_ledger_is_marked_in_the_report(bench_dir):
    """config.json says the benchmark selected 90 runs; the ledger holds 54: the report's
    title and the command say the report is partial, and how to complete it."""
    config = json.loads((bench_dir / "config.json").read_text())
    config["invocations"][0]["runs"] = 90
    (bench_dir / "config.json").write_text(json.dumps(config))
    result = run_cli("report", bench_dir, "--no-plots")
    assert result.exit_code == 0, result.output
    md = (bench_dir / "report.md").read_text()
    assert "# Benchmark report (partial: 54 of 90 runs)" in md and "rerun the same `relotamp bench`" in md
    assert "partial: 54 of 90 planned runs" in result.stderr


def test_a_complete_ledger_is_not_marked_partial(bench_dir):
    result = run_cli("report", bench_dir, "--no-plots")
    assert result.exit_code == 0 and "partial" not in (bench_dir / "report.md").read_text()
    assert "partial" not in result.output


def test_report_out_dir_new_spelling(bench_dir, tmp_path):
    out = tmp_path / "elsewhere"
    result = run_cli("report", bench_dir, "--out-dir", out, "--no-plots")
    assert result.exit_code == 0, result.output
    assert (out / "report.md").is_file() and "deprecated" not in result.output
