"""How closely a controller tracks real plans, without physics: the kinematic bicycle (the
simulator's own car model, 50 Hz) driven closed loop along each plan's timed trajectory.

    python scripts/tracking_errors.py --task T.yaml ... --plan P.json ... [--controller NAME]
        [--option NAME=VALUE ...] [--json out.json]

Per plan: the largest cross-track error (the tracker's own projection), the largest heading
error against the reference at the car's progress, and at the end of every push the car's
position and heading error against the push's last path pose, with the error that puts on
the carried object's centre if it stayed on the bumper (`object`).  Why a script: the car
in `relotamp simulate` is kinematic, so this isolates the tracker's share of the errors in
a fraction of a second per plan, where a Drake run takes minutes.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from relotamp.geometry.bicycle import BicycleCar
from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.se2 import wrap_angle
from relotamp.plan.model import PUSH_KINDS
from relotamp.plan.timing import time_plan
from relotamp.plan.tracking import create_controller

RATE = 50.0


def _option(text: str) -> tuple[str, object]:
    name, _, value = text.partition("=")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError:
        return name, value


def measure(task, plan, controller) -> dict:
    """Drive `controller` along `plan` and return the error figures (m, rad)."""
    traj = time_plan(plan, task.robot)
    limits = task.robot.car_limits()
    tracker = controller.start(traj, limits)
    car = BicycleCar(limits, traj.pose[0].copy())
    dt, t, limit = 1.0 / RATE, 0.0, 2.0 * traj.duration + 10.0
    max_ct = max_head = 0.0
    run_end_pose = {}
    prog = tracker.progress
    last_run = prog.run
    while not tracker.finished and t < limit:
        cmd = tracker.command(t, car.state())
        if prog.run != last_run:  # the tracker has left a run: the car rests at its end
            run_end_pose[last_run] = car.pose.copy()
            last_run = prog.run
        max_ct = max(max_ct, tracker.cross_track_error)
        if not prog.done:
            ref = prog.pose_at(np.array(min(prog.s, prog.s_end)))
            max_head = max(max_head, abs(float(wrap_angle(car.pose[2] - ref[2]))))
        car.step(cmd.speed, cmd.steering, dt)
        t += dt
    run_end_pose.setdefault(last_run, car.pose.copy())
    r = task.robot
    fp = RobotFootprint(rear=r.rear, front=r.front, width=r.width)
    pushes = []
    for k, (_, last) in enumerate(traj.runs):
        ai = int(traj.action[last])
        action = plan.actions[ai]
        is_push_end = action.kind in PUSH_KINDS and (last + 1 >= len(traj) or traj.action[last + 1] != ai)
        if not is_push_end or k not in run_end_pose:
            continue
        planned, actual = traj.pose[last], run_end_pose[k]
        poly = task.object(action.object).shape.polygon()
        obj_plan = fp.carried_object_pose(planned, poly, action.face)
        obj_real = fp.carried_object_pose(actual, poly, action.face)
        pushes.append(
            {
                "action": ai,
                "object": action.object,
                "car": float(math.hypot(*(actual[:2] - planned[:2]))),
                "heading": float(abs(wrap_angle(actual[2] - planned[2]))),
                "object_error": float(math.hypot(*(obj_real[:2] - obj_plan[:2]))),
            }
        )
    return {
        "finished": tracker.finished,
        "time": t,
        "duration": traj.duration,
        "max_cross_track": max_ct,
        "max_heading": max_head,
        "pushes": pushes,
    }


def main(argv: list[str] | None = None) -> int:
    from relotamp.plan.io import load_plan
    from relotamp.task.loader import load_task

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", action="append", required=True)
    ap.add_argument("--plan", action="append", required=True)
    ap.add_argument("--controller", default="pure-pursuit")
    ap.add_argument("--option", action="append", default=[], type=_option, help="NAME=VALUE of the controller")
    ap.add_argument("--json", help="write the per-plan figures here")
    args = ap.parse_args(argv)
    if len(args.task) != len(args.plan):
        ap.error("give one --task per --plan")
    controller = create_controller(args.controller, **dict(args.option))
    rows = []
    print("plan | max cross-track mm | max heading rad | push end: car mm (max) | heading rad (max) | object mm (max)")
    for tp, pp in zip(args.task, args.plan, strict=True):
        m = measure(load_task(tp), load_plan(pp), controller)
        m["plan"] = pp
        rows.append(m)
        p = m["pushes"]
        print(
            f"{pp} | {m['max_cross_track'] * 1e3:.1f} | {m['max_heading']:.3f} | "
            f"{max(x['car'] for x in p) * 1e3:.1f} | {max(x['heading'] for x in p):.3f} | "
            f"{max(x['object_error'] for x in p) * 1e3:.1f}" + ("" if m["finished"] else " | UNFINISHED")
        )
    allp = [x for m in rows for x in m["pushes"]]
    ct = np.array([m["max_cross_track"] for m in rows])
    obj = np.array([x["object_error"] for x in allp])
    head = np.array([x["heading"] for x in allp])
    print(
        f"max cross-track: median {np.median(ct) * 1e3:.1f} mm, max {ct.max() * 1e3:.1f} mm; "
        f"push ends ({len(allp)}): heading median {np.median(head):.4f} max {head.max():.4f} rad, "
        f"object median {np.median(obj) * 1e3:.1f} mm p90 {np.percentile(obj, 90) * 1e3:.1f} mm "
        f"max {obj.max() * 1e3:.1f} mm; unfinished {sum(not m['finished'] for m in rows)}"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
