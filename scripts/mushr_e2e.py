"""End-to-end figures of the MuSHR executor on mushr-sim (docs/execution.md, issue 14).

usage: .venv/bin/python scripts/mushr_e2e.py [--physics kinematic|drake] [--speedup X] [--controller NAME]
       [--pose-timeout S] [--object-feedback] [--fault SPEC]... [--record-dir DIR]
       TASK PLAN [TASK PLAN ...]

Runs each plan on a fresh simulated car (a child process) and prints,
per plan: outcome, the largest object error to its goal (m, rad), whether every object is
within 3 cm / 0.1 rad, the median and largest cross-track error, and the command stream's
p99 interval, both as the executor sent it and as the car received it (simulated time).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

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
    # The executor's pose limit is in its clock (wall x speedup): the default 0.2 s is only
    # 0.1 s of wall time at --speedup 2, which a loaded 2-core machine does not always give a
    # process.  --pose-timeout 0.4 at --speedup 2 keeps the 0.2 s of wall time a real car has.
    ap.add_argument("--pose-timeout", type=float, default=0.2, help="executor's pose limit, in its clock (s)")
    ap.add_argument("--record-dir", default=None, help="write each run's record (TASKSTEM.jsonl) here")
    ap.add_argument("--fault", action="append", default=[], help="mushr-sim fault, e.g. nudge:b2:0.1,0@+20")
    ap.add_argument("files", nargs="+")
    args = ap.parse_args()
    pairs = list(zip(args.files[::2], args.files[1::2], strict=True))
    load = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"
    print(f"# {args.physics} physics, speedup {args.speedup:g}, {args.controller}, load average {load}", flush=True)
    print(
        "task | outcome | worst object (m, rad) | all within 3 cm/0.1 rad | cross-track median / max (cm) | p99 interval sent / received (ms) | wall s | load after"
    )
    for task_file, plan_file in pairs:
        task, plan = load_task(task_file), load_plan(plan_file)
        t0 = time.monotonic()
        config = SimConfig(speedup=args.speedup, step=0.02 if args.physics == "drake" else SimConfig.step)
        faults = [parse_fault(f) for f in args.fault]
        with SimProcess(task, config, faults=faults, physics=args.physics) as sim:
            record = None
            if args.record_dir:
                record = Path(args.record_dir) / f"{Path(task_file).stem}.{args.physics}.{args.controller}.jsonl"
            report = MushrExecutor(
                url=sim.url,
                time_scale=args.speedup,
                object_feedback=args.object_feedback,
                controller=args.controller,
                pose_timeout=args.pose_timeout,
                record=record,
                force=True,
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
            f"{report.command_interval_p99 * 1000:.0f} / {p99_rx * 1000:.0f} | {time.monotonic() - t0:.0f} | load {Path('/proc/loadavg').read_text().split()[0]}",
            flush=True,
        )
        if len(received) > 1:
            # where a late command was late: the interval between stamps is the executor's
            # sending (its clock, the same rate as the simulator's); arrival minus stamp, less
            # its smallest value, is the delay added between the two (transport, the
            # simulator's reading)
            stamps = np.array([c[1] for c in rec.commands])
            lag = (received - stamps) - float(np.min(received - stamps))
            print(
                f"    stamps p99 interval {np.percentile(np.diff(stamps), 99) * 1000:.0f} ms; "
                f"arrival lag median / p99 / max {np.median(lag) * 1000:.0f} / "
                f"{np.percentile(lag, 99) * 1000:.0f} / {lag.max() * 1000:.0f} ms",
                flush=True,
            )
        if not report.completed:
            print(f"    {report.message}", flush=True)


if __name__ == "__main__":
    main()
