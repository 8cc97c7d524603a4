"""The independent plan verifier: a correct hand-made plan passes; each broken rule is named."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from relotamp.cli.plan_file_commands import export, verify
from relotamp.errors import InputError
from relotamp.geometry import ConvexPolygon, RobotFootprint
from relotamp.geometry.segments import integrate_pieces
from relotamp.plan.io import load_plan, save_plan
from relotamp.plan.model import (
    Action,
    PathSegment,
    Piece,
    Plan,
    PlanMeta,
    compute_metrics,
    task_hash,
)
from relotamp.plan.verifier import verify_plan
from relotamp.task.model import Pose2, Task

HALF_PI = math.pi / 2
SQUARE = ConvexPolygon.square(0.15)
FOOTPRINT = RobotFootprint()  # the task defaults: rear 0.12, front 0.375, width 0.285
FACE_MINUS_Y = 3  # square faces: 0 +x, 1 +y, 2 -x, 3 -y (outward normals)


# ----------------------------------------------------------------------------- builders
def make_task(objects: dict, goals: dict | None = None, start=(2.0, 0.8, HALF_PI), goal_extra=None) -> Task:
    """4 x 5.2 m room, 0.15 m squares; `objects` / `goals`: name -> (x, y, theta)."""
    goals = goals if goals is not None else objects
    return Task.model_validate(
        {
            "name": "hand-made",
            "workspace": {"width": 4.0, "height": 5.2},
            "robot": {"start": list(start)},
            "objects": [{"name": n, "shape": {"square": 0.15}, "pose": list(p)} for n, p in objects.items()],
            "goals": [{"name": n, "pose": list(p), **((goal_extra or {}).get(n, {}))} for n, p in goals.items()],
        }
    )


def segment(start, pieces) -> PathSegment:
    """pieces: (curvature, gear, length) triples."""
    return PathSegment(
        primitive="hand",
        start=Pose2(x=float(start[0]), y=float(start[1]), theta=float(start[2])),
        pieces=[Piece(curvature=float(k), gear=g, length=float(n)) for k, g, n in pieces],
    )


def end_of(seg: PathSegment) -> np.ndarray:
    pose = np.array(seg.start.as_tuple())
    for pc in seg.pieces:
        pose = integrate_pieces(pose, np.float64(pc.curvature), np.float64(pc.gear * pc.length))
    return pose


def pose2(p) -> Pose2:
    return Pose2(x=float(p[0]), y=float(p[1]), theta=float(p[2]))


def transit(*segments: PathSegment) -> Action:
    return Action(kind="transit", segments=list(segments))


def push(name: str, face: int, *segments: PathSegment, before=None, after=None, kind="push") -> Action:
    return Action(
        kind=kind,
        object=name,
        face=face,
        segments=list(segments),
        object_before=pose2(before) if before is not None else None,
        object_after=pose2(after) if after is not None else None,
    )


def make_plan(task: Task, actions: list[Action], robot_start=None, hash_=None) -> Plan:
    return Plan(
        robot_start=pose2(robot_start if robot_start is not None else task.robot.start.as_tuple()),
        actions=actions,
        metrics=compute_metrics(actions),
        meta=PlanMeta(
            task_hash=hash_ or task_hash(task),
            task_name=task.name,
            method="hand",
            seed=0,
            wall_time=0.0,
            cpu_time=0.0,
            relotamp_version="test",
        ),
    )


def carried(robot_pose, face=FACE_MINUS_Y) -> np.ndarray:
    return FOOTPRINT.carried_object_pose(np.asarray(robot_pose, dtype=float), SQUARE, face)


A_START, A_GOAL = (2.0, 2.0, 0.0), (2.0, 3.0, 0.0)
B_POSE = (0.8, 4.2, 0.0)  # another object, already at its goal


def basic_task(**kw) -> Task:
    objects = {"A": A_START, "B": kw.pop("b", B_POSE)}
    goals = {"A": kw.pop("a_goal", A_GOAL), "B": kw.pop("b_goal", objects["B"])}
    return make_task(objects, goals, **kw)


def basic_actions(push_length=1.0, push_pieces=None, start=(2.0, 0.8, HALF_PI)):
    """Transit straight to A's -y pushing pose, then push A straight along +y."""
    p_push = FOOTPRINT.pushing_pose(np.array(A_START), SQUARE, FACE_MINUS_Y)
    assert np.allclose(p_push, [2.0, 1.55, HALF_PI])
    t = segment(start, [(0.0, 1, float(p_push[1] - start[1]))])
    p = segment(p_push, push_pieces or [(0.0, 1, push_length)])
    after = carried(end_of(p))
    return [transit(t), push("A", FACE_MINUS_Y, p, before=A_START, after=after)], p_push


def correct_plan():
    task = basic_task()
    actions, _ = basic_actions()
    return task, make_plan(task, actions)


# ----------------------------------------------------------------------------- accepted
def test_correct_plan_is_accepted():
    task, plan = correct_plan()
    report = verify_plan(task, plan)
    assert report.ok, report.format()
    assert report.violations == []
    assert report.n_samples > 170  # 1.75 m at <= 1 cm
    assert report.path_length == pytest.approx(1.75)
    assert report.pushing_length == pytest.approx(1.0)
    assert report.summary().startswith("OK:")


def test_symmetric_contact_keeps_true_heading():
    """A square at heading pi/2 pushed on face 0 (robot heading pi/2): the contact holds
    modulo the square's symmetry; the true heading is tracked for explicit orientations."""
    obj, goal = (2.0, 2.0, HALF_PI), (2.0, 3.0, HALF_PI)
    for orientations, ok in (([HALF_PI + 0.01], True), ([0.0], False), (None, True)):
        extra = {"A": {"orientations": orientations}} if orientations else None
        task = make_task({"A": obj}, {"A": goal}, goal_extra=extra)
        p_push = np.array([2.0, 1.55, HALF_PI])
        t = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 0.75)])
        p = segment(p_push, [(0.0, 1, 1.0)])
        # face 0 of the square carried at robot heading pi/2 has heading -pi/2 (= pi/2 mod pi/2)
        assert carried(p_push, face=0)[2] == pytest.approx(-HALF_PI)
        report = verify_plan(task, make_plan(task, [transit(t), push("A", 0, p, before=obj)]))
        assert report.ok is ok, report.format()
        if not ok:
            assert report.rules == {"goal"}


def test_reverse_transit_and_turns_within_limits_are_accepted():
    """Reversing away after the push, then turning at exactly rho_np: still valid."""
    task = basic_task()
    actions, _ = basic_actions()
    end = end_of(actions[-1].segments[-1])
    back = segment(end, [(0.0, -1, 0.5), (1.0 / task.robot.rho_transit, 1, 0.3)])
    report = verify_plan(task, make_plan(task, [*actions, transit(back)]))
    assert report.ok, report.format()


# ----------------------------------------------------------------------------- rejected
def test_collision_with_another_object():
    task = basic_task(b=(2.1, 2.6, 0.0))  # B sits on A's way to its goal
    actions, _ = basic_actions()
    report = verify_plan(task, make_plan(task, actions))
    assert "collision" in report.rules
    hits = report.by_rule("collision")
    assert all(v.action == 1 for v in hits)
    messages = " | ".join(v.message for v in hits)
    assert "pushed object A overlaps object B" in messages
    assert "robot footprint overlaps object B" in messages
    # consecutive samples are collapsed: one entry per (part, object) run, with a count
    assert len(hits) == 2 and all(v.count > 1 for v in hits)
    assert all(v.objects[-1] == "B" for v in hits)
    first = min(hits, key=lambda v: v.s)
    assert 0.0 < first.s < 1.0 and first.x == pytest.approx(2.0)


def test_curvature_limit_depends_on_the_action_kind():
    task = basic_task()
    k = 0.9  # radius 1.11 m: allowed in transit (rho_np 1.09), not while pushing (rho_p 1.43)
    actions, p_push = basic_actions(push_pieces=[(0.0, 1, 0.5), (k, 1, 0.1)])
    report = verify_plan(task, make_plan(task, actions))
    curv = report.by_rule("curvature")
    assert len(curv) == 1 and curv[0].action == 1 and curv[0].segment == 0
    assert curv[0].s == pytest.approx(0.5)
    assert "rho_p" in curv[0].message
    # the same curvature in a transit is fine; a tighter one is not
    start = (2.0, 0.8, HALF_PI)
    for kt, bad in ((k, False), (1.2, True)):
        t1 = segment(start, [(kt, 1, 0.1), (-kt, 1, 0.1)])
        rest = transit(t1)
        report = verify_plan(task, make_plan(task, [rest]))
        assert ("curvature" in report.rules) is bad, report.format()


def test_pushing_in_reverse():
    task = basic_task()
    actions, _ = basic_actions()
    end = end_of(actions[-1].segments[-1])
    pull = segment(end, [(0.0, -1, 0.2)])
    report = verify_plan(task, make_plan(task, [*actions, push("A", FACE_MINUS_Y, pull)]))
    assert "reverse-push" in report.rules
    (v,) = report.by_rule("reverse-push")
    assert v.action == 2 and "A" in v.message
    assert report.rules <= {"reverse-push", "goal"}


def test_object_not_at_goal():
    task = basic_task()
    actions, _ = basic_actions(push_length=0.9)
    report = verify_plan(task, make_plan(task, actions))
    assert report.rules == {"goal"}
    (v,) = report.violations
    assert v.action is None and v.objects == ("A",) and "0.1000 m" in v.message
    # within a looser tolerance it passes
    assert verify_plan(task, make_plan(task, actions), position_tol=0.11).ok


def test_goal_heading_tolerance_modulo_symmetry():
    task = basic_task(a_goal=(2.0, 3.0, HALF_PI + 0.03))  # = 0.03 modulo a square's symmetry
    actions, _ = basic_actions()
    report = verify_plan(task, make_plan(task, actions))
    assert report.rules == {"goal"}
    assert verify_plan(task, make_plan(task, actions), heading_tol=0.031).ok


def test_jump_in_the_path():
    task = basic_task()
    start = (2.0, 0.8, HALF_PI)
    t1 = segment(start, [(0.0, 1, 0.3)])
    t2 = segment((2.0, 1.15, HALF_PI), [(0.0, 1, 0.4)])  # 5 cm ahead of where t1 ends
    actions, _ = basic_actions()
    report = verify_plan(task, make_plan(task, [transit(t1, t2), actions[1]]))
    assert report.rules == {"continuity"}
    (v,) = report.violations
    assert (v.action, v.segment) == (0, 1) and v.s == pytest.approx(0.3)
    assert "0.05 m" in v.message


def test_start_pose_mismatch():
    task, plan = correct_plan()
    moved = make_plan(task, list(plan.actions), robot_start=(2.0, 0.7, HALF_PI))
    report = verify_plan(task, moved)
    assert report.rules == {"continuity"}
    assert report.violations[0].action is None
    # and a first segment that does not start at the task's start
    actions, _ = basic_actions(start=(2.0, 0.7, HALF_PI))
    report = verify_plan(task, make_plan(task, actions))
    assert report.rules == {"continuity"}
    assert (report.violations[0].action, report.violations[0].segment) == (0, 0)


def test_transit_through_an_object_is_a_collision():
    task = basic_task()
    through = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 1.5)])  # drives through A at (2, 2)
    report = verify_plan(task, make_plan(task, [transit(through)]))
    assert "collision" in report.rules
    (v,) = report.by_rule("collision")
    assert v.action == 0 and v.objects == ("A",) and "robot footprint overlaps object A" in v.message
    assert report.rules == {"collision", "goal"}  # A was never pushed (a transit moves nothing)


def test_object_fields_disagreeing_with_tracked_poses():
    task = basic_task()
    actions, _ = basic_actions()
    t, p = actions
    altered = p.model_copy(update={"object_after": Pose2(x=2.0, y=3.1, theta=0.0)})
    report = verify_plan(task, make_plan(task, [t, altered]))
    assert report.rules == {"object-moved"}
    assert "object_after of A" in report.violations[0].message
    wrong_before = p.model_copy(update={"object_before": Pose2(x=2.05, y=2.0, theta=0.0)})
    assert verify_plan(task, make_plan(task, [t, wrong_before])).rules == {"object-moved"}
    # a transit that claims to move an object
    claims = t.model_copy(update={"object": "B", "object_after": Pose2(x=1.0, y=4.2, theta=0.0)})
    report = verify_plan(task, make_plan(task, [claims, p]))
    assert report.rules == {"object-moved"}
    assert report.violations[0].action == 0 and "names object 'B'" in report.violations[0].message


def test_push_structure():
    task = basic_task()
    t, p = basic_actions()[0]
    for update, text in (
        ({"object": "Z"}, "not an object of the task"),
        ({"face": 7}, "faces 0 to 3"),
        ({"face": None}, "gives no face"),
    ):
        bad = p.model_copy(update=update)
        report = verify_plan(task, make_plan(task, [t, bad]))
        assert "action" in report.rules and text in report.by_rule("action")[0].message


def test_contact_missing():
    task = basic_task()
    start = (2.0, 0.8, HALF_PI)
    t = segment(start, [(0.0, 1, 0.65)])  # stops 10 cm short of the pushing pose
    p = segment(end_of(t), [(0.0, 1, 1.1)])
    report = verify_plan(task, make_plan(task, [transit(t), push("A", FACE_MINUS_Y, p)]))
    assert "contact" in report.rules
    (v,) = report.by_rule("contact")
    assert v.action == 1 and v.s == 0.0 and v.objects == ("A",) and "0.1 m" in v.message


def test_footprint_outside_the_workspace():
    task = basic_task()
    actions, p_push = basic_actions()
    start = (2.0, 0.8, HALF_PI)
    # reverse until the rear (0.12 m behind the axle) is 8 cm beyond the wall, then come back
    t = segment(start, [(0.0, -1, 0.76), (0.0, 1, 0.76 + 0.75)])
    report = verify_plan(task, make_plan(task, [transit(t), actions[1]]))
    assert report.rules == {"workspace"}
    (v,) = report.violations
    assert v.action == 0 and "robot footprint leaves the workspace" in v.message
    assert v.count > 1 and v.s == pytest.approx(0.68, abs=0.011)


def test_carried_object_outside_the_workspace():
    task = make_task({"A": (2.0, 4.6, 0.0)}, {"A": (2.0, 4.6, 0.0)})
    p_push = FOOTPRINT.pushing_pose(np.array([2.0, 4.6, 0.0]), SQUARE, FACE_MINUS_Y)
    t = segment((2.0, 3.0, HALF_PI), [(0.0, 1, float(p_push[1] - 3.0))])
    out_and_back = [segment(p_push, [(0.0, 1, 0.6)])]
    task = task.model_copy(
        update={"robot": task.robot.model_copy(update={"start": Pose2(x=2.0, y=3.0, theta=HALF_PI)})}
    )
    report = verify_plan(task, make_plan(task, [transit(t), push("A", FACE_MINUS_Y, *out_and_back)]))
    assert "workspace" in report.rules
    assert any("pushed object A leaves the workspace" in v.message for v in report.by_rule("workspace"))


def test_wrong_task_hash():
    task, plan = correct_plan()
    report = verify_plan(task, make_plan(task, list(plan.actions), hash_="0" * 64))
    assert report.rules == {"task-hash"}
    assert "plan was made for a different task" in report.violations[0].message
    other = basic_task(a_goal=(2.0, 3.0, 0.0), b=(0.8, 4.3, 0.0))
    assert "task-hash" in verify_plan(other, plan).rules


def test_non_finite_pieces_are_reported_not_raised():
    task, plan = correct_plan()
    bad_piece = Piece.model_construct(curvature=float("nan"), gear=1, length=0.1)
    seg = plan.actions[0].segments[0]
    seg = seg.model_copy(update={"pieces": [*seg.pieces, bad_piece]})
    action = plan.actions[0].model_copy(update={"segments": [seg]})
    report = verify_plan(task, plan.model_copy(update={"actions": [action, plan.actions[1]]}))
    assert "malformed" in report.rules and not report.ok


def test_bad_arguments():
    task, plan = correct_plan()
    with pytest.raises(ValueError, match="spacing"):
        verify_plan(task, plan, spacing=0)
    with pytest.raises(ValueError, match="position_tol"):
        verify_plan(task, plan, position_tol=-1)


# ----------------------------------------------------------------------------- speed
def eight_object_plan():
    """8 blocks in lanes 0.45 m apart, each pushed 1.4 m along +y.  Each transit reverses
    down the emptied lane, then drives an S-curve at exactly rho_np into the next lane's
    pushing pose (from below).  About 41 m of path in total."""
    lanes = [0.4 + 0.45 * i for i in range(8)]
    objects = {f"b{i}": (x, 1.95, 0.0) for i, x in enumerate(lanes)}
    goals = {f"b{i}": (x, 3.35, 0.0) for i, x in enumerate(lanes)}
    task = make_task(objects, goals, start=(lanes[0], 0.3, HALF_PI))
    R = task.robot.rho_transit
    alpha = math.acos(1.0 - 0.45 / (2.0 * R))
    rise = 2 * R * math.sin(alpha)
    actions = []
    pose = np.array([lanes[0], 0.3, HALF_PI])
    for i in range(len(lanes)):
        p_push = FOOTPRINT.pushing_pose(np.array(objects[f"b{i}"]), SQUARE, FACE_MINUS_Y)
        if i == 0:
            t = segment(pose, [(0.0, 1, p_push[1] - pose[1])])
        else:
            down = pose[1] - (p_push[1] - rise)
            t = segment(pose, [(0.0, -1, down), (-1 / R, 1, R * alpha), (1 / R, 1, R * alpha)])
        end = end_of(t)
        assert np.allclose(end, p_push, atol=1e-9), (end, p_push)
        p = segment(p_push, [(0.0, 1, 1.4)])
        actions += [
            transit(t),
            push(f"b{i}", FACE_MINUS_Y, p, before=objects[f"b{i}"], after=carried(end_of(p))),
        ]
        pose = end_of(p)
        assert np.allclose(carried(pose), goals[f"b{i}"], atol=1e-9)
    return task, make_plan(task, actions)


def test_eight_object_plan_is_valid_and_fast():
    task, plan = eight_object_plan()
    assert 38.0 < plan.metrics.path_length < 45.0
    verify_plan(task, plan)  # warm-up (imports, caches)
    t0 = time.perf_counter()
    report = verify_plan(task, plan)
    elapsed = time.perf_counter() - t0
    assert report.ok, report.format()
    assert report.n_samples >= 4000
    assert elapsed < 0.5, elapsed


def test_eight_object_plan_with_a_displaced_block_reports_runs():
    task, plan = eight_object_plan()
    objects = {o.name: o.pose.as_tuple() for o in task.objects}
    objects["b7"] = (objects["b7"][0] - 0.25, 2.2, 0.0)  # moved towards lane 6
    goals = {g.name: g.pose.as_tuple() for g in task.goals}
    moved = make_task(objects, goals, start=task.robot.start.as_tuple())
    report = verify_plan(moved, plan)
    assert report.rules == {"collision", "task-hash", "contact", "object-moved"}
    hits = report.by_rule("collision")
    # the robot grazes b7 in lane 6, during the transit and the push of b6: one run each
    assert [(v.action, v.objects) for v in hits] == [(13, ("b7",)), (14, ("b7",))]
    assert all(v.count > 50 for v in hits)
    (contact,) = report.by_rule("contact")
    assert contact.action == 15 and contact.objects == ("b7",)


# ----------------------------------------------------------------------------- files and CLI
def cli_app() -> typer.Typer:
    app = typer.Typer(add_completion=False, pretty_exceptions_enable=False)
    app.command("verify")(verify)
    app.command("export")(export)
    return app


def write_task(task: Task, path) -> None:
    path.write_text(json.dumps(task.model_dump(mode="json")), encoding="utf-8")


def test_plan_file_round_trip(tmp_path):
    task, plan = correct_plan()
    path = tmp_path / "plan.json"
    save_plan(plan, path)
    assert load_plan(path) == plan
    with pytest.raises(InputError, match="exists"):
        save_plan(plan, path)
    save_plan(plan, path, force=True)


@pytest.mark.parametrize(
    "text,expected",
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "JSON object at the top level"),
        ('{"version": 3}', "version 3 is not supported"),
        (
            '{"version": 1, "robot_start": [0, 0], "actions": [{"kind": "fly", "segments": []}]}',
            "actions[0].kind",
        ),
        ('{"robot_start": [0, 0, NaN]}', "NaN is not allowed"),
    ],
)
def test_malformed_plan_files(tmp_path, text, expected):
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_plan(path)
    message = str(info.value)
    assert expected in message and str(path) in message
    assert "pydantic.dev" not in message and "Traceback" not in message
    assert info.value.exit_code == 2


def test_missing_plan_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_plan(tmp_path / "nope.json")


def test_verify_command_exit_codes(tmp_path):
    task, plan = correct_plan()
    task_path, plan_path = tmp_path / "task.json", tmp_path / "plan.json"
    write_task(task, task_path)
    save_plan(plan, plan_path)
    runner = CliRunner()
    ok = runner.invoke(cli_app(), ["verify", str(task_path), str(plan_path)])
    assert ok.exit_code == 0, ok.output
    assert "OK" in ok.stdout and len(ok.stdout.strip().splitlines()) == 1

    actions, _ = basic_actions(push_length=0.9)
    bad_path = tmp_path / "bad_plan.json"
    save_plan(make_plan(task, actions), bad_path)
    bad = runner.invoke(cli_app(), ["verify", str(task_path), str(bad_path)])
    assert bad.exit_code == 1
    assert "goal" in bad.stdout and "object A" in bad.stdout

    actions, _ = basic_actions(push_pieces=[(0.0, 1, 0.5), (0.9, 1, 0.1)])
    curved = tmp_path / "curved.json"
    save_plan(make_plan(task, actions), curved)
    result = runner.invoke(cli_app(), ["verify", str(task_path), str(curved)])
    assert result.exit_code == 1 and "action 1 (push A), segment 0, s=0.500 m" in result.stdout

    (tmp_path / "broken.json").write_text("{", encoding="utf-8")
    broken = runner.invoke(cli_app(), ["verify", str(task_path), str(tmp_path / "broken.json")])
    assert broken.exit_code == 2 and "not valid JSON" in broken.stderr
    missing = runner.invoke(cli_app(), ["verify", str(tmp_path / "none.yaml"), str(plan_path)])
    assert missing.exit_code == 2


def test_contact_within_pose_tolerance_is_touching_not_collision():
    """A transit ending 0.5 um deep in the face it will push is within the 1e-6 contact
    tolerance: neither a collision nor a contact violation."""
    task = basic_task()
    t = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 0.75 + 5e-7)])
    p = segment(end_of(t), [(0.0, 1, 1.0 - 5e-7)])
    report = verify_plan(task, make_plan(task, [transit(t), push("A", FACE_MINUS_Y, p)]))
    assert report.ok, report.format()
    deeper = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 0.75 + 1e-4)])
    report = verify_plan(task, make_plan(task, [transit(deeper)]))
    assert "collision" in report.rules


def test_reported_metrics_must_match_the_actions():
    task, plan = correct_plan()
    inflated = plan.model_copy(update={"metrics": plan.metrics.model_copy(update={"pushing_length": 0.5})})
    report = verify_plan(task, inflated)
    assert report.rules == {"metrics"}
    assert "metrics.pushing_length says 0.5" in report.violations[0].message
