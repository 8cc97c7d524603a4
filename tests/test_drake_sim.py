"""The Drake MultibodyPlant simulator `drake-sim` and `relotamp simulate`.

Every scene is one 0.15 m block pushed by the car from its pushing pose (no transit), so
each run simulates about 5 s; the boss-m8 figures are measured by `relotamp bench-sim`
(docs/benchmarks.md), not here.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

pytest.importorskip("pydrake")

from cli_helpers import run_cli  # noqa: E402

from relotamp.geometry import ConvexPolygon  # noqa: E402
from relotamp.geometry.footprint import RobotFootprint  # noqa: E402
from relotamp.geometry.se2 import compose, wrap_angle  # noqa: E402
from relotamp.plan.io import plan_json  # noqa: E402
from relotamp.plan.model import Action, PathSegment, Piece, Plan, PlanMeta, compute_metrics, task_hash  # noqa: E402
from relotamp.plan.verifier import verify_plan  # noqa: E402
from relotamp.task.loader import task_from_document  # noqa: E402
from relotamp.task.model import Pose2  # noqa: E402

START = (1.0, 2.0, 0.0)


def arc_end(X: np.ndarray, k: float, s: float) -> np.ndarray:
    """The pose after `s` m forward on curvature `k` from `X` (closed form, the oracle)."""
    x, y, th = X
    if abs(k) < 1e-12:
        return np.array([x + s * math.cos(th), y + s * math.sin(th), th])
    return np.array(
        [x + (math.sin(th + k * s) - math.sin(th)) / k, y - (math.cos(th + k * s) - math.cos(th)) / k, th + k * s]
    )


def push_scene(curvature=0.0, length=1.0, friction=0.73, robot=None, others=()):
    """A task with block A at the bumper of the car at START, its goal where a push of
    `length` m at `curvature` (1/m) puts it, and the plan of that one push.  `others`:
    (name, x, y) blocks added to the task only (at their goals)."""
    fp = RobotFootprint()
    poly = ConvexPolygon.square(0.15)
    X_WR = np.array(START)
    X_WO = compose(X_WR, fp.object_offset_in_robot(poly, 0))
    face = next(k for k in range(4) if np.allclose(fp.pushing_pose(X_WO, poly, k), X_WR, atol=1e-9))
    end = arc_end(X_WR, curvature, length)
    X_goal = compose(end, fp.object_offset_in_robot(poly, 0))
    X_goal[2] = wrap_angle(X_goal[2])
    objects = [{"name": "A", "pose": [float(v) for v in X_WO], "friction": friction}]
    goals = [{"name": "A", "pose": [float(v) for v in X_goal]}]
    for name, x, y in others:
        objects.append({"name": name, "pose": [x, y, 0.0]})
        goals.append({"name": name, "pose": [x, y, 0.0]})
    task = task_from_document(
        {
            "version": 1,
            "name": "one-push",
            "robot": {"start": list(START), **(robot or {})},
            "objects": objects,
            "goals": goals,
        },
        source="<test>",
    )
    pose = lambda X: Pose2(x=float(X[0]), y=float(X[1]), theta=float(X[2]))  # noqa: E731
    seg = PathSegment(primitive="dubins", start=pose(X_WR), pieces=[Piece(curvature=curvature, gear=1, length=length)])
    action = Action(
        kind="push", object="A", face=face, segments=[seg], object_before=pose(X_WO), object_after=pose(X_goal)
    )
    meta = PlanMeta(
        task_hash=task_hash(task), method="hand", seed=0, wall_time=0.0, cpu_time=0.0, relotamp_version="test"
    )
    plan = Plan(robot_start=pose(X_WR), actions=[action], metrics=compute_metrics([action]), meta=meta)
    return task, plan


def simulator(**options):
    from relotamp.plugin_manager import default_registry

    return default_registry().create("simulator", "drake-sim", **options)


def rigid_carry_error(task, report) -> float:
    """How far (m) A ends from where the bumper would hold it at the car's final pose."""
    from relotamp_drake_sim.run import _in_car_frame

    X_RO = RobotFootprint().object_offset_in_robot(ConvexPolygon.square(0.15), 0)
    final = np.array(report.final_poses["A"])
    car = report.extra["car_final_pose"]
    rel = _in_car_frame(np.array(car), final)
    return float(np.hypot(*(rel[:2] - X_RO[:2])))


def test_registered_as_simulator():
    from relotamp.interfaces import Simulator

    assert isinstance(simulator(), Simulator)
    with pytest.raises(ValueError, match="unknown drake-sim option"):
        simulator(time_stepp=0.01)


def test_partner_friction_combines_to_the_pair_coefficient():
    from relotamp.physics.plant import partner_friction

    for mu, partner in ((0.73, 1.0), (0.05, 1.0), (0.35, 1.0), (1.5, 1.5)):
        g = partner_friction(mu, partner)
        assert 2 * g * partner / (g + partner) == pytest.approx(mu, rel=1e-12)


@pytest.mark.parametrize(
    "controller, curvature, pos_tol, head_tol",
    [
        ("pure-pursuit", 0.0, 0.002, 0.002),
        ("sampling-mpc", 1 / 1.43, 0.003, 0.01),
        # with the curvature feed-forward pure pursuit ends the arc on it (measured 0.8 mm,
        # 0.000 rad; plain pure pursuit ended it 0.02 rad behind, 10.8 mm at the block)
        ("pure-pursuit", 1 / 1.43, 0.003, 0.005),
    ],
    ids=["straight", "arc-rho-push-mpc", "arc-rho-push-pursuit"],
)
def test_push_ends_where_the_plan_puts_the_block(controller, curvature, pos_tol, head_tol):
    task, plan = push_scene(curvature)
    assert verify_plan(task, plan).ok
    report = simulator(controller=controller).simulate(task, plan)
    assert report.success, report.message
    assert report.tracking_finished
    assert not report.slips and not report.contacts
    # the block stays on the bumper to within 1.5 mm: the physics moved it as the plan does
    assert rigid_carry_error(task, report) < 0.0015
    assert report.max_slip["A"][0] < 0.003
    # the rest of the end error is the car's own tracking
    assert report.position_errors["A"] < pos_tol
    assert report.heading_errors["A"] < head_tol


def test_tight_radius_push_slips():
    # 0.4 m is half the quasi-static limit (0.815 m in the paper); give the car the steering for it
    task, plan = push_scene(1 / 0.4, robot={"max_steering": 0.8})
    report = simulator().simulate(task, plan)
    assert report.tracking_finished and report.max_cross_track_error < 0.02  # the car could follow
    assert [s.object for s in report.slips] == ["A"]
    assert not report.success and "slip" in report.failure_causes()


def test_low_bumper_friction_slips():
    task, plan = push_scene(1 / 1.43, friction=0.05)
    report = simulator().simulate(task, plan)
    assert [s.object for s in report.slips] == ["A"]
    assert report.max_slip["A"][0] > 0.05
    assert not report.success


def test_the_same_push_with_paper_friction_does_not_slip():
    """The control for the two tests above: only the radius or friction made it slip."""
    task, plan = push_scene(1 / 0.9, robot={"max_steering": 0.8})
    report = simulator().simulate(task, plan)
    assert not report.slips and report.success, report.message


def test_grazing_another_block_is_reported():
    # B's near edge 1 cm inside the car's side, halfway along the push; the plan ignores B
    half = RobotFootprint().width / 2
    task, plan = push_scene(0.0, others=[("B", START[0] + 0.5, START[1] + half + 0.075 - 0.01)])
    assert not verify_plan(task, plan).ok  # the verifier sees the collision too
    report = simulator().simulate(task, plan)
    parties = {frozenset(c.parties) for c in report.contacts}
    assert frozenset({"car", "B"}) in parties
    contact = next(c for c in report.contacts if set(c.parties) == {"car", "B"})
    # the front corner reaches B's near edge after 5 cm of travel (about 0.4 s at 0.73 m/s^2)
    assert contact.action == 0 and 0.3 < contact.start < 1.0 and contact.max_force > 0.01
    assert contact.planned_clearance == 0.0  # the plan's own footprint overlaps B
    assert not report.success  # B was shoved off its goal


def test_a_far_block_is_locked_and_does_not_change_the_push():
    task, plan = push_scene(0.0, others=[("C", 3.5, 4.5)])
    locked = simulator().simulate(task, plan)
    free = simulator(lock_far=False).simulate(task, plan)
    assert locked.success and free.success
    assert locked.final_poses["C"] == pytest.approx((3.5, 4.5, 0.0), abs=1e-9)  # locked: not a micron of drift
    assert locked.position_errors["A"] == pytest.approx(free.position_errors["A"], abs=0.001)


def _files(tmp_path, **scene):
    import yaml

    task, plan = push_scene(**scene)
    tmp_path.mkdir(parents=True, exist_ok=True)
    tf, pf = tmp_path / "task.yaml", tmp_path / "plan.json"
    tf.write_text(yaml.safe_dump(task.model_dump(mode="json")))
    pf.write_text(plan_json(plan))
    return tf, pf


def test_cli_exit_0_json_and_html(tmp_path):
    tf, pf = _files(tmp_path)
    html = tmp_path / "sim.html"
    r = run_cli("simulate", tf, pf, "--json", "--html", html)
    assert r.exit_code == 0, r.stdout + r.stderr
    doc = json.loads(r.stdout)  # one document, valid against the committed schema
    schema = json.loads((Path(__file__).parents[1] / "schemas" / "simulate-result.schema.json").read_text())
    jsonschema.validate(doc, schema)
    assert "simulating" in r.stderr and "simulating" not in r.stdout  # the human text on stderr
    assert doc["success"] is True and doc["within_tolerance"] == {"A": True}
    assert doc["position_errors"]["A"] < 0.01 and doc["cpu_real_time_factor"] > 0
    page = html.read_text()
    assert "<html" in page.lower() and len(page) > 100_000
    again = run_cli("simulate", tf, pf, "--html", html)  # never overwrite without --force
    assert again.exit_code == 2 and "--force" in again.stderr


def test_cli_exit_1_when_a_block_misses_its_goal(tmp_path):
    tf, pf = _files(tmp_path, curvature=1 / 1.43, friction=0.05)
    r = run_cli("simulate", tf, pf)
    assert r.exit_code == 1, r.stdout + r.stderr
    assert "slip" in r.stdout and "A" in r.stdout


def test_cli_exit_2_on_bad_input(tmp_path):
    tf, pf = _files(tmp_path)
    r = run_cli("simulate", tf, tmp_path / "missing.json")
    assert r.exit_code == 2 and "no such file" in r.stderr
    r = run_cli("simulate", tf, pf, "--controller", "no-such-tracker")
    assert r.exit_code == 2 and "pure-pursuit" in r.stderr  # the message lists the installed ones
    r = run_cli("simulate", tf, pf, "--tolerance", "-1")
    assert r.exit_code == 2
    # a plan the verifier rejects: the task's goal moved, the plan kept
    other, _ = _files(tmp_path / "other", curvature=1 / 1.43)
    r = run_cli("simulate", other, pf)
    assert r.exit_code == 2 and "verifier rejects" in r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_heading_error_is_modulo_symmetry():
    from relotamp_drake_sim.run import heading_error

    task, _ = push_scene(0.0)
    goal = task.goal("A").pose.theta
    assert heading_error(task, "A", goal + math.pi / 2 + 0.01) == pytest.approx(0.01, abs=1e-9)


def test_bench_sim_table_and_json_lines(tmp_path):
    good_task, good_plan = _files(tmp_path / "good")
    bad_task, bad_plan = _files(tmp_path / "bad", curvature=1 / 1.43, friction=0.05)
    lines = tmp_path / "runs.jsonl"
    args = ("bench-sim", good_plan, bad_plan, "--task", good_task, "--task", bad_task, "--out", lines)
    r = run_cli(*args)
    assert r.exit_code == 1, r.stdout + r.stderr  # one plan failed
    assert "1/2 plans (50 %)" in r.stdout and "slip" in r.stdout
    rows = [json.loads(x) for x in lines.read_text().splitlines()]
    assert [row["success"] for row in rows] == [True, False]
    assert rows[1]["failure_causes"] == ["slip"] and rows[1]["slips"][0]["object"] == "A"
    assert run_cli(*args).exit_code == 2  # the JSONL exists: --force needed
    r = run_cli("bench-sim", good_plan, "--task", good_task, "--task", bad_task)
    assert r.exit_code == 2 and "once per plan" in r.stderr


def test_a_convex_polygon_block_rests_on_the_floor():
    """A non-square shape becomes an extruded `Convex` with its own mass and inertia."""
    from pydrake.systems.analysis import Simulator

    from relotamp.physics.plant import PhysicsParams, build_model

    r = 0.09
    hexagon = [[r * math.cos(k * math.pi / 3), r * math.sin(k * math.pi / 3)] for k in range(6)]
    task = task_from_document(
        {
            "version": 1,
            "objects": [{"name": "H", "shape": {"vertices": hexagon}, "mass": 0.6, "pose": [2.0, 2.0, 0.3]}],
            "goals": [{"name": "H", "pose": [2.0, 2.0, 0.3]}],
        },
        source="<test>",
    )
    model = build_model(task, PhysicsParams())
    sim = Simulator(model.diagram)
    sim.AdvanceTo(1.0)
    pc = model.plant.GetMyContextFromRoot(sim.get_context())
    X = model.plant.GetFreeBodyPose(pc, model.blocks["H"])
    assert X.translation() == pytest.approx([2.0, 2.0, 0.0], abs=1e-4)
    assert X.rotation().ToRollPitchYaw().yaw_angle() == pytest.approx(0.3, abs=1e-4)
    assert model.blocks["H"].default_mass() == pytest.approx(0.6)
