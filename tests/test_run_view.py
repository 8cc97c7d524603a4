"""An executed run's record beside the plan: `relotamp view --run` and `relotamp simulate
--run`, from a real record (the MuSHR executor against `mushr-sim` on 127.0.0.1, object
feedback on, so the record has object poses), and their errors for bad records."""

from __future__ import annotations

import json
import time

import jsonschema
import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import ONE_BLOCK, REPO
from relotamp_mushr.executor import MushrExecutor
from test_viewer import decode_page, manifest_of

from relotamp.errors import InputError
from relotamp.mushrsim.runner import SimProcess
from relotamp.mushrsim.sim import SimConfig
from relotamp.plan.io import load_plan, save_plan
from relotamp.plan.model import plan_hash
from relotamp.plan.timing import time_plan
from relotamp.planner.planner import plan_task
from relotamp.replan import goal_error
from relotamp.run_record import check_run, load_run
from relotamp.scene import PALETTE
from relotamp.task.loader import load_task

SPEEDUP = 2.0
ONE = ONE_BLOCK
OTHER = ONE.replace("name: one-block", "name: other").replace("[2.3, 1.3, 0]", "[2.3, 1.6, 0]")


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """A task, its plan file and the record of executing it on mushr-sim."""
    d = tmp_path_factory.mktemp("run")
    (d / "task.yaml").write_text(ONE)
    task = load_task(d / "task.yaml")
    result = plan_task(task)
    assert result.success, result.message
    save_plan(result.plan, d / "plan.json")
    plan = load_plan(d / "plan.json")
    record = d / "run.jsonl"
    with SimProcess(task, SimConfig(speedup=SPEEDUP)) as sim:
        report = MushrExecutor(
            url=sim.url, time_scale=SPEEDUP, pose_timeout=0.2 * SPEEDUP, record=record, object_feedback=True
        ).run(task, plan)
        time.sleep(0.3)
    assert report.completed, report.message
    return task, plan, d, record, report


def _lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def _write(path, lines):
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return path


def _positions(command) -> np.ndarray:
    """The vertices (N, 3) of a mesh `set_object` command of an exported page."""
    geometry = command["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    return np.frombuffer(geometry[2], dtype="<f4").reshape(-1, 3).astype(float)


def _tracks(commands) -> dict:
    anim = next(c for c in commands if c.get("type") == "set_animation")
    return {(clip["path"], t["name"]): t["keys"] for clip in anim["animations"] for t in clip["clip"]["tracks"]}


# ---------------------------------------------------------------------------- the reader
def test_the_record_names_its_task_and_plan_and_parses(executed):
    task, plan, d, record, report = executed
    run = load_run(record)
    assert run.meta["plan_hash"] == plan_hash(plan) and run.meta["task"] == "one-block"
    assert run.outcome == "completed" and run.cross_track_max == pytest.approx(report.cross_track_max)
    start = next(e for e in run.events if e["what"] == "start")
    assert run.t0 == start["t"] and run.car[0, 0] < run.t0 < run.car[-1, 0]
    assert np.allclose(run.car[0, 1:3], (0.6, 1.0), atol=0.01)  # the car started at the task's start
    assert set(run.objects) == {"a"}  # object feedback: the block's poses are in the record
    assert run.final_objects()["a"] == pytest.approx(report.object_poses["a"])
    check_run(run, task, plan)  # its own task and plan pass
    other = load_task_text(d, OTHER)
    with pytest.raises(InputError, match="another task"):
        check_run(run, other, plan)
    shorter = plan.model_copy(update={"actions": plan.actions[:-1]})
    with pytest.raises(InputError, match="another plan"):
        check_run(run, task, shorter)


def load_task_text(d, text: str):
    (d / "other.yaml").write_text(text)
    return load_task(d / "other.yaml")


def test_a_record_without_hashes_is_matched_by_task_name_and_actions(executed, tmp_path):
    task, plan, _, record, _ = executed
    lines = _lines(record)
    for key in ("task_hash", "plan_hash"):
        del lines[0][key]
    old = load_run(_write(tmp_path / "old.jsonl", lines))
    check_run(old, task, plan)
    with pytest.raises(InputError, match="a plan of 4 actions, this plan has 3"):
        check_run(old, task, plan.model_copy(update={"actions": plan.actions[:3]}))
    with pytest.raises(InputError, match="of task 'one-block', not 'renamed'"):
        check_run(old, task.model_copy(update={"name": "renamed"}), plan)


# ---------------------------------------------------------------------------- view --run
def test_view_html_shows_the_executed_run_beside_the_plan(executed):
    task, plan, d, record, report = executed
    page = d / "view.html"
    result = run_cli("view", d / "task.yaml", d / "plan.json", "--run", record, "--html", page)
    assert result.exit_code == 0, result.output
    assert "executed run" in result.output and "completed" in result.output
    text = page.read_text()
    commands = decode_page(text)
    manifest = manifest_of(text)
    run = load_run(record)

    # the executed path: a ribbon along the recorded car poses, in its own colour
    mesh = next(c for c in commands if c.get("type") == "set_object" and c["path"] == "/relotamp/run/path")
    xy = _positions(mesh)[:, :2]
    half = len(xy) // 2
    centre = 0.5 * (xy[:half] + xy[half:])  # the ribbon's left and right edges
    nearest = np.min(np.hypot(*(run.car[:, None, 1:3] - centre[None]).transpose(2, 0, 1)), axis=1)
    assert np.max(nearest) < 0.005  # every recorded car pose lies on the drawn path
    assert mesh["object"]["materials"][0]["color"] == int(PALETTE["executed"][1:], 16)
    labels = {e["label"]: e["colour"] for e in manifest["legend"]}
    assert labels["executed path (record)"] == PALETTE["executed"]

    # the summary: in the manifest and in the page's box
    info = manifest["run"]
    assert info["outcome"] == "completed" and info["reason"] == "completed"
    assert info["cross_track_max"] == pytest.approx(report.cross_track_max)
    assert info["objects_final"]["a"] == pytest.approx(list(report.object_poses["a"]))
    assert 'id="relotamp-run"' in text and f"{100 * report.cross_track_max:.2f} cm" in text

    # animated on the timed plan's clock: the plan's robot, the executed car and block
    tracks = _tracks(commands)
    fps = manifest["animation"]["fps"]
    assert manifest["animation"]["clock"] == "timed plan"
    planned = tracks[("/relotamp/robot", ".position")]
    assert (len(planned) - 1) / fps == pytest.approx(time_plan(plan, task.robot).duration, abs=1.5 / fps)
    car = tracks[("/relotamp/run/robot", ".position")]
    assert np.allclose(car[0]["value"][:2], run.car[0, 1:3], atol=1e-3)
    assert np.allclose(car[-1]["value"][:2], run.final_car[:2], atol=1e-3)
    assert manifest["animation"]["frames"] == max(len(planned), len(car))
    # one clock: frame f is the record's pose f / fps after the motion's start, and the
    # plan's robot is then where the timed plan has it
    traj = time_plan(plan, task.robot)
    for f in (len(planned) // 4, len(planned) // 2, 3 * len(planned) // 4):
        t = f / fps
        at = [np.interp(run.t0 + t, run.car[:, 0], run.car[:, k]) for k in (1, 2)]
        assert np.allclose(car[f]["value"][:2], at, atol=1e-4)
        assert np.allclose(planned[f]["value"][:2], traj.sample_at(t).pose[:2], atol=0.01)
        assert np.hypot(*(np.array(car[f]["value"][:2]) - planned[f]["value"][:2])) < 1.0  # the car follows it
    block = tracks[("/relotamp/run/objects/a", ".position")]
    assert np.allclose(block[-1]["value"][:2], report.object_poses["a"][:2], atol=1e-3)
    dist, _ = goal_error(task, "a", report.object_poses["a"])
    assert dist < 0.03  # the executed block ended at its goal, and the page shows it there


def test_the_live_view_shows_the_run_too(executed):
    """`relotamp view --run` without --html serves the same scene: the live Meshcat holds
    the executed path and summary text, and the viewer's manifest the run."""
    import urllib.request

    from relotamp_meshcat_viewer.viewer import MeshcatViewer

    task, plan, _, record, report = executed
    viewer = MeshcatViewer(graph=False)
    url = viewer.show(task, plan, run=load_run(record))
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200
    live = viewer._live
    assert live.HasPath("/relotamp/run/path") and live.HasPath("/relotamp/run/summary")
    assert viewer.last_manifest["run"]["outcome"] == "completed"
    assert viewer.last_manifest["animation"]["clock"] == "timed plan"


def test_view_run_errors_are_input_errors(executed, tmp_path):
    task, plan, d, record, _ = executed
    base = ["view", d / "task.yaml", d / "plan.json", "--html", tmp_path / "x.html", "--run"]

    def fails(*args, says: str) -> None:
        result = run_cli(*args)
        assert result.exit_code == 2, result.output
        assert says in result.output and "Traceback" not in result.output
        assert not (tmp_path / "x.html").exists()

    fails(*base, tmp_path / "missing.jsonl", says="no such record file")
    (tmp_path / "bad.jsonl").write_text('{"type": "meta"}\nnot json\n')
    fails(*base, tmp_path / "bad.jsonl", says="bad.jsonl:2: not a JSON line")
    lines = _lines(record)
    fails(*base, _write(tmp_path / "headless.jsonl", lines[1:]), says="first line must be the 'meta' line")
    carless = [line for line in lines if not (line["type"] == "pose" and line["body"] == "car")]
    fails(*base, _write(tmp_path / "carless.jsonl", carless), says="no car pose")
    (d / "other.yaml").write_text(OTHER)
    other_plan = plan_task(load_task(d / "other.yaml")).plan
    save_plan(other_plan, tmp_path / "other.json")
    wrong_task = ["view", d / "other.yaml", tmp_path / "other.json", "--html", tmp_path / "x.html"]
    fails(*wrong_task, "--run", record, says="the record is of another task")
    fails("view", d / "task.yaml", "--html", tmp_path / "x.html", "--run", record, says="--run needs the PLAN")


# ---------------------------------------------------------------------------- simulate --run
def test_simulate_reports_the_executed_errors_beside_the_simulated_ones(executed, tmp_path):
    task, plan, d, record, report = executed
    html = tmp_path / "sim.html"
    result = run_cli("simulate", d / "task.yaml", d / "plan.json", "--run", record, "--json", "--html", html)
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    jsonschema.validate(doc, json.loads((REPO / "schemas" / "simulate-result.schema.json").read_text()))
    ex = doc["executed"]
    assert ex["outcome"] == "completed" and ex["record"] == str(record)
    assert ex["final_poses"]["a"] == pytest.approx(list(report.object_poses["a"]))
    dist, head = goal_error(task, "a", report.object_poses["a"])
    assert ex["position_errors"]["a"] == pytest.approx(dist) and ex["heading_errors"]["a"] == pytest.approx(head)
    assert ex["within_tolerance"]["a"] is (dist <= doc["position_tol"] and head <= doc["heading_tol"])
    assert ex["car_final_pose"] == pytest.approx(list(load_run(record).final_car))
    assert set(doc["position_errors"]) == {"a"}  # and the simulation's own beside them
    # the replay has the executed path as a second ghost
    commands = decode_page(html.read_text())
    paths = {c["path"] for c in commands if c.get("type") == "set_object"}
    assert "/relotamp/run/path" in paths and "/relotamp/run/objects/a/outline" in paths
    assert any(p.startswith("/relotamp/plan/path/") for p in paths)


def test_simulate_table_says_when_the_record_has_no_object_poses(executed, tmp_path):
    task, plan, d, record, _ = executed
    lines = [line for line in _lines(record) if not (line["type"] == "pose" and line["body"] != "car")]
    lines[-1]["object_poses"] = {}
    bare = _write(tmp_path / "bare.jsonl", lines)
    result = run_cli("simulate", d / "task.yaml", d / "plan.json", "--run", bare)
    assert result.exit_code == 0, result.output
    assert "executed run" in result.output and "the record has no object poses" in result.output
    assert "the executed car ended at" in result.output and "mm apart" in result.output
    no_json = run_cli("simulate", d / "task.yaml", d / "plan.json", "--run", tmp_path / "nope.jsonl")
    assert no_json.exit_code == 2 and "no such record file" in no_json.output  # before simulating
