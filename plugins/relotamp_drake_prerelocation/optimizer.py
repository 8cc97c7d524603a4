"""Prerelocation by gradient-based optimisation with Drake (ReloPush-BO and ReloPush-BOSS).

For one problem (object j, start face k, goal face l) and every departure face b != k that
can push j into its goal, o_pre = (x, y, θ) minimises L(P1) + L(P2) (paper eq. 1-5; the
program is `model`, the local solves `program`):

1. **Seeds.**  BOSS: the paper's two constructions (P1 = S C with P2 = S, and P1 = S with
   P2 = C S; `seeds`); a construction that would need a negative straight still gives its
   pose as a "virtual" seed, without the theorem's bound.  BO: the object's start pose (the
   paper's uninformed ablation).
2. **Piecewise-smooth descent** (`_descend`).  The shortest Dubins length is only
   piecewise smooth: it jumps where the optimal word changes and has kinks where an arc is
   zero, and every BOSS seed sits on such a point (its pushes are S, S C or C S).  So each
   local solve holds the two Dubins words fixed and follows their arcs continuously through
   zero (`words`), with arc >= 0 as constraints.  When a solve ends at a stationary point,
   the KKT multipliers of the active constraints (non-negative least squares) say whether
   an arc at zero holds the cost up; if so, that arc's turn direction is flipped (e.g. LSL
   -> RSL, the neighbouring word across that zero) and the next solve starts there.  When a
   solve ends elsewhere and the held words are no longer the shortest there, the next solve
   takes the shortest ones.  At most `max_rounds` solves per descent.  BO's start (the
   object's pose, P1 of zero length) is far from feasible in a cramped room, so BO first
   descends the cost alone and then the constrained program from there.  A BOSS seed whose
   pushes violate the surrogate constraints by more than `max_seed_violation` is not
   optimised (such seeds hardly ever become feasible locally; it saves most of the time).
3. **Lazy obstacle constraints** (`_optimise`).  A descent starts with the clearance
   constraints of the objects near the seed's pushes; objects its result overlaps are added
   and the descent repeated (at most `constraint_rounds` descents).  A descent is a pure
   function of its data (poses, faces, seed, room, the objects in its constraints), so it
   is memoised: when an object far from these pushes moves, nothing is re-optimised.
4. **Exact check.**  Every optimum and every seed is checked by the planner's exact sweep
   (`relotamp.prerelocation_toolkit`, the same gate as the sampler); only accepted
   ones are returned, cheapest first, the rest as `alternatives`.
5. **Sampled fallback** (`sampled_fallback`, off by default).  When nothing of step 4
   passes, the sampler's candidate poses (`axis_poses`: every face's push axis at map
   resolution up to 2 m, orientation kept; what ReloPush-B tries) are checked exactly in
   the same way, for every departure face (P2 only from the poses whose P1 is free;
   the poses that fit the room are kept per object pose).  The descents are local:
   around a fixed obstacle the only prerelocations may be far from both BOSS seeds (a
   detour around a shelf's end), and an object without any candidate strands the search.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from relotamp import clock
from relotamp.interfaces import (
    FailureReach,
    PlanningContext,
    PrerelocationOptimizer,
    PrerelocationProblem,
    PrerelocationResult,
    PrerelocationStatus,
    WorldState,
)
from relotamp.prerelocation_toolkit import (
    arrival_pushes,
    axis_poses,
    departure_face_bounds,
    departure_pushes,
    departures_approachable,
)
from relotamp_drake_prerelocation.model import (
    Body,
    Evaluation,
    PrerelocationProgram,
    carried_points,
    robot_discs,
)
from relotamp_drake_prerelocation.seeds import STRAIGHT_TOL, Seed, boss_seeds, required_turn, start_seed
from relotamp_drake_prerelocation.words import flip

SOLVER_NAMES = ("snopt", "ipopt", "nlopt")
SEEDINGS = {"boss": "drake-boss", "start": "drake-bo"}
#: a point counts as feasible below this constraint violation (m, m^2)
FEASIBLE_TOL = 1e-6
#: objects whose bounding disc comes this close (m) to the seed's pushes start in the
#: clearance constraints; others are added when a result overlaps them
NEAR = 0.3
#: a solve that ends this far (m) from feasible ends the descent
HOPELESS = 0.05
TIMED_OUT = "the time budget ran out"
#: added to a failure's reach (m), for rounding (the near and hit tests take the exact
#: worst sample, so no smooth-maximum slack is needed)
REACH_SLACK = 0.02
#: a constraint within this of its bound is active (m, m^2)
ACTIVE_TOL = 1e-5
#: a multiplier above this (relative to |grad f|) asks for the arc to turn the other way
MULTIPLIER_TOL = 1e-4


@dataclass
class Descent:
    """The best point of one seeded descent and what it took."""

    z: np.ndarray
    cost: float  # true (shortest-path) cost at z
    violation: float
    solves: int = 0
    evaluations: int = 0
    status: str = "not run"
    exit_code: int | None = None
    solve_time: float = 0.0
    words: tuple[int, int] | None = None
    seed_violation: float = float("nan")  # surrogate violation at the (clipped) seed


@dataclass
class _Point:
    z: np.ndarray
    cost: float
    violation: float

    def key(self) -> tuple[bool, float]:
        return (self.violation > FEASIBLE_TOL, self.violation if self.violation > FEASIBLE_TOL else self.cost)


@dataclass
class _Run:
    """What one planning run remembers between calls (`ctx.run_state`): the descent memo
    (a pure function of its key, so it never changes an answer), the geometry of the last
    (state, object), and the current call's box and deadline."""

    memo_size: int
    memo: dict[bytes, Descent] = field(default_factory=dict)
    geometry_key: tuple | None = None
    geometry: _Geometry | None = None
    box: tuple[np.ndarray, np.ndarray] | None = None
    deadline: float = float("inf")
    #: object pose -> its sampled poses that fit the room (`sampled_fallback`)
    axis: dict[tuple[int, bytes], np.ndarray] = field(default_factory=dict)


@dataclass
class _Geometry:
    """Everything about object j and the room that the programs need."""

    box: tuple[np.ndarray, np.ndarray]
    room: tuple[float, float, float, float]
    bodies: list[Body]  # per face: robot and carried object, robot frame
    obstacles: np.ndarray  # (m, 2) bounding-disc centres of every object in the state
    obstacle_radii: np.ndarray  # (m,)
    others: list[int] = field(default_factory=list)


@dataclass
class _FaceWork:
    """What the descents of one departure face produced (`DrakePrerelocation._face`)."""

    runs: list[dict[str, Any]] = field(default_factory=list)
    cands: list[tuple[np.ndarray, int, int]] = field(default_factory=list)  # (o_pre, b, run index; -1: seed)
    probed: list[tuple[PrerelocationProgram, np.ndarray, float]] = field(default_factory=list)
    unseeded: bool = False
    timed_out: bool = False


def _joined(done: dict[int, _FaceWork], faces: list[int]):
    """The runs, candidates and tested points of the faces done, in face order (the order
    `solve` gives them, whichever faces ran first); run indices renumbered."""
    runs, cands, probed = [], [], []
    for b in faces:
        if b not in done:
            continue
        work = done[b]
        cands += [(z, face, -1 if i < 0 else i + len(runs)) for z, face, i in work.cands]
        runs += work.runs
        probed += work.probed
    return runs, cands, probed


#: the kinds of virtual seed `boss_seeds` makes (`virtual_seeds` may keep some of them)
VIRTUAL_KINDS = ("sc-s-virtual", "s-cs-virtual", "s-cs-clipped-virtual")


def _virtual_option(value) -> tuple[bool, frozenset[str]]:
    """`virtual_seeds` as (make virtual seeds at all, the kinds kept)."""
    if isinstance(value, bool):
        return value, frozenset(VIRTUAL_KINDS if value else ())
    if isinstance(value, list | tuple) and value and all(v in VIRTUAL_KINDS for v in value):
        return True, frozenset(value)
    raise ValueError(f"virtual_seeds must be true, false or a list of {', '.join(VIRTUAL_KINDS)}, got {value!r}")


class DrakePrerelocation(PrerelocationOptimizer):
    """`seeding="boss"` (ReloPush-BOSS) or `"start"` (ReloPush-BO); `solver` is "snopt",
    "ipopt" or "nlopt" with `solver_options` passed to it verbatim (Drake option names) and
    `max_iterations` its iteration cap (NLopt: evaluations / 4).  `max_rounds` local solves
    per descent, `constraint_rounds` descents while adding violated obstacles,
    `max_alternatives` verified results returned.  `virtual_seeds`: a BOSS construction that
    needs a negative straight still seeds its face (`seeds`, kind "...-virtual"); true for
    every virtual kind, or a list of the kinds to keep (`VIRTUAL_KINDS`).
    `straight_tolerance` (m, BOSS only): a construction's straight this little below zero is
    rounding and counts as zero (0 reproduces the seeds of relopush-boss-v1).
    `straight_spacing` (m, or None): the clearance constraints also sample each push's
    straight every this many metres; None samples it at its end only (the paper's program
    and relopush-boss-v7 and older), which leaves an object in the middle of a long straight
    to the exact check, so that such an optimum is rejected rather than moved clear.
    `sampled_fallback`: when no optimum and no seed passes the exact check, check the
    sampler's axis poses too (step 5 of the module's description); off: as before."""

    def __init__(
        self,
        seeding: str = "boss",
        solver: str = "snopt",
        solver_options: dict[str, Any] | None = None,
        max_iterations: int = 20,
        max_rounds: int = 3,
        constraint_rounds: int = 3,
        max_alternatives: int = 6,
        max_seed_violation: float = 0.7,
        memo_size: int = 20000,
        virtual_seeds: bool | list[str] = True,
        straight_tolerance: float = STRAIGHT_TOL,
        straight_spacing: float | None = None,
        sampled_fallback: bool = False,
    ):
        if seeding not in SEEDINGS:
            raise ValueError(f"seeding must be one of {', '.join(map(repr, SEEDINGS))}, got {seeding!r}")
        if not isinstance(solver, str) or solver.lower() not in SOLVER_NAMES:
            raise ValueError(f"solver must be one of {', '.join(SOLVER_NAMES)}, got {solver!r}")
        if solver_options is not None and not isinstance(solver_options, dict):
            raise ValueError(f"solver_options must be a mapping of option name to value, got {solver_options!r}")
        for name, value in (
            ("max_iterations", max_iterations),
            ("max_rounds", max_rounds),
            ("constraint_rounds", constraint_rounds),
            ("max_alternatives", max_alternatives),
            ("memo_size", memo_size),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if (
            isinstance(max_seed_violation, bool)
            or not isinstance(max_seed_violation, int | float)
            or not max_seed_violation > 0
        ):
            raise ValueError(f"max_seed_violation must be a positive number (m), got {max_seed_violation!r}")
        if (
            isinstance(straight_tolerance, bool)
            or not isinstance(straight_tolerance, int | float)
            or not 0 <= straight_tolerance < 1e-3
        ):
            raise ValueError(f"straight_tolerance must be a number in [0, 0.001) (m), got {straight_tolerance!r}")
        if straight_spacing is not None and (
            isinstance(straight_spacing, bool)
            or not isinstance(straight_spacing, int | float)
            or not 0.01 <= straight_spacing <= 10
        ):
            raise ValueError(f"straight_spacing must be null or a number in [0.01, 10] (m), got {straight_spacing!r}")
        self.straight_spacing = None if straight_spacing is None else float(straight_spacing)
        if not isinstance(sampled_fallback, bool):
            raise ValueError(f"sampled_fallback must be true or false, got {sampled_fallback!r}")
        self.sampled_fallback = sampled_fallback
        self.virtual_seeds, self.virtual_kinds = _virtual_option(virtual_seeds)
        self.straight_tolerance = float(straight_tolerance)
        self.seeding = seeding
        self.name = SEEDINGS[seeding]
        self.solver = solver.lower()
        self.solver_options = dict(solver_options or {})
        self.max_iterations = max_iterations
        self.max_rounds = max_rounds
        self.constraint_rounds = constraint_rounds
        self.max_alternatives = max_alternatives
        self.max_seed_violation = float(max_seed_violation)
        self.memo_size = memo_size
        self._options = None
        if self.solver_options:
            # the solver only reads its options when it solves: try them now, so that a
            # misspelt option is an input error rather than a failure halfway through a plan
            from relotamp_drake_prerelocation import program  # pydrake, only with solver options

            try:
                self._options = program.solver_options(self.solver, self.max_iterations, self.solver_options)
                program.check_options(self.solver, self._options)
            except (RuntimeError, ValueError, TypeError) as exc:
                raise ValueError(f"{self.solver} rejected solver_options {self.solver_options}: {exc}") from None

    # --- the problem's geometry ---------------------------------------------------------
    def _geometry_of(self, run: _Run, ctx: PlanningContext, state: WorldState, obj: int) -> _Geometry:
        key = (state.key(), obj)
        if run.geometry_key == key and run.geometry is not None:
            return run.geometry
        poly = ctx.polygons[obj]
        xmin, ymin, xmax, ymax = ctx.bounds
        m = ctx.margin
        R = poly.circumradius + m
        box = (np.array([xmin + R, ymin + R, -np.inf]), np.array([xmax - R, ymax - R, np.inf]))
        disc_c, disc_r = _robot_cover(ctx)
        obj_c, obj_r = poly.bounding_circle
        bodies = []
        for face in range(poly.num_faces):
            X_RO = ctx.X_RO(obj, face)
            bodies.append(
                Body(
                    points=np.concatenate([ctx.robot_vertices, carried_points(X_RO, poly.vertices)]),
                    discs=np.concatenate([disc_c, carried_points(X_RO, np.asarray(obj_c)[None])]),
                    radii=np.concatenate([disc_r, [obj_r + m]]),
                )
            )
        centres, radii = ctx.bounding_discs(state.poses)
        fixed_c, fixed_r = ctx.fixed_discs()  # fixed obstacles: discs after the objects'
        n = len(ctx.names)
        geo = _Geometry(
            box=box,
            room=(xmin + m, ymin + m, xmax - m, ymax - m),
            bodies=bodies,
            obstacles=np.concatenate([centres, fixed_c]) if len(fixed_r) else centres,
            obstacle_radii=np.concatenate([radii, fixed_r]) if len(fixed_r) else radii,
            others=[i for i in range(n) if i != obj] + list(range(n, n + len(fixed_r))),
        )
        run.geometry_key, run.geometry = key, geo
        return geo

    # --- one seeded descent ---------------------------------------------------------------
    def _points(self, run: _Run, program: PrerelocationProgram, Z: np.ndarray) -> list[_Point]:
        """True (shortest-path) cost and surrogate constraint violation of many o_pre."""
        Z = np.asarray(Z, dtype=float).reshape(-1, 3)
        c, _, _ = program.shortest(Z)
        inside = np.all((run.box[0] <= Z) & (run.box[1] >= Z), axis=1)
        return [_Point(Z[i], float(c[i]), program.violation(Z[i]) if inside[i] else np.inf) for i in range(len(Z))]

    def _descend(
        self,
        run: _Run,
        program_module,
        program: PrerelocationProgram,
        z0: np.ndarray,
        relax_key: bytes | None,
        seed_violation: float | None = None,
    ) -> Descent:
        """Local solves from z0 with the word pair held fixed, switching the turn direction
        of an arc whose `arc >= 0` constraint ends active with a positive multiplier.
        With `relax_key` (BO), descend the cost alone first (no room or clearance rows;
        memoised under that key) and start the constrained descent where that ends.
        `seed_violation`: `program.violation(z0)` when the caller knows it (z0 in the box)."""
        z = np.clip(np.asarray(z0, dtype=float), run.box[0], run.box[1])
        if seed_violation is None:
            best = self._points(run, program, z)[0]
        else:
            best = _Point(z, float(program.shortest(z[None])[0][0]), seed_violation)
        out = Descent(best.z, best.cost, best.violation, seed_violation=best.violation)
        if relax_key is not None:
            first = run.memo.get(relax_key)
            if first is None:
                first = self._solves(run, program_module, program.unconstrained(), z, Descent(z, np.inf, np.inf), None)
                if first.status != TIMED_OUT:
                    run.memo[relax_key] = first
            out.solves, out.evaluations, out.solve_time = first.solves, first.evaluations, first.solve_time
            z = np.clip(first.z, run.box[0], run.box[1])
            here = self._points(run, program, z)[0]
            best = min(best, here, key=_Point.key)
        elif best.violation > self.max_seed_violation:
            out.status = "not run: the seed's pushes are too far from feasible"
            return out
        return self._solves(run, program_module, program, z, out, best)

    def _solves(
        self,
        run: _Run,
        program_module,
        program: PrerelocationProgram,
        z,
        out: Descent,
        best: _Point | None,
        rounds: int = 0,
    ) -> Descent:
        """The loop of fixed-word solves from z (see `_descend`); `best` is the best point
        so far (None: the unconstrained phase, which keeps the last point)."""
        words = program.best_words(z)
        branch = _arcs_of(program, z, words)
        seen = set()
        last = z
        for _ in range(rounds or self.max_rounds):
            if clock.passed(run.deadline):  # on the run's clock
                out.status = TIMED_OUT
                break
            seen.add(words)
            layout = program.layout(z, words, branch)
            sol = program_module.solve_fixed_words(
                program, words, branch, layout, z, run.box, self.solver, self._options
            )
            out.solves += 1
            out.evaluations += sol.evaluations
            out.solve_time += sol.wall_time
            out.status, out.exit_code, out.words = sol.status, sol.exit_code, words
            last = sol.z
            here = self._points(run, program, sol.z)[0] if best is not None else None
            if here is not None and here.key() < best.key():
                best = here
            nxt = None
            if sol.status not in ("kInfeasibleConstraints", "kIterationLimit"):
                # a stationary point of this word pair: does an arc at zero want to turn
                # the other way?
                e = program.evaluate(sol.z, words, branch, layout)
                flips = _flips(e, program.bounds(words, layout), sol.z, run.box)
                if flips:
                    nxt = list(words)
                    for i in flips:
                        nxt[i // 2] = flip(nxt[i // 2], i % 2)
                    nxt = tuple(nxt)
                    branch = tuple(0.0 if i in flips else float(e.arcs[i]) / program.radius for i in range(4))
            if here is not None and here.violation > HOPELESS and (out.solves > 1 or sol.status == "kIterationLimit"):
                break  # far from feasible: one change of words from the seed at most
            if nxt is None and program.best_words(sol.z) != words:
                # the held words are no longer the shortest where the solve ended
                nxt = program.best_words(sol.z)
                branch = _arcs_of(program, sol.z, nxt)
            if nxt is None or nxt in seen:
                break
            words, z = nxt, sol.z
        if best is None:
            out.z = last
        else:
            out.z, out.cost, out.violation = best.z, best.cost, best.violation
        return out

    def _optimise(self, run: _Run, program_module, geo: _Geometry, program: PrerelocationProgram, seed: Seed):
        """Descents from `seed`, adding the objects the result's pushes overlap (by the
        surrogate discs) as clearance constraints.  Returns the last descent, the number
        of obstacles in its constraints, whether every descent came from the memo, and the
        points whose pushes were tested against every object (which objects are near the
        seed, which a result hits): only objects near those pushes shape the descents."""
        full = program.with_obstacles(geo.obstacles[geo.others], geo.obstacle_radii[geo.others])
        others = np.asarray(geo.others, dtype=int)
        # start with the objects near the seed's pushes; add the ones a result overlaps.
        # The same evaluation gives the seed's violation for every program with at least
        # these obstacles (the others' rows are below -NEAR there), if the seed is in the box
        near, seed_violation, walls_violation = full.near_and_violations(seed.z, NEAR)
        active = sorted(others[near].tolist())
        if seed.kind == "start" or not _in_box(seed.z, run.box):
            seed_violation = None
        # everything a descent depends on, so that the memo is a pure function
        base = b"".join(
            np.asarray(a, dtype=float).round(9).tobytes()
            for a in (
                program.p_s,
                program.p_g,
                program.X_OR_k,
                program.X_OR_b,
                seed.z,
                geo.box,
                geo.room,
                program.body1.points,
                program.body1.radii,
                program.body2.points,
                program.body2.radii,
                [program.radius, program.min_push],
            )
        )
        cached = True
        descent = None
        # the points whose pushes were tested against every object (for the reach); a seed
        # that the room alone puts too far from feasible is never run, whatever the objects
        if seed.kind != "start" and seed_violation is None:
            walls_violation = program.violation(np.clip(seed.z, *run.box))  # judged where it is clipped to
        walls_only = seed.kind != "start" and walls_violation > self.max_seed_violation
        probed = []  # (point, distance): objects within `distance` of its surrogate discs count
        for round_ in range(self.constraint_rounds):
            prog = program.with_obstacles(geo.obstacles[active], geo.obstacle_radii[active])
            key = base + prog.obstacles.round(9).tobytes() + prog.obstacle_radii.round(9).tobytes()
            descent = run.memo.get(key)
            if descent is None:
                cached = False
                relax = base + b"unconstrained" if seed.kind == "start" else None
                descent = self._descend(run, program_module, prog, seed.z, relax, seed_violation)
                if descent.status != TIMED_OUT:  # a cut descent may go further with more time
                    if len(run.memo) >= run.memo_size:
                        run.memo.clear()
                    run.memo[key] = descent
            if round_ == 0 and not walls_only:
                # a seed that ran depends on the objects near it; one that did not, only on
                # those that overlap it (only they can lift its violation over the limit)
                probed.append((seed.z, 0.0 if descent.status.startswith("not run") else NEAR))
            if descent.violation > HOPELESS:
                break  # not even the room constraints hold: more obstacles will not help
            probed.append((descent.z, 0.0))  # its hit test: objects that overlap it
            hit = full.obstacles_hit(descent.z)
            new = sorted(set(others[hit].tolist()) - set(active))
            if not new:
                break
            active = sorted(active + new)
        return descent, len(active), cached, probed

    # --- the optimiser ------------------------------------------------------------------------
    def solve(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float
    ) -> PrerelocationResult:
        return self._solve(ctx, state, problem, deadline, float("inf"))

    def solve_below(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float, cap: float
    ) -> PrerelocationResult:
        """Departure faces whose lower bound (`departure_face_bounds`) is above `cap` are
        optimised only when the other faces give a verified prerelocation that costs no
        more than `cap`; then the result is the full one (`solve`'s)."""
        return self._solve(ctx, state, problem, deadline, cap)

    def _solve(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float, cap: float
    ) -> PrerelocationResult:
        t0, c0 = time.monotonic(), time.process_time()
        from relotamp_drake_prerelocation import program  # pydrake, only when an optimiser runs

        if self._options is None:
            self._options = program.solver_options(self.solver, self.max_iterations, self.solver_options)
        run = ctx.run_state(self, lambda: _Run(memo_size=self.memo_size))
        run.deadline = deadline
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        faces = ctx.departure_faces(j, k, g)
        if not faces:
            return self._fail("no other face can push the object into its goal", t0)
        geo = self._geometry_of(run, ctx, state, j)
        run.box = geo.box
        if (geo.box[0][:2] > geo.box[1][:2]).any():
            return self._fail("the room is too small for the object", t0)
        bounds = departure_face_bounds(ctx, problem) if np.isfinite(cap) else {}
        later = [b for b in faces if round(bounds.get(b, -np.inf), 9) > round(cap, 9)]
        done: dict[int, _FaceWork] = {}

        def optimise_faces(chosen: list[int]) -> bool:
            """Optimise the faces `chosen` (until the deadline); True if it cut them short."""
            for b in chosen:
                done[b] = self._face(run, program, ctx, state, problem, geo, b, deadline)
                if done[b].timed_out:
                    return True
            return False

        timed_out = optimise_faces([b for b in faces if b not in later])
        runs, cands, probed = _joined(done, faces)
        results, blockers, approached = self._verified(ctx, state, problem, cands, runs)
        capped = False
        if later and not timed_out:
            if results and round(results[0].cost, 9) <= round(cap, 9):
                timed_out = optimise_faces(later)  # a prerelocation within the cap: the full answer, as `solve`
                runs, cands, probed = _joined(done, faces)
                results, blockers, approached = self._verified(ctx, state, problem, cands, runs)
            else:
                capped = True
        stats = {
            "optimizer": self.name,
            "solver": self.solver,
            "optimizations": len(runs),
            "faces_without_seed": [b for b in faces if b in done and done[b].unseeded],
            "candidates": len(results),
            "cost": _num(results[0].cost) if results else None,
            "wall_time": time.monotonic() - t0,
            "cpu_time": time.process_time() - c0,
            "runs": runs,
        }
        cut = timed_out or any(r["status"] == TIMED_OUT for r in runs)
        found = (cands, blockers, approached)
        if not results and not capped and not cut and self.sampled_fallback:
            cut, results, found = self._fallback(run, ctx, state, problem, faces, deadline, stats, (t0, c0), found)
        cands, blockers, approached = found
        if capped:
            reason = f"no prerelocation within the cost cap {cap:.3f} m (departure faces {later} not optimised)"
            stats["faces_not_optimised"] = later
            reach = None if cut else self._reach(ctx, problem.obj, probed, cands, blockers, approached)
            return PrerelocationResult(
                False, reason=reason, stats={**stats, "status": "capped"}, capped=True, reach=reach
            )
        if not results:
            if timed_out and not runs:
                reason = "the time budget ran out before any optimisation"
            elif not runs:
                reason = "no departure face has a BOSS seed (both constructions need a negative straight)"
            else:
                reason = (
                    "no optimised prerelocation passes the exact check (both pushes free, departure face reachable)"
                )
            reach = None if cut else self._reach(ctx, problem.obj, probed, cands, blockers, approached)
            status = PrerelocationStatus.TIMED_OUT if cut else PrerelocationStatus.NO_PRERELOCATION
            return PrerelocationResult(
                False, reason=reason, stats={**stats, "status": reason}, reach=reach, status=status
            )
        results = [
            PrerelocationResult(True, r.o_pre, r.departure_face, r.p1, r.p2, r.cost, stats=stats) for r in results
        ]
        return PrerelocationResult.ranked(results[: self.max_alternatives], stats)

    def _fallback(self, run: _Run, ctx, state, problem, faces, deadline: float, stats: dict, start, found: tuple):
        """The sampled fallback (`sampled_fallback`) after the descents found nothing: whether
        the deadline had passed (then nothing is done), its accepted prerelocations, and
        `found` (the candidates, their blockers and which had their approach tested, for the
        failure's reach) with its own added.  Its figures go into `stats`, and the call's
        times from `start` (wall, CPU) are brought up to date."""
        if clock.passed(deadline):  # on the run's clock
            return True, [], found
        c1 = time.process_time()
        results, more, tested, n_poses = self._axis_verified(run, ctx, state, problem, faces)
        cands, blockers, approached = found
        stats["sampled_fallback"] = {"poses": n_poses, "verified": len(results), "cpu_time": time.process_time() - c1}
        stats["candidates"] = len(results)
        stats["cost"] = _num(results[0].cost) if results else None
        stats["wall_time"], stats["cpu_time"] = time.monotonic() - start[0], time.process_time() - start[1]
        tested_too = np.concatenate([approached, np.ones(len(tested), dtype=bool)])
        return False, results, (cands + tested, blockers + more, tested_too)

    @staticmethod
    def _axis_poses(run: _Run, ctx: PlanningContext, state: WorldState, j: int) -> np.ndarray:
        """The sampler's poses of object j (`axis_poses`) that fit the room (walls and fixed
        obstacles: that never changes, so they are kept for the run per object pose)."""
        key = (j, np.asarray(state.poses[j], dtype=float).tobytes())
        poses = run.axis.get(key)
        if poses is None:
            poses, _ = axis_poses(ctx, state, j)
            if len(poses):
                poses = poses[ctx.fits_room(ctx.polygons[j].at(poses))]
            run.axis[key] = poses
        return poses

    def _axis_verified(self, run: _Run, ctx, state, problem, faces: list[int]):
        """The sampler's poses checked exactly as `_verified` checks the seeds, for every
        departure face: the accepted prerelocations, cheapest first; the objects that
        blocked each rejected candidate; the candidates (o_pre, b, -1) whose departure's
        approach was tested; the number of poses.  P2 is swept only from poses whose P1 is
        free: a candidate whose P1 is blocked stays rejected while one of P1's blockers
        stays, whatever P2 does."""
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        poses = self._axis_poses(run, ctx, state, j)
        if not len(poses) or not faces:
            return [], [], [], len(poses)
        at = ctx.pushing_poses(j, poses)  # (C, K, 3)
        p1 = arrival_pushes(ctx, state, j, at[:, k], np.full(len(poses), k))
        blockers = [tuple(np.nonzero(p1.blocked[i])[0].tolist()) for i in np.nonzero(p1.inside & ~p1.free())[0]]
        first = np.nonzero(p1.free() & (p1.length > 1e-9))[0]
        if not len(first):
            return [], blockers, [], len(poses)
        rows = np.repeat(first, len(faces))  # (pose, face) pairs, pose-major
        fb = np.tile(np.asarray(faces, dtype=int), len(first))
        depart = at[rows, fb]
        p2 = departure_pushes(ctx, state, j, depart, fb, np.full(len(rows), g))
        blockers += [tuple(np.nonzero(p2.blocked[i])[0].tolist()) for i in np.nonzero(p2.inside & ~p2.free())[0]]
        ok = p2.free()
        tested = [(poses[rows[i]], int(fb[i]), -1) for i in np.nonzero(ok)[0]]
        if ok.any():
            ok[ok] &= departures_approachable(ctx, state, j, depart[ok])
        cost = p1.length[rows] + p2.length
        order = sorted(np.nonzero(ok)[0].tolist(), key=lambda i: (round(float(cost[i]), 9), i))
        results = [
            PrerelocationResult(
                True,
                o_pre=poses[rows[i]],
                departure_face=int(fb[i]),
                p1=(int(p1.word[rows[i]]), p1.segments[rows[i]]),
                p2=(int(p2.word[i]), p2.segments[i]),
                cost=float(cost[i]),
            )
            for i in order
        ]
        return results, blockers, tested, len(poses)

    def _face(
        self, run: _Run, program_module, ctx, state, problem, geo: _Geometry, b: int, deadline: float
    ) -> _FaceWork:
        """The seeded descents of departure face b: their records, the candidates (each
        optimum and each seed) and the points tested against every object."""
        j, k = problem.obj, problem.start_face
        X_OR = ctx.pushing_poses(j, np.zeros(3))
        work = _FaceWork()
        prog = PrerelocationProgram(
            ctx.primitive,
            ctx.rho_push,
            np.asarray(problem.start_pose, dtype=float),
            np.asarray(problem.goal_pose, dtype=float),
            X_OR[k],
            X_OR[b],
            geo.room,
            geo.bodies[k],
            geo.bodies[b],
            np.zeros((0, 2)),
            np.zeros(0),
            min_push=ctx.resolution,
            straight_spacing=np.inf if self.straight_spacing is None else self.straight_spacing,
        )
        seeds = (
            boss_seeds(
                problem.start_pose,
                problem.goal_pose,
                X_OR[k],
                X_OR[b],
                ctx.rho_push,
                self.virtual_seeds,
                ctx.resolution,  # a clipped seed's P1, as BO's start (`start_seed`)
                self.straight_tolerance,
            )
            if self.seeding == "boss"
            else []
        )
        if self.seeding == "start":
            seeds = [start_seed(state.poses[j], problem.start_pose, ctx.resolution)]
        elif all(seed.virtual for seed in seeds):
            work.unseeded = True  # neither construction exists (a straight would be negative)
        # a virtual seed outside the room is no pose at all: it is not optimised from its
        # clipped image, as a construction's seed is (measured: hardly ever verified)
        seeds = [s for s in seeds if not s.virtual or (s.kind in self.virtual_kinds and _in_box(s.z, geo.box))]
        for seed in seeds:
            if clock.passed(deadline):  # on the run's clock
                work.timed_out = True
                break
            t1, c1 = time.monotonic(), time.process_time()
            descent, n_obstacles, cached, tested = self._optimise(run, program_module, geo, prog, seed)
            work.probed += [(prog, z, distance) for z, distance in tested]
            seed_cost = float(prog.shortest(seed.z[None])[0][0])
            record = {
                "departure_face": b,
                "seed": seed.kind,
                "seed_cost": _num(seed_cost),
                "seed_pose": [float(v) for v in seed.z],
                "optimum_pose": [float(v) for v in descent.z],
                "optimum_cost": _num(descent.cost),
                "solver": self.solver,
                "status": descent.status,
                "exit_code": descent.exit_code,
                "solves": descent.solves,
                "evaluations": descent.evaluations,
                "constraint_violation": _num(descent.violation),
                "seed_violation": _num(descent.seed_violation),
                "obstacle_constraints": n_obstacles,
                "memoised": cached,
                "wall_time": time.monotonic() - t1,
                "cpu_time": time.process_time() - c1,
            }
            if seed.kind != "start":
                turn = required_turn(problem.start_pose, problem.goal_pose, X_OR[k], X_OR[b], 1)
                # a virtual seed has no S-C-S curve: construction cost and bound are None
                record["seed_construction_cost"] = _num(seed.cost)
                record["seed_straights"] = [_num(v) for v in seed.straights]
                record["seed_arc"] = _num(seed.arc)
                # every prerelocation turns the object by the same angle mod 2π
                record["rotation_lower_bound"] = _num(ctx.rho_push * min(turn, 2 * np.pi - turn))
                record["theorem_bound"] = _num(seed.bound)
                record["seed_excess"] = _num(seed_cost - descent.cost)
            work.runs.append(record)
            work.cands.append((descent.z, b, len(work.runs) - 1))
            work.cands.append((seed.z, b, -1))
        return work

    def _verified(self, ctx, state, problem, cands, runs) -> tuple[list[PrerelocationResult], list, np.ndarray]:
        """The candidates the exact check accepts, cheapest first, without duplicates; and
        for the failure's reach, the objects that blocked the pushes of each candidate
        rejected by them (one that leaves the room fails whatever the objects), and which
        candidates had their departure's approach tested (both pushes free)."""
        if not cands:
            return [], [], np.zeros(0, dtype=bool)
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        Z = np.array([c[0] for c in cands], dtype=float)
        Z[:, 2] = np.pi - np.mod(np.pi - Z[:, 2], 2 * np.pi)
        faces = np.array([c[1] for c in cands])
        # a seed that was not descended from is its own optimum: sweep each pose once
        unique: dict[tuple[bytes, int], int] = {}  # (pose, face) -> its row in the sweeps
        inv = np.array([unique.setdefault((Z[i].tobytes(), int(faces[i])), len(unique)) for i in range(len(Z))])
        u = np.unique(inv, return_index=True)[1]  # the first candidate of each row
        at = ctx.pushing_poses(j, Z[u])  # (U, K, 3)
        depart_u = at[np.arange(len(u)), faces[u]]
        p1 = arrival_pushes(ctx, state, j, at[:, k], np.full(len(u), k))
        p2 = departure_pushes(ctx, state, j, depart_u, faces[u], np.full(len(u), g))
        moves = p1.length > 1e-9  # o_pre is not the start pose
        ok_u = p1.free() & p2.free() & moves
        approached = ok_u[inv]
        if ok_u.any():
            ok_u[ok_u] &= departures_approachable(ctx, state, j, depart_u[ok_u])
        ok, cost = ok_u[inv], (p1.length + p2.length)[inv]
        swept = (p1.inside & p2.inside & moves)[inv]
        hits = (p1.blocked | p2.blocked)[inv]
        blockers = [tuple(np.nonzero(hits[i])[0].tolist()) for i in np.nonzero(swept & hits.any(axis=1))[0]]
        for i, (_, _, run) in enumerate(cands):
            if run >= 0:
                runs[run]["verified"] = bool(ok[i])
                runs[run]["verified_cost"] = _num(cost[i]) if ok[i] else None
        order = sorted(np.nonzero(ok)[0].tolist(), key=lambda i: (round(float(cost[i]), 9), i))
        out: list[PrerelocationResult] = []
        for i in order:
            if any(
                r.departure_face == faces[i]
                and np.abs(r.o_pre[:2] - Z[i, :2]).max() < 1e-3
                and abs(np.angle(np.exp(1j * (r.o_pre[2] - Z[i, 2])))) < 1e-3
                for r in out
            ):
                continue
            n = inv[i]
            out.append(
                PrerelocationResult(
                    True,
                    o_pre=Z[i],
                    departure_face=int(faces[i]),
                    p1=(int(p1.word[n]), p1.segments[n]),
                    p2=(int(p2.word[n]), p2.segments[n]),
                    cost=float(cost[i]),
                )
            )
        return out, blockers, approached

    def _reach(self, ctx: PlanningContext, j: int, probed, cands, blockers, approached) -> FailureReach:
        """What other objects could have decided a failed solve of object j (`FailureReach`).
        The descents see only the objects near the surrogate's discs at its samples of the
        pushes at the points tested against every object (a seed that ran: within NEAR; one
        that did not, and each descent's end: overlapping), so those discs, grown by that
        distance (the test takes the exact worst sample, not the smooth maximum).  A
        candidate the exact check rejected stays rejected while one of its blockers stays
        (more objects only block more), and one whose approach test failed while nothing
        moves behind its departure pose."""
        rows = []
        for prog, z, distance in probed:
            z = np.asarray(z, dtype=float)
            words = prog.best_words(z)
            poses, _, s1 = prog.sample_poses(z, words, None, prog.layout(z, words))
            for body, at in ((prog.body1, poses[:s1]), (prog.body2, poses[s1:])):
                rows.append(_body_discs(body, at, distance + REACH_SLACK))
        tested = np.nonzero(approached)[0]
        if tested.size:
            Z = np.array([cands[i][0] for i in tested], dtype=float)
            faces = np.array([cands[i][1] for i in tested])
            depart = ctx.pushing_poses(j, Z)[np.arange(len(Z)), faces]
            robot = Body(np.zeros((0, 2)), *_robot_cover(ctx))
            rows.append(_body_discs(robot, ctx.approach_poses(depart).reshape(-1, 3), REACH_SLACK))
        discs = np.concatenate(rows) if rows else np.zeros((0, 3))
        return FailureReach(discs, tuple(blockers))

    def _fail(self, reason: str, t0: float) -> PrerelocationResult:
        return PrerelocationResult(
            False,
            reason=reason,
            stats={"optimizer": self.name, "solver": self.solver, "status": reason, "wall_time": time.monotonic() - t0},
            reach=FailureReach(np.zeros((0, 3))),  # these reasons do not depend on other objects
            status=PrerelocationStatus.NO_PRERELOCATION,
        )


def _arcs_of(program: PrerelocationProgram, z: np.ndarray, words: tuple[int, int]) -> tuple[float, ...]:
    """The four arc angles (rad, in [0, 2π)) of a word pair at z: the branch to follow."""
    _, (seg1, *_), (seg2, *_) = program.segments(z, words)
    return tuple(float(a) / program.radius for a in (seg1[0], seg1[2], seg2[0], seg2[2]))


def _nnls(M: np.ndarray, b: np.ndarray, iterations: int = 10) -> np.ndarray:
    """x >= 0 minimising |M x - b| for a few columns (drop the negative ones and refit)."""
    keep = list(range(M.shape[1]))
    x = np.zeros(M.shape[1])
    for _ in range(iterations):
        x[:] = 0.0
        if not keep:
            break
        x[keep] = np.linalg.lstsq(M[:, keep], b, rcond=None)[0]
        if (x[keep] >= 0).all():
            break
        keep = [i for i in keep if x[i] > 0]
    return np.maximum(x, 0.0)


def _flips(e: Evaluation, bounds: tuple[np.ndarray, np.ndarray], z: np.ndarray, box) -> list[int]:
    """The arcs (0, 1: P1 first, last; 2, 3: P2 first, last) at zero whose constraint
    arc >= 0 holds the cost up: KKT multipliers of the active constraints by non-negative
    least squares, grad f = sum_i lambda_i grad g_i (upper bounds with the sign flipped)."""
    active_arcs = [i for i in range(4) if e.arcs[i] < ACTIVE_TOL]
    if not active_arcs:
        return []
    lo, hi = bounds
    lower = np.nonzero(e.g - lo < ACTIVE_TOL)[0]
    upper = np.nonzero(hi - e.g < ACTIVE_TOL)[0]
    lower = [i for i in lower.tolist() if i >= 4]  # arcs go first, in `active_arcs` order
    rows = [e.J[i] for i in active_arcs] + [e.J[i] for i in lower] + [-e.J[i] for i in upper.tolist()]
    for i in range(3):
        if z[i] - box[0][i] < ACTIVE_TOL:
            rows.append(np.eye(3)[i])
        if box[1][i] - z[i] < ACTIVE_TOL:
            rows.append(-np.eye(3)[i])
    lam = _nnls(np.array(rows).T, e.grad)
    scale = max(1.0, float(np.linalg.norm(e.grad)))
    return [i for n, i in enumerate(active_arcs) if lam[n] > MULTIPLIER_TOL * scale]


def _robot_cover(ctx: PlanningContext) -> tuple[np.ndarray, np.ndarray]:
    """Discs (centres (d, 2), radii (d,)) covering the robot's footprint, robot frame."""
    fp = ctx.footprint
    centres, radius = robot_discs(fp.rear, fp.front, fp.width)
    return centres, np.full(len(centres), radius + ctx.margin)


def _body_discs(body: Body, poses: np.ndarray, grow: float) -> np.ndarray:
    """(len(poses) * d, 3) world discs (x, y, r) of a body's covering discs at robot poses
    (S, 3), radii grown by `grow`."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, 0, None] + c * body.discs[None, :, 0] - s * body.discs[None, :, 1]
    y = poses[:, 1, None] + s * body.discs[None, :, 0] + c * body.discs[None, :, 1]
    r = np.broadcast_to(body.radii[None, :] + grow, x.shape)
    return np.column_stack([x.ravel(), y.ravel(), r.ravel()])


def _in_box(z: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> bool:
    """Is o_pre = z inside the box on (x, y, θ) (the room shrunk by the object)?"""
    return bool(np.all((box[0] <= z) & (z <= box[1])))


def _num(x: float) -> float | None:
    """A JSON-safe float (None for inf / NaN)."""
    x = float(x)
    return x if np.isfinite(x) else None
