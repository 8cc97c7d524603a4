"""ReloPush-BOSS and ReloPush-BO on hand-made edges whose optimum is known (issue 4).

Every edge is built backwards from a prerelocation: object A starts at START in a 14 m room
(walls and other objects play no part), the robot pushes it on face K along P1 = S(s1) C(arc1)
to o_pre, changes to face b and pushes it along P2 = C(arc2) S(s2) into its goal; the goal
pushing face is b, so the problem is the edge (K -> b) and its departure face b.  The
direct push from the start face is much longer than the prerelocation (checked below).

What is known about the optimum of  min over o_pre and departure faces of L(P1) + L(P2):

* Theorem IV.1: on departure face b' the object turns by the same angle Δ_b' mod 2π in every
  prerelocation, so any prerelocation costs at least min_b' ρ·min(Δ_b', 2π - Δ_b').  When the
  construction is two pure arcs (s1 = s2 = 0) turning by that minimum, it attains the bound:
  its cost ρ·Δ *is* the global optimum, exactly (`PURE_ARCS`).
* With straights, the theorem only brackets the optimum (seed - (s1 + s2) <= optimum <= seed),
  so the reference is a dense grid over (x, y, θ) of the exact cost (the primitive's
  shortest paths, every word) on every departure face, polished by a pattern search from the
  best grid points (`reference_optimum`).  It is an upper bound of the optimum; BOSS may not
  do better than it by more than the tolerance and must come within the tolerance of it.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import pytest
from relotamp_drake_prerelocation.optimizer import DrakePrerelocation
from relotamp_drake_prerelocation.seeds import boss_seeds

from relotamp.geometry.se2 import compose, inverse
from relotamp.interfaces import PrerelocationProblem, PrerelocationResult, integrate_pieces
from relotamp.planner.context import PlanningContext
from relotamp.planner.planner import build_context
from relotamp.task.loader import task_from_document

ROOM = 14.0
START = np.array([7.0, 7.0, 0.0])
K = 2  # start face: the robot behind the object, pushing it along +x
#: BOSS must come this close to the known or reference optimum: 1 mm or 0.1 %, whichever is
#: larger (the optima below have a near-tangent LSR / RSL or a push at its minimum length, and
#: the program keeps LSR / RSL straights >= 1 % of ρ, so SNOPT's end point depends a little on
#: its iteration limit: up to 1.4 mm on S_CS with 50 iterations instead of 20)
TOL_ABS, TOL_REL = 1e-3, 1e-3


def tol(optimum: float) -> float:
    return max(TOL_ABS, TOL_REL * optimum)


#: the reference grid: o_pre within this of START (m), and grid points per axis
GRID_HALF_WIDTH = 4.0
GRID_POINTS = 80


def _task(goal: np.ndarray):
    return task_from_document(
        {
            "name": "hand-made-edge",
            "workspace": {"width": ROOM, "height": ROOM},
            "robot": {"start": [0.6, 0.6, 0.0]},
            "objects": [{"name": "A", "pose": START.tolist()}],
            "goals": [{"name": "A", "pose": [float(v) for v in goal]}],
        },
        "test",
    )


def _drive(pose: np.ndarray, pieces: list[tuple[float, float]]) -> np.ndarray:
    """The pose after driving (curvature 1/m, length m) pieces forward from `pose`."""
    for curvature, length in pieces:
        pose = integrate_pieces(np.asarray(pose, float), np.array(curvature), np.array(length))
    return np.asarray(pose, float)


@dataclass(frozen=True)
class Edge:
    """A hand-made prerelocation problem and the prerelocation it was built from."""

    ctx: PlanningContext
    problem: PrerelocationProblem
    face: int  # departure face of the construction
    o_pre: np.ndarray  # the construction's intermediate pose
    cost: float  # its length s1 + ρ (arc1 + arc2) + s2 (m)
    straights: tuple[float, float]


@functools.cache
def edge(turn: int, s1: float, arc1: float, arc2: float, s2: float, face: int) -> Edge:
    """The edge whose construction is P1 = S(s1) C(arc1), P2 = C(arc2) S(s2) (arcs in rad,
    turning left for turn = +1, right for -1) with departure face `face`."""
    X_OR = build_context(_task(START), method="relopush-boss").pushing_poses(0, np.zeros(3))
    rho = 1.43  # the default ρ_p (checked against the context below)
    p_s = compose(START, X_OR[K])
    A = _drive(p_s, [(0.0, s1), (turn / rho, rho * arc1)])
    o_pre = compose(A, inverse(X_OR[K]))
    p_g = _drive(compose(o_pre, X_OR[face]), [(turn / rho, rho * arc2), (0.0, s2)])
    ctx = build_context(_task(compose(p_g, inverse(X_OR[face]))), method="relopush-boss")
    assert ctx.rho_push == rho
    start_pose = ctx.pushing_poses(0, ctx.start_state.poses[0])[K]
    goal_pose = ctx.pushing_poses(0, ctx.goal_poses[0])[face]
    assert np.allclose(goal_pose[:2], p_g[:2], atol=1e-9) and np.cos(goal_pose[2] - p_g[2]) > 1 - 1e-12
    problem = PrerelocationProblem(0, K, face, start_pose, goal_pose)
    return Edge(ctx, problem, face, o_pre, s1 + rho * (arc1 + arc2) + s2, (s1, s2))


@functools.cache
def solved(seeding: str, *construction) -> PrerelocationResult:
    e = edge(*construction)
    return DrakePrerelocation(seeding=seeding).solve(e.ctx, e.ctx.start_state, e.problem, time.monotonic() + 30)


# --- the exact cost and the reference optimum ------------------------------------------------


def exact_cost(e: Edge, face: int, Z: np.ndarray) -> np.ndarray:
    """L(P1) + L(P2) (N,) at o_pre = Z (N, 3) with departure face `face`: shortest paths of
    the primitive (all six words); inf where P1 is shorter than the optimisers' minimum push."""
    ctx, p = e.ctx, e.problem
    at = ctx.pushing_poses(p.obj, Z)
    n = len(Z)
    p1 = ctx.primitive.shortest(np.broadcast_to(p.start_pose, (n, 3)), at[:, p.start_face], ctx.rho_push)
    p2 = ctx.primitive.shortest(at[:, face], np.broadcast_to(p.goal_pose, (n, 3)), ctx.rho_push)
    cost = p1.length + p2.length
    cost[p1.length < ctx.resolution - 1e-9] = np.inf
    return cost


_OFFSETS = np.stack(np.meshgrid(*[np.linspace(-1.0, 1.0, 5)] * 3, indexing="ij"), -1).reshape(-1, 3)


def _polish(e: Edge, face: int, z: np.ndarray, step: np.ndarray) -> tuple[float, np.ndarray]:
    """Pattern search on the exact cost from z: the best of 5^3 offsets, shrinking the step."""
    best = exact_cost(e, face, z[None])[0]
    while step.max() > 1e-8:
        cost = exact_cost(e, face, z + _OFFSETS * step)
        i = int(cost.argmin())
        if cost[i] < best - 1e-12:
            z, best = z + _OFFSETS[i] * step, float(cost[i])
        else:
            step = step / 3.0
    return float(best), z


@functools.cache
def grid(construction: tuple) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per departure face, the exact cost on a GRID_POINTS^3 grid around START and the grid."""
    e = edge(*construction)
    axes = [np.linspace(START[i] - GRID_HALF_WIDTH, START[i] + GRID_HALF_WIDTH, GRID_POINTS) for i in range(2)]
    axes.append(np.linspace(-np.pi, np.pi, GRID_POINTS, endpoint=False))
    Z = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return {b: (exact_cost(e, b, Z), Z) for b in range(4) if b != K}


def reference_optimum(construction: tuple, starts: int = 6) -> tuple[float, int]:
    """(cost, departure face) of the best polished grid point over every departure face."""
    e = edge(*construction)
    step = np.array([2 * GRID_HALF_WIDTH / (GRID_POINTS - 1)] * 2 + [2 * np.pi / GRID_POINTS])
    best = (np.inf, -1)
    for b, (cost, Z) in grid(construction).items():
        picked: list[np.ndarray] = []
        for i in np.argsort(cost, kind="stable")[:2000]:
            if all(np.abs(Z[i] - z).max() > 0.25 for z in picked):
                picked.append(Z[i])
            if len(picked) == starts:
                break
        for z in picked:
            best = min(best, (_polish(e, b, z, step)[0], b))
    return best


def rotation_bound(e: Edge) -> float:
    """Theorem IV.1: no prerelocation of this edge is shorter than this (m)."""
    X_OR = e.ctx.pushing_poses(0, np.zeros(3))
    bound = np.inf
    for b in range(4):
        if b == K:
            continue
        turn = np.mod(e.problem.goal_pose[2] - (X_OR[b, 2] - X_OR[K, 2]) - e.problem.start_pose[2], 2 * np.pi)
        bound = min(bound, e.ctx.rho_push * min(turn, 2 * np.pi - turn))
    return float(bound)


def _assert_exact_paths(e: Edge, result: PrerelocationResult) -> None:
    """The returned pushes are the primitive's shortest paths at o_pre and sum to the cost."""
    assert sum(result.p1[1]) + sum(result.p2[1]) == pytest.approx(result.cost, abs=1e-9)
    assert exact_cost(e, result.departure_face, result.o_pre[None])[0] == pytest.approx(result.cost, abs=1e-9)


def result_runs(construction: tuple) -> list[dict]:
    return solved("boss", *construction).stats["runs"]


def _best_run(result: PrerelocationResult) -> dict:
    runs = [r for r in result.stats["runs"] if r.get("verified")]
    return min(runs, key=lambda r: r["verified_cost"])


# --- an edge whose optimum is exact: two pure arcs at the rotation bound -----------------------

#: P1 = L(0.6354 rad), P2 = L(0.6354 rad) on face 1: the object turns by Δ = π/2 - 0.3 in all,
#: the least turn of any departure face (faces 3 and 0 need 1.87 and 2.84 rad), so the optimum
#: is ρΔ = 1.8172 m exactly.  Neither BOSS construction exists here (both need a negative
#: straight) and every perturbation of o_pre is ~9 m dearer (P1 or P2 needs a loop), so the
#: optimum is an isolated point of the cost that no grid finds either.
PURE_ARCS = (1, 0.0, (np.pi / 2 - 0.3) / 2, (np.pi / 2 - 0.3) / 2, 0.0, 1)


def test_pure_arc_construction_attains_the_rotation_bound():
    e = edge(*PURE_ARCS)
    delta = np.pi / 2 - 0.3
    assert e.cost == pytest.approx(e.ctx.rho_push * delta)
    assert rotation_bound(e) == pytest.approx(e.cost, abs=1e-9)  # so it is the optimum
    assert exact_cost(e, e.face, e.o_pre[None])[0] == pytest.approx(e.cost, abs=1e-9)
    # the theorem holds on a dense grid of every departure face, and the optimum is isolated
    assert min(cost.min() for cost, _ in grid(PURE_ARCS).values()) >= e.cost - 1e-9
    rng = np.random.default_rng(0)
    nearby = e.o_pre + rng.normal(scale=1e-3, size=(200, 3))
    assert exact_cost(e, e.face, nearby).min() > e.cost + 5.0
    direct = e.ctx.primitive.shortest(e.problem.start_pose, e.problem.goal_pose, e.ctx.rho_push).length[0]
    assert direct > e.cost + 5.0
    for seeding in ("boss", "start"):
        result = solved(seeding, *PURE_ARCS)
        assert not result.success or result.cost >= e.cost - 1e-9


@pytest.mark.xfail(
    strict=True,
    reason="limitation: the global optimum (two pure arcs, cost = the rotation bound) is an "
    "isolated point where both pushes are single arcs; no BOSS construction exists on face 1 "
    "and the CSC-word program cannot reach pure-arc pushes (coincident turning circles / "
    "LSR-RSL tangency), so BOSS's best (from a virtual seed on face 3, 8.68 m) and BO's "
    "(9.00 m) end about 7 m above the optimum (1.82 m)",
)
def test_boss_finds_the_pure_arc_optimum():
    e = edge(*PURE_ARCS)
    result = solved("boss", *PURE_ARCS)
    assert result.success and result.cost <= e.cost + tol(e.cost)


# --- one edge per BOSS construction, against the dense-grid reference --------------------------

#: sc-s: P1 = S(0.4) R(1.2 rad), P2 = S(0.6) on face 1; seed 2.716 m, theorem bound 1.0 m.
#: The reference (2.01566 m, face 1) has P1 a single right arc (1.83 m) and P2 a near-tangent
#: LSR (0.19 m); BOSS's sc-s descent ends within 0.1 mm of it.
SC_S = (-1, 0.4, 1.2, 0.0, 0.6, 1)
#: s-cs: P1 = S(0.3), P2 = L(1.5 rad) S(0.5) on face 3; seed 2.945 m, theorem bound 0.8 m.
#: Its descent ends at 2.499 m on face 3, but the s-cs construction of face 0 (the opposite
#: face; a 26.7 m seed far out along +x) descends to the reference, 2.4826 m: P1 the minimum
#: push (a 0.1 m LSR nudge) and P2 an RSL of 2.38 m from the opposite face.
S_CS = (1, 0.3, 0.0, 1.5, 0.5, 3)


@pytest.mark.parametrize(("construction", "kind", "face"), [(SC_S, "sc-s", 1), (S_CS, "s-cs", 0)], ids=["sc-s", "s-cs"])
def test_boss_reaches_the_optimum_from_the_expected_seed(construction, kind, face):
    e = edge(*construction)
    # the seed construction recovers the hand-made prerelocation exactly
    X_OR = e.ctx.pushing_poses(0, np.zeros(3))
    seeds = {
        s.kind: s for s in boss_seeds(e.problem.start_pose, e.problem.goal_pose, X_OR[K], X_OR[e.face], e.ctx.rho_push)
    }
    seed = seeds[kind]
    assert seed.cost == pytest.approx(e.cost, abs=1e-9)
    assert seed.straights == pytest.approx(e.straights, abs=1e-9)
    assert np.allclose(seed.z, e.o_pre, atol=1e-9)
    assert exact_cost(e, e.face, seed.z[None])[0] == pytest.approx(e.cost, abs=1e-9)
    direct = e.ctx.primitive.shortest(e.problem.start_pose, e.problem.goal_pose, e.ctx.rho_push).length[0]
    assert direct > e.cost + 2.0
    # the construction's own seed descends and is verified (it need not be the best run)
    own = [r for r in result_runs(construction) if r["seed"] == kind and r["departure_face"] == e.face]
    assert own and own[0]["seed_cost"] == pytest.approx(e.cost, abs=1e-9)
    assert own[0]["verified"] and own[0]["verified_cost"] <= e.cost + 1e-9

    reference, reference_face = reference_optimum(construction)
    # what the theorem says about the optimum, which the reference respects
    assert rotation_bound(e) - 1e-9 <= reference <= e.cost
    assert e.cost - reference <= sum(e.straights) + 1e-9

    result = solved("boss", *construction)
    assert result.success, result.reason
    assert reference - tol(reference) <= result.cost <= reference + tol(reference)
    assert result.departure_face == reference_face == face
    _assert_exact_paths(e, result)
    best = _best_run(result)
    assert best["seed"] == kind and best["departure_face"] == face
    assert best["verified_cost"] == pytest.approx(result.cost)
    assert best["optimum_cost"] >= best["rotation_lower_bound"] - 1e-9
    assert best["seed_excess"] <= best["theorem_bound"] + 1e-9


# --- BO's uninformed start is trapped ----------------------------------------------------------


def test_bo_is_trapped_in_a_worse_minimum_than_boss():
    # SC_S's goal is 1.8 m from the start, the object turned 1.2 rad to the right.  BO starts
    # every departure face at the object's start pose (P1 a 0.1 m nudge), from where the goal
    # pushing pose is too close for the turning circle: P2 loops (7.6-10.6 m).  From there
    # the descents end in worse minima: on face 3 where it started (P2 = LRL, 7.59 m), on
    # face 0 in another loop, and on face 1 at 2.82 m, 0.8 m above BOSS.  (Which minimum a
    # descent that hits its iteration cap ends in depends on rounding: the 1e-11 differences
    # between the numpy and the compiled evaluation moved face 1 out of its loop, so only the
    # basin of the starts and the gap to BOSS are asserted.)  BOSS's sc-s seed on face 1
    # puts the turn in P1 instead and descends to the 2.016 m optimum.
    e = edge(*SC_S)
    boss, bo = solved("boss", *SC_S), solved("start", *SC_S)
    assert boss.success and bo.success
    _assert_exact_paths(e, bo)
    assert boss.cost == pytest.approx(2.016, abs=1e-3)
    assert bo.cost > boss.cost + 0.5
    assert {r["seed"] for r in bo.stats["runs"]} == {"start"}
    for run in bo.stats["runs"]:  # every face's descent starts in the loop basin
        assert run["seed_cost"] > boss.cost + 5.0
        assert run["optimum_cost"] > boss.cost + 0.5


# --- a seed with a zero straight ---------------------------------------------------------------


def _zero_straight(s1: float) -> tuple:
    """sc-s with s1 ~ 0: P1 = L(1 rad), P2 = S(0.5) on face 1, a seed of cost 1.93 m."""
    return (1, s1, 1.0, 0.0, 0.5, 1)


def test_a_seed_with_a_zero_straight_is_kept():
    for s1 in (1e-12, 0.0, -1e-12):  # all the same construction to within 1e-12 m
        e = edge(*_zero_straight(s1))
        X_OR = e.ctx.pushing_poses(0, np.zeros(3))
        seeds = boss_seeds(e.problem.start_pose, e.problem.goal_pose, X_OR[K], X_OR[e.face], e.ctx.rho_push)
        sc_s = [s for s in seeds if s.kind == "sc-s"]
        assert sc_s, f"no sc-s seed for s1 = {s1}"
        assert sc_s[0].cost == pytest.approx(e.ctx.rho_push * 1.0 + 0.5, abs=1e-9)


def test_straight_tolerance_zero_drops_the_rounded_construction_as_v1_did():
    """`drake-boss` option `straight_tolerance` (0 in relopush-boss-v1): a straight a hair
    below zero is then no construction, as before the rounding fix."""
    for s1, kept_at_zero in ((-1e-12, False), (1e-12, True)):
        e = edge(*_zero_straight(s1))
        X_OR = e.ctx.pushing_poses(0, np.zeros(3))
        args = (e.problem.start_pose, e.problem.goal_pose, X_OR[K], X_OR[e.face], e.ctx.rho_push)
        assert [s for s in boss_seeds(*args) if s.kind == "sc-s"]  # the default keeps it
        strict = [s for s in boss_seeds(*args, straight_tol=0.0) if s.kind == "sc-s"]
        assert bool(strict) == kept_at_zero, f"s1 = {s1}"
    assert DrakePrerelocation(straight_tolerance=0).straight_tolerance == 0.0
    for bad in (-1e-9, 0.1, True, "0"):
        with pytest.raises(ValueError, match="straight_tolerance"):
            DrakePrerelocation(straight_tolerance=bad)
