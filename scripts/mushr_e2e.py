"""End-to-end figures of the MuSHR executor on mushr-sim (docs/execution.md, issue 14).

usage: .venv/bin/python scripts/mushr_e2e.py [--physics kinematic|drake] [--speedup X] [--controller NAME]
       [--object-feedback] [--fault SPEC]...
       TASK PLAN [TASK PLAN ...]

Runs each plan on a fresh simulated car (a child process) and prints,
per plan: outcome, the largest object error to its goal (m, rad), whether every object is
within 3 cm / 0.1 rad, the median and largest cross-track error, and the command stream's
p99 interval, both as the executor sent it and as the car received it (simulated time).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from relotamp_mushr.executor import MushrExecutor

from relotamp.mushrsim.faults import parse_fault
from relotamp.mushrsim.runner import SimProcess
from relotamp.mushrsim.sim import SimConfig
from relotamp.plan.io import load_plan
from relotamp.replan import goal_error
from relotamp.task.loader import load_task


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speedup", type=float, default=1.0)
    ap.add_argument("--object-feedback", action="store_true")
    ap.add_argument("--physics", choices=("kinematic", "drake"), default="kinematic")
    ap.add_argument("--controller", default="pure-pursuit")
    ap.add_argument("--fault", action="append", default=[], help="mushr-sim fault, e.g. nudge:b2:0.1,0@+20")
    ap.add_argument("files", nargs="+")
    args = ap.parse_args()
    pairs = list(zip(args.files[::2], args.files[1::2], strict=True))
    print(
        "task | outcome | worst object (m, rad) | all within 3 cm/0.1 rad | cross-track median / max (cm) | p99 interval sent / received (ms) | wall s"
    )
    for task_file, plan_file in pairs:
        task, plan = load_task(task_file), load_plan(plan_file)
        t0 = time.monotonic()
        config = SimConfig(speedup=args.speedup, step=0.02 if args.physics == "drake" else SimConfig.step)
        faults = [parse_fault(f) for f in args.fault]
        with SimProcess(task, config, faults=faults, physics=args.physics) as sim:
            report = MushrExecutor(
                url=sim.url, time_scale=args.speedup, object_feedback=args.object_feedback, controller=args.controller
            ).run(task, plan)
            time.sleep(0.5 / args.speedup)
        rec = sim.record
        errors = [goal_error(task, o.name, rec.final[o.name]) for o in task.objects]
        worst = (max(e[0] for e in errors), max(e[1] for e in errors))
        ok = all(d <= 0.03 and h <= 0.1 for d, h in errors)
        received = np.array([c[0] for c in rec.commands])
        p99_rx = float(np.percentile(np.diff(received), 99)) if len(received) > 1 else 0.0
        print(
            f"{task_file} | {report.outcome} ({report.reason}{', ' + str(report.replans) + ' re-plans' if report.replans else ''}) | {worst[0]:.3f}, {worst[1]:.3f} | {ok} | "
            f"{report.cross_track_median * 100:.2f} / {report.cross_track_max * 100:.2f} | "
            f"{report.command_interval_p99 * 1000:.0f} / {p99_rx * 1000:.0f} | {time.monotonic() - t0:.0f}",
            flush=True,
        )
        if not report.completed:
            print(f"    {report.message}", flush=True)


if __name__ == "__main__":
    main()
