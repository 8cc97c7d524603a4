"""The Drake prerelocation optimisers (ReloPush-BO, ReloPush-BOSS) and their presets."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA
from relotamp_drake_prerelocation.model import PrerelocationProgram
from relotamp_drake_prerelocation.optimizer import DrakePrerelocation, _Run
from relotamp_drake_prerelocation.seeds import boss_seeds, rotated_goal
from relotamp_drake_prerelocation.words import CSC_TURNS, csc
from relotamp_dubins.primitive import DubinsPrimitive
from relotamp_sampled_prerelocation.sampler import AxisSampledPrerelocation

from relotamp.errors import InputError
from relotamp.interfaces import PrerelocationProblem, integrate_pieces
from relotamp.plan.verifier import verify_plan
from relotamp.planner.candidates import Candidate
from relotamp.planner.planner import build_context, plan_task
from relotamp.task.loader import load_task, task_from_document
from relotamp.task.model import PlannerSettings

ROOM = DATA / "rooms" / "needs_prerelocation.yaml"
#: (start face, goal face) problems of needs_prerelocation.yaml that have a prerelocation
SOLVABLE = [(0, 3), (3, 0)]


@pytest.fixture(scope="module")
def room():
    task = load_task(ROOM)
    ctx = build_context(task, method="relopush-boss")
    return task, ctx


def problem(ctx, k, l_face, state=None):
    state = state or ctx.start_state
    starts = ctx.pushing_poses(0, state.poses[0])
    goals = ctx.pushing_poses(0, ctx.goal_poses[0])
    return PrerelocationProblem(0, k, l_face, starts[k], goals[l_face])


def solve(ctx, k, l_face, **options):
    return DrakePrerelocation(**options).solve(ctx, ctx.start_state, problem(ctx, k, l_face), time.monotonic() + 30)


# --- planning -----------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["relopush-boss", "relopush-bo"])
def test_presets_plan_with_a_verified_prerelocation(method):
    task = load_task(ROOM)
    result = plan_task(task, method=method, budget=30)
    assert result.success, result.message
    assert verify_plan(task, result.plan).ok
    kinds = [a.kind for a in result.plan.actions]
    assert kinds == ["transit", "prerelocation", "transit", "push"]
    # v2: the DFS forward check; relopush-boss v3: virtual BOSS seeds; bo v3 / boss v4:
    # backjumping; bo v4 / boss v5: the analysis passes over culprits already learned;
    # bo v5 / boss v6: the prerelocation screens; boss v7: fewer virtual seeds; boss v8:
    # the found plan's transits refined to 2 cm; boss v9: straights sampled, sampled fallback
    assert result.plan.meta.method == f"{method}-v{9 if method == 'relopush-boss' else 5}"
    optimizer = "drake-boss" if method == "relopush-boss" else "drake-bo"
    assert result.plan.meta.components["optimizer"].name == optimizer
    # every call's record is in the context; the plan keeps those of the prerelocation it uses
    records = result.context.optimizer_records
    assert records and all(r["optimizer"] == optimizer and r["solver"] == "snopt" for r in records)
    assert len(records) == result.plan.metrics.search.optimizer_calls
    summary = result.plan.metrics.search.optimizers
    assert list(summary) == [optimizer] and summary[optimizer].calls == len(records)
    assert summary[optimizer].successes == sum(r["success"] for r in records) >= 1
    used = result.plan.meta.optimizer_records
    assert result.plan.meta.optimizer_records_kept == "used"
    assert len(used) == 1 and used[0] in records and used[0]["object"] == result.plan.actions[1].object
    # the landscape figure marks the seeds of the used problem's departure face from them
    from relotamp.figures import cost_landscape

    land = cost_landscape(task, result.plan, resolution=0.25)
    face_seeds = [run["seed_pose"] for run in used[0]["runs"] if run["departure_face"] == land.departure_face]
    assert land.seeds and all(any(np.allclose(p, q) for q in face_seeds) for _, p in land.seeds)
    runs = [run for r in records for run in r["runs"]]
    assert runs
    for run in runs:
        assert {"seed", "seed_cost", "optimum_cost", "status", "solves", "evaluations", "wall_time"} <= set(run)
        if method == "relopush-boss":
            assert run["seed"] in ("sc-s", "s-cs", "sc-s-virtual", "s-cs-virtual", "s-cs-clipped-virtual")
            assert {"theorem_bound", "seed_excess", "seed_construction_cost"} <= set(run)
        else:
            assert run["seed"] == "start"


def test_boss_is_the_default_method():
    assert PlannerSettings().method == "relopush-boss"


def test_boss_improves_on_its_seed_and_on_the_sampled_best(room):
    _, ctx = room
    for k, l_face in SOLVABLE:
        boss = solve(ctx, k, l_face)
        sampled = AxisSampledPrerelocation(rule="best").solve(
            ctx, ctx.start_state, problem(ctx, k, l_face), time.monotonic() + 30
        )
        assert boss.success and sampled.success
        assert boss.cost <= sampled.cost - 0.1  # here the optimum is clearly shorter
        run = min(
            (r for r in boss.stats["runs"] if r.get("verified")),
            key=lambda r: r["verified_cost"],
        )
        assert run["verified_cost"] == pytest.approx(boss.cost)
        assert boss.cost <= run["seed_cost"] + 1e-9
        # the exact check agrees with the returned paths
        assert sum(boss.p1[1]) + sum(boss.p2[1]) == pytest.approx(boss.cost)
        for alt in boss.alternatives:
            assert alt.success and alt.cost >= boss.cost


def test_theorem_bound(room):
    # Theorem IV.1: every prerelocation turns by the same angle, so its cost is at least the
    # rotation lower bound, and a seed exceeds any optimum by at most L(S1) + L(S2) (plus
    # the difference when the seed has to turn the long way round)
    _, ctx = room
    checked = 0
    for k, l_face in ctx.goal_face_pairs(0):
        for run in solve(ctx, k, l_face).stats["runs"]:
            assert run["optimum_cost"] >= run["rotation_lower_bound"] - 1e-9
            if run["seed"].endswith("-virtual"):  # no construction: no bound to check
                assert run["theorem_bound"] is None
                continue
            assert run["seed_cost"] <= run["seed_construction_cost"] + 1e-9
            slack = run["seed_arc"] - run["rotation_lower_bound"]
            assert run["seed_excess"] <= run["theorem_bound"] + slack + 1e-9
            checked += 1
    assert checked


def test_bad_solver_name_is_a_value_error_at_construction():
    with pytest.raises(ValueError, match="solver must be one of snopt, ipopt, nlopt"):
        DrakePrerelocation(solver="cplex")
    with pytest.raises(ValueError, match="max_iterations"):
        DrakePrerelocation(max_iterations=0)
    with pytest.raises(InputError, match="drake-boss.*solver must be one of"):
        plan_task(load_task(ROOM), method="relopush-boss", options={"drake-boss": {"solver": "cplex"}})
    with pytest.raises(ValueError, match="snopt rejected solver_options"):
        DrakePrerelocation(solver_options={"Bogus option": 1})
    DrakePrerelocation(solver="ipopt", solver_options={"tol": 1e-5})  # a real one is fine


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_solver_selection(room, solver):
    _, ctx = room
    result = solve(ctx, 0, 3, solver=solver)
    assert result.success, result.reason
    assert result.stats["solver"] == solver
    assert all(run["solver"] == solver for run in result.stats["runs"])


def test_solver_option_from_the_command_line():
    result = run_cli("plan", ROOM, "--method", "relopush-boss", "--option", "drake-boss.solver=ipopt")
    assert result.exit_code == 0, result.output


def test_deterministic(room):
    _, ctx = room
    a, b = solve(ctx, 0, 3), solve(ctx, 0, 3)
    optimizer = DrakePrerelocation()
    c = optimizer.solve(ctx, ctx.start_state, problem(ctx, 0, 3), time.monotonic() + 30)
    d = optimizer.solve(ctx, ctx.start_state, problem(ctx, 0, 3), time.monotonic() + 30)  # memoised
    for other in (b, c, d):
        assert other.cost == a.cost and other.departure_face == a.departure_face
        assert np.array_equal(other.o_pre, a.o_pre)
        assert other.p1[0] == a.p1[0] and np.array_equal(other.p1[1], a.p1[1])
        assert [x.cost for x in other.alternatives] == [x.cost for x in a.alternatives]
    assert all(run["memoised"] for run in d.stats["runs"])


# --- degenerate problems ---------------------------------------------------------------------------


def _task(objects, goals, width=2.0, height=4.0):
    return task_from_document(
        {
            "name": "degenerate",
            "workspace": {"width": width, "height": height},
            "robot": {"start": [width - 0.5, height / 2, 1.5708]},
            "objects": [{"name": n, "pose": list(p)} for n, p in objects],
            "goals": [{"name": n, "pose": list(p)} for n, p in goals],
        },
        "test",
    )


def test_object_at_its_goal_gives_a_result_not_an_error():
    ctx = build_context(_task([("A", (1.0, 2.0, 0.0))], [("A", (1.0, 2.0, 0.0))]), method="relopush-boss")
    for seeding in ("boss", "start"):
        result = DrakePrerelocation(seeding=seeding).solve(
            ctx, ctx.start_state, problem(ctx, 0, 2), time.monotonic() + 30
        )
        assert isinstance(result.success, bool)
        assert result.success or result.reason


def test_no_free_space_is_a_clear_failure():
    # A sits in a corner walled in by B and C: no push of A goes anywhere
    objects = [("A", (0.12, 0.12, 0.0)), ("B", (0.32, 0.12, 0.0)), ("C", (0.12, 0.32, 0.0))]
    goals = [("A", (1.6, 1.6, 0.0)), ("B", (0.32, 1.6, 0.0)), ("C", (1.6, 0.32, 0.0))]
    ctx = build_context(_task(objects, goals, 2.0, 2.0), method="relopush-boss")
    for seeding in ("boss", "start"):
        result = DrakePrerelocation(seeding=seeding).solve(
            ctx, ctx.start_state, problem(ctx, 0, 0), time.monotonic() + 30
        )
        assert not result.success
        assert result.reason and result.stats["status"] == result.reason


def test_expired_deadline_is_a_clear_failure(room):
    _, ctx = room
    result = DrakePrerelocation().solve(ctx, ctx.start_state, problem(ctx, 0, 3), time.monotonic() - 1)
    assert not result.success and "time budget" in result.reason


# --- the program ------------------------------------------------------------------------------------


def test_csc_words_match_the_primitive():
    rng = np.random.default_rng(3)
    primitive = DubinsPrimitive()
    checked = 0
    for _ in range(300):
        A = rng.uniform([-3, -3, -4], [3, 3, 4])
        B = rng.uniform([-3, -3, -4], [3, 3, 4])
        for w in CSC_TURNS:
            length, segments = primitive.word_length(A, B, w, 1.43)
            if not np.isfinite(length[0]) or (segments[0, [0, 2]] < 1e-3).any() or segments[0, 1] < 1e-3:
                continue
            seg, dA, dB, _, _, _ = csc(A, B, 1.43, w)
            _, gA, gB = primitive.word_length_gradient(A, B, w, 1.43)
            assert seg == pytest.approx(segments[0], abs=1e-9)
            assert dA.sum(axis=0) == pytest.approx(gA[0], abs=1e-7)
            assert dB.sum(axis=0) == pytest.approx(gB[0], abs=1e-7)
            checked += 1
    assert checked > 500


def _program(ctx, k, l_face, b, obstacles=((0.8, 2.8), (1.5, 1.2))):
    opt = DrakePrerelocation()
    geo = opt._geometry_of(_Run(opt.memo_size), ctx, ctx.start_state, 0)
    X_OR = ctx.pushing_poses(0, np.zeros(3))
    p = problem(ctx, k, l_face)
    return PrerelocationProgram(
        ctx.primitive,
        ctx.rho_push,
        p.start_pose,
        p.goal_pose,
        X_OR[k],
        X_OR[b],
        geo.room,
        geo.bodies[k],
        geo.bodies[b],
        np.array(obstacles, dtype=float),
        np.full(len(obstacles), 0.1),
        min_push=ctx.resolution,
    )


def test_gradients_given_to_drake_match_central_differences(room):
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
    from relotamp_drake_prerelocation.program import drake_functions

    _, ctx = room
    rng = np.random.default_rng(7)
    for k, l_face, b in [(0, 3, 3), (3, 0, 0), (1, 2, 3)]:
        prog = _program(ctx, k, l_face, b)
        for _ in range(3):
            z = rng.uniform([0.4, 0.6, -np.pi], [1.6, 3.4, np.pi])
            words = prog.best_words(z)
            e = prog.evaluate(z, words, None, prog.layout(z, words))
            branch = tuple(e.arcs / prog.radius)
            f, g, _ = drake_functions(prog, words, branch, prog.layout(z, words))
            zad = InitializeAutoDiff(z.reshape(-1, 1)).reshape(-1)
            fad, gad = f(zad), g(zad)
            grad, jac = np.array(fad.derivatives()), ExtractGradient(gad)
            assert fad.value() == pytest.approx(f(z)) and ExtractValue(gad).reshape(-1) == pytest.approx(g(z))
            h = 1e-6
            for i in range(3):
                dz = np.eye(3)[i] * h
                assert grad[i] == pytest.approx((f(z + dz) - f(z - dz)) / (2 * h), abs=1e-5)
                assert jac[:, i] == pytest.approx((g(z + dz) - g(z - dz)) / (2 * h), abs=1e-5)


def test_sampled_poses_follow_the_pushes(room):
    _, ctx = room
    prog = _program(ctx, 0, 3, 3)
    z = np.array([0.7, 1.9, 0.4])
    words = prog.best_words(z)
    P, _, S1 = prog.sample_poses(z, words, None, prog.layout(z, words))
    A, _, B, _ = prog.end_poses(z)
    for got, want in ((P[S1 - 1], A), (P[S1], B), (P[-1], prog.p_g)):
        assert got[:2] == pytest.approx(want[:2], abs=1e-9)
        assert np.cos(got[2] - want[2]) == pytest.approx(1.0)
    # every sample lies on the primitive's own path
    for start, word, samples in ((prog.p_s, words[0], P[:S1]), (B, words[1], P[S1:])):
        segs = prog.segments(z, words)[1 if start is prog.p_s else 2][0]
        dense = ctx.primitive.sample_batch(start[None], np.array([word]), segs[None], ctx.rho_push, 0.001)[0]
        gap = np.hypot(*(samples[:, None, :2] - dense[None, :, :2]).transpose(2, 0, 1)).min(axis=1)
        assert gap.max() < 1e-3


def test_straight_spacing_makes_an_object_in_the_middle_of_a_straight_a_constraint(room):
    """Sampled at its end only, a push's straight crosses an obstacle unseen; with
    `straight_spacing` the clearance rows see it (and the optimiser takes the option)."""
    _, ctx = room
    rng = np.random.default_rng(11)
    base = _program(ctx, 0, 3, 3, obstacles=())
    spaced = dataclasses.replace(base, straight_spacing=0.2)
    for _ in range(500):
        z = rng.uniform([0.4, 0.6, -np.pi], [1.6, 3.4, np.pi])
        words = base.best_words(z)
        seg1 = base.segments(z, words)[1][0]
        if seg1[1] > 1.0:
            break
    else:
        pytest.fail("no o_pre with a P1 straight over 1 m")
    layout = spaced.layout(z, words)
    assert layout.counts1[1] >= 5 and base.layout(z, words).counts1[1] == 1
    P, _, _ = spaced.sample_poses(z, words, None, layout)
    middle = P[layout.counts1[0] + layout.counts1[1] // 2 - 1]  # the robot halfway along P1's straight
    obstacle = (np.array([middle[:2]]), np.array([0.05]))
    assert not base.with_obstacles(*obstacle).obstacles_hit(z).any()
    assert spaced.with_obstacles(*obstacle).obstacles_hit(z).all()
    assert DrakePrerelocation(straight_spacing=0.4).straight_spacing == 0.4
    for bad in (0, -1, True, "0.4", 100):
        with pytest.raises(ValueError, match="straight_spacing"):
            DrakePrerelocation(straight_spacing=bad)


def test_boss_seeds_are_the_papers_constructions(room):
    _, ctx = room
    X_OR = ctx.pushing_poses(0, np.zeros(3))
    r = ctx.rho_push
    primitive = ctx.primitive
    found = 0
    for k, l_face in ctx.goal_face_pairs(0):
        p = problem(ctx, k, l_face)
        for b in range(4):
            if b == k:
                continue
            for seed in boss_seeds(p.start_pose, p.goal_pose, X_OR[k], X_OR[b], r):
                found += 1
                s1, s2 = seed.straights
                A = ctx.pushing_poses(0, seed.z)[k]
                B = ctx.pushing_poses(0, seed.z)[b]
                if seed.kind == "sc-s":  # P2 is the straight into the goal, P1 = S then C
                    assert np.allclose(B[:2] + s2 * np.array([np.cos(B[2]), np.sin(B[2])]), p.goal_pose[:2])
                    assert primitive.shortest(B, p.goal_pose, r).length[0] == pytest.approx(s2, abs=1e-9)
                else:  # P1 is the straight from the start, P2 = C then S
                    assert np.allclose(p.start_pose[:2] + s1 * np.array([np.cos(A[2]), np.sin(A[2])]), A[:2])
                    assert primitive.shortest(p.start_pose, A, r).length[0] == pytest.approx(s1, abs=1e-9)
                # three-point form: rotated about o_pre, P1 and P2 are one S-C-S curve
                # from the start pose to the rotated goal, whose only arc is the rotation
                end = integrate_pieces(p.start_pose, np.array(0.0), np.array(s1))
                end = integrate_pieces(end, np.array(seed.turn / r), np.array(seed.arc))
                end = integrate_pieces(end, np.array(0.0), np.array(s2))
                goal = rotated_goal(seed.z, p.goal_pose, X_OR[k], X_OR[b])
                assert end[:2] == pytest.approx(goal[:2], abs=1e-9)
                assert np.cos(end[2] - goal[2]) == pytest.approx(1.0)
                assert seed.cost == pytest.approx(s1 + seed.arc + s2)
                # and the exact cost of the seed is at most the construction's
                total = (
                    primitive.shortest(p.start_pose, A, r).length[0] + primitive.shortest(B, p.goal_pose, r).length[0]
                )
                assert total <= seed.cost + 1e-9
    assert found > 0


def test_hooks_do_not_import_pydrake():
    code = "import sys, relotamp_drake_prerelocation.hooks; print('pydrake' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --- lazy prerelocation candidates (relotamp.planner.candidates) ----------------------------------


def _room_of_four():
    return _task(
        [("A", (0.6, 0.8, 0.0)), ("B", (1.9, 1.0, 0.6)), ("C", (1.2, 2.3, 1.2)), ("D", (2.4, 2.6, 0.0))],
        [("A", (2.3, 1.8, 1.5708)), ("B", (0.6, 2.6, 0.0)), ("C", (1.4, 0.5, 3.1416)), ("D", (0.5, 1.6, 0.3))],
        width=3.0,
        height=3.2,
    )


def _eager(ctx, state, graph):
    """The candidates as the search built them before it was lazy: every prerelocation solved,
    then everything sorted."""
    from relotamp.planner.candidates import prerelocation_candidates

    out = []
    for j in state.unarranged:
        starts = ctx.pushing_poses(j, state.poses[j])
        reachable = ctx.approachable(starts, state) | (np.abs(starts - state.robot).max(axis=1) < 1e-9)
        pairs = [(k, g) for k, g in ctx.goal_face_pairs(j) if reachable[k]]
        routed = []
        for k, g in pairs:
            route = graph.routes_from(j, k).get(g)
            if route is not None:
                out.append(Candidate(j, k, g, route.cost, route=route))
                routed.append((k, g))
        out += prerelocation_candidates(ctx, state, j, [p for p in pairs if p not in routed])
    return sorted(out, key=Candidate.sort_key)


def test_lazy_candidates_are_the_eager_order_with_fewer_optimisations():
    from relotamp.planner.candidates import candidates
    from relotamp.planner.ptgraph import PTGraph

    ctx = build_context(_room_of_four(), method="relopush-b")
    state = ctx.start_state
    graph = PTGraph(ctx, state)
    eager = _eager(ctx, state, graph)
    solved = ctx.stats.optimizer_calls
    assert any(c.prerelocation for c in eager) and any(c.route for c in eager)
    queue = candidates(ctx, state, graph)
    first = queue[0]
    assert ctx.stats.optimizer_calls - solved < solved  # the first candidate needs fewer solves
    lazy = list(queue)
    assert [c.sort_key() for c in lazy] == [c.sort_key() for c in eager]
    assert first is lazy[0] and len(queue) == len(eager) and bool(queue)
    assert [c.sort_key() for c in queue[:2]] == [c.sort_key() for c in eager[:2]]


def test_prerelocation_lower_bound_is_below_every_result(room):
    from relotamp.planner.prerelocation_bounds import prerelocation_lower_bound

    _, ctx = room
    checked = 0
    for optimizer in (DrakePrerelocation(), AxisSampledPrerelocation(rule="best")):
        for k, l_face in ctx.goal_face_pairs(0):
            p = problem(ctx, k, l_face)
            bound = prerelocation_lower_bound(ctx, p)
            result = optimizer.solve(ctx, ctx.start_state, p, time.monotonic() + 30)
            for r in (result, *result.alternatives) if result.success else ():
                assert bound <= r.cost
                checked += 1
    assert checked > 4


class _FixedCosts:
    """An optimiser with a known cost per (start face, goal face), None = no prerelocation."""

    def __init__(self, costs):
        self.costs = costs
        self.asked = []

    def solve(self, ctx, state, problem, deadline):
        from relotamp.interfaces import PrerelocationResult

        self.asked.append((problem.start_face, problem.goal_face))
        cost = self.costs[(problem.start_face, problem.goal_face)]
        if cost is None:
            return PrerelocationResult(False, reason="none")
        return PrerelocationResult(True, np.zeros(3), 1, (0, np.zeros(3)), (0, np.zeros(3)), cost)


def test_candidate_queue_never_drops_or_misorders_the_best_prerelocation(room):
    from relotamp.planner.candidates import CandidateQueue

    _, ctx = room
    ctx.stats.optimizer_calls = 0
    fake = _FixedCosts({(0, 0): 3.0, (0, 1): 1.8, (0, 2): 2.6, (0, 3): 2.0, (1, 0): None, (1, 1): 5.0})
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        routed = Candidate(0, 2, 2, 2.0)
        pending = [
            (1.0, problem(ctx, 0, 0)),  # a weak bound: solved early, but sorted by its cost 3.0
            (1.5, problem(ctx, 0, 1)),  # cheaper than the routed candidate: must come first
            (2.5, problem(ctx, 0, 2)),  # bound above the first two: not solved for them
            (2.0, problem(ctx, 0, 3)),  # bound equal to the routed cost and a tie: index order
            (0.5, problem(ctx, 1, 0)),  # fails: dropped
            (4.0, problem(ctx, 1, 1)),
        ]
        queue = CandidateQueue(ctx, ctx.start_state, [routed], pending)
        assert queue[0].cost == 1.8 and queue[0].prerelocation is not None
        assert (0, 2) not in fake.asked and (1, 1) not in fake.asked
        assert [(c.cost, c.start_face, c.goal_face) for c in queue[:3]] == [(1.8, 0, 1), (2.0, 0, 3), (2.0, 2, 2)]
        assert (0, 2) not in fake.asked
        assert [c.cost for c in queue] == [1.8, 2.0, 2.0, 2.6, 3.0, 5.0]
        assert sorted(fake.asked) == sorted(k for k in fake.costs)
        assert ctx.stats.optimizer_calls == len(fake.costs)
    finally:
        ctx.prerelocation = saved


class _CappedCosts(_FixedCosts):
    """`_FixedCosts` that answers "nothing within the cap" when its cost is above it."""

    def __init__(self, costs):
        super().__init__(costs)
        self.capped = []

    def solve_below(self, ctx, state, problem, deadline, cap):
        from relotamp.interfaces import PrerelocationResult

        cost = self.costs[(problem.start_face, problem.goal_face)]
        if cost is not None and cost > cap:
            self.capped.append((problem.start_face, problem.goal_face, cap))
            return PrerelocationResult(False, reason="above the cap", capped=True)
        return self.solve(ctx, state, problem, deadline)


def test_capped_solves_keep_the_queues_order(room):
    """Asked only for a prerelocation that beats the waiting candidate, a problem that has
    none waits after it and is solved in full when its turn comes: the same order."""
    from relotamp.planner.candidates import CandidateQueue

    _, ctx = room
    costs = {(0, 0): 3.0, (0, 1): 1.8, (0, 2): 2.6, (0, 3): 2.0, (1, 0): None, (1, 1): 5.0}
    fake = _CappedCosts(costs)
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        routed = Candidate(0, 2, 2, 2.0)
        pending = [(1.0, problem(ctx, 0, 0)), (1.5, problem(ctx, 0, 1)), (2.5, problem(ctx, 0, 2))]
        pending += [(2.0, problem(ctx, 0, 3)), (0.5, problem(ctx, 1, 0)), (4.0, problem(ctx, 1, 1))]
        queue = CandidateQueue(ctx, ctx.start_state, [routed], pending)
        assert queue[0].cost == 1.8
        assert (0, 0, 2.0) in fake.capped  # 3.0 cannot beat the routed 2.0: not solved in full
        assert (0, 0) not in fake.asked
        assert [c.cost for c in queue] == [1.8, 2.0, 2.0, 2.6, 3.0, 5.0]
        assert [(c.start_face, c.goal_face) for c in queue][1:3] == [(0, 3), (2, 2)]
        assert (0, 0) in fake.asked  # solved in full once the candidates below 3.0 were out
    finally:
        ctx.prerelocation = saved


def test_drake_solve_below_skips_faces_above_the_cap_and_otherwise_equals_solve(room):
    from relotamp.planner.prerelocation_bounds import departure_face_bounds

    _, ctx = room
    k, g = SOLVABLE[0]
    p = problem(ctx, k, g)
    full = DrakePrerelocation().solve(ctx, ctx.start_state, p, time.monotonic() + 30)
    assert full.success
    bounds = departure_face_bounds(ctx, p)
    # a cap below every face's bound: nothing is optimised, and it says so
    low = DrakePrerelocation().solve_below(ctx, ctx.start_state, p, time.monotonic() + 30, min(bounds.values()) / 2)
    assert not low.success and low.capped and low.stats["optimizations"] == 0
    # a cap at the full answer's cost: the full answer, the same runs
    at = DrakePrerelocation().solve_below(ctx, ctx.start_state, p, time.monotonic() + 30, full.cost)
    assert at.success and not at.capped
    assert at.cost == full.cost and np.allclose(at.o_pre, full.o_pre)
    assert [a.cost for a in at.alternatives] == [a.cost for a in full.alternatives]
    strip = ("wall_time", "cpu_time")
    assert [{k: v for k, v in r.items() if k not in strip} for r in at.stats["runs"]] == [
        {k: v for k, v in r.items() if k not in strip} for r in full.stats["runs"]
    ]


def test_prerelocation_lower_bound_holds_for_any_intermediate_pose():
    # brute force: no o_pre and departure face gives two shortest pushes below the bound;
    # and coupling each push's heading and distance bounds beats the two bounds on their own
    # (the triangle inequality, the paper's rotation bound) somewhere
    from relotamp.planner.prerelocation_bounds import prerelocation_lower_bound

    ctx = build_context(_room_of_four(), method="relopush-b")
    rng = np.random.default_rng(11)
    Z = rng.uniform([-1.0, -1.0, -np.pi], [4.0, 4.2, np.pi], (4000, 3))
    gaps = []
    for j in range(2):
        starts, goals = ctx.pushing_poses(j, ctx.start_state.poses[j]), ctx.pushing_poses(j, ctx.goal_poses[j])
        pairs = ctx.goal_face_pairs(j)
        for k, l_face in pairs:
            bound = prerelocation_lower_bound(ctx, PrerelocationProblem(j, k, l_face, starts[k], goals[l_face]))
            at = np.stack([ctx.pushing_poses(j, z) for z in Z])  # (N, K, 3)
            best = np.inf
            for b in {b for b, g in pairs if g == l_face}:
                p1 = ctx.primitive.shortest(np.broadcast_to(starts[k], (len(Z), 3)), at[:, k], ctx.rho_push)
                p2 = ctx.primitive.shortest(at[:, b], np.broadcast_to(goals[l_face], (len(Z), 3)), ctx.rho_push)
                best = min(best, float((p1.length + p2.length).min()))
            assert bound <= best
            X = ctx.pushing_poses(j, np.zeros(3))
            faces = [b for b, g in pairs if g == l_face]
            turn = np.mod(goals[l_face][2] - starts[k][2] - (X[faces, 2] - X[k, 2]), 2 * np.pi)
            rotation = ctx.rho_push * np.minimum(turn, 2 * np.pi - turn)
            straight = np.hypot(*(goals[l_face][:2] - starts[k][:2])) - np.hypot(*(X[faces, :2] - X[k, :2]).T)
            gaps.append(bound - np.maximum(rotation, straight).min())
    assert min(gaps) > -1e-6 and max(gaps) > 0.05


# --- the DFS forward check (a departure from the paper's pure cost order) ---------------------------


def test_objects_with_candidates_solves_only_route_less_objects_and_keeps_the_order(room):
    from relotamp.planner.candidates import CandidateQueue

    _, ctx = room
    costs = {(0, 0): 3.0, (0, 1): 1.8, (0, 2): None, (1, 0): None}
    pending = [(1.0, problem(ctx, 0, 0)), (1.5, problem(ctx, 0, 1)), (0.5, problem(ctx, 1, 0))]
    fake = _FixedCosts(costs)
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        # object 0 has a route: it counts without a single solve
        queue = CandidateQueue(ctx, ctx.start_state, [Candidate(0, 2, 2, 2.0)], pending)
        have = queue.objects_with_candidates()
        assert set(have) == {0} and have[0].route is None and have[0].cost == 2.0 and fake.asked == []
        # without a route: solved in the order of the bounds, until one succeeds
        queue = CandidateQueue(ctx, ctx.start_state, [], pending)
        have = queue.objects_with_candidates()
        assert set(have) == {0} and have[0].cost == 3.0
        assert fake.asked == [(1, 0), (0, 0)]  # (1, 0) fails, (0, 0) succeeds, (0, 1) is not needed
        fresh = CandidateQueue(ctx, ctx.start_state, [], pending)
        assert [c.sort_key() for c in queue] == [c.sort_key() for c in fresh]  # same order as before
        # nothing solves: no candidate
        fake = _FixedCosts(dict.fromkeys(costs))
        ctx.prerelocation = fake
        assert CandidateQueue(ctx, ctx.start_state, [], pending).objects_with_candidates() == {}
    finally:
        ctx.prerelocation = saved


def test_objects_with_candidates_solves_only_the_objects_asked_for(room):
    """`solve_only` (the forward check of relopush-boss-v7): an object outside it is neither
    solved nor reported, unless a route already gives it a candidate."""
    from relotamp.planner.candidates import CandidateQueue

    _, ctx = room
    costs = {(0, 0): 3.0, (1, 0): None}  # object 0's (start face, goal face) problems
    pending = [(1.0, problem(ctx, 0, 0)), (0.5, problem(ctx, 1, 0))]
    fake = _FixedCosts(costs)
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        queue = CandidateQueue(ctx, ctx.start_state, [], pending)
        assert queue.objects_with_candidates(solve_only={1}) == {} and fake.asked == []
        assert set(queue.objects_with_candidates(solve_only={0})) == {0} and fake.asked == [(1, 0), (0, 0)]
        routed = CandidateQueue(ctx, ctx.start_state, [Candidate(0, 2, 2, 2.0)], pending)
        assert set(routed.objects_with_candidates(solve_only=set())) == {0} and len(fake.asked) == 2
        # the queue's order is that of a queue that solved nothing in the check
        assert [c.sort_key() for c in queue] == [
            c.sort_key() for c in CandidateQueue(ctx, ctx.start_state, [], pending)
        ]
    finally:
        ctx.prerelocation = saved


def test_a_prerelocation_witness_that_still_passes_the_exact_check_spares_the_solves(room):
    from relotamp.planner.candidates import CandidateQueue, carried_over, solve_prerelocation, still_free

    _, ctx = room
    k, g = SOLVABLE[0]
    witness = solve_prerelocation(ctx, ctx.start_state, problem(ctx, k, g))
    assert witness is not None and carried_over(ctx, ctx.start_state, witness) is not None
    fake = _FixedCosts({(k, g): None})
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        queue = CandidateQueue(ctx, ctx.start_state, [], [(1.0, problem(ctx, k, g))])
        found = queue.objects_with_candidates({0: witness})
        assert list(found) == [0] and fake.asked == []
        assert found[0].cost == pytest.approx(witness.cost, abs=1e-9)  # rebuilt here: same pushes
        assert list(queue) == [found[0]]  # and offered as a candidate of this state
        fake.asked.clear()
        without = CandidateQueue(ctx, ctx.start_state, [], [(1.0, problem(ctx, k, g))])
        assert without.objects_with_candidates() == {} and fake.asked == [(k, g)]  # solved, fails
    finally:
        ctx.prerelocation = saved
    # the exact check is redone, not assumed: the same witness moved out of the room fails
    moved = dataclasses.replace(witness.prerelocation, o_pre=np.asarray(witness.prerelocation.o_pre) + [50.0, 0, 0])
    assert carried_over(ctx, ctx.start_state, dataclasses.replace(witness, prerelocation=moved)) is None
    assert not still_free(ctx, ctx.start_state, dataclasses.replace(witness, prerelocation=moved))
    # an object that clearing has moved: P1 is re-planned from where it is now, P2 is kept
    heading = ctx.pushing_poses(0, ctx.start_state.poses[0])[k, 2]
    back = -0.05 * np.array([np.cos(heading), np.sin(heading), 0.0])  # 5 cm against the push
    nudged = ctx.start_state.with_object(0, ctx.start_state.poses[0] + back)
    again = carried_over(ctx, nudged, witness)
    assert again is not None
    assert again.prerelocation.p2[0] == witness.prerelocation.p2[0]
    np.testing.assert_allclose(again.prerelocation.p2[1], witness.prerelocation.p2[1], atol=1e-9)
    p1_length = float(np.sum(np.abs(again.prerelocation.p1[1])))
    assert abs(p1_length - float(np.sum(np.abs(witness.prerelocation.p1[1])))) > 0.01
    assert again.cost == pytest.approx(p1_length + float(np.sum(np.abs(again.prerelocation.p2[1]))), abs=1e-9)


def test_carry_false_counts_a_witness_without_offering_it(room):
    """`carry=False` (`dfs.carry_witnesses`, off in relopush-boss-v1..v3 / relopush-bo-v1..v2):
    a witness that passes still spares the solves and counts its object, but it is passed on
    as found and does not join the state's candidates (docs/methods.md)."""
    from relotamp.planner.candidates import CandidateQueue, solve_prerelocation

    _, ctx = room
    k, g = SOLVABLE[0]
    witness = solve_prerelocation(ctx, ctx.start_state, problem(ctx, k, g))
    assert witness is not None
    fake = _FixedCosts({(k, g): None})
    ctx.prerelocation, saved = fake, ctx.prerelocation
    try:
        queue = CandidateQueue(ctx, ctx.start_state, [], [(1.0, problem(ctx, k, g))])
        found = queue.objects_with_candidates({0: witness}, carry=False)
        assert found == {0: witness} and found[0] is witness and fake.asked == []
        assert list(queue) == [] and fake.asked == [(k, g)]  # its own problem solved (fails): no candidate
        carried = CandidateQueue(ctx, ctx.start_state, [], [(1.0, problem(ctx, k, g))])
        assert list(carried.objects_with_candidates({0: witness})) == [0]
        assert len(list(carried)) == 1  # carried over (the default): offered here
    finally:
        ctx.prerelocation = saved


def test_the_dfs_passes_carry_witnesses_to_the_forward_check():
    from relotamp_sequencers.dfs import DepthFirstSequencer

    assert DepthFirstSequencer().carry_witnesses is True
    assert DepthFirstSequencer(carry_witnesses=False).carry_witnesses is False
    with pytest.raises(ValueError, match="carry_witnesses"):
        DepthFirstSequencer(carry_witnesses="no")
