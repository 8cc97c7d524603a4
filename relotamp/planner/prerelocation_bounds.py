"""Lower bounds on the cost of a prerelocation, valid for every optimiser.

The candidate queue orders unsolved prerelocation problems by them, and an optimiser asked
for a prerelocation below a cost (`PrerelocationOptimizer.solve_below`) skips the departure
faces whose bound is already above it.
"""

from __future__ import annotations

import numpy as np

from relotamp.interfaces import PrerelocationProblem
from relotamp.planner.context import PlanningContext


def departure_face_bounds(
    ctx: PlanningContext, problem: PrerelocationProblem, goal_pairs: list[tuple[int, int]] | None = None
) -> dict[int, float]:
    """For each departure face b that can finish `problem` (it pushes the object into its
    goal), a cost (m) below which no prerelocation departing from b exists.

    Valid for every optimiser, since a result's cost is the length of its two pushes of the
    motion primitive at ρ_push, each a path of curvature at most 1/ρ.  Such a path from
    pose p to pose q is at least |q - p| long, and at least ρ·(the angle between their
    headings), as it turns by at most L/ρ.  For o_pre = (c, θ) and a departure face b (one
    that pushes the object into its goal pose) the arrival pose A = o_pre * X_OR_k has
    heading θ + φ_k, the departure pose B = o_pre * X_OR_b heading θ + φ_b, and
    B - A = R(θ)(r_b - r_k).  With r1(θ), r2(θ) the two heading bounds and
    w(θ) = p_g - p_s - R(θ)(r_b - r_k), minimising max(|u|, r1) + max(|w - u|, r2) over the
    translation (u = A - p_s) gives

        L(P1) + L(P2) >= f(θ) = max(r1(θ) + r2(θ), |w(θ)|),

    and f is minimised over θ on a grid of `BOUND_HEADINGS` angles, less the most f can
    dip between grid points (it is Lipschitz with constant max(2ρ, |r_b - r_k|)).  This is
    at least |p_g - p_s| - |r_b - r_k| (the triangle inequality) and at least ρ min(Δ, 2π - Δ)
    for the object's fixed net turn Δ (the paper's Theorem IV.1).  `goal_pairs`:
    `ctx.goal_face_pairs(obj)` when the caller has it."""
    j, l_face = problem.obj, problem.goal_face
    faces = [b for b, g in (ctx.goal_face_pairs(j) if goal_pairs is None else goal_pairs) if g == l_face]
    if not faces:
        return {}
    at_origin = ctx.pushing_poses(j, np.zeros(3))  # (K, 3): the pushing poses in the object frame
    X_OR, X_k = at_origin[faces], at_origin[problem.start_face]
    p_s, p_g = np.asarray(problem.start_pose, float), np.asarray(problem.goal_pose, float)
    rho = ctx.rho_push
    theta = np.linspace(-np.pi, np.pi, BOUND_HEADINGS, endpoint=False)  # (N,)
    c, s = np.cos(theta), np.sin(theta)
    d = X_OR[:, :2] - X_k[:2]  # (F, 2): r_b - r_k
    wx = p_g[0] - p_s[0] - (c * d[:, 0, None] - s * d[:, 1, None])  # (F, N)
    wy = p_g[1] - p_s[1] - (s * d[:, 0, None] + c * d[:, 1, None])
    r1 = rho * np.abs(_wrap(theta + X_k[2] - p_s[2]))  # (N,)
    r2 = rho * np.abs(_wrap(theta[None] + X_OR[:, 2, None] - p_g[2]))  # (F, N)
    f = np.maximum(r1 + r2, np.hypot(wx, wy))
    dip = np.maximum(2 * rho, np.hypot(d[:, 0], d[:, 1])) * np.pi / BOUND_HEADINGS  # L h / 2
    coupled = f.min(axis=1) - dip
    # the two bounds on their own (exact, no grid): the coupled one is at least as strong
    straight = np.hypot(*(p_g[:2] - p_s[:2])) - np.hypot(d[:, 0], d[:, 1])
    rotation = rho * np.abs(_wrap(p_g[2] - p_s[2] - (X_OR[:, 2] - X_k[2])))
    per_face = np.maximum(coupled, np.maximum(straight, rotation))
    # a margin for rounding: the bound must never exceed a true cost
    return {b: float(max(0.0, v - BOUND_SLACK)) for b, v in zip(faces, per_face.tolist(), strict=True)}


def prerelocation_lower_bound(
    ctx: PlanningContext, problem: PrerelocationProblem, goal_pairs: list[tuple[int, int]] | None = None
) -> float:
    """No prerelocation of `problem` costs less than this (m): the least of its departure
    faces' bounds (`departure_face_bounds`); inf when no face can finish it."""
    bounds = departure_face_bounds(ctx, problem, goal_pairs)
    return min(bounds.values()) if bounds else float("inf")


def _wrap(a):
    """Angles in [-π, π)."""
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


#: subtracted from every lower bound (m) so that rounding never lifts it above a true cost
BOUND_SLACK = 1e-7
#: headings θ of o_pre on which the coupled bound of `departure_face_bounds` is taken
BOUND_HEADINGS = 720
