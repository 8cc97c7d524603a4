"""Prerelocation by seeded random restarts and coordinate descent (numpy only).

For one problem (object j, start face k, goal pushing face g):

1. **Restarts.** `n_restarts` candidate poses o_pre, a third from each of three seeded
   families: poses in discs of `radius` metres around the object and around its goal
   (heading turned by at most `max_turn`, mostly by little); the poses where a random
   forward arc push from the start pushing pose leaves the object (so P1 can be short
   and stay in the room); and the poses where a random arc driven backwards from the goal
   pushing pose starts, on a random departure face (so P2 can).  Only poses where the
   object is inside the room and clear of every other object are kept.
2. **Exactness gate.** For every restart and departure face b != k that can reach the
   goal face, P1 (start pushing pose -> arrival pose at o_pre, face k) and P2
   (departure pose at o_pre, face b -> goal pushing pose) are the primitive's shortest
   pushes, swept exactly by `cached_pushes` (robot with the object at the bumper, whole
   footprint in the room); the departure pose must also have room behind it for the robot
   to drive in.  Only poses that pass are ever returned.
3. **Local refinement.** The `n_refine` cheapest feasible restarts are improved by
   coordinate descent on L(P1) + L(P2) over (x, y, theta): each probe moves one
   coordinate by +-step, is scored with the *fixed* Dubins words of the current paths
   (`MotionPrimitive.word_length`), and is accepted only if it is cheaper and passes the
   exactness gate; a candidate's step halves after a sweep without progress, down to
   `min_step`.
4. The cheapest feasible pose is the result and the next `max_alternatives` distinct
   ones are its `alternatives`.

The deadline is checked between restart chunks and between descent probes; when it
passes, the best gated pose so far is returned (or a failure that says so).
"""

from __future__ import annotations

import math
import time
import zlib

import numpy as np

from relotamp.interfaces import PrerelocationOptimizer, PrerelocationProblem, PrerelocationResult, integrate_pieces

NAME = "random-restart"
#: restarts gated per batch (the deadline is checked between batches)
CHUNK = 16


class RandomRestartPrerelocation(PrerelocationOptimizer):
    """Every option is a constructor keyword argument (task files: `planner.options`)."""

    def __init__(
        self,
        n_restarts: int = 48,
        radius: float = 1.0,
        max_turn: float = 0.5,
        n_refine: int = 2,
        initial_step: float = 0.16,
        min_step: float = 0.02,
        max_sweeps: int = 6,
        max_alternatives: int = 4,
        seed: int = 0,
    ):
        self.n_restarts = n_restarts
        self.radius = radius
        self.max_turn = max_turn
        self.n_refine = n_refine
        self.initial_step = initial_step
        self.min_step = min_step
        self.max_sweeps = max_sweeps
        self.max_alternatives = max_alternatives
        self.seed = seed
        self._validate()

    def _validate(self) -> None:
        """The parameter constraints, in one place (raises ValueError)."""
        ints = {
            "n_restarts": (self.n_restarts, 1),
            "n_refine": (self.n_refine, 0),
            "max_sweeps": (self.max_sweeps, 0),
            "max_alternatives": (self.max_alternatives, 0),
            "seed": (self.seed, 0),
        }
        for name, (value, low) in ints.items():
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        for name, value in (("radius", self.radius), ("initial_step", self.initial_step), ("min_step", self.min_step)):
            if isinstance(value, bool) or not isinstance(value, int | float) or not (0 < value < math.inf):
                raise ValueError(f"{name} must be a positive number (m), got {value!r}")
        if self.min_step > self.initial_step:
            raise ValueError(f"min_step ({self.min_step}) must not exceed initial_step ({self.initial_step})")
        if (
            isinstance(self.max_turn, bool)
            or not isinstance(self.max_turn, int | float)
            or not 0 <= self.max_turn <= math.pi
        ):
            raise ValueError(f"max_turn must be in [0, pi] rad, got {self.max_turn!r}")

    # --- the search ---------------------------------------------------------------------
    def solve(self, ctx, state, problem: PrerelocationProblem, deadline: float) -> PrerelocationResult:
        t0 = time.monotonic()
        stats = {"optimizer": NAME, "restarts": self.n_restarts, "seed": self.seed}
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        if t0 >= deadline:
            return self._fail("the deadline passed before the search started", t0, stats)
        pairs = set(ctx.goal_face_pairs(j))
        faces = [b for b in range(ctx.polygons[j].num_faces) if b != k and (b, g) in pairs]
        if not faces:
            return self._fail(f"no departure face other than start face {k} reaches goal face {g}", t0, stats)
        poses, deps = self._restarts(ctx, state, problem, faces)
        stats["free_restarts"] = len(poses)
        if not len(poses):
            return self._fail(f"no free object pose among the {self.n_restarts} restarts", t0, stats)

        # 2: every restart gated exactly, in chunks
        found: list[tuple[float, np.ndarray, int, tuple, tuple]] = []
        gated = 0
        for lo in range(0, len(poses), CHUNK):
            if time.monotonic() >= deadline:
                break
            ok, cost, p1, p2 = self._gate(ctx, state, problem, poses[lo : lo + CHUNK], deps[lo : lo + CHUNK])
            found += [(float(cost[i]), poses[lo + i], int(deps[lo + i]), p1[i], p2[i]) for i in np.nonzero(ok)[0]]
            gated = min(lo + CHUNK, len(poses))
        stats["gated_restarts"] = gated
        stats["feasible"] = len(found)
        if not found:
            why = "the deadline passed before any" if gated < len(poses) else "no"
            return self._fail(f"{why} restart gives two collision-free pushes", t0, stats)
        found.sort(key=lambda c: (c[0], c[2], tuple(c[1])))
        stats["seed_cost"] = found[0][0]

        # 3: coordinate descent from the cheapest feasible restarts
        if self.n_refine and time.monotonic() < deadline:
            refined, sweeps = self._descend(ctx, state, problem, found[: self.n_refine], deadline)
            stats["sweeps"] = sweeps
            found = sorted(refined + found, key=lambda c: (c[0], c[2], tuple(c[1])))

        # 4: the best, then distinct alternatives
        chosen: list[tuple] = []
        for cand in found:
            if any(c[2] == cand[2] and np.abs(c[1] - cand[1]).max() < 1e-3 for c in chosen):
                continue
            chosen.append(cand)
            if len(chosen) > self.max_alternatives:
                break
        stats.update(
            cost=chosen[0][0],
            status="deadline" if time.monotonic() >= deadline else "ok",
            wall_time=time.monotonic() - t0,
        )
        results = [
            PrerelocationResult(True, o_pre=pose, departure_face=b, p1=p1, p2=p2, cost=cost, stats=stats)
            for cost, pose, b, p1, p2 in chosen
        ]
        first = results[0]
        return PrerelocationResult(
            True,
            o_pre=first.o_pre,
            departure_face=first.departure_face,
            p1=first.p1,
            p2=first.p2,
            cost=first.cost,
            stats=stats,
            alternatives=tuple(results[1:]),
        )

    def _rng(self, ctx, state, *key: int) -> np.random.Generator:
        entropy = [self.seed, int(ctx.seed) % 2**32, zlib.crc32(state.key()), *key]
        return np.random.default_rng(np.random.SeedSequence(entropy))

    def _restarts(self, ctx, state, problem: PrerelocationProblem, faces: list[int]):
        """Free restart candidates: `(o_pre (N, 3), departure face (N,))`, in draw order.

        A third of the restarts each: (a) poses in the discs of `radius` around the object
        and around its goal, heading turned by `max_turn * u**3` (u uniform in [-1, 1]),
        each with every departure face; (b) where a random forward arc push from the start
        pushing pose leaves the object, so that P1 can be that arc; (c) where a random arc
        driven backwards from the goal pushing pose on a random departure face starts, so
        that P2 can be that arc.  Arcs have curvature up to 1/rho_push and length up to
        `radius`.  Each family has its own seeded stream, so (a) is shared by every
        problem of the object and (b) by every problem with the same start face."""
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        n_arc = self.n_restarts // 3
        n_disc = self.n_restarts - 2 * n_arc
        kappa = 1.0 / ctx.rho_push

        rng = self._rng(ctx, state, j, 0)
        r = self.radius * np.sqrt(rng.random(n_disc))
        phi = rng.uniform(-np.pi, np.pi, n_disc)
        turn = self.max_turn * rng.uniform(-1.0, 1.0, n_disc) ** 3
        centres = np.where((np.arange(n_disc) % 2 == 0)[:, None], state.poses[j][:2], ctx.goal_poses[j][:2])
        disc = np.stack(
            [centres[:, 0] + r * np.cos(phi), centres[:, 1] + r * np.sin(phi), state.poses[j][2] + turn], -1
        )
        poses = [np.repeat(disc, len(faces), axis=0)]
        deps = [np.tile(np.array(faces), n_disc)]

        rng = self._rng(ctx, state, j, 1, k)
        ends = integrate_pieces(
            np.asarray(problem.start_pose, float),
            kappa * rng.uniform(-1, 1, n_arc) ** 3,
            self.radius * rng.random(n_arc),
        )
        forward = ctx.carried_pose(ends, j, k)
        poses.append(np.repeat(forward, len(faces), axis=0))
        deps.append(np.tile(np.array(faces), n_arc))

        rng = self._rng(ctx, state, j, 2, g)
        b = np.array(faces)[rng.integers(len(faces), size=n_arc)]
        starts = integrate_pieces(
            np.asarray(problem.goal_pose, float),
            kappa * rng.uniform(-1, 1, n_arc) ** 3,
            -self.radius * rng.random(n_arc),
        )
        poses.append(ctx.carried_pose(starts, j, b).reshape(-1, 3))
        deps.append(b)

        poses, deps = np.concatenate(poses), np.concatenate(deps)
        free = self._free(ctx, state, j, poses)
        return poses[free], deps[free]

    @staticmethod
    def _free(ctx, state, obj: int, poses: np.ndarray) -> np.ndarray:
        """(N,) the object at each pose is inside the room and overlaps no other object."""
        from relotamp.geometry import polygons_inside_rect, polygons_overlap

        if not len(poses):
            return np.zeros(0, dtype=bool)
        verts = ctx.polygons[obj].at(poses)
        free = polygons_inside_rect(verts, ctx.bounds, ctx.margin)
        others = [i for i in range(len(ctx.names)) if i != obj]
        if others and free.any():
            free &= ~polygons_overlap(verts, ctx.obstacle_vertices(state)[others], ctx.margin).any(axis=1)
        return free

    @staticmethod
    def _gate(ctx, state, problem: PrerelocationProblem, poses: np.ndarray, faces: np.ndarray):
        """The exactness gate for N candidates (o_pre (N, 3), departure face (N,)):
        `(ok (N,), cost (N,), p1 [(word, segments)], p2 [...])` from the shortest pushes."""
        from relotamp.prerelocation_toolkit import arrival_pushes, departure_pushes, departures_approachable

        j, k, N = problem.obj, problem.start_face, len(poses)
        at = ctx.pushing_poses(j, poses)  # (N, K, 3)
        arrival, depart = at[:, k], at[np.arange(N), faces]
        b1 = arrival_pushes(ctx, state, j, arrival, np.full(N, k))
        b2 = departure_pushes(ctx, state, j, depart, faces, np.full(N, problem.goal_face))
        cost = b1.length + b2.length
        ok = b1.free() & b2.free() & np.isfinite(cost)
        if ok.any():
            # the robot drives into the departure pose forwards: it needs room behind it
            ok[ok] &= departures_approachable(ctx, state, j, depart[ok])
        p1 = [(int(b1.word[i]), b1.segments[i].copy()) for i in range(N)]
        p2 = [(int(b2.word[i]), b2.segments[i].copy()) for i in range(N)]
        return ok, cost, p1, p2

    def _descend(self, ctx, state, problem: PrerelocationProblem, start: list[tuple], deadline: float):
        """Coordinate descent from each feasible candidate; returns (improved candidates,
        sweeps).  Every accepted move has passed the exactness gate."""
        j, k = problem.obj, problem.start_face
        cost = np.array([c[0] for c in start])
        q = np.array([c[1] for c in start], dtype=float)
        faces = np.array([c[2] for c in start])
        p1 = [c[3] for c in start]
        p2 = [c[4] for c in start]
        step = np.full(len(start), float(self.initial_step))
        lever = float(np.hypot(*ctx.X_RO(j, k)[:2]))  # metres of robot motion per radian of turn
        th0 = q[:, 2].copy()  # the descent turns each restart by at most max_turn
        coords = (0, 1, 2) if self.max_turn > 0 else (0, 1)
        improved = np.zeros(len(start), dtype=bool)
        sweeps = 0
        while sweeps < self.max_sweeps and (step >= self.min_step).any():
            sweeps += 1
            moved = np.zeros(len(start), dtype=bool)
            for c in coords:
                for sign in (1.0, -1.0):
                    if time.monotonic() >= deadline:
                        return self._collect(q, cost, faces, p1, p2, improved), sweeps
                    rows = np.nonzero(step >= self.min_step)[0]
                    probe = q[rows].copy()
                    probe[:, c] += sign * (step[rows] / lever if c == 2 else step[rows])
                    keep = np.abs(probe[:, 2] - th0[rows]) <= self.max_turn + 1e-12
                    estimate = self._fixed_word_cost(ctx, problem, probe, faces[rows], p1, p2, rows)
                    keep &= estimate < cost[rows] - 1e-9
                    keep[keep] &= self._free(ctx, state, j, probe[keep])
                    if not keep.any():
                        continue
                    rows, probe = rows[keep], probe[keep]
                    ok, new_cost, n1, n2 = self._gate(ctx, state, problem, probe, faces[rows])
                    for n, r in enumerate(rows.tolist()):
                        if ok[n] and new_cost[n] < cost[r] - 1e-9:
                            q[r], cost[r], p1[r], p2[r] = probe[n], new_cost[n], n1[n], n2[n]
                            moved[r] = improved[r] = True
            step[~moved] *= 0.5
        return self._collect(q, cost, faces, p1, p2, improved), sweeps

    @staticmethod
    def _collect(q, cost, faces, p1, p2, improved) -> list[tuple]:
        return [(float(cost[r]), q[r].copy(), int(faces[r]), p1[r], p2[r]) for r in np.nonzero(improved)[0]]

    @staticmethod
    def _fixed_word_cost(ctx, problem, probe, faces, p1, p2, rows) -> np.ndarray:
        """L(P1) + L(P2) at the probes with each candidate's current Dubins words."""
        j, k, N = problem.obj, problem.start_face, len(probe)
        at = ctx.pushing_poses(j, probe)
        legs = (
            (np.repeat(np.asarray(problem.start_pose, float)[None], N, 0), at[:, k], [p1[r][0] for r in rows]),
            (
                at[np.arange(N), faces],
                np.repeat(np.asarray(problem.goal_pose, float)[None], N, 0),
                [p2[r][0] for r in rows],
            ),
        )
        total = np.zeros(N)
        for A, B, words in legs:
            words = np.asarray(words)
            for w in np.unique(words).tolist():
                sel = words == w
                total[sel] += ctx.primitive.word_length(A[sel], B[sel], int(w), ctx.rho_push)[0]
        return total

    def _fail(self, reason: str, t0: float, stats: dict) -> PrerelocationResult:
        return PrerelocationResult(
            False, reason=reason, stats={**stats, "status": reason, "wall_time": time.monotonic() - t0}
        )
