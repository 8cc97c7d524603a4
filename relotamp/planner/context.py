"""Everything a sequencer needs to ask geometric and planning questions about one task.

Built once per planning run from the task and the chosen components; sequencers, the
PT-graph, optimisers and clearing strategies all go through it, so that collision rules,
spacing and statistics are defined in one place.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from pydantic import ConfigDict, PrivateAttr

from relotamp.clock import WALL, Clock, for_components
from relotamp.geometry import ConvexPolygon, RobotFootprint, SweepChecker, angle_distance
from relotamp.geometry.sweep import sweep_failure
from relotamp.interfaces import (
    MotionPrimitive,
    ObstacleClearing,
    PathPiece,
    PrerelocationOptimizer,
    TransitPlanner,
    TransitQuery,
    TransitResult,
    TransitStatus,
    sample_pieces,
)
from relotamp.interfaces.state import WorldState
from relotamp.plan.model import OptimizerStats, PhaseTime, SearchStats
from relotamp.planner import guard
from relotamp.task.model import Task

if TYPE_CHECKING:
    from relotamp.interfaces.context import PrerelocationScreening

#: poses of an object this close (m, rad) cover the same floor for the caches
#: (`PlanningContext.moved_objects`); `WorldState.key` rounds to the same 1e-9
SAME_PLACE = 1e-9

T = TypeVar("T")

#: sample spacing of the final checks; equal to the verifier's so both see the same poses
CHECK_SPACING = 0.01


_MUTABLE = ConfigDict(frozen=False, strict=True, extra="forbid", validate_assignment=False)


class _PhaseAcc(PhaseTime):
    model_config = _MUTABLE


class _OptimizerAcc(OptimizerStats):
    model_config = _MUTABLE


class Phase:
    """One timed entry into a phase (`Stats.phase`), a context manager.  After it exits,
    `cpu` and `wall` hold its inclusive CPU and wall time (s)."""

    __slots__ = ("stats", "name", "cpu", "wall", "_c0", "_w0", "_child_cpu", "_child_wall")

    def __init__(self, stats: Stats, name: str):
        self.stats, self.name = stats, name
        self.cpu = self.wall = self._child_cpu = self._child_wall = 0.0

    def __enter__(self) -> Phase:
        self.stats._stack.append(self)
        self._c0, self._w0 = time.process_time(), time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        self.cpu = cpu = time.process_time() - self._c0
        self.wall = wall = time.perf_counter() - self._w0
        stack = self.stats._stack
        if stack and stack[-1] is self:
            stack.pop()
        else:  # not left in the order entered (a generator left mid-phase): still close it
            stack.remove(self)
        acc = self.stats.phases.get(self.name)
        if acc is None:
            acc = self.stats.phases[self.name] = _PhaseAcc()
        acc.calls += 1
        acc.cpu_time += cpu - self._child_cpu
        acc.wall_time += wall - self._child_wall
        if all(p.name != self.name for p in stack):  # the outermost entry of this phase
            acc.cpu_time_inclusive += cpu
            acc.wall_time_inclusive += wall
        if stack:
            stack[-1]._child_cpu += cpu
            stack[-1]._child_wall += wall


class Stats(SearchStats):
    """The search statistics while planning (mutable; frozen into the plan's metadata).

    `phase(name)` times a block into `phases[name]`, exclusively by stack (see
    `PhaseTime`): `with ctx.stats.phase("graph") as ph: ...`, then `ph.wall`/`ph.cpu` are
    the block's own inclusive durations.  `timed(name)` decorates a function whose first
    argument is the planning context.  `count_optimizer` adds one optimiser call to
    `optimizers`."""

    model_config = _MUTABLE
    _stack: list[Phase] = PrivateAttr(default_factory=list)

    def phase(self, name: str) -> Phase:
        return Phase(self, name)

    def count_optimizer(self, name: str, record: dict[str, Any], success: bool, phase: Phase) -> None:
        acc = self.optimizers.get(name)
        if acc is None:
            acc = self.optimizers[name] = _OptimizerAcc()
        acc.calls += 1
        acc.successes += bool(success)
        acc.failures += not success
        acc.memoised += is_memoised(record)
        acc.cpu_time += phase.cpu
        acc.wall_time += phase.wall
        status = record.get("status") or ("success" if success else "failure")
        acc.statuses[str(status)] = acc.statuses.get(str(status), 0) + 1


def is_memoised(record: dict[str, Any]) -> bool:
    """Did an optimiser answer this call (its record) entirely from its memo: the call
    marked `memoised`, or every run of a non-empty `runs` list?"""
    if record.get("memoised") is True:
        return True
    runs = record.get("runs")
    return bool(runs) and isinstance(runs, list) and all(isinstance(r, dict) and r.get("memoised") for r in runs)


def timed(name: str):
    """Decorate a function whose first argument is a `PlanningContext`: each call is timed
    as phase `name` of its statistics (`Stats.phase`)."""

    def wrap(fn):
        @functools.wraps(fn)
        def inner(ctx, *args, **kwargs):
            with ctx.stats.phase(name):
                return fn(ctx, *args, **kwargs)

        return inner

    return wrap


@functools.lru_cache(maxsize=16)
def fixed_cover(room) -> tuple[np.ndarray, np.ndarray]:
    """`relotamp.geometry.room.disc_cover` of a room, memoised (rooms are frozen)."""
    from relotamp.geometry.room import disc_cover

    return disc_cover(room)


@dataclass
class PlanningContext:
    """The task in the planner's terms, the components, the budget and the statistics."""

    task: Task
    primitive: MotionPrimitive
    transit_planner: TransitPlanner
    clearing: ObstacleClearing | None
    prerelocation: PrerelocationOptimizer | None
    deadline: float
    seed: int = 0
    params: dict[str, Any] = field(default_factory=dict)
    graph_spacing: float = 0.02
    margin: float = 0.0
    stats: Stats = field(default_factory=Stats)
    optimizer_records: list[dict[str, Any]] = field(default_factory=list)
    #: the prerelocation screens of this run, when the sequencer turns them on (None: every
    #: prerelocation problem goes to the optimiser)
    prerelocation_screens: PrerelocationScreening | None = None
    #: the clock `deadline` is on (`relotamp.clock`: wall by default, CPU with --budget-clock cpu)
    clock: Clock = WALL
    #: slot -> the registry entry of each component (names them in `ComponentError`s)
    component_entries: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = self.task
        self.names = [o.name for o in t.objects]
        self.polygons: list[ConvexPolygon] = [o.shape.polygon() for o in t.objects]
        #: first object with the same polygon: pushes of equal shapes share one batched sweep
        self.shape_of = np.array([self.polygons.index(p) for p in self.polygons], dtype=int)
        self.footprint = RobotFootprint(rear=t.robot.rear, front=t.robot.front, width=t.robot.width)
        self.robot_vertices = self.footprint.polygon.vertices
        self.bounds = t.workspace.bounds
        from relotamp.task.room import room_of

        self.room = room_of(t)
        self.fixed_vertices = self.room.fixed_vertices
        self._fixed_scene = self.room.scene  # None for the plain empty rectangle
        self.resolution = t.workspace.resolution
        self.rho_push = t.robot.rho_push
        self.rho_transit = t.robot.rho_transit
        assignment = t.resolved_assignment()
        self.goal_poses = np.array([t.goal(assignment[n]).pose.as_tuple() for n in self.names])
        self.goal_specs = [t.goal(assignment[n]) for n in self.names]
        self.start_state = WorldState(
            np.array([o.pose.as_tuple() for o in t.objects]),
            np.array(t.robot.start.as_tuple()),
            tuple(False for _ in self.names),
        )
        # an object that starts at its goal is arranged from the start (it stays an obstacle)
        done = tuple(self.at_goal(i, self.start_state.poses[i]) for i in range(len(self.names)))
        self.start_state = WorldState(self.start_state.poses, self.start_state.robot, done)
        #: (m,) each object's rotational symmetry: turned by it, an object covers the same floor
        self.symmetry_periods = np.array([p.symmetry_period for p in self.polygons], dtype=float)
        kmax = max(len(p.vertices) for p in self.polygons)
        self._kmax = kmax
        self._vertex_memo: dict[bytes, np.ndarray] = {}
        from relotamp.planner.push_paths import PushCache

        self.push_cache = PushCache()
        self._checker_memo: dict[bytes, SweepChecker] = {}
        self._goal_pairs_memo: dict[int, list[tuple[int, int]]] = {}
        self._transit_memo: dict[bytes, TransitResult] = {}
        self._run_states: dict[int, tuple[object, Any]] = {}

    def run_state(self, owner: object, factory: Callable[[], T]) -> T:
        """The per-run state of component `owner` (see `relotamp.interfaces.context`): made
        by `factory()` on first use, kept with the owner so its id cannot be reused."""
        entry = self._run_states.get(id(owner))
        if entry is None or entry[0] is not owner:
            entry = self._run_states[id(owner)] = (owner, factory())
        return entry[1]

    # --- time -------------------------------------------------------------------------
    def time_left(self) -> float:
        return self.deadline - self.clock.now()

    def expired(self) -> bool:
        return self.clock.now() >= self.deadline

    def component_deadline(self) -> float:
        """The deadline a component receives: a `time.monotonic()` value (`relotamp.clock`)."""
        return for_components(self.clock, self.deadline)

    # --- objects ------------------------------------------------------------------------
    def vertices_at(self, index: int, pose: np.ndarray) -> np.ndarray:
        """World vertices (Kmax, 2) of object `index` at `pose`, padded to a common count."""
        v = self.polygons[index].at(pose)
        if len(v) < self._kmax:
            v = np.concatenate([v, np.repeat(v[-1:], self._kmax - len(v), axis=0)])
        return v

    def obstacle_vertices(self, state: WorldState) -> np.ndarray:
        """(m, Kmax, 2) world vertices of every object in `state` (memoised per state)."""
        key = state.poses.tobytes()
        cached = self._vertex_memo.get(key)
        if cached is None:
            cached = np.stack([self.vertices_at(i, state.poses[i]) for i in range(len(self.names))])
            if len(self._vertex_memo) > 256:
                self._vertex_memo.clear()
            self._vertex_memo[key] = cached
        return cached

    def bounding_discs(self, poses: np.ndarray, rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Bounding-disc centres (n, 2) and radii (n,) of objects `rows` (default: all) at
        `poses` (m, 3): the discs the optimisers' clearance constraints and reaches use."""
        rows = np.arange(len(self.names)) if rows is None else np.asarray(rows, dtype=int)
        centres, radii = [], []
        for i in rows.tolist():
            c, r = self.polygons[i].bounding_circle
            th = poses[i, 2]
            rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
            centres.append(poses[i, :2] + rot @ np.asarray(c))
            radii.append(r)
        return np.array(centres, dtype=float).reshape(-1, 2), np.array(radii, dtype=float)

    def moved_objects(self, before: np.ndarray, after: np.ndarray) -> np.ndarray:
        """Indices of the objects whose footprint differs between poses `before` and `after`
        (m, 3) by more than `SAME_PLACE` (m, rad), turns by a multiple of an object's
        symmetry period not counted.  Why: a block pushed to its goal along another route or
        from another face ends a rounding error (~1e-11 m) or a quarter turn away from where
        the first push left it and covers the same floor, so the caches of answers that
        depend on the floor others cover (the PT-graph's pushes, the failure memo) hold."""
        shift = np.abs(before[:, :2] - after[:, :2]).max(axis=1)
        turn = angle_distance(before[:, 2], after[:, 2], self.symmetry_periods)
        return np.nonzero((shift > SAME_PLACE) | (turn > SAME_PLACE))[0]

    def fixed_discs(self) -> tuple[np.ndarray, np.ndarray]:
        """Discs covering the fixed pieces where they border free space (see the protocol)."""
        return fixed_cover(self.room)

    def fits_room(self, vertices: np.ndarray) -> np.ndarray:
        """(N,) polygons (N, K, 2) inside the room: the walls and the fixed pieces, `margin`."""
        from relotamp.geometry import polygons_inside_rect, polygons_overlap

        V = np.asarray(vertices, dtype=float)
        ok = polygons_inside_rect(V, self.bounds, self.margin)
        if len(self.fixed_vertices) and ok.any():
            idx = np.flatnonzero(ok)
            ok[idx] = ~polygons_overlap(V[idx], self.fixed_vertices, self.margin).any(axis=1)
        return ok

    def X_RO(self, obj: int, face: int) -> np.ndarray:
        return self.footprint.object_offset_in_robot(self.polygons[obj], face)

    def pushing_poses(self, obj: int, pose: np.ndarray) -> np.ndarray:
        """(K, 3) pushing poses of every face of object `obj` at `pose`."""
        return self.footprint.all_pushing_poses(pose, self.polygons[obj])

    def carried_pose(self, X_WR: np.ndarray, obj: int, face: int) -> np.ndarray:
        return self.footprint.carried_object_pose(X_WR, self.polygons[obj], face)

    def at_goal(self, obj: int, pose: np.ndarray, pos_tol: float = 1e-6, ang_tol: float = 1e-6) -> bool:
        """Is `pose` the object's goal, modulo its accepted orientations?"""
        goal = self.goal_poses[obj]
        if np.hypot(*(pose[:2] - goal[:2])) > pos_tol:
            return False
        spec = self.goal_specs[obj]
        if spec.orientations:
            return any(angle_distance(pose[2], a) <= ang_tol for a in spec.orientations)
        return bool(angle_distance(pose[2], goal[2], self.polygons[obj].symmetry_period) <= ang_tol)

    def goal_face_pairs(self, obj: int) -> list[tuple[int, int]]:
        """(start face k, goal pushing face l) pairs that leave the object at its goal
        (memoised: they depend on the object's shape and goal only; a fresh list each call)."""
        pairs = self._goal_pairs_memo.get(obj)
        if pairs is None:
            goal_poses = self.pushing_poses(obj, self.goal_poses[obj])
            pairs = []
            for k in range(self.polygons[obj].num_faces):
                for l_face, X_WR in enumerate(goal_poses):
                    if self.at_goal(obj, self.carried_pose(X_WR, obj, k)):
                        pairs.append((k, l_face))
            self._goal_pairs_memo[obj] = pairs
        return list(pairs)

    def departure_faces(self, obj: int, start_face: int, goal_face: int) -> list[int]:
        """The faces b != `start_face` from which a push leaves object `obj` at its goal with
        the robot at goal pushing pose `goal_face`: a prerelocation's possible P2 faces."""
        return [b for b, l_face in self.goal_face_pairs(obj) if l_face == goal_face and b != start_face]

    # --- collision ------------------------------------------------------------------------
    def checker(self, state: WorldState) -> SweepChecker:
        """The exact checker of `state`: every object is an obstacle (memoised per state)."""
        key = state.poses.tobytes()
        cached = self._checker_memo.get(key)
        if cached is None:
            cached = SweepChecker(
                self.bounds, self.footprint, self.obstacle_vertices(state), self.margin, fixed=self._fixed_scene
            )
            if len(self._checker_memo) > 256:
                self._checker_memo.clear()
            self._checker_memo[key] = cached
        return cached

    def sweep(
        self, samples: np.ndarray, state: WorldState, carried: int | np.ndarray | None, face: int | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """`(inside (E,), blocked (E, m))` for sampled robot paths (E, S, 3) in `state`:
        whole footprint (and carried object) in the room at every sample, and which objects
        the sweep touches.  The carried object's own column is always False.  `carried` may
        be one object or (E,) objects of one shape (`shape_of`), all pushed on `face`."""
        E, S, _ = samples.shape
        m = len(self.names)
        inside = np.zeros(E, dtype=bool)
        blocked = np.zeros((E, m), dtype=bool)
        # cheap rejection first: a rear axle (a point of the footprint) outside the room
        xmin, ymin, xmax, ymax = self.bounds
        x, y = samples[..., 0], samples[..., 1]
        kept = np.nonzero(~((x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)).any(axis=1))[0]
        if kept.size == 0:
            return inside, blocked
        flat = samples[kept].reshape(-1, 3)
        own = None if carried is None else np.broadcast_to(np.asarray(carried, dtype=int), (E,))
        poly = None if own is None else self.polygons[int(own[0])]
        free, hit = self.checker(state).inside_and_hits(flat, poly, face)
        inside[kept] = free.reshape(len(kept), S).all(axis=1)
        blocked[kept] = hit.reshape(len(kept), S, m).any(axis=1)
        if own is not None:
            blocked[np.arange(E), own] = False
        return inside, blocked

    def pieces_free(
        self,
        start: np.ndarray,
        pieces: list[PathPiece],
        state: WorldState,
        carried: int | None,
        face: int | None,
        ignore: tuple[int, ...] = (),
    ) -> tuple[bool, str]:
        """Exact final check of one path at the verifier's spacing: (ok, reason)."""
        samples, _ = sample_pieces(start, pieces, CHECK_SPACING)
        inside, blocked = self.sweep(samples[None], state, carried, face)
        blocked = blocked[0].copy()
        blocked[list(ignore)] = False
        why = sweep_failure(bool(inside[0]), blocked, self.names)
        if not inside[0] and self._fixed_scene is not None:
            why = self._fixed_failure(samples, carried, face) or why
        return not why, why

    def _fixed_failure(self, samples: np.ndarray, carried: int | None, face: int | None) -> str:
        """ "hits fixed obstacle NAME" (or the map area, or a wall of the boundary) for a
        path that is not inside the room only because of fixed pieces; "" otherwise."""
        far = (-1e9, -1e9, 1e9, 1e9)
        pieces = SweepChecker(far, self.footprint, self.fixed_vertices, self.margin)
        poly = None if carried is None else self.polygons[carried]
        hit = pieces.obstacles_hit(samples.reshape(-1, 3), poly, face).any(axis=0)
        words = {"obstacle": "fixed obstacle", "map": "occupied map area", "wall": "the wall at"}
        names = [f"{words[p.kind]} {p.name}" for p, h in zip(self.room.pieces, hit, strict=True) if h]
        return "hits " + ", ".join(names) if names else ""

    #: how far the robot must be able to back off a pushing pose for it to count as
    #: approachable (about one transit step)
    APPROACH_LENGTH = 0.3

    def approachable(self, poses: np.ndarray, state: WorldState) -> np.ndarray:
        """(N,) can the robot drive into each pushing pose (N, 3)?  The last motion into a
        pushing pose is forward (the object is right at the bumper), so some straight or
        full-lock arc of `APPROACH_LENGTH` behind it must be free.  Pushing poses with a
        wall or an object right behind fail this at once instead of exhausting the transit
        planner's budget."""
        back = self.approach_poses(poses)  # (N, 3, n, 3)
        free = self.checker(state).poses_free(back.reshape(-1, 3)).reshape(back.shape[:3]).all(axis=2)
        return free.any(axis=1)

    def approach_poses(self, poses: np.ndarray) -> np.ndarray:
        """(N, 3, n, 3) the robot poses `approachable` tests behind each pose (N, 3): along
        the straight and the two full-lock arcs of `APPROACH_LENGTH`, backwards."""
        from relotamp.interfaces import integrate_pieces

        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        n = int(np.ceil(self.APPROACH_LENGTH / self.graph_spacing)) + 1
        back = -np.linspace(0.0, self.APPROACH_LENGTH, n)
        arcs = [
            integrate_pieces(poses[:, None, :], np.full((1, n), k), back[None, :])
            for k in (0.0, 1.0 / self.rho_transit, -1.0 / self.rho_transit)
        ]
        return np.stack(arcs, axis=1)

    def robot_free_fn(self, state: WorldState):
        """collision_free(poses (N, 3)) for transit: footprint inside and touching no object."""
        checker = self.checker(state)

        def collision_free(poses: np.ndarray) -> np.ndarray:
            return checker.poses_free(np.asarray(poses, dtype=float).reshape(-1, 3))

        return collision_free

    #: expansions of the reverse-time probe that detects enclosed goals
    PROBE_EXPANSIONS = 300

    def _enclosed_probe(self, query: TransitQuery) -> TransitResult | None:
        """A short search from the goal back to the start (paths are reversible with the
        gears flipped).  When it runs out of states, the goal sits in a pocket the robot
        cannot get into (e.g. a pushing pose with a wall right behind the robot); saying so
        at once saves the forward search its whole budget.  None when inconclusive."""
        probe = self.transit_planner.plan(
            replace(query, start=query.goal, goal=query.start, expansion_budget=self.PROBE_EXPANSIONS),
            deadline=self.component_deadline(),
        )
        if probe.status is TransitStatus.NO_PATH:
            return TransitResult(
                False,
                reason="the pose is enclosed: no way out of it (and so none in)",
                status=TransitStatus.NO_PATH,
                expansions=probe.expansions,
                wall_time=probe.wall_time,
            )
        return None

    # --- transit ----------------------------------------------------------------------------
    def transit(self, start: np.ndarray, goal: np.ndarray, state: WorldState) -> TransitResult:
        """Plan a transit in `state`, counting it in the statistics."""
        key = state.poses.round(9).tobytes() + np.round(np.concatenate([start, goal]), 9).tobytes()
        cached = self._transit_memo.get(key)
        if cached is not None:  # the same query in the same world: same answer
            return cached
        entry = self.component_entries.get("transit_planner")
        with self.stats.phase("transit") as ph, guard.component_call(entry, "transit_planner", "plan()"):
            result = self._plan_transit(start, goal, state)
        wrong = guard.transit_problem(result)
        if wrong is not None:
            raise guard.bad_result(entry, "transit_planner", "plan()", wrong)
        self.stats.transit_queries += 1
        self.stats.transit_failures += not result.success
        self.stats.transit_time += ph.wall
        if result.status is not TransitStatus.TIMED_OUT:
            self._transit_memo[key] = result  # not time-outs: those may succeed with more time
        return result

    def transit_query(self, start: np.ndarray, goal: np.ndarray, state: WorldState) -> TransitQuery:
        """The transit planner's query for driving from `start` to `goal` in `state`."""
        return TransitQuery(
            start=np.asarray(start, float),
            goal=np.asarray(goal, float),
            radius=self.rho_transit,
            bounds=self.bounds,
            resolution=self.resolution,
            collision_free=self.robot_free_fn(state),
            obstacle_polygons=self._transit_obstacles(state),
            footprint=(self.footprint.rear, self.footprint.front, self.footprint.width),
        )

    def _transit_obstacles(self, state: WorldState) -> np.ndarray:
        """The objects of `state` then the fixed pieces, padded to one vertex count."""
        objs = self.obstacle_vertices(state)
        if not len(self.fixed_vertices):
            return objs
        from relotamp.geometry import pad_polygons

        return pad_polygons([*objs, *self.fixed_vertices])

    def _plan_transit(self, start: np.ndarray, goal: np.ndarray, state: WorldState) -> TransitResult:
        query = self.transit_query(start, goal, state)
        # Most queries are solved within the probe's budget: try the forward search with it
        # first.  A budget only stops a search early, so an answer found within it is the
        # full search's own (the same plans); only when the budget runs out is the goal
        # probed and the full search run.
        quick = self.transit_planner.plan(
            replace(query, expansion_budget=self.PROBE_EXPANSIONS), deadline=self.component_deadline()
        )
        if quick.status is not TransitStatus.EXPANSION_BUDGET:  # solved, or failed for good
            return quick
        result = self._enclosed_probe(query)
        if result is None:
            result = self.transit_planner.plan(query, deadline=self.component_deadline())
        return result
