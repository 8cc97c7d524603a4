"""CPU cost of one local solve of drake-boss/drake-bo (issue 12, part 3).

    .venv/bin/python scripts/bench_drake_solve.py                 # fixed overhead, recorded solves
    .venv/bin/python scripts/bench_drake_solve.py --plan scenario:boss-m8-v1#0 [--budget 60]

Without --plan: the pieces of a solve on trivial programs (3 variables; a Python AutoDiffXd
cost and a one-row Python constraint, or a C++ quadratic cost; started at the optimum, so
SNOPT stops at once), then `solve_fixed_words` on the 16 recorded problems of
tests/data/drake_solves.json.  With --plan: one `plan_task` run (relopush-boss) with a CPU
timer around every `solve_fixed_words` call.  All figures are CPU time (time.process_time);
per-call figures are the minimum over repetitions, which is what survives another job on
the machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _min_cpu(fn, n: int, repeats: int = 5) -> float:
    """Minimum over `repeats` of the mean CPU (s) of n calls of fn."""
    fn()
    best = np.inf
    for _ in range(repeats):
        c0 = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - c0) / n)
    return best


def fixed_overhead() -> None:
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
    from pydrake.solvers import MathematicalProgram
    from relotamp_drake_prerelocation import program as P

    opts = P.solver_options("snopt", 20, None)
    snopt = P.solver_instance("snopt")
    box = (np.array([-1.0, -1.0, -np.inf]), np.array([1.0, 1.0, np.inf]))
    start = np.zeros(3)
    calls = [0]

    def f(z):
        calls[0] += 1
        v = ExtractValue(z).reshape(-1)
        return AutoDiffXd(float(v @ v), (2 * v) @ ExtractGradient(z))

    def g(z):
        v = ExtractValue(z).reshape(-1)
        return InitializeAutoDiff(v[:1].reshape(-1, 1), np.array([[1.0, 0.0, 0.0]]) @ ExtractGradient(z)).reshape(-1)

    def build():
        prog = MathematicalProgram()
        z = prog.NewContinuousVariables(3, "o_pre")
        prog.AddCost(f, z)
        bb = prog.AddBoundingBoxConstraint(box[0], box[1], z)
        rows = prog.AddConstraint(g, np.full(1, -1.0), np.full(1, 1.0), z)
        return prog, bb, rows

    prog, bb, rows = build()
    quad = MathematicalProgram()
    zq = quad.NewContinuousVariables(3)
    quad.AddQuadraticCost(2 * np.eye(3), np.zeros(3), zq)
    quad.AddBoundingBoxConstraint(box[0], box[1], zq)

    def quiet():
        with P._quiet_stdout(True), P._quiet_drake_log(False):
            pass

    def solve_and_read(p):
        with P._quiet_stdout(True), P._quiet_drake_log(False):
            r = snopt.Solve(p, start, opts)
        r.GetSolution()
        r.get_solution_result()
        r.get_solver_details()

    def full():
        solve_and_read(build()[0])

    def full_reused():
        rebound()
        solve_and_read(prog)

    def rebound():
        bb.evaluator().set_bounds(box[0], box[1])
        rows.evaluator().set_bounds(np.full(1, -1.0), np.full(1, 1.0))

    calls[0] = 0
    snopt.Solve(prog, start, opts)
    rows_ = [
        ("SNOPT through Drake, C++ quadratic cost", _min_cpu(lambda: snopt.Solve(quad, start, opts), 2000)),
        (f"SNOPT through Drake, Python cost + 1-row constraint ({calls[0]} points)", None),
        ("  Solve of a built program", _min_cpu(lambda: snopt.Solve(prog, start, opts), 2000)),
        ("  build the MathematicalProgram (3 vars, cost, box, constraint)", _min_cpu(build, 5000)),
        ("  instead: reuse it, set_bounds on box and constraint", _min_cpu(rebound, 5000)),
        ("  _quiet_stdout + _quiet_drake_log", _min_cpu(quiet, 5000)),
        (
            "  SolverOptions (solver_options; made once per optimiser)",
            _min_cpu(lambda: P.solver_options("snopt", 20, None), 5000),
        ),
        ("  all of it: build, silence, solve, read the result", _min_cpu(full, 2000)),
        ("  all of it with the program reused (set_bounds instead of build)", _min_cpu(full_reused, 2000)),
    ]
    print("fixed overhead of one solve (CPU, ms)")
    for name, t in rows_:
        print(f"  {name:72s} {'' if t is None else f'{t * 1e3:7.3f}'}")


def recorded_solves(repeats: int = 5) -> None:
    """`solve_fixed_words` against the implementation before issue 12 (the test's
    `_reference_solve`), interleaved problem by problem so that both see the same load."""
    sys.path.insert(0, str(ROOT / "tests"))
    from relotamp_drake_prerelocation import program as P
    from test_drake_solve import _recorded, _reference_solve

    opts = P.solver_options("snopt", 20, None)
    problems = _recorded()
    variants = {"solve_fixed_words": P.solve_fixed_words, "before issue 12": _reference_solve}
    best = {name: np.full(len(problems), np.inf) for name in variants}
    points = sum(P.solve_fixed_words(*p, "snopt", opts).evaluations for p in problems)
    for _ in range(repeats):
        for i, p in enumerate(problems):
            for name, solve in variants.items():
                c0 = time.process_time()
                solve(*p, "snopt", opts)
                best[name][i] = min(best[name][i], time.process_time() - c0)
    print(
        f"the {len(problems)} recorded problems ({points / len(problems):.1f} points per solve; CPU, minimum of {repeats}):"
    )
    for name, t in best.items():
        print(f"  {name:20s} {t.mean() * 1e3:.3f} ms per solve, {t.sum() / points * 1e6:.1f} us per point")


def plan(source: str, budget: float | None) -> None:
    from relotamp_drake_prerelocation import program as P

    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    solve = P.solve_fixed_words
    stats = {"calls": 0, "cpu": 0.0}

    def timed(*args):
        c0 = time.process_time()
        try:
            return solve(*args)
        finally:
            stats["cpu"] += time.process_time() - c0
            stats["calls"] += 1

    P.solve_fixed_words = timed
    task = load_task(source)
    c0 = time.process_time()
    result = plan_task(task, method="relopush-boss", budget=budget)
    cpu = time.process_time() - c0
    records = result.context.optimizer_records  # every call's record (a plan may keep only some)
    print(
        json.dumps(
            {
                "source": source,
                "success": result.success,
                "plan_cpu": round(cpu, 3),
                "optimiser_calls": len(records),
                "optimiser_cpu": round(sum(r.get("cpu_time", 0.0) for r in records), 3),
                "solve_fixed_words_calls": stats["calls"],
                "solve_fixed_words_cpu": round(stats["cpu"], 3),
                "ms_per_solve": round(stats["cpu"] / max(1, stats["calls"]) * 1e3, 3),
                "pushing_length": result.plan.metrics.pushing_length if result.plan else None,
                "dfs_nodes": result.plan.metrics.search.dfs_nodes if result.plan else None,
                # the plan's actions, to compare runs (same plan: same digest)
                "plan_digest": hashlib.sha256(
                    json.dumps([a.model_dump(mode="json") for a in result.plan.actions]).encode()
                ).hexdigest()[:16]
                if result.plan
                else None,
            }
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", help="a task source, e.g. scenario:boss-m8-v1#0")
    parser.add_argument("--budget", type=float, default=None)
    args = parser.parse_args()
    if args.plan:
        plan(args.plan, args.budget)
    else:
        fixed_overhead()
        recorded_solves()


if __name__ == "__main__":
    main()
