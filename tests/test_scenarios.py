"""Benchmark scenarios: reproducible generation, bounds, checks, resolution, the loader and the CLI."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import clearances_ok
from typer.testing import CliRunner

from relotamp.bench import planning
from relotamp.bench.scenarios import (
    DATA_DIR,
    PERTURBATION,
    REFERENCE_DIR,
    list_scenarios,
    perturbation,
    perturbed_task,
    resolve_scenario,
    scenario_names,
    scenario_seed,
    sources_for,
)
from relotamp.cli.main import app
from relotamp.errors import InputError, TaskFileError
from relotamp.task.checks import task_issues
from relotamp.task.loader import load_task
from relotamp.task.model import Task

GENERATED = [f"boss-m{m}-v1" for m in range(9, 14)]
BOSS_FILE = REFERENCE_DIR / "boss_instances" / "ReloPush-BOSS_8_objects.txt"
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "three_blocks.yaml"

# Recorded once from the generator (numpy PCG64 streams are stable across versions).
PINNED = {
    ("boss-m10-v1", 3, "objects", 0): (1.1436601389035053, 2.5551545214333924, 0.045521301142192994),
    ("boss-m10-v1", 3, "goals", 9): (0.5368018890639716, 1.7955303718928377, 0.004093596282683909),
    ("boss-m13-v1", 99, "objects", 12): (1.9884480680209167, 4.406025422281614, -0.03303186860092538),
    ("boss-m13-v1", 99, "goals", 0): (0.6413190340040995, 3.005245766999018, 0.852720347217564),
}
SEEDS = {
    "boss-m9-v1": 820187548,
    "boss-m10-v1": 1282148077,
    "boss-m11-v1": 3435133399,
    "boss-m12-v1": 1016405116,
    "boss-m13-v1": 1353094529,
}


def poses(task: Task) -> np.ndarray:
    return np.array([o.pose.as_tuple() for o in task.objects] + [g.pose.as_tuple() for g in task.goals])


def test_registry_lists_the_named_scenarios():
    names = [s.name for s in list_scenarios()]
    assert names[:6] == [f"boss-m{m}-v1" for m in range(8, 14)]
    assert {"relopush-2o", "relopush-3o", "relopush-4o", "relopush-5o", "relopush-6o", "relopush-8o"} <= set(names)
    for s in list_scenarios():
        assert s.n_instances == 100
        if s.name.startswith("boss-m"):
            assert s.n_objects == int(s.name.split("-")[1][1:])
            assert len(s.nominal().objects) == s.n_objects


def test_seeds_are_a_stable_hash_of_the_name():
    assert {n: scenario_seed(n) for n in GENERATED} == SEEDS
    assert scenario_seed("boss-m10-v1") == int(hashlib.sha256(b"boss-m10-v1").hexdigest()[:8], 16)


def test_pinned_poses_in_this_process():
    for (name, index, kind, k), expected in PINNED.items():
        task = resolve_scenario(name).task(index)
        assert getattr(task, kind)[k].pose.as_tuple() == expected


def test_pinned_poses_in_a_fresh_process():
    code = (
        "import json; from relotamp.bench.scenarios import resolve_scenario as r; "
        f"keys = {json.dumps([list(k) for k in PINNED])}; "
        "print(json.dumps([getattr(r(n).task(i), kind)[k].pose.as_tuple() for n, i, kind, k in keys]))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert [tuple(p) for p in json.loads(run.stdout)] == list(PINNED.values())


def test_same_instance_twice_is_identical_and_indices_differ():
    s = resolve_scenario("boss-m11-v1")
    assert s.task(7) == s.task(7)
    assert s.task(7).model_dump() == resolve_scenario("scenario:boss-m11-v1").task(7).model_dump()
    assert s.task(7).name == "boss-m11-v1#7"
    assert not np.allclose(poses(s.task(7)), poses(s.task(8)))


@pytest.mark.parametrize("name", GENERATED)
def test_every_instance_is_valid_and_within_the_bounds(name):
    s = resolve_scenario(name)
    nominal = s.nominal()
    assert not task_issues(nominal)
    tasks = [s.task(i) for i in range(s.n_instances)]  # task() itself re-draws until the checks pass
    for i, task in enumerate(tasks):
        # the design's margins: a 0.2 m clear gap between blocks (and between goals), 0.05 m to the walls
        assert clearances_ok(task, gap=0.2, wall=0.05), f"{name}#{i}"
        if i % 10 == 0:
            assert task_issues(task) == [], f"{name}#{i}"
    offsets = np.array([poses(t) - poses(nominal) for t in tasks])
    assert np.all(np.abs(offsets) <= PERTURBATION + 1e-12)
    # every object and goal is really perturbed, over the whole range
    assert np.all(np.abs(offsets).max(axis=0) > 0.9 * PERTURBATION)
    assert len({tuple(o.ravel()) for o in offsets}) == s.n_instances


def test_instance_uses_the_documented_stream():
    s = resolve_scenario("boss-m9-v1")
    rng = np.random.default_rng([SEEDS["boss-m9-v1"], 5])
    expected = rng.uniform(-1.0, 1.0, size=(18, 3)) * np.array([0.05, 0.05, 0.1])
    assert np.allclose(poses(s.task(5)) - poses(s.nominal()), expected, atol=1e-12)


def test_a_failing_draw_is_redrawn_from_the_next_substream():
    # two blocks 0.16 m apart: many draws overlap them
    tight = Task.model_validate(
        {
            "objects": [{"name": "a", "pose": [1.0, 2.0, 0.0]}, {"name": "b", "pose": [1.16, 2.0, 0.0]}],
            "goals": [{"name": "a", "pose": [1.0, 3.0, 0.0]}, {"name": "b", "pose": [2.0, 3.0, 0.0]}],
        }
    )
    seed = scenario_seed("tight")
    redrawn = 0
    for index in range(20):
        task = perturbed_task("tight", tight, index)
        attempt = 0
        while task_issues(with_poses(tight, poses(tight) + perturbation(seed, index, attempt, 2))):
            attempt += 1
        assert np.allclose(poses(task), poses(tight) + perturbation(seed, index, attempt, 2), atol=1e-12)
        assert task_issues(task) == []
        redrawn += attempt > 0
    assert redrawn > 0


def with_poses(task: Task, rows: np.ndarray) -> Task:
    """`task` with its objects' then goals' poses replaced by `rows` (x, y, theta)."""
    doc = task.model_dump(mode="json")
    for item, (x, y, th) in zip(doc["objects"] + doc["goals"], rows.tolist(), strict=True):
        item["pose"] = [x, y, th]
    return Task.model_validate(doc)


def test_boss_m8_is_the_papers_file():
    from relotamp_relopush_format.parser import parse_line, read_lines

    assert hashlib.sha256(BOSS_FILE.read_bytes()).hexdigest().startswith("a3e5628e0350e820")
    s = resolve_scenario("boss-m8-v1")
    lines = read_lines(BOSS_FILE)
    assert len(lines) == s.n_instances == 100
    tasks = [s.task(i) for i in range(100)]  # checked by the loader
    for i, (line, task) in enumerate(zip(lines, tasks, strict=True)):
        doc = parse_line(line)
        expected = [o["pose"] for o in doc["objects"]] + [g["pose"] for g in doc["goals"]]
        assert np.array_equal(poses(task), np.array(expected)), i
        assert clearances_ok(task, gap=0.2, wall=0.05), i
    assert s.source(3) == "scenario:boss-m8-v1#3"
    # the drawn nominal is the instances' centre
    mean = np.mean([poses(t) for t in tasks], axis=0)
    assert np.all(np.abs(mean - poses(s.nominal())) < 0.03)
    assert not task_issues(s.nominal())


def test_bundled_reference_data_carries_its_licences():
    for folder in ("boss_instances", "relopush_testdata"):
        files = {p.name for p in (REFERENCE_DIR / folder).iterdir()}
        assert "README.md" in files
        assert any(f.startswith("LICENSE") for f in files)
    assert all((DATA_DIR / f"boss-m{m}-v1.yaml").is_file() for m in range(8, 14))


def test_relopush_scenarios_and_the_invalid_2o_set():
    s4 = resolve_scenario("relopush-4o")
    assert (s4.n_objects, s4.n_instances) == (4, 100)
    assert s4.task(2).name == "relopush-4o#2"
    s2 = resolve_scenario("relopush-2o")
    with pytest.raises(TaskFileError, match="outside"):
        s2.task(0)


def test_resolve_a_relopush_file_a_folder_and_a_task_file(tmp_path):
    lines = (REFERENCE_DIR / "relopush_testdata" / "data_3o_2.txt").read_text().splitlines()[:2]
    txt = tmp_path / "two.txt"
    txt.write_text("\n".join(lines))
    s = resolve_scenario(str(txt))
    assert (s.n_objects, s.n_instances) == (3, 2)
    assert s.source(1) == f"{txt}#1"
    assert s.task(1) == load_task(f"{txt}#1")

    folder = tmp_path / "tasks"
    folder.mkdir()
    for name in ("b.yaml", "a.yaml"):
        (folder / name).write_text(EXAMPLE.read_text())
    (folder / "notes.md").write_text("not a task")
    f = resolve_scenario(str(folder))
    assert (f.n_objects, f.n_instances) == (3, 2)
    assert f.source(0) == str(folder / "a.yaml")
    assert f.task(1) == load_task(folder / "b.yaml")

    one = resolve_scenario(str(EXAMPLE))
    assert (one.n_instances, one.source(0)) == (1, str(EXAMPLE))

    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="no task files"):
        resolve_scenario(str(empty))


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(InputError) as info:
        resolve_scenario("boss-m99-v1")
    message = str(info.value)
    assert "boss-m99-v1" in message
    assert all(n in message for n in scenario_names())


def test_out_of_range_instance_is_an_input_error():
    s = resolve_scenario("boss-m10-v1")
    with pytest.raises(InputError, match="0 to 99"):
        s.task(100)
    with pytest.raises(InputError):
        s.source(-1)


def test_sources_for_delegates_to_the_scenarios():
    assert planning.sources_for("boss-m10-v1", range(98, 103)) == [
        "scenario:boss-m10-v1#98",
        "scenario:boss-m10-v1#99",
    ]
    data = REFERENCE_DIR / "relopush_testdata" / "data_4o.txt"
    assert (
        planning.sources_for(str(data), range(0, 2))
        == sources_for(str(data), range(0, 2))
        == [
            f"{data}#0",
            f"{data}#1",
        ]
    )
    with pytest.raises(InputError, match="unknown scenario"):
        planning.sources_for("no/such/dir", range(1))


def test_the_scenario_prefix_loads_through_load_task():
    task = load_task("scenario:boss-m12-v1#4")
    assert task.model_dump() == resolve_scenario("boss-m12-v1").task(4).model_dump()
    with pytest.raises(InputError, match="holds 100 tasks"):
        load_task("scenario:boss-m12-v1")
    with pytest.raises(InputError, match="no task loader claims the prefix 'nosuch:'"):
        load_task("nosuch:thing#1")


runner = CliRunner()


def test_cli_validate_and_list():
    result = runner.invoke(app, ["validate", "scenario:boss-m10-v1#3"])
    assert result.exit_code == 0, result.output
    assert "boss-m10-v1#3" in result.output
    bad = runner.invoke(app, ["validate", "scenario:boss-m10-v1#100"])
    assert bad.exit_code == 2
    assert "entry 100 does not exist" in bad.output
    unknown = runner.invoke(app, ["validate", "scenario:nope#1"])
    assert unknown.exit_code == 2
    assert "unknown scenario 'nope'" in unknown.output
    listed = runner.invoke(app, ["scenarios"])
    assert listed.exit_code == 0, listed.output
    assert all(n in listed.output for n in scenario_names())


def test_cli_draw(tmp_path):
    png = tmp_path / "m9.png"
    result = runner.invoke(app, ["scenarios", "draw", "boss-m9-v1", "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = runner.invoke(app, ["scenarios", "draw", "boss-m9-v1", "-o", str(png)])
    assert again.exit_code == 2
    assert "exists" in again.output
    unknown = runner.invoke(app, ["scenarios", "draw", "nope", "-o", str(tmp_path / "x.png")])
    assert unknown.exit_code == 2
    assert "unknown scenario" in unknown.output


def test_cli_export_writes_task_files_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "export"
    result = runner.invoke(app, ["scenarios", "export", "boss-m10-v1", "-o", str(out), "--instances", "2:5"])
    assert result.exit_code == 0, result.output
    files = sorted(p.name for p in out.iterdir())
    assert files == ["boss-m10-v1_002.yaml", "boss-m10-v1_003.yaml", "boss-m10-v1_004.yaml"]
    s = resolve_scenario("boss-m10-v1")
    for i in (2, 3, 4):
        assert np.array_equal(poses(load_task(out / f"boss-m10-v1_{i:03d}.yaml")), poses(s.task(i)))
    before = (out / "boss-m10-v1_003.yaml").read_text()
    refused = runner.invoke(app, ["scenarios", "export", "boss-m10-v1", "-o", str(out), "--instances", "3"])
    assert refused.exit_code == 2
    assert "--force" in refused.output
    assert (out / "boss-m10-v1_003.yaml").read_text() == before
    forced = runner.invoke(app, ["scenarios", "export", "boss-m10-v1", "-o", str(out), "--instances", "3", "--force"])
    assert forced.exit_code == 0, forced.output
    invalid = runner.invoke(app, ["scenarios", "export", "relopush-2o", "-o", str(tmp_path / "r2"), "--instances", "0"])
    assert invalid.exit_code == 2
    assert "skipped invalid instance" in invalid.output


def test_setuptools_ships_every_scenario_data_file():
    import tomllib

    root = Path(__file__).resolve().parents[1]
    patterns = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    bench = DATA_DIR.parent
    shipped = {p for pattern in patterns.get("relotamp.bench", []) for p in bench.glob(pattern) if p.is_file()}
    present = {p for p in DATA_DIR.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    assert present and present <= shipped, sorted(str(p) for p in present - shipped)
