"""Behaviour regression for refactors: plan a fixed list of tasks with every built-in
method and compare the plans (actions and lengths, never timings) with a recorded run.

    python scripts/plan_regression.py record regression.json   # before the change
    python scripts/plan_regression.py check regression.json    # after: exit 1 on any difference
    python scripts/plan_regression.py check regression.json --as relopush-boss=relopush-boss-v6
                       # a new preset version: check that the old id still plans as recorded

Why a script and not a test: the list takes a few minutes of CPU, too long for the suite,
and the reference must come from the code *before* a change, which a test cannot hold.
Budgets are wall time; the tasks are chosen so that every method ends well inside them.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from pathlib import Path

TASKS = [
    "tests/data/rooms/blocked_push.yaml",
    "tests/data/rooms/greedy_dead_end.yaml",
    "tests/data/rooms/needs_prerelocation.yaml",
    "scenario:boss-m8-v1#0",
    "scenario:boss-m8-v1#1",
    "scenario:boss-m10-v1#0",
    "scenario:boss-m12-v1#0",
    "scenario:relopush-5o#0",
    "scenario:relopush-8o#0",
]
METHODS = ["plrs-push", "relopush", "relopush-b", "relopush-bo", "relopush-boss"]
#: plRS-Push tries random orders until its budget ends on the dense rooms: where it ends
#: depends on the machine's speed, so it is compared only where it finishes
PLRS_TASKS = {"tests/data/rooms/blocked_push.yaml", "tests/data/rooms/greedy_dead_end.yaml", "scenario:relopush-5o#0"}
BUDGET = 120.0


def fingerprint(result) -> dict:
    """What must not change: success, the reason of a failure, and the plan's actions and
    lengths (a digest of the actions' JSON, and the metrics' lengths rounded to 1 nm)."""
    out = {"success": bool(result.success)}
    if result.plan is None:
        out["message"] = result.message
        return out
    actions = [a.model_dump(mode="json") for a in result.plan.actions]
    blob = json.dumps(actions, sort_keys=True).encode()
    m = result.plan.metrics
    out.update(
        actions=hashlib.sha256(blob).hexdigest(),
        n_actions=len(actions),
        pushing_length=round(m.pushing_length, 9),
        path_length=round(m.path_length, 9),
    )
    return out


def run(ids: dict[str, str]) -> dict[str, dict]:
    """Plan every task with every method (under `ids[method]` when given), keyed by name."""
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    results: dict[str, dict] = {}
    for spec in TASKS:
        task = load_task(spec)
        for method in METHODS:
            if method == "plrs-push" and spec not in PLRS_TASKS:
                continue
            t0 = time.process_time()
            result = plan_task(task, method=ids.get(method, method), budget=BUDGET, seed=0)
            key = f"{spec} {method}"
            results[key] = fingerprint(result)
            print(f"{key}: {'ok' if result.success else 'no plan'} ({time.process_time() - t0:.1f} s CPU)", flush=True)
    return results


def main(argv: list[str]) -> int:
    ids = {}
    while len(argv) > 2 and argv[-2] == "--as" and "=" in argv[-1]:
        name, method_id = argv[-1].split("=", 1)
        ids[name] = method_id
        argv = argv[:-2]
    if len(argv) != 2 or argv[0] not in ("record", "check"):
        print(__doc__)
        return 2
    mode, path = argv[0], Path(argv[1])
    results = run(ids)
    if mode == "record":
        path.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"recorded {len(results)} plans to {path}")
        return 0
    reference = json.loads(path.read_text(encoding="utf-8"))
    differ = [k for k in sorted(set(reference) | set(results)) if reference.get(k) != results.get(k)]
    for key in differ:
        print(f"DIFFERS {key}:\n  before {reference.get(key)}\n  after  {results.get(key)}")
    print(f"{len(results) - len(differ)} of {len(results)} plans unchanged")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
