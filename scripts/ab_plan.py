"""A/B of planner methods and options: plan instances one after another, one JSON line each,
and compare two such files (docs/benchmarks.md, "relopush-boss-v7: fewer seeds").

usage: .venv/bin/python scripts/ab_plan.py [--method ID] [--option NAME.KEY=VALUE ...] -o OUT.jsonl SOURCE...
       .venv/bin/python scripts/ab_plan.py [--option ...] -o A.jsonl --paired B.jsonl [--b-option ...] SOURCE...
       .venv/bin/python scripts/ab_plan.py --compare A.jsonl B.jsonl

`relotamp bench` runs presets only; this runs any options, with a 60 s CPU budget per plan
(`--budget`).  Run the two sides at the same time (two processes) so that the machine's
load inflates their CPU times alike.  OUT is appended to, so a cut run can go on.
`--paired B.jsonl` plans each source twice in this one process, with `--option` (to OUT)
and with `--b-option` (to B.jsonl), A first on every other source: the two sides
alternate, so they see the same load while only one plan runs at a time (a source already
in a side's file is not planned again for that side).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import defaultdict

import numpy as np

from relotamp.cli.plan_commands import parse_options
from relotamp.planner.planner import plan_task
from relotamp.task.loader import load_task


def plan_line(source: str, method: str, options: dict | None, budget: float) -> dict:
    """Plan one source on a CPU budget; its JSON line."""
    t0 = time.process_time()
    result = plan_task(load_task(source), method=method, budget=budget, budget_clock="cpu", options=options)
    stats = result.context.stats
    return {
        "ref": source,
        "ok": bool(result.success),
        "cpu": time.process_time() - t0,
        "push": result.plan.metrics.pushing_length if result.success else None,
        "calls": stats.optimizer_calls,
        "nodes": stats.dfs_nodes,
    }


def _write(f, line: dict, label: str = "") -> None:
    f.write(json.dumps(line) + "\n")
    f.flush()
    print(label + line["ref"], "ok" if line["ok"] else "FAIL", f"{line['cpu']:.1f} s CPU", flush=True)


def run(sources: list[str], out: str, method: str, options: dict, budget: float) -> None:
    with open(out, "a") as f:
        for source in sources:
            _write(f, plan_line(source, method, options, budget))


def run_paired(sources, out_a, out_b, method, options_a, options_b, budget) -> None:
    """Each source with options A and with options B in this process, A first on every
    other source (so neither side always runs on the other's warm caches)."""
    done = {path: set(_read(path)) if os.path.exists(path) else set() for path in (out_a, out_b)}
    with open(out_a, "a") as fa, open(out_b, "a") as fb:
        sides = [("A ", fa, out_a, options_a), ("B ", fb, out_b, options_b)]
        for n, source in enumerate(sources):
            for label, f, path, options in sides if n % 2 == 0 else sides[::-1]:
                if source not in done[path]:
                    _write(f, plan_line(source, method, options, budget), label)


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
        same = sum(abs(a[r]["push"] - b[r]["push"]) < 1e-6 for r in both)
        push = [np.mean([side[r]["push"] for r in both]) if both else float("nan") for side in (a, b)]
        print(
            f"| {family} ({len(refs)}) | {sum(a[r]['ok'] for r in refs)} / {sum(b[r]['ok'] for r in refs)} | "
            f"{np.median([a[r]['cpu'] for r in refs]):.1f} / {np.median([b[r]['cpu'] for r in refs]):.1f} | "
            f"{ratio:.3f} | {same} of {len(both)} | {push[0]:.2f} / {push[1]:.2f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="relopush-boss")
    ap.add_argument("--option", action="append", default=[], help="NAME.KEY=VALUE, as relotamp plan --option")
    ap.add_argument("--budget", type=float, default=60.0, help="CPU seconds per plan")
    ap.add_argument("-o", "--out")
    ap.add_argument("--paired", metavar="B.jsonl", help="also plan each source with --b-option, alternately")
    ap.add_argument("--b-option", action="append", default=[], help="NAME.KEY=VALUE of the paired side B")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    ap.add_argument("sources", nargs="*", help="task files or scenario:NAME#I")
    args = ap.parse_args()
    if args.compare:
        compare(*args.compare)
    elif args.out and args.sources and args.paired:
        options_a, options_b = (parse_options(o) or None for o in (args.option, args.b_option))
        run_paired(args.sources, args.out, args.paired, args.method, options_a, options_b, args.budget)
    elif args.out and args.sources:
        run(args.sources, args.out, args.method, parse_options(args.option) or None, args.budget)
    else:
        ap.error("give -o OUT and sources, or --compare A B")


if __name__ == "__main__":
    main()
