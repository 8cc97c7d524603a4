"""Hybrid A* for the car-like robot without an object (forward and reverse).

The search runs over continuous poses binned into a lattice of (x, y, heading) cells of
`cell_size` metres and `heading_bins` bins.  Each expansion applies the motion primitives
(constant-curvature arcs of length `step`, every steering level in both gears), checks all
their swept poses in one `collision_free` call, and keeps the cheapest arrival in each cell.
A Reeds-Shepp shot to the goal, checked by sampling, ends the search, so a returned plan
ends exactly at the goal.

Heuristic: the larger of the obstacle-free Reeds-Shepp length and a 2-D grid distance
(Dijkstra from the goal over the map at the query resolution, obstacles grown by
`grid_clearance`), times `heuristic_weight`.  The Reeds-Shepp term is evaluated lazily,
when a node first reaches the top of the open list.  The grid also proves infeasibility
early: a cell is blocked only where no rear-axle position inside it can be
`grid_clearance` away from every obstacle and wall, so when `grid_clearance` does not
exceed the robot's true axle clearance (for the default robot min(LB, w/2) = 0.12 m), a
start that the grid cannot connect to the goal has no path at all.

Every returned path is re-integrated from the start and checked with `collision_free` at
`validation_spacing` (1 cm) before it is returned; a path failing that check is dropped
and the search goes on.  With `shortcut`, a collision-free Reeds-Shepp shot to the goal
from an earlier node of the found chain replaces the tail when that is cheaper.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import replace

import numpy as np

from relotamp import clock
from relotamp.geometry.segments import PathPiece, integrate_pieces, sample_pieces
from relotamp.interfaces.transit_planner import TransitPlanner, TransitQuery, TransitResult, TransitStatus
from relotamp_hybrid_astar.clearance import clearance_query
from relotamp_hybrid_astar.reeds_shepp import _make_path, _solve, reeds_shepp_distance, reeds_shepp_path

__all__ = ["HybridAStar", "merge_pieces"]

_TWO_PI = 2.0 * math.pi
#: Start and goal closer than this (m and rad) are the same pose.
_SAME_POSE_TOL = 1e-9
#: The returned chain must end within this of the goal (interface contract).
_GOAL_TOL = 1e-6


def merge_pieces(pieces) -> tuple[PathPiece, ...]:
    """Drop zero-length pieces and merge neighbours with the same curvature and gear."""
    out: list[PathPiece] = []
    for p in pieces:
        if p.length <= 0.0:
            continue
        if out and out[-1].curvature == p.curvature and out[-1].gear == p.gear:
            out[-1] = PathPiece(p.curvature, p.gear, out[-1].length + p.length)
        else:
            out.append(PathPiece(float(p.curvature), int(p.gear), float(p.length)))
    return tuple(out)


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


def _check_number(name, value, *, low=None, high=None, low_open=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"{name} must be a number, got {value!r}")
    if integer and not isinstance(value, int):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low}, got {value!r}")
    if high is not None and value > high:
        raise ValueError(f"{name} must be <= {high}, got {value!r}")
    return value


class _Grid:
    """The 2-D obstacle grid and the Dijkstra distance from the goal cell (metres)."""

    def __init__(self, query: TransitQuery, resolution: float, clearance: float):
        xmin, ymin, xmax, ymax = (float(b) for b in query.bounds)
        self.xmin, self.ymin, self.res = xmin, ymin, resolution
        self.nx = max(1, int(math.ceil((xmax - xmin) / resolution - 1e-9)))
        self.ny = max(1, int(math.ceil((ymax - ymin) / resolution - 1e-9)))
        cx = xmin + (np.arange(self.nx) + 0.5) * resolution
        cy = ymin + (np.arange(self.ny) + 0.5) * resolution
        # A cell is blocked when its whole square is closer than `clearance` to an obstacle
        # or wall: its centre is closer than clearance - half diagonal (1-Lipschitz bound).
        reach = clearance - 0.5 * math.sqrt(2.0) * resolution
        gx, gy = np.meshgrid(cx, cy, indexing="ij")  # (nx, ny)
        wall = np.minimum.reduce([gx - xmin, xmax - gx, gy - ymin, ymax - gy])
        blocked = wall < reach
        polys = np.asarray(query.obstacle_polygons, dtype=float)
        if polys.size and reach > 0:
            blocked |= self._near_polygons(gx, gy, polys, reach)
        self.blocked = blocked

    @staticmethod
    def _near_polygons(gx, gy, polys, reach):
        """Cells whose centre is inside a polygon or within `reach` of its boundary."""
        px, py = gx.ravel(), gy.ravel()
        lo = polys.min(axis=1) - reach  # (M, 2)
        hi = polys.max(axis=1) + reach
        cand = (
            (px[:, None] >= lo[None, :, 0])
            & (px[:, None] <= hi[None, :, 0])
            & (py[:, None] >= lo[None, :, 1])
            & (py[:, None] <= hi[None, :, 1])
        )
        ci, mi = np.nonzero(cand)
        out = np.zeros(px.shape, dtype=bool)
        if len(ci) == 0:
            return out.reshape(gx.shape)
        p = np.stack([px[ci], py[ci]], axis=-1)[:, None, :]  # (P, 1, 2)
        a = polys[mi]  # (P, K, 2)
        b = np.roll(a, -1, axis=1)
        ab = b - a
        ap = p - a
        t = np.clip(
            np.einsum("pkd,pkd->pk", ap, ab) / np.maximum(np.einsum("pkd,pkd->pk", ab, ab), 1e-300),
            0.0,
            1.0,
        )
        d = np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)
        # Even-odd crossing test (any simple polygon).
        ay, by_ = a[..., 1], b[..., 1]
        yy = p[..., 1]
        straddle = (ay > yy) != (by_ > yy)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = a[..., 0] + (yy - ay) * ab[..., 0] / (by_ - ay)
        inside = (np.count_nonzero(straddle & (p[..., 0] < xcross), axis=1) % 2) == 1
        hit = inside | (d < reach)
        np.logical_or.at(out, ci, hit)
        return out.reshape(gx.shape)

    def cell(self, x: float, y: float) -> tuple[int, int]:
        i = min(max(int(math.floor((x - self.xmin) / self.res)), 0), self.nx - 1)
        j = min(max(int(math.floor((y - self.ymin) / self.res)), 0), self.ny - 1)
        return i, j

    def start_search(self, goal_cell, free_cells) -> None:
        """Start a resumable 8-connected Dijkstra from the goal cell.

        `free_cells` are forced unblocked.  Distances are settled on demand by `bound`, so
        a query only pays for the part of the map its search looks at.
        """
        blocked = self.blocked.copy()
        for c in free_cells:
            blocked[c] = False
        # Flat arrays with a blocked border: neighbours are fixed offsets, no bounds tests.
        w = self.ny + 2
        free = np.zeros((self.nx + 2, w), dtype=bool)
        free[1:-1, 1:-1] = ~blocked
        self._w = w
        self._free = free.ravel().tolist()
        self._dist = [math.inf] * len(self._free)
        self._done = [False] * len(self._free)
        r = self.res
        self._diag = d = r * math.sqrt(2.0)
        self._steps = ((w, r), (-w, r), (1, r), (-1, r), (w + 1, d), (w - 1, d), (-w + 1, d), (-w - 1, d))
        g = (goal_cell[0] + 1) * w + goal_cell[1] + 1
        self._dist[g] = 0.0
        self._heap = [(0.0, g)]

    def distance(self, i: int, j: int) -> float:
        """Grid distance (m) from cell (i, j)'s centre to the goal cell's; inf if cut off."""
        k = (i + 1) * self._w + j + 1
        done = self._done
        if done[k]:
            return self._dist[k]
        heap, dist, free, steps = self._heap, self._dist, self._free, self._steps
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            d, c = pop(heap)
            if done[c]:
                continue
            done[c] = True
            for off, step in steps:
                n = c + off
                nd = d + step
                if free[n] and nd < dist[n]:
                    dist[n] = nd
                    push(heap, (nd, n))
            if c == k:
                break
        return dist[k] if done[k] else math.inf

    def bound(self, x: float, y: float) -> float:
        """Near-lower bound (m) on a collision-free path from (x, y) to the goal.

        The grid distance less one cell diagonal: the pose and the goal may each lie half a
        diagonal away from their cell centres.
        """
        i = min(max(int(math.floor((x - self.xmin) / self.res)), 0), self.nx - 1)
        j = min(max(int(math.floor((y - self.ymin) / self.res)), 0), self.ny - 1)
        return max(self.distance(i, j) - self._diag, 0.0)


class HybridAStar(TransitPlanner):
    """Hybrid A* with Reeds-Shepp shots for the robot without an object.

    Parameters (all keyword-only; lengths in metres):

    heading_bins : int >= 8, default 72
        Heading bins of the search lattice (72 = 5 degrees).
    step : float > 0 or None, default None
        Arc length of one motion primitive; None means 3 x the query resolution (0.3 m on
        the default 0.1 m map).  It should exceed the cell diagonal so that every
        primitive leaves its cell.
    cell_size : float > 0 or None, default None
        x-y size of a search-lattice cell; None means 2 x the query resolution (0.2 m).
    min_step : float > 0 or None, default None
        A primitive that collides is cut back to its last collision-free sample when that
        is at least this long (partial extension, so the robot can manoeuvre out of tight
        spots such as a start at an object's face); None means step / 3.  Must not exceed
        `step`.
    steering : tuple of floats in [-1, 1], default (1.0, 0.0, -1.0)
        Steering levels as fractions of the maximum curvature 1/radius (left positive);
        e.g. (1, 0.5, 0, -0.5, -1) adds half-curvature arcs.  Every level is used in both
        gears.
    reverse_penalty : float >= 1, default 2.0
        Cost multiplier on reverse arc length (>= 1 keeps the heuristic a lower bound).
    direction_change_penalty : float >= 0, default 0.5
        Cost (metres-equivalent) added at each gear change.
    steer_penalty : float >= 0, default 0.05
        Cost per metre of arc times |steering level|, which prefers straight motion.
    heuristic_weight : float >= 1, default 3.0
        Weight on the heuristic (1 = plain A*).  Larger weights expand far fewer nodes; in
        the rooms measured the paths did not get longer up to 3, because the Reeds-Shepp
        shots and the shortcut pass straighten the end of the greedier search.
    max_expansions : int >= 1, default 20000
        Expansion budget per query.
    analytic_expansion_every : int >= 1, default 3
        Try a Reeds-Shepp shot to the goal from the start and then at every N-th
        expansion; a shot is skipped when the grid distance already exceeds its length.
    motion_check_spacing : float in (0, 0.02], default 0.02
        Travel between collision-checked poses on primitives and shots during the search.
    validation_spacing : float in (0, 0.01], default 0.01
        Travel between checked poses in the final check of a path before it is returned
        (the poses of `sample_pieces` at this spacing, plus those at half of it).
    grid_clearance : float >= 0, default 0.12
        Distance the rear-axle point must keep from obstacles and walls in the grid
        heuristic; must not exceed the robot's true clearance (min(LB, w/2) plus the
        collision margin) or the grid may cut real passages.  0 disables the inflation.
    shortcut : bool, default True
        After a path is found, replace its tail by a cheaper collision-free Reeds-Shepp
        shot from an earlier node where one exists.
    preferred_clearance : float >= 0, default 0.0
        Clearance (m) to keep from every object where one can be had: the query is first
        searched with the footprint inflated by it (outside small zones around the start
        and the goal, which sit at objects' faces; `clearance.py`), and only when that
        finds nothing with the exact check, so no transit is lost.  0 is the plain search.
    refine_clearance : float >= 0, default 0.0
        Clearance (m) that `refine` gives the transits of a found plan: a transit that
        comes closer than this to an object (outside the same end zones) is searched
        again with the clearance check of `preferred_clearance`, in the same world state,
        and replaced when that finds a path; otherwise it is kept.  The search itself
        keeps its exact transits.  0 keeps every transit.
    refine_expansions : int >= 1, default 1500
        Expansion budget of each refinement search (the smaller of it and
        `max_expansions`).  On the boss-m8 plans 126 of 128 refinement searches succeeded
        within 1347 expansions (median 65); the two that found nothing would have spent
        the whole budget (docs/benchmarks.md, "Transit refinement").

    Measured with the defaults (one core, a numpy separating-axis `collision_free` taking
    ~40 % of the time): 4 x 5.2 m room with 13 random 0.15 m squares, 600 random queries:
    median ~10 ms, mean ~20 ms, 90th percentile ~40 ms; the ReloPush-BOSS 8-object room,
    520 queries from the robot start to 5 cm behind every pushing pose: median ~21 ms,
    mean ~33 ms, 90th percentile ~64 ms, worst ~0.55 s.
    """

    def __init__(
        self,
        *,
        heading_bins: int = 72,
        step: float | None = None,
        steering: tuple[float, ...] = (1.0, 0.0, -1.0),
        reverse_penalty: float = 2.0,
        direction_change_penalty: float = 0.5,
        steer_penalty: float = 0.05,
        heuristic_weight: float = 3.0,
        max_expansions: int = 20000,
        analytic_expansion_every: int = 3,
        motion_check_spacing: float = 0.02,
        validation_spacing: float = 0.01,
        grid_clearance: float = 0.12,
        cell_size: float | None = None,
        min_step: float | None = None,
        shortcut: bool = True,
        preferred_clearance: float = 0.0,
        refine_clearance: float = 0.0,
        refine_expansions: int = 1500,
    ):
        self.heading_bins = _check_number("heading_bins", heading_bins, low=8, integer=True)
        if step is not None:
            _check_number("step", step, low=0.0, low_open=True)
        self.step = step
        if cell_size is not None:
            _check_number("cell_size", cell_size, low=0.0, low_open=True)
        self.cell_size = cell_size
        if min_step is not None:
            _check_number("min_step", min_step, low=0.0, low_open=True)
            if step is not None and min_step > step:
                raise ValueError(f"min_step ({min_step}) must not exceed step ({step})")
        self.min_step = min_step
        steering = tuple(steering)
        if not steering:
            raise ValueError("steering must not be empty")
        for s in steering:
            _check_number("steering level", s, low=-1.0, high=1.0)
        if len(set(steering)) != len(steering):
            raise ValueError(f"steering levels must be distinct, got {steering!r}")
        self.steering = tuple(float(s) for s in steering)
        self.reverse_penalty = _check_number("reverse_penalty", reverse_penalty, low=1.0)
        self.direction_change_penalty = _check_number("direction_change_penalty", direction_change_penalty, low=0.0)
        self.steer_penalty = _check_number("steer_penalty", steer_penalty, low=0.0)
        self.heuristic_weight = _check_number("heuristic_weight", heuristic_weight, low=1.0)
        self.max_expansions = _check_number("max_expansions", max_expansions, low=1, integer=True)
        self.analytic_expansion_every = _check_number(
            "analytic_expansion_every", analytic_expansion_every, low=1, integer=True
        )
        self.motion_check_spacing = _check_number(
            "motion_check_spacing", motion_check_spacing, low=0.0, low_open=True, high=0.02
        )
        self.validation_spacing = _check_number(
            "validation_spacing", validation_spacing, low=0.0, low_open=True, high=0.01
        )
        self.grid_clearance = _check_number("grid_clearance", grid_clearance, low=0.0)
        if not isinstance(shortcut, bool):
            raise TypeError(f"shortcut must be a bool, got {shortcut!r}")
        self.shortcut = shortcut
        self.preferred_clearance = float(_check_number("preferred_clearance", preferred_clearance, low=0.0))
        self.refine_clearance = float(_check_number("refine_clearance", refine_clearance, low=0.0))
        self.refine_expansions = _check_number("refine_expansions", refine_expansions, low=1, integer=True)

    def __repr__(self) -> str:
        opts = ", ".join(
            f"{k}={getattr(self, k)!r}"
            for k in (
                "heading_bins", "step", "cell_size", "min_step", "steering", "reverse_penalty",
                "direction_change_penalty", "steer_penalty", "heuristic_weight",
                "max_expansions", "analytic_expansion_every", "motion_check_spacing",
                "validation_spacing", "grid_clearance", "shortcut", "preferred_clearance",
                "refine_clearance", "refine_expansions",
            )
        )  # fmt: skip
        return f"HybridAStar({opts})"

    # ------------------------------------------------------------------ planning
    def plan(self, query: TransitQuery, deadline: float | None = None) -> TransitResult:
        t0 = time.monotonic()
        expansions = 0
        wide = clearance_query(query, self.preferred_clearance) if self.preferred_clearance > 0 else None
        if wide is not None:  # first with the clearance; the exact search only if that fails
            search = _Search(self, wide, deadline)
            success, pieces, status, reason = search.run()
            expansions = search.expansions
            if success or status is TransitStatus.TIMED_OUT:
                return self._result(success, pieces, status, reason, expansions, t0)
        search = _Search(self, query, deadline)
        success, pieces, status, reason = search.run()
        return self._result(success, pieces, status, reason, expansions + search.expansions, t0)

    @property
    def refines(self) -> bool:
        return self.refine_clearance > 0

    def refine(
        self, query: TransitQuery, pieces: tuple[PathPiece, ...], deadline: float | None = None
    ) -> TransitResult | None:
        """A path that keeps `refine_clearance` from the objects for a transit of the final
        plan whose `pieces` come closer (outside the end zones, `clearance.py`), or None:
        the option is off, `pieces` already keep it, the clearance search finds nothing
        (within `refine_expansions`) or `deadline` passes."""
        wide = clearance_query(query, self.refine_clearance) if self.refine_clearance > 0 else None
        if wide is None or (deadline is not None and clock.time_left(deadline) < 0):
            return None
        t0 = time.monotonic()
        budget = (
            self.refine_expansions
            if query.expansion_budget is None
            else min(self.refine_expansions, query.expansion_budget)
        )
        search = _Search(self, replace(wide, expansion_budget=budget), deadline)
        if search._validate(pieces):  # the clearance check at validation_spacing: already clear
            return None
        success, found, status, reason = search.run()
        if not success:
            return None
        return self._result(success, found, status, reason, search.expansions, t0)

    @staticmethod
    def _result(success: bool, pieces, status: TransitStatus, reason: str, expansions: int, t0: float) -> TransitResult:
        return TransitResult(
            success=success,
            pieces=pieces,
            length=float(sum(p.length for p in pieces)) if success else float("inf"),
            reason=reason,
            expansions=expansions,
            wall_time=time.monotonic() - t0,
            status=status,
        )


class _Search:
    """One query's search state (kept out of the planner so the planner is reusable)."""

    def __init__(self, cfg: HybridAStar, query: TransitQuery, deadline: float | None):
        self.cfg = cfg
        self.q = query
        self.deadline = deadline
        self.expansions = 0
        radius = float(query.radius)
        res = float(query.resolution)
        if not radius > 0 or not math.isfinite(radius):
            raise ValueError(f"query.radius must be positive, got {query.radius!r}")
        if not res > 0 or not math.isfinite(res):
            raise ValueError(f"query.resolution must be positive, got {query.resolution!r}")
        self.radius, self.res = radius, res
        budget = query.expansion_budget
        self.max_expansions = cfg.max_expansions if budget is None else max(1, min(cfg.max_expansions, int(budget)))
        self.start = np.asarray(query.start, dtype=float).reshape(3).copy()
        self.goal = np.asarray(query.goal, dtype=float).reshape(3).copy()
        self.step = float(cfg.step) if cfg.step is not None else 3.0 * res
        self.cell = float(cfg.cell_size) if cfg.cell_size is not None else 2.0 * res
        self.dtheta = _TWO_PI / cfg.heading_bins

        # Motion primitives: (curvature, gear, cost per metre); the order is fixed.
        prims = []
        for gear in (1, -1):
            for s in cfg.steering:
                rate = (cfg.reverse_penalty if gear < 0 else 1.0) + cfg.steer_penalty * abs(s)
                prims.append((s / radius, gear, rate))
        self.prims = prims
        self.p_curv = np.array([p[0] for p in prims])
        self.p_gear = np.array([p[1] for p in prims], dtype=int)
        self.p_rate = np.array([p[2] for p in prims])
        # Swept samples of each primitive in the robot frame, at most motion_check_spacing apart.
        n = max(1, int(math.ceil(self.step / cfg.motion_check_spacing - 1e-12)))
        s = np.linspace(0.0, self.step, n + 1)[1:]
        local = integrate_pieces(
            np.zeros(3), self.p_curv[:, None] * np.ones(n), self.p_gear[:, None] * s[None, :]
        )  # (P, n, 3)
        self.n_samples = n
        min_step = float(cfg.min_step) if cfg.min_step is not None else self.step / 3.0
        if min_step > self.step:
            raise ValueError(f"min_step ({min_step}) must not exceed step ({self.step})")
        self.n_min = max(1, int(math.ceil(min_step / (self.step / n) - 1e-9)))
        self.local = local.reshape(-1, 3)

    # -------------------------------------------------------------- helpers
    def _free(self, poses: np.ndarray) -> np.ndarray:
        out = np.asarray(self.q.collision_free(np.ascontiguousarray(poses, dtype=float)))
        return out.astype(bool).reshape(len(poses))

    def _timed_out(self) -> bool:
        return self.deadline is not None and clock.time_left(self.deadline) < 0  # the run's clock

    def _shot(self, pose, path=None):
        """Collision-checked Reeds-Shepp pieces from `pose` to the goal, or None.

        `path` is the Reeds-Shepp path if already known.  The samples are checked
        coarse-to-fine (every 8th first), so that most failing shots cost one small
        collision call.
        """
        if path is None:
            path = reeds_shepp_path(pose, self.goal, self.radius)
        if not path.pieces:
            return ()
        poses, _ = sample_pieces(pose, list(path.pieces), self.cfg.motion_check_spacing)
        poses = poses[1:]
        coarse = np.zeros(len(poses), dtype=bool)
        coarse[7::8] = True
        coarse[-1] = True
        if not self._free(poses[coarse]).all():
            return None
        rest = poses[~coarse]
        if len(rest) and not self._free(rest).all():
            return None
        return path.pieces

    def _cost(self, pieces) -> float:
        """The search's cost of a piece chain (reverse, gear-change and steering penalties)."""
        cfg = self.cfg
        cost = 0.0
        gear = 0
        for p in pieces:
            cost += p.length * (cfg.reverse_penalty if p.gear < 0 else 1.0)
            cost += cfg.steer_penalty * p.length * abs(p.curvature) * self.radius
            if gear != 0 and p.gear != gear:
                cost += cfg.direction_change_penalty
            gear = p.gear
        return cost

    def _finish(self, node: int, shot) -> tuple[PathPiece, ...] | None:
        """The validated piece chain start -> node -> goal, or None if it fails the check.

        With `shortcut`, a Reeds-Shepp shot from an earlier node of the chain replaces the
        tail when it is collision-free and cheaper (earliest such node wins).
        """
        nodes = [node]
        while self.parent[nodes[-1]] >= 0:
            nodes.append(self.parent[nodes[-1]])
        nodes.reverse()
        prim_pieces = [
            PathPiece(self.prims[self.prim[n]][0], self.prims[self.prim[n]][1], self.plen[n]) for n in nodes[1:]
        ]
        pieces = merge_pieces(prim_pieces + list(shot))
        if not self._validate(pieces):
            return None
        if not self.cfg.shortcut:
            return pieces
        best = self._cost(pieces)
        for i, n in enumerate(nodes[:-1]):
            if self._timed_out():
                break
            if n in self.shot_tried:
                continue
            self.shot_tried.add(n)
            prefix = prim_pieces[:i]
            pose = self.poses[n]
            base = self._cost(prefix)
            if base + reeds_shepp_distance(pose, self.goal, self.radius) >= best - 1e-9:
                continue
            tail = self._shot(np.array(pose))
            if tail is None:
                continue
            cand = merge_pieces(prefix + list(tail))
            if self._cost(cand) < best - 1e-9 and self._validate(cand):
                return cand
        return pieces

    def _validate(self, pieces) -> bool:
        """Does the chain end at the goal and pass `collision_free` at validation_spacing?

        The samples of `sample_pieces(start, pieces, validation_spacing)` (what a verifier
        at that spacing re-samples) are checked together with those at half the spacing, in
        one call, so that slivers shorter than the spacing are caught more often too.
        """
        pieces = list(pieces)
        spacing = self.cfg.validation_spacing
        poses, _ = sample_pieces(self.start, pieces, spacing)
        end = poses[-1]
        err = max(abs(end[0] - self.goal[0]), abs(end[1] - self.goal[1]))
        if err > _GOAL_TOL or abs(_wrap(end[2] - self.goal[2])) > _GOAL_TOL:
            return False
        finer, _ = sample_pieces(self.start, pieces, 0.5 * spacing)
        return bool(self._free(np.concatenate([poses, finer[1:]])).all())

    # -------------------------------------------------------------- search
    def run(self):
        cfg = self.cfg
        ends = self._free(np.stack([self.start, self.goal]))
        if not ends[0]:
            return False, (), TransitStatus.START_IN_COLLISION, "start pose in collision"
        if not ends[1]:
            return False, (), TransitStatus.GOAL_IN_COLLISION, "goal pose in collision"
        d = self.goal - self.start
        if max(abs(d[0]), abs(d[1]), abs(_wrap(d[2]))) <= _SAME_POSE_TOL:
            return True, (), TransitStatus.SUCCESS, ""
        if self._timed_out():
            return False, (), TransitStatus.TIMED_OUT, "time budget exhausted"

        self.parent = [-1]
        self.prim = [-1]
        self.plen = [0.0]
        self.rs_h = {}
        self.shot_tried = {0}
        self.poses = [tuple(float(v) for v in self.start)]

        # The cheap case first: a direct shot from the start.
        shot = self._shot(self.start)
        if shot is not None:
            pieces = self._finish(0, shot)
            if pieces is not None:
                return True, pieces, TransitStatus.SUCCESS, ""

        clearance = cfg.grid_clearance
        if self.q.footprint is not None:  # the axle is at least min(LB, w/2) from anything
            rear, _, width = self.q.footprint
            clearance = min(clearance, rear, width / 2)
        self.grid = _Grid(self.q, self.res, clearance)
        start_cell = self.grid.cell(self.start[0], self.start[1])
        goal_cell = self.grid.cell(self.goal[0], self.goal[1])
        self.grid.start_search(goal_cell, (start_cell, goal_cell))
        if not math.isfinite(self.grid.distance(*start_cell)):
            return False, (), TransitStatus.NO_PATH, "no path exists in the search space"
        if self._timed_out():
            return False, (), TransitStatus.TIMED_OUT, "time budget exhausted"

        return self._search()

    def _search(self):
        """The expansion loop.  One function on purpose: it is the transit planner's hot
        loop, and CPython reads local variables much faster than attributes, so the search
        state and the bound methods are loaded into locals once, here."""
        cfg = self.cfg
        w = cfg.heuristic_weight
        goal = self.goal
        gx, gy = float(goal[0]), float(goal[1])
        radius = self.radius
        grid_h = self.grid.bound
        gxmin, gymin = self.grid.xmin, self.grid.ymin
        cell, dth, bins = self.cell, self.dtheta, cfg.heading_bins
        p_curv, p_gear, p_rate = self.p_curv, self.p_gear, self.p_rate.tolist()
        n_min = self.n_min
        p_gear_l = p_gear.tolist()
        dcp = cfg.direction_change_penalty
        every = cfg.analytic_expansion_every
        n_prims, ns, local = len(self.prims), self.n_samples, self.local

        def key_of(x, y, th):
            return (
                int(math.floor((x - gxmin) / cell)),
                int(math.floor((y - gymin) / cell)),
                int(round(_wrap(th) / dth)) % bins,
            )

        # Nodes: flat lists indexed by node id.  The Reeds-Shepp part of the heuristic is
        # evaluated lazily, when a node first reaches the top of the open list (its queue key
        # until then is the admissible max(grid, Euclidean) bound).
        poses = self.poses = [tuple(float(v) for v in self.start)]
        parent, prim, plen, gears, g_cost = self.parent, self.prim, self.plen, [0], [0.0]
        hgrid = [grid_h(*poses[0][:2])]
        exact = [False]
        keys = [key_of(*poses[0])]
        best_g: dict[tuple[int, int, int], float] = {keys[0]: 0.0}
        closed: set[tuple[int, int, int]] = set()
        counter = 0
        heap = [(w * max(hgrid[0], math.hypot(gx - poses[0][0], gy - poses[0][1])), 0, 0)]
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            if self._timed_out():
                return False, (), TransitStatus.TIMED_OUT, "time budget exhausted"
            _, _, node = pop(heap)
            key = keys[node]
            g = g_cost[node]
            if key in closed or g > best_g[key]:
                continue
            pose = poses[node]
            if not exact[node]:
                exact[node] = True
                rs = _solve(pose, goal, radius, cutoff=hgrid[node])
                h_rs = radius * rs[0]
                self.rs_h[node] = (h_rs, rs)
                f_new = g + w * max(hgrid[node], h_rs)
                if heap and f_new > heap[0][0]:
                    counter += 1
                    push(heap, (f_new, counter, node))
                    continue
            if self.expansions >= self.max_expansions:
                return False, (), TransitStatus.EXPANSION_BUDGET, f"expansion budget ({self.max_expansions}) exhausted"
            closed.add(key)
            self.expansions += 1

            h_rs, rs = self.rs_h[node]
            if node != 0 and self.expansions % every == 0 and hgrid[node] <= h_rs:
                self.shot_tried.add(node)
                shot = self._shot(np.array(pose), _make_path(*rs, radius))
                if shot is not None:
                    pieces = self._finish(node, shot)
                    if pieces is not None:
                        return True, pieces, TransitStatus.SUCCESS, ""

            # All successors' swept poses in one collision call.
            px, py, pth = pose
            c, s = math.cos(pth), math.sin(pth)
            world = np.empty_like(local)
            world[:, 0] = px + c * local[:, 0] - s * local[:, 1]
            world[:, 1] = py + s * local[:, 0] + c * local[:, 1]
            world[:, 2] = pth + local[:, 2]
            free = self._free(world).reshape(n_prims, ns)
            # Samples before the first collision; a blocked primitive is cut back to its last
            # free sample when that still covers at least `min_step` (partial extension).
            n_free = np.where(free.all(axis=1), ns, np.argmin(free, axis=1))
            idx = np.nonzero(n_free >= n_min)[0]
            if len(idx) == 0:
                continue
            lengths = n_free[idx] * (self.step / ns)
            lengths[n_free[idx] == ns] = self.step
            ends = integrate_pieces(np.array(pose)[None, :], p_curv[idx], p_gear[idx] * lengths).tolist()
            gear0 = gears[node]
            for end, p_i, length in zip(ends, idx.tolist(), lengths.tolist(), strict=True):
                ex, ey, eth = end
                k2 = key_of(ex, ey, eth)
                if k2 in closed:
                    continue
                g2 = g + p_rate[p_i] * length
                if gear0 != 0 and p_gear_l[p_i] != gear0:
                    g2 += dcp
                if g2 >= best_g.get(k2, math.inf):
                    continue
                hg = grid_h(ex, ey)
                if not math.isfinite(hg):
                    continue  # cell disconnected from the goal in the grid
                best_g[k2] = g2
                nid = len(poses)
                poses.append((ex, ey, eth))
                parent.append(node)
                prim.append(p_i)
                plen.append(length)
                gears.append(p_gear_l[p_i])
                g_cost.append(g2)
                hgrid.append(hg)
                exact.append(False)
                keys.append(k2)
                counter += 1
                push(heap, (g2 + w * max(hg, math.hypot(gx - ex, gy - ey)), counter, nid))
        return False, (), TransitStatus.NO_PATH, "no path exists in the search space"
