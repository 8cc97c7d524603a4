"""The timed trajectory (`relotamp.plan.timing`), the kinematic bicycle, the robot's driving
limits and the timed CSV of `relotamp export` / `plan --trajectory`."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA
from pydantic import ValidationError
from test_verifier import correct_plan, eight_object_plan, make_plan

from relotamp.geometry.bicycle import BicycleCar, bicycle_step, rollout
from relotamp.geometry.se2 import wrap_angle
from relotamp.interfaces import CarLimits
from relotamp.interfaces.segments import integrate_pieces
from relotamp.plan.io import save_plan
from relotamp.plan.model import PUSH_KINDS
from relotamp.plan.timing import TIMED_CSV_HEADER, speed_profile, time_plan
from relotamp.plan.trajectory import CSV_HEADER, sample_plan, trajectory_csv
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task
from relotamp.task.model import Robot
from relotamp.testing.controller_checks import straight_trajectory

ROOM = DATA / "rooms" / "needs_prerelocation.yaml"


@pytest.fixture(scope="module")
def real():
    """(task, plan) of a real relopush-b plan with a prerelocation and Hybrid A* cusps."""
    task = load_task(ROOM)
    result = plan_task(task, method="relopush-b", budget=30, seed=0)
    assert result.success, result.message
    return task, result.plan


def plans(real):
    task, plan = eight_object_plan()
    return [("eight", task, plan), ("real", *real)]


def read(text: str) -> dict[str, np.ndarray]:
    rows = list(csv.DictReader(io.StringIO(text)))
    out = {k: np.array([float(r[k]) for r in rows]) for k in ("s", "x", "y", "theta", "gear", "t", "v", "steering")}
    out["pushing"] = np.array([r["pushing"] for r in rows], dtype=object)
    return out


def test_csv_obeys_speed_and_acceleration_limits(real):
    for label, task, plan in plans(real):
        r = task.robot
        c = read(trajectory_csv(plan, robot=r))
        v, s, t, gear = c["v"], c["s"], c["t"], c["gear"]
        pushing = c["pushing"] != ""
        assert np.abs(v[pushing]).max() <= r.push_speed + 1e-9, label
        assert np.abs(v[~pushing]).max() <= r.transit_speed + 1e-9, label
        assert np.abs(v).max() > 0.9 * r.push_speed, label  # the car does drive
        ds = np.diff(s)
        assert (np.abs(np.diff(v**2)) <= 2 * r.max_acceleration * ds + 1e-7).all(), label  # CSV: 1e-9 digits
        # the sign of v is the gear
        assert (np.sign(v[v != 0]) == gear[v != 0]).all(), label
        # full stops: start, end, both rows of every cusp, the end of every push action
        assert v[0] == 0 and v[-1] == 0
        cusp = np.flatnonzero(gear[1:] != gear[:-1])
        assert len(cusp) > 0, label
        assert (v[cusp] == 0).all() and (v[cusp + 1] == 0).all(), label
        timed = time_plan(plan, r)
        for ai, action in enumerate(plan.actions):
            rows = np.flatnonzero(timed.action == ai)
            if action.kind in PUSH_KINDS and len(rows):
                assert v[rows[-1]] == 0, f"{label}: push action {ai} does not end at rest"
        # time strictly increases with travel; duplicated rows (cusps, joins) share it
        dt = np.diff(t)
        assert (dt[ds > 1e-12] > 0).all() and (dt[ds <= 1e-12] == 0).all(), label


def test_trapezoid_and_triangle_durations():
    r = Robot()
    tr = straight_trajectory()  # 1.2 m transit: cruise at transit speed
    v, a, length = r.transit_speed, r.max_acceleration, 1.2
    assert tr.duration == pytest.approx(length / v + v / a, rel=1e-3)
    assert np.abs(tr.v).max() == pytest.approx(v)
    # short: triangular, peak sqrt(a * L) below the cruise speed
    s = np.linspace(0.0, 0.1, 101)
    cap = np.full_like(s, 0.38)
    cap[[0, -1]] = 0.0
    prof = speed_profile(s, cap, a)
    assert prof.max() == pytest.approx(math.sqrt(a * 0.1), rel=1e-3)


def test_transit_meets_push_at_the_lower_limit(real):
    task, plan = real
    tr = time_plan(plan, task.robot)
    starts = [
        i for i in range(1, len(tr)) if tr.pushing[i] != "" and tr.pushing[i - 1] == "" and tr.gear[i] == tr.gear[i - 1]
    ]
    assert starts, "the plan has a push entered without a gear change"
    for i in starts:
        assert abs(tr.v[i - 1]) <= task.robot.push_speed + 1e-12


def test_steering_reproduces_the_path_open_loop(real):
    for label, task, plan in plans(real):
        tr = time_plan(plan, task.robot)
        ds = np.diff(tr.s)
        pose, drift = tr.pose[0].copy(), 0.0
        for i in np.flatnonzero(ds > 0):
            if np.hypot(*(pose[:2] - tr.pose[i, :2])) > 1e-6:  # a jump between segments
                pose = tr.pose[i].copy()
            pose = integrate_pieces(pose, np.tan(tr.steering[i]) / r_wheelbase(task), tr.gear[i + 1] * ds[i])
            drift = max(drift, float(np.hypot(*(pose[:2] - tr.pose[i + 1, :2]))))
        assert drift < 1e-9, label


def r_wheelbase(task) -> float:
    return task.robot.wheelbase


def test_bicycle_driven_by_clock_follows_the_reference(real):
    """Feeding v(t) and steering(t) to the bicycle at 200 Hz drifts only a little."""
    task, plan = real
    tr = time_plan(plan, task.robot)
    first, last = tr.runs[1]
    t0, t1 = tr.t[first], tr.t[last]
    lim = CarLimits(task.robot.wheelbase, 1.0, 1e6, 10.0, 1e6)
    car = BicycleCar(lim, tr.pose[first].copy())
    dt = 1 / 200
    for t in np.arange(t0, t1, dt):
        ref = tr.sample_at(t + dt)
        car.step(ref.v, tr.sample_at(t + 0.5 * dt).steering, dt)
    end = tr.pose[last]
    assert np.hypot(*(car.pose[:2] - end[:2])) < 0.01
    assert abs(float(wrap_angle(car.pose[2] - end[2]))) < 0.02


def test_sample_at_rows_and_between(real):
    task, plan = real
    tr = time_plan(plan, task.robot)
    for i in (0, 5, len(tr) // 2, len(tr) - 1):
        p = tr.sample_at(float(tr.t[i]))
        assert p.s == pytest.approx(tr.s[i], abs=1e-9)
        assert p.pose[:2] == pytest.approx(tr.pose[i, :2], abs=1e-9)
    ts = np.linspace(0, tr.duration, 500)
    s = np.array([tr.sample_at(t).s for t in ts])
    assert (np.diff(s) >= -1e-12).all()
    assert tr.sample_at(-1.0).s == 0.0 and tr.sample_at(tr.duration + 5).s == pytest.approx(tr.length)
    mid = tr.sample_at(0.5 * (tr.t[10] + tr.t[11]))
    assert tr.s[10] < mid.s < tr.s[11] and mid.index in (10, 11)
    assert abs(mid.v) <= task.robot.transit_speed


def test_runs_split_at_every_stop(real):
    task, plan = real
    tr = time_plan(plan, task.robot)
    assert tr.runs[0, 0] == 0 and tr.runs[-1, 1] == len(tr) - 1
    for first, last in tr.runs:
        assert tr.v[first] == 0 and tr.v[last] == 0
        inner = tr.gear[first + 1 : last + 1]
        assert (inner == inner[0]).all()  # one gear per run
        assert (tr.v[first + 1 : last] != 0).all()  # no stop inside a run
    assert tr.run_of(int(tr.runs[1, 0]) + 1) == 1


def test_old_six_column_readers_still_work():
    task, plan = correct_plan()
    new = trajectory_csv(plan, robot=task.robot).splitlines()
    old = sample_plan(plan).to_csv().splitlines()
    assert tuple(new[0].split(",")) == TIMED_CSV_HEADER and TIMED_CSV_HEADER[:6] == CSV_HEADER
    assert len(new) == len(old)
    for a, b in zip(new, old, strict=True):  # by position: the first six fields are unchanged
        assert a.split(",")[:6] == b.split(",")
    by_name = list(csv.DictReader(io.StringIO("\n".join(new))))
    assert float(by_name[0]["x"]) == pytest.approx(2.0) and by_name[-1]["pushing"] == "A"


def test_plan_without_actions_is_one_sample_at_rest():
    task, _ = correct_plan()
    tr = time_plan(make_plan(task, []), task.robot)
    assert len(tr) == 1 and tr.duration == 0.0 and len(tr.runs) == 0
    assert tr.sample_at(1.0).pose == pytest.approx(task.robot.start.as_tuple())
    assert len(tr.to_csv().splitlines()) == 2


def test_bad_limits_are_rejected():
    _, plan = correct_plan()
    with pytest.raises(ValueError, match="push_speed"):
        time_plan(plan, type("R", (), {"push_speed": 0.0, "transit_speed": 1, "max_acceleration": 1, "wheelbase": 1})())


def test_robot_driving_limits():
    r = Robot()
    assert (r.push_speed, r.transit_speed, r.max_acceleration) == (0.295, 0.38, 0.73)
    assert r.max_steering > math.atan(r.wheelbase / r.rho_transit)
    lim = r.car_limits()
    assert lim == CarLimits(r.wheelbase, r.max_steering, r.max_steering_rate, 0.38, 0.73)
    for field in ("push_speed", "transit_speed", "max_acceleration", "max_steering", "max_steering_rate"):
        for bad in (0.0, -1.0, math.inf, math.nan):
            with pytest.raises(ValidationError, match=field):
                Robot(**{field: bad})
    with pytest.raises(ValidationError, match="max_steering"):
        Robot(max_steering=2.0)
    assert Robot(push_speed=0.2).car_limits().max_speed == 0.38


def test_example_task_files_still_load():
    root = DATA.parent.parent
    for path in sorted((root / "examples" / "tasks").glob("*.yaml")) + sorted((DATA / "rooms").glob("*.yaml")):
        assert load_task(path).robot.push_speed == 0.295


def test_bicycle_limits_and_batched_rollout():
    lim = CarLimits(0.29, 0.34, 2.0, 0.38, 0.73)
    pose, v, d = bicycle_step(lim, np.zeros(3), 0.0, 0.0, 5.0, 1.0, 0.1)
    assert v == pytest.approx(0.073) and d == pytest.approx(0.2)  # rate-limited, not clamped yet
    _, v, d = bicycle_step(lim, np.zeros(3), 0.38, 0.3, 5.0, 1.0, 1.0)
    assert v == 0.38 and d == 0.34  # clamped to the limits
    rng = np.random.default_rng(0)
    cs, cd = rng.uniform(-0.5, 0.5, (4, 7)), rng.uniform(-0.5, 0.5, (4, 7))
    poses, speeds, steers = rollout(lim, np.array([1.0, 2.0, 0.3]), 0.1, 0.05, cs, cd, 0.05)
    for k in range(4):
        car = BicycleCar(lim, np.array([1.0, 2.0, 0.3]), 0.1, 0.05)
        for j in range(7):
            car.step(cs[k, j], cd[k, j], 0.05)
            assert car.pose == pytest.approx(poses[k, j]) and car.speed == pytest.approx(speeds[k, j])
    # reversing with left steering turns the heading clockwise (theta' = v tan(delta) / L)
    car = BicycleCar(lim, np.zeros(3), -0.2, 0.3)
    car.step(-0.2, 0.3, 0.5)
    assert car.pose[2] < 0 and car.pose[0] < 0 and car.pose[1] > 0


def test_export_uses_the_task_robot_or_says_it_uses_the_default(tmp_path, real):
    task, plan = real
    plan_path = tmp_path / "plan.json"
    save_plan(plan, plan_path)
    out = tmp_path / "a.csv"
    result = run_cli("export", str(plan_path), "-t", str(out), "--task", str(ROOM))
    assert result.exit_code == 0, result.output
    assert "robot of" in result.output
    assert out.read_text() == trajectory_csv(plan, robot=task.robot)
    result = run_cli("export", str(plan_path), "-t", str(tmp_path / "b.csv"))
    assert result.exit_code == 0 and "default robot" in result.output
    other = DATA / "rooms" / "blocked_push.yaml"
    result = run_cli("export", str(plan_path), "-t", str(tmp_path / "c.csv"), "--task", str(other))
    assert result.exit_code == 2 and "another task" in result.output
    assert not (tmp_path / "c.csv").exists()


def test_driving_limits_leave_the_task_hash_alone():
    """Plans made before the driving limits existed still match their task."""
    from relotamp.plan.io import load_plan
    from relotamp.plan.model import task_hash
    from relotamp.plan.verifier import verify_plan

    task = load_task(ROOM)
    old = load_plan(DATA / "plans" / "old_needs_prerelocation.json")
    assert verify_plan(task, old).ok
    slower = task.model_copy(update={"robot": task.robot.model_copy(update={"push_speed": 0.1, "max_steering": 0.3})})
    assert task_hash(slower) == task_hash(task)
    moved = task.model_copy(update={"robot": task.robot.model_copy(update={"wheelbase": 0.3})})
    assert task_hash(moved) != task_hash(task)
