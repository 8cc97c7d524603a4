"""What in a room is occupied and never moves: the one description every check shares.

A `Room` is the bounding rectangle of the workspace (`bounds`, what the fast wall tests
use) plus convex **fixed pieces**: the task's obstacles, the occupied cells of a map
(merged rectangles), and, for a non-rectangular boundary, the convex pieces of the
bounding rectangle outside it.  Being inside the room is then "inside `bounds` and
overlapping no fixed piece", which is exact for any simple boundary polygon.

`FixedScene` is the collision side: the pieces as one `PolygonBatch` with a clearance
grid (a lower bound on the distance to the nearest piece, per cell), so that a pose far
from every piece costs one lookup and only the near ones get the exact separating-axis
test.  Its cost hardly grows with the number of pieces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from relotamp.geometry.collision import PolygonBatch, batch_from_vertices, overlap_any, pad_polygons
from relotamp.geometry.se2 import FloatArray

#: kinds of fixed piece: a task obstacle, an occupied map rectangle, or room outside the boundary
KINDS = ("obstacle", "map", "wall")
#: cells of the clearance grid (at most this many; the cell is at least `MIN_GRID_CELL` m)
MAX_GRID_CELLS = 250_000
MIN_GRID_CELL = 0.05


@dataclass(frozen=True, eq=False)
class FixedPiece:
    """One convex fixed piece: `name` (the obstacle's, `map[i]` or `wall[i]`), `kind` (in
    `KINDS`) and CCW world `vertices` (K, 2)."""

    name: str
    kind: str
    vertices: FloatArray


@dataclass(frozen=True, eq=False)
class Room:
    """The workspace: `bounds` (xmin, ymin, xmax, ymax), the `boundary` polygon (N, 2) CCW,
    and the fixed `pieces` (obstacles, map cells, walls of a non-rectangular boundary)."""

    bounds: tuple[float, float, float, float]
    boundary: FloatArray
    pieces: tuple[FixedPiece, ...] = ()

    @property
    def has_fixed(self) -> bool:
        return bool(self.pieces)

    @cached_property
    def fixed_vertices(self) -> FloatArray:
        """(F, Kmax, 2) every fixed piece, padded to a common vertex count."""
        if not self.pieces:
            return np.zeros((0, 4, 2))
        return pad_polygons([p.vertices for p in self.pieces])

    @cached_property
    def scene(self) -> FixedScene | None:
        """The collision side of the fixed pieces; None for an empty rectangular room."""
        return FixedScene(self.fixed_vertices, self.bounds) if self.pieces else None

    def pieces_of(self, *kinds: str) -> list[FixedPiece]:
        return [p for p in self.pieces if p.kind in kinds]


def convex_pieces(polygon) -> list[FloatArray]:
    """Convex CCW pieces (K, 2) whose union is the shapely (multi)polygon `polygon`.

    Shapely's constrained Delaunay triangulation, then greedy merging of neighbours while
    the union stays convex (Hertel-Mehlhorn style): an L-shaped cut-out gives 2 pieces.
    Shapely has no convex decomposition of its own, hence the merge here."""
    import shapely

    tris = list(shapely.constrained_delaunay_triangles(polygon).geoms)
    tris = [t for t in tris if t.area > 1e-12]
    merged = True
    while merged:
        merged = False
        for i in range(len(tris)):
            for j in range(i + 1, len(tris)):
                a, b = tris[i], tris[j]
                if a.intersection(b).length <= 1e-9:  # share no edge
                    continue
                u = shapely.union(a, b)
                if u.geom_type == "Polygon" and u.convex_hull.area - u.area <= 1e-9 * max(u.area, 1.0):
                    tris[i] = u.convex_hull
                    del tris[j]
                    merged = True
                    break
            if merged:
                break
    return [_ccw(np.asarray(t.exterior.coords)[:-1]) for t in tris]


def _ccw(v: FloatArray) -> FloatArray:
    """Vertices CCW, without collinear points (what the collision tests expect)."""
    import shapely

    poly = shapely.Polygon(v).simplify(0.0)
    v = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords)[:-1]
    return np.ascontiguousarray(v, dtype=float)


def outside_pieces(boundary: FloatArray, bounds: tuple[float, float, float, float]) -> list[FloatArray]:
    """Convex pieces of the rectangle `bounds` outside the simple polygon `boundary`."""
    import shapely

    rest = shapely.box(*bounds).difference(shapely.Polygon(boundary))
    if rest.is_empty or rest.area <= 1e-12:
        return []
    return convex_pieces(rest)


@dataclass(frozen=True, eq=False)
class FixedScene:
    """The fixed pieces for collision tests: `clear(parts, margin)` is (P,) True where no
    part comes within `margin` of any piece (the exact test of `collision.overlap_any`),
    with a clearance grid that skips the test for parts far from every piece."""

    vertices: FloatArray
    bounds: tuple[float, float, float, float]
    batch: PolygonBatch = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "batch", batch_from_vertices(self.vertices))

    @cached_property
    def _grid(self) -> tuple[float, float, float, int, int, FloatArray]:
        """(x0, y0, cell, nx, ny, lower (nx, ny)): a lower bound of the distance from any
        point of a cell to the pieces (the centre's exact distance minus half the diagonal)."""
        import shapely

        xmin, ymin, xmax, ymax = self.bounds
        cell = max(MIN_GRID_CELL, math.sqrt((xmax - xmin) * (ymax - ymin) / MAX_GRID_CELLS))
        nx = max(1, math.ceil((xmax - xmin) / cell))
        ny = max(1, math.ceil((ymax - ymin) / cell))
        cx = xmin + (np.arange(nx) + 0.5) * cell
        cy = ymin + (np.arange(ny) + 0.5) * cell
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        union = shapely.union_all(shapely.polygons(self.vertices))
        d = shapely.distance(shapely.points(gx.ravel(), gy.ravel()), union).reshape(nx, ny)
        lower = d - 0.5 * math.sqrt(2.0) * cell
        lower.setflags(write=False)
        return xmin, ymin, cell, nx, ny, lower

    def lower_bound(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Lower bound of the distance from points (x, y) inside `bounds` to the pieces
        (points beyond them take the nearest edge cell's: callers test the walls first)."""
        x0, y0, cell, nx, ny, lower = self._grid
        ix = ((x - x0) * (1.0 / cell)).astype(np.intp)
        iy = ((y - y0) * (1.0 / cell)).astype(np.intp)
        np.clip(ix, 0, nx - 1, out=ix)
        np.clip(iy, 0, ny - 1, out=iy)
        return lower[ix, iy]

    def clear(self, parts: list[PolygonBatch], margin: float, free: np.ndarray | None = None) -> np.ndarray:
        """(P,) bool: every part clear of every piece by `margin` (only where `free`)."""
        ok = np.ones(parts[0].size, dtype=bool) if free is None else free.copy()
        for part in parts:
            cand = np.flatnonzero(ok)
            if not cand.size:
                break
            c, r = part.centre[:, cand], part.radius[cand]
            near = cand[self.lower_bound(c[0], c[1]) < r + margin]
            if near.size:
                ok[near] = ~overlap_any([part.take(near)], self.batch, margin)
        return ok


#: side (m) of the squares whose circumscribed discs cover a large fixed piece, and the
#: bounding radius up to which a piece is covered by its one bounding disc
COVER_CELL = 0.2
ONE_DISC_RADIUS = 0.3


def disc_cover(room: Room) -> tuple[FloatArray, FloatArray]:
    """Centres (d, 2) and radii (d,) of discs that cover every fixed piece where it borders
    free space: a small piece by its bounding disc, a large one by the circumscribed discs
    of the `COVER_CELL` squares that meet it within one cell of free space (deeper squares
    cannot be reached without crossing these).  For disc-based clearance constraints (the
    Drake prerelocation program); the exact checks decide, so the cover only has to guide."""
    import shapely

    if not room.pieces:
        return np.zeros((0, 2)), np.zeros(0)
    polys = shapely.polygons(room.fixed_vertices)
    free = shapely.Polygon(room.boundary).difference(shapely.union_all(polys)).buffer(COVER_CELL)
    centres, radii = [], []
    for piece, poly in zip(room.pieces, polys, strict=True):
        v = piece.vertices
        c = v.mean(axis=0)
        r = float(np.hypot(*(v - c).T).max())
        if r <= ONE_DISC_RADIUS:
            centres.append(c[None])
            radii.append([r])
            continue
        lo, hi = v.min(axis=0), v.max(axis=0)
        xs = np.arange(lo[0], hi[0], COVER_CELL) + 0.5 * COVER_CELL
        ys = np.arange(lo[1], hi[1], COVER_CELL) + 0.5 * COVER_CELL
        gx, gy = (g.ravel() for g in np.meshgrid(xs, ys, indexing="ij"))
        h = 0.5 * COVER_CELL
        boxes = shapely.box(gx - h, gy - h, gx + h, gy + h)
        keep = shapely.intersects(boxes, poly) & shapely.intersects(boxes, free)
        centres.append(np.column_stack([gx[keep], gy[keep]]))
        radii.append(np.full(int(keep.sum()), h * math.sqrt(2.0)))
    return np.concatenate(centres).reshape(-1, 2), np.concatenate(radii)
