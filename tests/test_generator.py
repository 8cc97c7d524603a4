"""Generated rooms: valid and reproducible instances, the registered layouts-mM families, the CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import clearances_ok

from relotamp.bench import generate, layouts
from relotamp.bench.layouts import LayoutParams, base_layout
from relotamp.bench.scenarios import PERTURBATION, list_scenarios, resolve_scenario, scenario_seed, sources_for
from relotamp.errors import InputError
from relotamp.task.checks import task_issues
from relotamp.task.loader import load_task
from relotamp.task.model import Task

FAMILIES = ("layouts-m10", "layouts-m12", "layouts-m13")
# Recorded once from the generator: a change here changes the registered families (publish new names).
PINNED = {
    ("layouts-m12", 7, "objects", 0): (0.9302513507497491, 1.9499454535613558, -0.05474803652732934),
    ("layouts-m13", 99, "goals", 12): (2.406236886020373, 0.8173110138451821, -0.038542616379841334),
    ("layouts-m10", 42, "robot", 0): (2.1616, 0.4782, -1.6627),
}


def poses(task: Task) -> np.ndarray:
    return np.array([o.pose.as_tuple() for o in task.objects] + [g.pose.as_tuple() for g in task.goals])


def pinned_pose(task: Task, kind: str, k: int) -> tuple[float, float, float]:
    return task.robot.start.as_tuple() if kind == "robot" else getattr(task, kind)[k].pose.as_tuple()


def clear_gaps(task: Task, gap: float, wall: float) -> bool:
    """Blocks (and goals) at least `gap` apart and `wall` inside the room; the robot clear of both."""
    return clearances_ok(task, gap, wall, robot_gap=0.05)


def small(seed: int = 11, m: int = 10, k: int = 3, n: int = 2):
    return generate.generated_scenario(LayoutParams(m, k, n, seed), f"t-s{seed}")


def test_generated_instances_are_valid_and_reproducible_from_the_seed():
    s = small()
    first = [s.document(i) for i in range(s.n_instances)]
    base_layout.cache_clear()
    again = small()
    assert [again.document(i) for i in range(again.n_instances)] == first
    for i in range(s.n_instances):
        task = s.task(i)
        assert task_issues(task) == [], i
        assert clear_gaps(task, gap=0.2, wall=0.05), i
        assert task.name == f"t-s11#{i}"
        layout, p = s.layout_of(i)
        assert (layout, p) == divmod(i, 2)
        offsets = poses(task) - poses(s.nominal(layout))
        assert np.all(np.abs(offsets) <= PERTURBATION + 1e-12)
        assert task.robot.start == s.nominal(layout).robot.start  # the start is the layout's, not perturbed


def test_different_seeds_differ_and_layouts_do_not_depend_on_k_or_n():
    a, b = small(11), small(12)
    assert not np.allclose(poses(a.nominal(0)), poses(b.nominal(0)))
    assert not np.allclose(poses(a.task(0)), poses(b.task(0)))
    bigger = small(11, k=5, n=4)  # more layouts and perturbations only add instances
    assert bigger.nominal(2) == a.nominal(2)
    assert poses(bigger.task(4 * 2 + 1)).tolist() == poses(a.task(2 * 2 + 1)).tolist()


def test_a_layout_is_drawn_from_its_documented_stream():
    rng = np.random.default_rng([11, layouts.LAYOUT_STREAM, 1])
    doc = None
    while doc is None:  # base_layout's loop: restart until the points fit (and the checks pass)
        doc = layouts._draw(rng, 10)
    assert base_layout(11, 10, 1) == Task.model_validate({"name": "layout 1", **doc})


def test_registered_families_resolve_with_100_instances_of_20_layouts():
    names = [s.name for s in list_scenarios()]
    assert all(f in names for f in FAMILIES)
    for name in FAMILIES:
        s = resolve_scenario(name)
        assert (s.n_objects, s.n_instances, s.registered) == (int(name[len("layouts-m") :]), 100, True)
        assert s.layouts == LayoutParams(s.n_objects, 20, 5, scenario_seed(name))
        rooms = [s.nominal(layout) for layout in range(20)]
        assert len({poses(r).round(6).tobytes() for r in rooms}) == 20
        assert all(len(r.objects) == s.n_objects and task_issues(r) == [] for r in rooms)
        headings = np.array([r.robot.start.theta for r in rooms])
        assert np.ptp(headings) > math.pi  # starts face every way, not just +x
        assert len(set(np.floor((headings + math.pi) / (math.pi / 2)).astype(int) % 4)) == 4  # every quadrant
        for i in (0, 7, 99):
            task = s.task(i)
            assert task.name == f"{name}#{i}"
            assert np.all(np.abs(poses(task) - poses(rooms[i // 5])) <= PERTURBATION + 1e-12)
        with pytest.raises(InputError, match="layout 20 does not exist"):
            s.nominal(20)


@pytest.mark.parametrize("name", FAMILIES)
def test_every_family_instance_is_valid(name):
    s = resolve_scenario(name)
    for i in range(0, s.n_instances, 3):  # task() re-draws until the checks pass; a third re-checked here
        task = s.task(i)
        assert task_issues(task) == [] and clear_gaps(task, gap=0.2, wall=0.05), f"{name}#{i}"


def test_pinned_poses_in_a_fresh_process():
    code = (
        "import json\n"
        "from relotamp.bench.scenarios import resolve_scenario\n"
        "out = []\n"
        f"for name, i, kind, k in {list(PINNED)!r}:\n"
        "    t = resolve_scenario(name).task(i)\n"
        "    out.append(t.robot.start.as_tuple() if kind == 'robot' else getattr(t, kind)[k].pose.as_tuple())\n"
        "print(json.dumps(out))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert [tuple(p) for p in json.loads(run.stdout)] == list(PINNED.values())
    for (name, i, kind, k), expected in PINNED.items():
        assert pinned_pose(resolve_scenario(name).task(i), kind, k) == expected


def test_family_instances_load_as_scenario_sources():
    task = load_task("scenario:layouts-m12#7")
    assert task.name == "layouts-m12#7"
    assert task == resolve_scenario("layouts-m12").task(7)
    assert sources_for("layouts-m13", range(98, 102)) == ["scenario:layouts-m13#98", "scenario:layouts-m13#99"]


def test_bench_default_scenarios_stay_the_boss_rooms():
    from relotamp.cli.bench_suite_commands import _scenarios

    assert [s.name for s in _scenarios(None)] == [f"boss-m{m}-v1" for m in range(8, 14)]


def test_parameters_are_checked():
    for args, match in (
        ((0, 2, 2, 1), "--objects"),
        ((10, 0, 2, 1), "--layouts"),
        ((10, 2, 0, 1), "--perturbations"),
        ((10, 2, 2, -1), "--seed"),
    ):
        with pytest.raises(InputError, match=match):
            LayoutParams(*args)
    with pytest.raises(InputError, match="--name"):
        generate.generated_scenario(LayoutParams(3, 1, 1, 0), "a/b")


# --- the CLI --------------------------------------------------------------------------------


def test_cli_generate_writes_files_and_manifest_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "gen"
    args = ["scenarios", "generate", "--objects", "8", "--layouts", "2", "--perturbations", "2", "--seed", "5"]
    result = run_cli(*args, "-o", out)
    assert result.exit_code == 0, result.output
    assert "wrote 4 task file(s)" in result.stdout
    names = [f"layouts-m8-s5_{i:03d}.yaml" for i in range(4)]
    assert sorted(p.name for p in out.iterdir()) == [*names, "manifest.json"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert (manifest["seed"], manifest["parameters"]) == (5, {"objects": 8, "layouts": 2, "perturbations": 2})
    assert manifest["checked"] is False and manifest["check"] is None
    assert [(e["file"], e["layout"], e["perturbation"], e["valid"], e["solved"]) for e in manifest["instances"]] == [
        (n, i // 2, i % 2, True, None) for i, n in enumerate(names)
    ]
    folder = resolve_scenario(str(out))  # the folder is a scenario; the manifest is not an instance
    assert folder.n_instances == 4
    s = generate.generated_scenario(LayoutParams(8, 2, 2, 5), "layouts-m8-s5")
    for i in range(4):
        assert load_task(out / names[i]) == s.task(i)
    before = (out / names[1]).read_text()
    refused = run_cli(*args, "-o", out)
    assert refused.exit_code == 2
    assert "--force" in refused.output and "Traceback" not in refused.output
    assert (out / names[1]).read_text() == before
    forced = run_cli(*args, "-o", out, "--force")
    assert forced.exit_code == 0, forced.output
    assert (out / names[1]).read_text() == before  # same seed, same files


def test_cli_generate_reproduces_a_registered_family(tmp_path):
    seed = str(scenario_seed("layouts-m12"))
    args = ["scenarios", "generate", "-m", "12", "-k", "2", "-n", "5", "--seed", seed, "--name", "layouts-m12"]
    assert run_cli(*args, "-o", tmp_path / "g").exit_code == 0
    assert run_cli("scenarios", "export", "layouts-m12", "--instances", "0:10", "-o", tmp_path / "e").exit_code == 0
    for i in range(10):
        name = f"layouts-m12_{i:03d}.yaml"
        assert (tmp_path / "g" / name).read_text() == (tmp_path / "e" / name).read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--objects", "0", "--layouts", "2"], "--objects must be an integer from 1 to 14"),
        (["--objects", "8", "--layouts", "-1"], "--layouts must be an integer"),
        (["--objects", "8", "--layouts", "2", "--seed", "-3"], "--seed must be a non-negative integer"),
        (["--objects", "8", "--layouts", "2", "--check", "nosuch"], "unknown method(s) nosuch"),
        (["--objects", "8", "--layouts", "2", "--check", "relopush-b", "--budget", "0"], "--budget must be positive"),
        (["--objects", "8", "--layouts", "2", "--name", "../x"], "--name"),
        (["--objects", "eight", "--layouts", "2"], "Invalid value for '--objects'"),
    ],
)
def test_cli_generate_bad_arguments_exit_2_without_writing(tmp_path, extra, message):
    out = tmp_path / "gen"
    result = run_cli("scenarios", "generate", *extra, "-o", out)
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output
    assert not out.exists()


def test_check_stops_at_the_first_solving_method_and_flags_the_rest(monkeypatch):
    from relotamp.bench import planning

    calls = []

    def fake_run_one(source, method, budget, seed):
        calls.append(method)
        ok = method == "good"
        return {"status": "success" if ok else "no_plan", "cpu_time": 1.23456, "planning_time": 2.0, "message": "x"}

    monkeypatch.setattr(planning, "run_one", fake_run_one)
    solved = generate.check_instance((3, "f.yaml", ("bad", "good", "never"), 5.0, 0))
    assert calls == ["bad", "good"]
    assert (solved["index"], solved["solved"], solved["solved_by"], solved["cpu_time"]) == (3, True, "good", 1.235)
    assert [m["status"] for m in solved["methods"]] == ["no_plan", "success"]
    flagged = generate.check_instance((4, "f.yaml", ("bad",), 5.0, 0))
    assert (flagged["solved"], flagged["solved_by"], flagged["cpu_time"]) == (False, None, None)
    assert flagged["methods"][0]["message"] == "x"


def test_cli_generate_check_plans_each_instance(tmp_path):
    out = tmp_path / "gen"
    result = run_cli(
        "scenarios", "generate", "-m", "2", "-k", "1", "-n", "1", "-o", out, "--check", "relopush-b", "--budget", "20"
    )
    assert result.exit_code == 0, result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["checked"] is True
    assert manifest["check"] == {"methods": ["relopush-b"], "budget": 20.0, "seed": 0}
    (entry,) = manifest["instances"]
    assert [m["method"] for m in entry["methods"]] == ["relopush-b"]
    assert (entry["solved"], entry["solved_by"]) == (True, "relopush-b")  # two blocks: well within 20 s
    assert entry["cpu_time"] > 0
    assert "checked: " in result.stdout


def test_cli_draw_a_layout(tmp_path):
    png = tmp_path / "l3.png"
    result = run_cli("scenarios", "draw", "layouts-m10", "--layout", "3", "-o", png, "--dpi", "40")
    assert result.exit_code == 0, result.output
    assert png.read_bytes()[:4] == b"\x89PNG"
    wrong = run_cli("scenarios", "draw", "boss-m9-v1", "--layout", "1", "-o", tmp_path / "x.png")
    assert wrong.exit_code == 2
    assert "--layout is for generated families" in wrong.output
