"""Virtual BOSS seeds: a departure face whose constructions need a negative straight is
still optimised, from the pose that solves the construction's system."""

from __future__ import annotations

import time

import numpy as np
import pytest
from relotamp_drake_prerelocation.optimizer import DrakePrerelocation, _Run
from relotamp_drake_prerelocation.seeds import boss_seeds, rotated_goal

from relotamp.bench.claims import diagnose, seed_rows, summarise, summary_rows
from relotamp.interfaces import PrerelocationProblem, integrate_pieces
from relotamp.planner.planner import build_context
from relotamp.task.loader import task_from_document

#: a 3 m x 4 m room; object A at (1.0, 1.2) must go to (0.4, 3.2) by the left wall.  From
#: start face 1 to goal face 0 no departure face has a BOSS construction (each needs a
#: negative straight), yet a prerelocation exists (found by searching a grid of such rooms)
ROOM = {
    "name": "virtual-seed",
    "workspace": {"width": 3.0, "height": 4.0},
    "robot": {"start": [1.0, 0.3, 1.5708]},
    "objects": [{"name": "A", "pose": [1.0, 1.2, 0.0]}],
    "goals": [{"name": "A", "pose": [0.4, 3.2, 0.0]}],
}
START_FACE, GOAL_FACE = 1, 0


@pytest.fixture(scope="module")
def edge():
    ctx = build_context(task_from_document(ROOM, "<virtual-seed room>"), method="relopush-boss")
    starts = ctx.pushing_poses(0, ctx.start_state.poses[0])
    goals = ctx.pushing_poses(0, ctx.goal_poses[0])
    return ctx, PrerelocationProblem(0, START_FACE, GOAL_FACE, starts[START_FACE], goals[GOAL_FACE])


def _u(theta: float) -> np.ndarray:
    return np.array([np.cos(theta), np.sin(theta)])


def _same_pose(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.allclose(a[:2], b[:2], atol=1e-9) and np.cos(a[2] - b[2]) == pytest.approx(1.0))


def test_a_face_without_a_construction_gets_virtual_seeds(edge):
    ctx, p = edge
    X_OR = ctx.pushing_poses(0, np.zeros(3))
    r, k = ctx.rho_push, p.start_face
    checked = 0
    for b in range(ctx.polygons[0].num_faces):
        if b == k:
            continue
        assert boss_seeds(p.start_pose, p.goal_pose, X_OR[k], X_OR[b], r) == []  # no construction
        seeds = boss_seeds(p.start_pose, p.goal_pose, X_OR[k], X_OR[b], r, virtual=True, min_push=ctx.resolution)
        assert seeds, f"face {b} has no virtual seed"
        assert seeds[-1].kind == "s-cs-clipped-virtual"  # no s-cs: also σ1 clipped to one push step
        for seed in seeds:
            s1, s2 = seed.straights
            A, B = ctx.pushing_poses(0, seed.z)[[k, b]]
            assert seed.virtual and np.isnan(seed.bound) and np.isnan(seed.cost)  # no theorem
            if seed.kind == "s-cs-clipped-virtual":  # P1 = the shortest push, orientation kept
                assert s1 == ctx.resolution and np.isnan(s2)
                assert _same_pose(integrate_pieces(p.start_pose, np.array(0.0), np.array(s1)), A)
                assert seed.z[2] == pytest.approx(ctx.start_state.poses[0][2])
                continue
            assert seed.kind in ("sc-s-virtual", "s-cs-virtual")
            assert min(s1, s2) < 0.0 <= max(s1, s2)  # one straight backwards, the other not
            # the half whose straight is non-negative is exact at the seed
            if seed.kind == "sc-s-virtual" and s1 >= 0:  # P1 = S then C ends at A
                end = integrate_pieces(p.start_pose, np.array(0.0), np.array(s1))
                assert _same_pose(integrate_pieces(end, np.array(seed.turn / r), np.array(seed.arc)), A)
            if seed.kind == "sc-s-virtual" and s2 >= 0:  # P2 = S into the goal
                assert _same_pose(integrate_pieces(B, np.array(0.0), np.array(s2)), p.goal_pose)
            if seed.kind == "s-cs-virtual" and s1 >= 0:  # P1 = S from the start
                assert _same_pose(integrate_pieces(p.start_pose, np.array(0.0), np.array(s1)), A)
            if seed.kind == "s-cs-virtual" and s2 >= 0:  # P2 = C then S into the goal
                end = integrate_pieces(B, np.array(seed.turn / r), np.array(seed.arc))
                assert _same_pose(integrate_pieces(end, np.array(0.0), np.array(s2)), p.goal_pose)
            # and the construction's system holds: the signed S-C-S curve reaches p_g'
            end = integrate_pieces(p.start_pose, np.array(0.0), np.array(s1))
            end = integrate_pieces(end, np.array(seed.turn / r), np.array(seed.arc))
            end = integrate_pieces(end, np.array(0.0), np.array(s2))
            assert _same_pose(end, rotated_goal(seed.z, p.goal_pose, X_OR[k], X_OR[b]))
            checked += 1
    assert checked


def test_the_optimiser_solves_an_edge_that_had_no_seed(edge):
    ctx, p = edge
    old = DrakePrerelocation(virtual_seeds=False).solve(ctx, ctx.start_state, p, time.monotonic() + 30)
    assert not old.success and "no departure face has a BOSS seed" in old.reason
    new = DrakePrerelocation().solve(ctx, ctx.start_state, p, time.monotonic() + 30)
    assert new.success, new.reason
    # every face still counts as without a construction: the records stay honest
    assert sorted(new.stats["faces_without_seed"]) == sorted(set(range(4)) - {p.start_face})
    # the result is what the exact check measured, at a virtual seed or its descent's end
    assert sum(new.p1[1]) + sum(new.p2[1]) == pytest.approx(new.cost)
    runs = new.stats["runs"]
    assert all(r["seed"].endswith("-virtual") for r in runs)
    assert any(
        r["departure_face"] == new.departure_face
        and any(np.allclose(new.o_pre, r[key], atol=1e-6) for key in ("seed_pose", "optimum_pose"))
        for r in runs
    )
    for run in runs:  # no construction: no construction cost and no theorem bound
        assert run["theorem_bound"] is None and run["seed_construction_cost"] is None
        if run["seed"] != "s-cs-clipped-virtual":
            assert min(run["seed_straights"]) < 0 <= max(run["seed_straights"])
    # virtual seeds outside the room are not optimised (here one lies 5.1 m up a 4 m room)
    X_OR = ctx.pushing_poses(0, np.zeros(3))
    made = [
        seed.z
        for b in range(4)
        if b != p.start_face
        for seed in boss_seeds(
            p.start_pose, p.goal_pose, X_OR[p.start_face], X_OR[b], ctx.rho_push, True, ctx.resolution
        )
    ]
    opt = DrakePrerelocation()
    lo, hi = opt._geometry_of(_Run(opt.memo_size), ctx, ctx.start_state, 0).box
    inside = [z for z in made if np.all((lo <= z) & (z <= hi))]
    assert len(inside) < len(made) and len(runs) == len(inside)
    assert all(np.all((lo <= r["seed_pose"]) & (r["seed_pose"] <= hi)) for r in runs)
    # the claims benchmark does not hold a virtual seed to the theorem
    rows = seed_rows(runs)
    assert all(row["virtual"] and row["theorem_applies"] is None for row in rows)
    ok = {"success": True, "cost": new.cost, "departure_face": new.departure_face, "wall_time": 0.0, "cpu_time": 0.0}
    record = {"b": {**ok, "cost": new.cost - 1.0}, "boss": ok, "seeds": rows}
    assert diagnose(record) == "no-seed"  # B cheaper, and its face has no construction


def test_claims_count_virtual_seeds_apart_from_the_theorem():
    common = {"departure_face": 1, "status": "kSolutionFound", "verified": True, "rotation_lower_bound": 1.0}
    real = {**common, "seed": "sc-s", "seed_cost": 3.0, "optimum_cost": 2.5, "theorem_bound": 1.0, "seed_arc": 1.0}
    # a virtual seed turning the short way, whose excess no bound covers
    virtual = {**common, "seed": "s-cs-virtual", "seed_cost": 9.0, "optimum_cost": 2.5, "seed_arc": 1.0}
    virtual["theorem_bound"] = virtual["seed_construction_cost"] = None
    answer = {"success": True, "cost": 2.5, "departure_face": 1, "wall_time": 0.0, "cpu_time": 0.0}
    edge = {"b": answer, "boss": answer, "bo": answer, "seeds": seed_rows([real, virtual])}
    edge.update(rel_gap=0.0, bo_trapped=False)
    s = summarise([edge])
    assert (s.seeds, s.seeds_short, s.seeds_within, s.virtual_seeds) == (1, 1, 1, 1)
    assert ("virtual seeds with a verified optimum (no bound)", "1") in summary_rows(s)


def test_virtual_seeds_option_is_validated():
    with pytest.raises(ValueError, match="virtual_seeds"):
        DrakePrerelocation(virtual_seeds="yes")


def test_virtual_seeds_can_keep_some_kinds_only(edge):
    """`virtual_seeds` as a list runs only the virtual kinds it names; other values are
    input errors that name the kinds."""
    ctx, p = edge
    every = DrakePrerelocation().solve(ctx, ctx.start_state, p, time.monotonic() + 30)
    kinds = {r["seed"] for r in every.stats["runs"]}
    assert {"s-cs-clipped-virtual"} < kinds  # this edge has clipped and unclipped ones
    clipped = DrakePrerelocation(virtual_seeds=["s-cs-clipped-virtual"])
    runs = clipped.solve(ctx, ctx.start_state, p, time.monotonic() + 30).stats["runs"]
    assert runs and {r["seed"] for r in runs} == {"s-cs-clipped-virtual"}
    assert len(runs) == sum(r["seed"] == "s-cs-clipped-virtual" for r in every.stats["runs"])
    for bad in (["sc-s"], [], "yes", 1):
        with pytest.raises(ValueError, match="s-cs-clipped-virtual"):
            DrakePrerelocation(virtual_seeds=bad)
