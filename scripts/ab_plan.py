"""A/B of planner methods and options: plan instances one after another, one JSON line each,
and compare two such files (docs/benchmarks.md, "relopush-boss-v7: fewer seeds").

usage: .venv/bin/python scripts/ab_plan.py [--method ID] [--option NAME.KEY=VALUE ...] [--plans-dir DIR]
                                          [--clearance] -o OUT.jsonl SOURCE...
       .venv/bin/python scripts/ab_plan.py [--option ...] -o A.jsonl --paired B.jsonl [--b-option ...] SOURCE...
       .venv/bin/python scripts/ab_plan.py --compare A.jsonl B.jsonl

`relotamp bench` runs presets only; this runs any options, with a 60 s CPU budget per plan
(`--budget`).  Run the two sides at the same time (two processes) so that the machine's
load inflates their CPU times alike.  OUT is appended to, so a cut run can go on.

Each line also holds the CPU of the transit and transit-refinement phases, how many
transits the refinement replaced, and a digest of the plan's pushes (kind, object, face,
path), so the comparison tells plans with the same pushes from plans with the same
pushing length.  `--clearance` adds the planned clearance of every transit (the smallest
distance of the car's planned footprint to any object outside the 5 cm next to a push of
it, as `relotamp simulate` measures it; computed after the planning CPU is taken);
`--plans-dir` writes each plan there.

`--paired B.jsonl` plans each source twice in this one process, with `--option` (to OUT)
and with `--b-option` (to B.jsonl), A first on every other source: the two sides
alternate, so they see the same load while only one plan runs at a time (a source already
in a side's file is not planned again for that side).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from relotamp.cli.plan_commands import parse_options
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task


def push_digest(plan) -> str:
    """A digest of the plan's pushes: equal for plans whose pushes are the same."""
    pushes = [a.model_dump(mode="json") for a in plan.actions if a.kind != "transit"]
    return hashlib.sha256(json.dumps(pushes, sort_keys=True).encode()).hexdigest()[:16]


def transit_clearances(task, plan) -> list[float]:
    """Per transit action, the planned clearance (m) to the nearest object (`simulate`'s)."""
    from relotamp_drake_sim.run import planned_clearance

    from relotamp.plan.timing import time_plan

    traj = time_plan(plan, task.robot)
    out = []
    for ai, action in enumerate(plan.actions):
        if action.kind == "transit":
            c = [planned_clearance(task, plan, traj, ai, o.name) for o in task.objects]
            c = [v for v in c if math.isfinite(v)]
            out.append(min(c) if c else math.nan)
    return out


def plan_line(source: str, method: str, options: dict | None, budget: float, plans_dir=None, clearance=False) -> dict:
    """Plan one source on a CPU budget; its JSON line (and its plan in `plans_dir`)."""
    t0 = time.process_time()
    task = load_task(source)
    result = plan_task(task, method=method, budget=budget, budget_clock="cpu", options=options)
    cpu = time.process_time() - t0
    stats = result.context.stats
    phases = stats.phases
    line = {
        "ref": source,
        "ok": bool(result.success),
        "cpu": cpu,
        "plan_cpu": result.plan.meta.cpu_time if result.plan is not None else None,
        "push": result.plan.metrics.pushing_length if result.success else None,
        "path": result.plan.metrics.path_length if result.success else None,
        "calls": stats.optimizer_calls,
        "nodes": stats.dfs_nodes,
        "transit_cpu": phases["transit"].cpu_time if "transit" in phases else 0.0,
        "refine_cpu": phases["transit_refinement"].cpu_time if "transit_refinement" in phases else 0.0,
        "refined": stats.transits_refined,
        "pushes": push_digest(result.plan) if result.success else None,
    }
    if result.success and clearance:
        line["clearances"] = transit_clearances(task, result.plan)
    if result.success and plans_dir:
        from relotamp.plan.io import save_plan

        name = source.replace("scenario:", "").replace("#", "_").replace("/", "_")
        save_plan(result.plan, Path(plans_dir) / f"{name}.json")
    return line


def _write(f, line: dict, label: str = "") -> None:
    f.write(json.dumps(line) + "\n")
    f.flush()
    print(label + line["ref"], "ok" if line["ok"] else "FAIL", f"{line['cpu']:.1f} s CPU", flush=True)


def run(
    sources: list[str], out: str, method: str, options: dict, budget: float, plans_dir=None, clearance=False
) -> None:
    with open(out, "a") as f:
        for source in sources:
            _write(f, plan_line(source, method, options, budget, plans_dir, clearance))


def run_paired(sources, out_a, out_b, method, options_a, options_b, budget, clearance=False) -> None:
    """Each source with options A and with options B in this process, A first on every
    other source (so neither side always runs on the other's warm caches)."""
    done = {path: set(_read(path)) if os.path.exists(path) else set() for path in (out_a, out_b)}
    with open(out_a, "a") as fa, open(out_b, "a") as fb:
        sides = [("A ", fa, out_a, options_a), ("B ", fb, out_b, options_b)]
        for n, source in enumerate(sources):
            for label, f, path, options in sides if n % 2 == 0 else sides[::-1]:
                if source not in done[path]:
                    _write(f, plan_line(source, method, options, budget, clearance=clearance), label)


def _read(path: str) -> dict[str, dict]:
    with open(path) as f:
        return {r["ref"]: r for r in map(json.loads, f) if r}


def compare(path_a: str, path_b: str) -> None:
    """Per scenario: solved, median CPU, CPU ratio over the instances both solve, same plans."""
    a, b = _read(path_a), _read(path_b)
    families = defaultdict(list)
    for ref in a.keys() & b.keys():
        families[ref.split("#")[0]].append(ref)
    print(
        "| scenario | solved A / B | median CPU A / B (s) | CPU of both solved, B / A | same plan | mean push A / B (m) |"
    )
    print("|---|---|---|---|---|---|")
    for family, refs in sorted(families.items()):
        both = [r for r in refs if a[r]["ok"] and b[r]["ok"]]
        ratio = sum(b[r]["cpu"] for r in both) / max(1e-9, sum(a[r]["cpu"] for r in both))
        same = sum(
            a[r]["pushes"] == b[r]["pushes"]
            if "pushes" in a[r] and "pushes" in b[r]
            else abs(a[r]["push"] - b[r]["push"]) < 1e-6
            for r in both
        )
        push = [np.mean([side[r]["push"] for r in both]) if both else float("nan") for side in (a, b)]
        print(
            f"| {family} ({len(refs)}) | {sum(a[r]['ok'] for r in refs)} / {sum(b[r]['ok'] for r in refs)} | "
            f"{np.median([a[r]['cpu'] for r in refs]):.1f} / {np.median([b[r]['cpu'] for r in refs]):.1f} | "
            f"{ratio:.3f} | {same} of {len(both)} | {push[0]:.2f} / {push[1]:.2f} |"
        )
    both = [r for r in a.keys() & b.keys() if a[r]["ok"] and b[r]["ok"]]
    if both and all("transit_cpu" in side[r] for side in (a, b) for r in both):
        print()
        print("| over the instances both solve | A | B | ratio of sums, B / A |")
        print("|---|---|---|---|")
        for key, label in (
            ("plan_cpu", "planning CPU (the plan's cpu_time), sum / median (s)"),
            ("transit_cpu", "transit phase CPU, sum / median (s)"),
            ("refine_cpu", "transit refinement CPU, sum / median (s)"),
            ("path", "path length, sum / median (m)"),
        ):
            va, vb = ([side[r][key] for r in both] for side in (a, b))
            ratio = sum(vb) / sum(va) if sum(va) > 0 else float("nan")
            print(
                f"| {label} | {sum(va):.2f} / {np.median(va):.2f} | {sum(vb):.2f} / {np.median(vb):.2f} | {ratio:.3f} |"
            )
        refined = [sum(side[r]["refined"] for r in both) for side in (a, b)]
        print(f"| transits refined | {refined[0]} | {refined[1]} | |")
        if all("clearances" in side[r] for side in (a, b) for r in both):
            for label, fn in (
                ("smallest transit clearance per plan, median (mm)", lambda cs: np.median([np.nanmin(c) for c in cs])),
                ("plans with a transit within 10 mm of an object", lambda cs: sum(np.nanmin(c) < 0.01 for c in cs)),
                ("transits within 10 mm of an object", lambda cs: sum(int(np.sum(np.array(c) < 0.01)) for c in cs)),
                (
                    "transits within 20 mm of an object",
                    lambda cs: sum(int(np.sum(np.array(c) < 0.02 - 1e-4)) for c in cs),
                ),
            ):
                va, vb = (fn([side[r]["clearances"] for r in both]) for side in (a, b))
                cell = (lambda v: f"{1000 * v:.1f}") if "mm)" in label else (lambda v: f"{int(v)}")
                print(f"| {label} | {cell(va)} | {cell(vb)} | |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="relopush-boss")
    ap.add_argument("--option", action="append", default=[], help="NAME.KEY=VALUE, as relotamp plan --option")
    ap.add_argument("--budget", type=float, default=60.0, help="CPU seconds per plan")
    ap.add_argument("-o", "--out")
    ap.add_argument("--plans-dir", help="write each plan there (NAME_N.json)")
    ap.add_argument("--clearance", action="store_true", help="record every transit's planned clearance")
    ap.add_argument("--paired", metavar="B.jsonl", help="also plan each source with --b-option, alternately")
    ap.add_argument("--b-option", action="append", default=[], help="NAME.KEY=VALUE of the paired side B")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    ap.add_argument("sources", nargs="*", help="task files or scenario:NAME#I")
    args = ap.parse_args()
    if args.compare:
        compare(*args.compare)
    elif args.out and args.sources and args.paired:
        options_a, options_b = (parse_options(o) or None for o in (args.option, args.b_option))
        run_paired(args.sources, args.out, args.paired, args.method, options_a, options_b, args.budget, args.clearance)
    elif args.out and args.sources:
        if args.plans_dir:
            Path(args.plans_dir).mkdir(parents=True, exist_ok=True)
        opts = parse_options(args.option) or None
        run(args.sources, args.out, args.method, opts, args.budget, args.plans_dir, args.clearance)
    else:
        ap.error("give -o OUT and sources, or --compare A B")


if __name__ == "__main__":
    main()
