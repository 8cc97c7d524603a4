"""`relotamp bench`: hard kills, crash isolation, the ledger and resume, Ray vs local, Ctrl-C.

Misbehaving planners come from a throw-away plugin module that every worker process loads
through `RELOTAMP_EXTRA_PLUGINS` (environment variables reach the workers).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest
from cli_helpers import run_cli
from conftest import REPO, SHARED_REFERENCE

from relotamp.bench.ledger import Ledger, LedgerWarning
from relotamp.bench.worker import RECORD_FORMAT
from relotamp.errors import InputError
from relotamp.interfaces.bench_runner import RunSpec
from relotamp.plugin_manager import default_registry, reset_default_plugins

TASKS = SHARED_REFERENCE / "relopush_testdata" / "data_3o_2.txt"
pytestmark = pytest.mark.skipif(not TASKS.is_file(), reason=f"shared reference data not found at {TASKS}")

BAD_PLUGIN = """
import os, signal, subprocess, time
from relotamp.hookspecs import hookimpl
from relotamp.interfaces.sequencer import Sequencer
from relotamp.interfaces.method import MethodPreset

class Hang(Sequencer):
    def run(self, ctx):
        child = subprocess.Popen(["sleep", "1000"])  # something the worker started
        with open(os.environ["BENCH_TEST_PIDS"], "w") as fh:
            fh.write(f"{os.getpid()} {child.pid}")
        time.sleep(1000)

class Segv(Sequencer):
    def run(self, ctx):
        os.kill(os.getpid(), signal.SIGSEGV)

class Exit3(Sequencer):
    def run(self, ctx):
        os._exit(3)

class Raise(Sequencer):
    def run(self, ctx):
        raise RuntimeError("boom in a plugin")

KINDS = {"test-hang": Hang, "test-segv": Segv, "test-exit": Exit3, "test-raise": Raise}

@hookimpl
def relotamp_register_sequencers(registry):
    for name, cls in KINDS.items():
        registry.add(name, cls)

@hookimpl
def relotamp_register_methods(registry):
    for name in KINDS:
        preset = MethodPreset(name=name, version=1, sequencer=name, optimizer=None, clearing=None)
        registry.add(name, preset.as_factory())
"""


@pytest.fixture
def bad_plugins(tmp_path, monkeypatch):
    """The misbehaving methods, in this process and in every worker."""
    (tmp_path / "bench_bad_plugin.py").write_text(textwrap.dedent(BAD_PLUGIN))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("RELOTAMP_EXTRA_PLUGINS", "bench_bad_plugin")
    monkeypatch.setenv("BENCH_TEST_PIDS", str(tmp_path / "pids.txt"))
    reset_default_plugins()
    yield tmp_path / "pids.txt"
    reset_default_plugins()
    sys.modules.pop("bench_bad_plugin", None)


def _spec(method: str, instance: int = 0, budget: float = 20.0) -> RunSpec:
    return RunSpec(str(TASKS), instance, method, 0, budget, task_source=f"{TASKS}#{instance}")


def _runner(name: str, **options):
    return default_registry().create("bench_runner", name, **options)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie of the grandchild (re-parented to init) counts as gone
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def _gone(pids: list[int], within: float = 2.0) -> bool:
    end = time.monotonic() + within
    while time.monotonic() < end:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


def _read_pids(path: Path) -> list[int]:
    return [int(p) for p in path.read_text().split()]


def test_a_hanging_plugin_is_killed_at_budget_plus_grace(bad_plugins):
    [record] = list(_runner("local", jobs=1, grace=3.0).run([_spec("test-hang", budget=0.5)]))
    assert record["status"] == "timeout" and "budget + grace = 3.5 s" in record["message"]
    assert 3.5 <= record["wall_time"] < 6.0
    assert record["planning_time"] is not None and 0 < record["planning_time"] < record["wall_time"]
    assert record["n_objects"] == 3 and record["runner"] == "local" and record["format"] == RECORD_FORMAT
    # the worker and the process it started are both gone (SIGKILL to the process group)
    assert _gone(_read_pids(bad_plugins))


def test_one_crashing_run_never_stops_the_others(bad_plugins):
    specs = [_spec("test-segv"), _spec("test-exit"), _spec("test-raise"), _spec("relopush-b")]
    records = {r["method"]: r for r in _runner("local", jobs=2, grace=15.0).run(specs)}
    assert set(records) == {"test-segv", "test-exit", "test-raise", "relopush-b"}
    assert records["test-segv"]["status"] == "crash" and "SIGSEGV" in records["test-segv"]["message"]
    assert records["test-exit"]["status"] == "crash" and records["test-exit"]["exit_code"] == 3
    assert "exited with code 3" in records["test-exit"]["message"]
    raised = records["test-raise"]
    assert raised["status"] == "crash" and raised["message"].endswith("failed in run(): RuntimeError: boom in a plugin")
    assert raised["message"].startswith("sequencer 'test-raise' (plugin ")  # the component is named
    assert raised["n_objects"] == 3 and "boom" in raised["traceback"]
    ok = records["relopush-b"]
    assert ok["status"] == "success" and ok["pushing_length"] > 0 and ok["n_actions"] > 0
    assert ok["versions"]["plugins"]["relotamp"] == ok["versions"]["relotamp"]


def _bench(out: Path, *extra: str):
    return run_cli(
        "bench", "--scenarios", str(TASKS), "--methods", "relopush-b", "--instances", "0:1",
        "--budget", "20", "--jobs", "1", "--out", str(out), *extra,
    )  # fmt: skip


def test_rerun_resumes_and_writes_nothing_new(tmp_path):
    out = tmp_path / "bench"
    first = _bench(out)
    assert first.exit_code == 0, first.output
    assert "relotamp report" in first.output and "1/1" in first.output
    ledger = (out / "ledger.jsonl").read_bytes()
    [record] = [json.loads(line) for line in ledger.splitlines()]
    assert record["key"] == f"{TASKS}|0|relopush-b|0" and record["status"] == "success"
    t0 = time.monotonic()
    second = _bench(out)
    assert second.exit_code == 0 and "resumed: 1 of 1 runs already in the ledger" in second.output
    assert time.monotonic() - t0 < 5.0
    assert (out / "ledger.jsonl").read_bytes() == ledger
    config = json.loads((out / "config.json").read_text())
    assert [c["to_run"] for c in config["invocations"]] == [1, 0]
    other_budget = run_cli("bench", "--scenarios", str(TASKS), "--methods", "relopush-b", "--instances", "0:1",
                           "--budget", "5", "--out", str(out))  # fmt: skip
    assert other_budget.exit_code == 2 and "another budget" in other_budget.output
    # a record of an older version of the preset is not resumed into a newer one
    lines = ledger.decode().splitlines()
    older = json.loads(lines[0]) | {"method_id": "relopush-b-v0"}
    (out / "ledger.jsonl").write_text(json.dumps(older) + "\n")
    other_version = _bench(out)
    assert other_version.exit_code == 2 and "relopush-b-v0" in other_version.output
    assert "relopush-b-v1" in other_version.output


def test_bad_methods_and_scenarios_are_refused_before_anything_runs(tmp_path):
    result = run_cli("bench", "--scenarios", str(TASKS), "--methods", "relopush-b,nosuch", "--out", str(tmp_path / "o"))
    assert result.exit_code == 2 and "nosuch" in result.output and "relopush-boss" in result.output
    result = run_cli("bench", "--scenarios", "no-such-scenario", "--out", str(tmp_path / "o"))
    assert result.exit_code == 2 and "unknown scenario" in result.output
    assert not (tmp_path / "o").exists()


def _record(key: str) -> dict:
    return {"format": RECORD_FORMAT, "key": key, "scenario": "s", "instance": 0, "method": "m", "seed": 0,
            "budget": 1.0, "status": "success"}  # fmt: skip


def test_a_truncated_last_line_is_moved_aside_and_the_ledger_stays_appendable(tmp_path):
    path = tmp_path / "ledger.jsonl"
    good = json.dumps(_record("a")) + "\n"
    path.write_text(good + json.dumps(_record("b"))[:37])
    with pytest.warns(LedgerWarning, match="cut short"), Ledger(tmp_path) as ledger:
        assert set(ledger.state.budgets) == {"a"} and ledger.state.repaired
        ledger.append(_record("c"))
    assert [json.loads(line)["key"] for line in path.read_text().splitlines()] == ["a", "c"]
    assert (tmp_path / "ledger.jsonl.partial").read_text().startswith('{"format"')
    # a complete record that only lacks its newline is kept
    path.write_text(good + json.dumps(_record("d")))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with Ledger(tmp_path) as ledger:
            assert set(ledger.state.budgets) == {"a", "d"}


def test_a_ledger_that_is_not_ours_or_is_in_use_is_refused(tmp_path):
    (tmp_path / "ledger.jsonl").write_text("hello\n" + json.dumps(_record("a")) + "\n")
    with pytest.raises(InputError, match=r"ledger.jsonl:1: not a JSON record"):
        Ledger(tmp_path).open()
    (tmp_path / "ledger.jsonl").unlink()
    with Ledger(tmp_path), pytest.raises(InputError, match=r"another `relotamp bench` \(pid \d+\)"):
        Ledger(tmp_path).open()


def _comparable(record: dict) -> dict:
    drop = {"planning_time", "cpu_time", "wall_time", "started", "finished", "runner", "machine"}
    out = {k: v for k, v in record.items() if k not in drop}
    out["search"] = {k: v for k, v in (record["search"] or {}).items() if not k.endswith("_time")}
    for key in ("phases", "optimizers"):  # per phase and per optimiser: the counts, not the times
        if key in out["search"]:
            out["search"][key] = {
                n: {f: v for f, v in d.items() if "_time" not in f} for n, d in out["search"][key].items()
            }
    out["optimizer"] = {k: v for k, v in (record["optimizer"] or {}).items() if not k.endswith("_ms")}
    return out


def test_the_ray_runner_gives_the_same_records_as_the_local_runner():
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'relotamp[ray]')")
    specs = [_spec("relopush-b", instance=1)]
    local = list(_runner("local", jobs=1, grace=15.0).run(specs))
    remote = list(_runner("ray", jobs=1, grace=15.0).run(specs))
    assert [r["runner"] for r in remote] == ["ray"] and remote[0]["status"] == "success"
    assert [_comparable(r) for r in remote] == [_comparable(r) for r in local]
    assert set(remote[0]) == set(local[0])


def _start_bench(out: Path, grace: str) -> subprocess.Popen:
    code = "import sys; from relotamp.cli.main import app; sys.argv[0] = 'relotamp'; app()"
    args = ["bench", "--scenarios", str(TASKS), "--methods", "relopush-b,test-hang", "--instances", "0:1",
            "--budget", "1", "--grace", grace, "--jobs", "1", "--out", str(out)]  # fmt: skip
    return subprocess.Popen(
        [sys.executable, "-c", code, *args], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def test_ctrl_c_kills_the_workers_and_a_rerun_completes(bad_plugins, tmp_path):
    out = tmp_path / "bench"
    proc = _start_bench(out, grace="120")
    try:
        end = time.monotonic() + 40
        while not bad_plugins.exists() and time.monotonic() < end and proc.poll() is None:
            time.sleep(0.1)
        assert bad_plugins.exists(), "the hanging run never started"
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=15)
    finally:
        proc.kill()
    assert proc.returncode == 130, output
    assert "interrupted" in output and "1 records" in output and "rerun" in output
    assert _gone(_read_pids(bad_plugins))
    lines = (out / "ledger.jsonl").read_text().splitlines()
    assert [json.loads(line)["method"] for line in lines] == ["relopush-b"]
    rerun = _start_bench(out, grace="1")
    output, _ = rerun.communicate(timeout=40)
    assert rerun.returncode == 0, output
    assert "resumed: 1 of 2 runs already in the ledger" in output
    statuses = [json.loads(line)["status"] for line in (out / "ledger.jsonl").read_text().splitlines()]
    assert statuses[0] in ("success", "no_plan") and statuses[1] == "timeout"  # a 1 s budget may not suffice


def test_an_extra_plugin_that_fails_to_import_is_a_warning(monkeypatch):
    from relotamp.plugin_manager import PluginLoadWarning, load_plugins

    monkeypatch.setenv("RELOTAMP_EXTRA_PLUGINS", "no_such_module_for_relotamp")
    with pytest.warns(PluginLoadWarning, match="RELOTAMP_EXTRA_PLUGINS plugin 'no_such_module_for_relotamp'"):
        loaded = load_plugins()
    assert "local" in loaded.registry.names("bench_runner")


def test_optimizer_call_times_separate_memo_hits_from_solves():
    from relotamp.bench.worker import optimizer_call_times

    records = [
        {"wall_time": 0.040, "cpu_time": 0.030, "runs": [{"memoised": False}, {"memoised": True}]},
        {"wall_time": 0.001, "cpu_time": 0.001, "runs": [{"memoised": True}]},  # served by the memo
        {"wall_time": 0.020, "cpu_time": 0.010, "runs": [{"memoised": False}]},
        {"wall_time": 0.005},  # an optimiser without per-run records or CPU time
        {"wall_time": 0.002, "cpu_time": 0.002, "runs": []},  # nothing to optimise
    ]
    times = optimizer_call_times(records)
    assert times["calls"] == 5 and times["fresh_calls"] == 3
    assert times["median_wall_ms"] == pytest.approx(5.0)
    assert times["fresh_median_wall_ms"] == pytest.approx(20.0)
    assert times["fresh_median_cpu_ms"] == pytest.approx(20.0)
    assert optimizer_call_times([]) is None
