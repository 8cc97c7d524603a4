"""The push-traversability graph (paper §IV-B) with batched, incremental edge evaluation.

Vertices are the pushing poses of every face of every unarranged object at its current
pose (V^s) and at its goal (V^g).  An edge from a V^s vertex of object a to a vertex of
object c is a Dubins push at rho_p with a at the bumper; it is feasible when the robot and
the carried object stay inside the workspace and hit no object other than a and c.  A path
j -> b -> goal_j means that b blocks j's way and must be cleared first.

Edges are cached by their end poses and carried face (`push_paths.PushCache`): when one
object moves, only edges with an end at that object are new, and the other cached edges
are re-checked against the moved object alone, and only where it comes near their sweep.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext
from relotamp.planner.push_paths import PushCache, cached_pushes


@dataclass(frozen=True)
class Vertex:
    obj: int
    at_goal: bool
    face: int


@dataclass(frozen=True)
class GraphPath:
    """A push route for `obj` from start face to goal face through the graph."""

    obj: int
    start_face: int
    goal_face: int
    cost: float
    legs: tuple[tuple[np.ndarray, int, np.ndarray], ...]  # (start pose, word, segments)
    blockers: tuple[int, ...]  # objects whose vertices the route passes (to be cleared)


class PTGraph:
    """The PT-graph of one world state."""

    def __init__(self, ctx: PlanningContext, state: WorldState, cache: PushCache | None = None):
        with ctx.stats.phase("graph") as ph:
            self._init(ctx, state, cache)
        self.build_time = ph.wall
        ctx.stats.graph_builds += 1
        ctx.stats.edges_evaluated += self.n_evaluated
        ctx.stats.edges_reused += self.n_reused
        ctx.stats.graph_time += self.build_time

    def _init(self, ctx: PlanningContext, state: WorldState, cache: PushCache | None) -> None:
        self.ctx = ctx
        self.state = state
        self.cache = cache if cache is not None else ctx.push_cache
        self.vertices: list[Vertex] = []
        poses = []
        for j in state.unarranged:
            for at_goal, pose in ((False, state.poses[j]), (True, ctx.goal_poses[j])):
                for f, X in enumerate(ctx.pushing_poses(j, pose)):
                    self.vertices.append(Vertex(j, at_goal, f))
                    poses.append(X)
        self.poses = np.array(poses).reshape(-1, 3)
        self._index = {v: i for i, v in enumerate(self.vertices)}
        self._edges: dict[int, list[tuple[int, float, int, np.ndarray]]] = {}
        self.n_evaluated = 0
        self.n_rechecked = 0
        self.n_reused = 0
        self._build()

    def _build(self) -> None:
        ctx, state = self.ctx, self.state
        obj = np.array([v.obj for v in self.vertices], dtype=int)
        goal = np.array([v.at_goal for v in self.vertices], dtype=bool)
        face = np.array([v.face for v in self.vertices], dtype=int)
        # sources: start vertices; destinations: any vertex except the source object's starts
        src, dst = np.nonzero(~goal[:, None] & ~((obj[:, None] == obj[None, :]) & ~goal[None, :]))
        if src.size == 0:
            return
        before = (self.cache.evaluated, self.cache.reused, self.cache.rechecked)
        batch = cached_pushes(ctx, self.poses[src], self.poses[dst], state, obj[src], face[src], self.cache)
        self.n_evaluated = self.cache.evaluated - before[0]
        self.n_reused = self.cache.reused - before[1]
        self.n_rechecked = self.cache.rechecked - before[2]
        ignore = np.zeros(batch.blocked.shape, dtype=bool)
        rows = np.arange(len(src))
        ignore[rows, obj[src]] = True
        ignore[rows, obj[dst]] = True
        feasible = batch.free(ignore) & np.isfinite(batch.length)
        for i in np.nonzero(feasible)[0].tolist():
            self._edges.setdefault(int(src[i]), []).append(
                (int(dst[i]), float(batch.length[i]), int(batch.word[i]), batch.segments[i])
            )

    # -----------------------------------------------------------------------------------
    def edges(self):
        """Every feasible edge as (source vertex, target vertex, length (m), word, segments
        (3,)), in the order they were evaluated (vertices index `vertices` and `poses`)."""
        for src, edges in self._edges.items():
            for dst, length, word, segs in edges:
                yield src, dst, length, word, segs

    def vertex_index(self, obj: int, at_goal: bool, face: int) -> int:
        return self._index[Vertex(obj, at_goal, face)]

    def routes_from(self, obj: int, face: int) -> dict[int, GraphPath]:
        """Dijkstra from v_obj^{s,face}: the cheapest route to each goal face of obj.

        Routes may pass through other objects' start vertices (blockers), never through
        goal vertices or the object's own other faces."""
        src = self.vertex_index(obj, False, face)
        dist = {src: 0.0}
        prev: dict[int, tuple[int, int, np.ndarray]] = {}
        heap = [(0.0, src)]
        done = set()
        while heap:
            du, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            if self.vertices[u].at_goal:
                continue
            for v, w, word, segs in self._edges.get(u, ()):
                vd = self.vertices[v]
                if vd.obj == obj and not vd.at_goal or vd.at_goal and vd.obj != obj:
                    continue
                nd = du + w
                if nd < dist.get(v, np.inf) - 1e-12:
                    dist[v] = nd
                    prev[v] = (u, word, segs)
                    heapq.heappush(heap, (nd, v))
        routes = {}
        for l_face in range(self.ctx.polygons[obj].num_faces):
            g = self.vertex_index(obj, True, l_face)
            if g not in dist:
                continue
            legs, blockers, v = [], [], g
            while v != src:
                u, word, segs = prev[v]
                legs.append((self.poses[u], word, segs))
                if u != src:
                    blockers.append(self.vertices[u].obj)
                v = u
            legs.reverse()
            blockers.reverse()
            routes[l_face] = GraphPath(obj, face, l_face, dist[g], tuple(legs), tuple(blockers))
        return routes

    def n_edges(self) -> int:
        return sum(len(v) for v in self._edges.values())
