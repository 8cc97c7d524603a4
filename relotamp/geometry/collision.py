"""Exact batched collision tests for convex polygons (separating axes + exact distance).

Semantics.  Two convex polygons *overlap at margin m* iff their Euclidean gap (distance
between the closed sets, 0 when they intersect) is less than m; equivalently, their
interiors intersect after each is inflated by m/2 (a round Minkowski inflation, not a
mitred one).  Touching polygons at m = 0 do NOT overlap.  One absolute tolerance
`GEOMETRY_TOL` = 1e-12 m applies: a pair is reported as overlapping only if its gap is below
`m - GEOMETRY_TOL`, so rounding at exact contact (the robot's bumper against the face it
pushes) never shows up as a collision.

Method.  (1) Bounding circles discard far pairs cheaply (in a room most pairs are far).
(2) The separating-axis test over the outward edge normals of both polygons gives, per
remaining pair, the largest signed gap along those axes: < 0 iff the interiors intersect;
when >= 0 a lower bound on the Euclidean gap (exact unless the closest features are two
vertices).  (3) Pairs whose bound falls in [0, m) get the exact vertex-to-segment distance.
So the answer is exact for every margin while the common case costs one cheap filter.

Polygons are arrays (N, K, 2) of CCW vertices of strictly convex polygons (what
`ConvexPolygon.at` returns); this is not re-checked here, for speed.  Repeated vertices are
allowed, to pad polygons with fewer vertices to a common K (`pad_polygons`).

Internally a batch is one packed component-major array (`PolygonBatch`), so that gathering
the near pairs is a single `np.take` and reductions over the few vertices are elementwise
operations over long rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.se2 import FloatArray

GEOMETRY_TOL = 1e-12
"""Absolute tolerance (m) of contact: gaps within it of the margin count as clear."""

# Pairs per block of the narrow phase, and prefilter entries per block (bounded memory).
_PAIR_BLOCK = 100_000
_PREFILTER_BLOCK = 1_000_000
# Bounding circles are widened by this (m) so that rounding can never drop a close pair.
_CIRCLE_SLACK = 1e-6


# OpenBLAS switches to multi-threaded GEMM above roughly a million multiply-adds; for these
# skinny products on a shared machine that costs ~30 ms per call instead of ~1 ms.  Products
# are therefore blocked below that size (single-threaded and cache-resident).
_GEMM_BLOCK = 1 << 19


def _matmul(A: np.ndarray, B: np.ndarray) -> FloatArray:
    """A (m, k) @ B (k, n), blocked along the longer output axis to stay single-threaded."""
    m, k = A.shape
    n = B.shape[1]
    if m * n * k <= _GEMM_BLOCK:
        return A @ B
    out = np.empty((m, n))
    if n >= m:
        step = max(1, _GEMM_BLOCK // (m * k))
        for s in range(0, n, step):
            np.matmul(A, B[:, s : s + step], out=out[:, s : s + step])
    else:
        step = max(1, _GEMM_BLOCK // (n * k))
        for s in range(0, m, step):
            np.matmul(A[s : s + step], B, out=out[s : s + step])
    return out


class PolygonBatch:
    """N convex polygons with their separating axes and bounding circles, packed.

    `data` (5K + 3, N) stacks, per polygon column: vertex x (K), vertex y (K), outward unit
    edge normal x (K), normal y (K) (edge k runs from vertex k to k+1), support offsets
    n.v (K), bounding-circle centre x, y and radius.  A zero-length (padding) edge has
    n = 0 and offset +inf, so it never separates anything.
    """

    __slots__ = ("data", "K", "_prefilter")

    def __init__(self, data: FloatArray, K: int) -> None:
        self.data = data
        self.K = K
        self._prefilter: tuple[FloatArray, FloatArray] | None = None

    def prefilter_terms(self) -> tuple[FloatArray, FloatArray]:
        """(H (3, N) = [cx; cy; -1/2], |c|^2 (N,)) for `_near_pairs`; cached (static obstacles)."""
        if self._prefilter is None:
            cb = self.centre
            H = np.empty((3, cb.shape[1]))
            H[:2] = cb
            H[2] = -0.5
            self._prefilter = (H, cb[0] * cb[0] + cb[1] * cb[1])
        return self._prefilter

    @property
    def size(self) -> int:
        return int(self.data.shape[1])

    @property
    def V(self) -> FloatArray:
        """Vertices (2, K, N)."""
        return self.data[: 2 * self.K].reshape(2, self.K, self.data.shape[1])

    @property
    def n(self) -> FloatArray:
        """Outward unit edge normals (2, K, N)."""
        return self.data[2 * self.K : 4 * self.K].reshape(2, self.K, self.data.shape[1])

    @property
    def c(self) -> FloatArray:
        """Support offsets (K, N)."""
        return self.data[4 * self.K : 5 * self.K]

    @property
    def centre(self) -> FloatArray:
        """Bounding-circle centres (2, N)."""
        return self.data[5 * self.K : 5 * self.K + 2]

    @property
    def radius(self) -> FloatArray:
        """Bounding-circle radii (N,)."""
        return self.data[5 * self.K + 2]

    def take(self, idx: ArrayLike | slice) -> PolygonBatch:
        """The sub-batch `idx` (indices, boolean mask or slice), C-contiguous."""
        if isinstance(idx, slice):
            return PolygonBatch(np.ascontiguousarray(self.data[:, idx]), self.K)
        idx = np.asarray(idx)
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        return PolygonBatch(np.take(self.data, idx, axis=1), self.K)

    def inside_rect(self, lo: FloatArray, hi: FloatArray) -> np.ndarray:
        """(N,) bool: all vertices within the limits `lo`, `hi` (2, 1) from `rect_limits`."""
        V = self.V
        ok = np.all(V.min(axis=1) >= lo, axis=0)
        ok &= np.all(V.max(axis=1) <= hi, axis=0)
        return ok

    @staticmethod
    def concat(batches: Sequence[PolygonBatch]) -> PolygonBatch:
        """Join batches with the same K along N."""
        if len({b.K for b in batches}) != 1:
            raise ValueError("can only concatenate batches with the same vertex count")
        return PolygonBatch(np.concatenate([b.data for b in batches], axis=1), batches[0].K)


def _as_polygons(P: ArrayLike, name: str) -> FloatArray:
    P = np.asarray(P, dtype=float)
    if P.ndim == 2:
        P = P[None]
    if P.ndim != 3 or P.shape[-1] != 2 or P.shape[-2] < 3:
        raise ValueError(f"{name} must have shape (N, K, 2) with K >= 3, got {P.shape}")
    return P


def batch_from_vertices(P: ArrayLike) -> PolygonBatch:
    """PolygonBatch of world polygons P (N, K, 2)."""
    P = _as_polygons(P, "polygons")
    N, K, _ = P.shape
    data = np.empty((5 * K + 3, N))
    V = data[: 2 * K].reshape(2, K, N)
    V[...] = P.transpose(2, 1, 0)
    nxt = np.roll(V, -1, axis=1)
    ex, ey = nxt[0] - V[0], nxt[1] - V[1]
    length = np.sqrt(ex * ex + ey * ey)
    degenerate = length <= 0.0
    inv = 1.0 / np.where(degenerate, 1.0, length)
    n = data[2 * K : 4 * K].reshape(2, K, N)
    n[0], n[1] = ey * inv, -ex * inv
    c = data[4 * K : 5 * K]
    c[...] = n[0] * V[0] + n[1] * V[1]
    if degenerate.any():
        n[:, degenerate] = 0.0
        c[degenerate] = np.inf
    centre = data[5 * K : 5 * K + 2]
    centre[...] = V.mean(axis=1)
    d = V - centre[:, None, :]
    data[5 * K + 2] = np.sqrt((d[0] * d[0] + d[1] * d[1]).max(axis=0))
    return PolygonBatch(data, K)


@lru_cache(maxsize=512)
def pose_coefficients(polygon: ConvexPolygon, X_AB: tuple[float, float, float] | None = None) -> FloatArray:
    """Matrix (5K + 3, 7) taking pose features of frame A to the packed batch data of
    `polygon` held rigidly at X_AB in A (the body frame itself if X_AB is None).

    With X_AB = X_RO this gives the carried object straight from the robot poses.  Features
    per pose (`pose_features`): (cos, sin, x, y, cos*x + sin*y, cos*y - sin*x, 1).
    """
    v, nb = polygon.vertices, polygon.face_normals
    if X_AB is not None:
        x, y, th = (float(q) for q in X_AB)
        c, s = np.cos(th), np.sin(th)
        R = np.array([[c, -s], [s, c]])
        v = v @ R.T + [x, y]
        nb = nb @ R.T
    a = np.einsum("kd,kd->k", nb, v)
    cb = v.mean(axis=0)
    rb = float(np.max(np.hypot(v[:, 0] - cb[0], v[:, 1] - cb[1])))
    K = v.shape[0]
    C = np.zeros((5 * K + 3, 7))
    vx, vy, nx, ny = v[:, 0], v[:, 1], nb[:, 0], nb[:, 1]
    # world vertex: x = px + c vx - s vy, y = py + s vx + c vy
    C[:K, 0], C[:K, 1], C[:K, 2] = vx, -vy, 1.0
    C[K : 2 * K, 0], C[K : 2 * K, 1], C[K : 2 * K, 3] = vy, vx, 1.0
    # world normal: rotated body normal
    C[2 * K : 3 * K, 0], C[2 * K : 3 * K, 1] = nx, -ny
    C[3 * K : 4 * K, 0], C[3 * K : 4 * K, 1] = ny, nx
    # offset n_W . v_W = a + nx (c px + s py) + ny (c py - s px)
    C[4 * K : 5 * K, 4], C[4 * K : 5 * K, 5], C[4 * K : 5 * K, 6] = nx, ny, a
    C[5 * K, 0], C[5 * K, 1], C[5 * K, 2] = cb[0], -cb[1], 1.0
    C[5 * K + 1, 0], C[5 * K + 1, 1], C[5 * K + 1, 3] = cb[1], cb[0], 1.0
    C[5 * K + 2, 6] = rb
    C.setflags(write=False)
    return C


def pose_features(X_WB: ArrayLike) -> FloatArray:
    """Features (7, N) of poses X_WB (N, 3) that `pose_coefficients` matrices act on."""
    X = np.asarray(X_WB, dtype=float).reshape(-1, 3)
    F = np.empty((7, X.shape[0]))
    c, s = np.cos(X[:, 2], out=F[0]), np.sin(X[:, 2], out=F[1])
    px, py = X[:, 0], X[:, 1]
    F[2], F[3] = px, py
    np.multiply(c, px, out=F[4])
    F[4] += s * py
    np.multiply(c, py, out=F[5])
    F[5] -= s * px
    F[6] = 1.0
    return F


def batch_from_poses(polygon: ConvexPolygon, X_WB: ArrayLike) -> PolygonBatch:
    """PolygonBatch of `polygon` at poses X_WB (N, 3): one small matrix product, no per-pose
    normal recomputation (the body normals are rotated)."""
    return PolygonBatch(_matmul(pose_coefficients(polygon), pose_features(X_WB)), polygon.num_faces)


def edge_normals(P: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Outward unit edge normals n (N, K, 2) and support offsets c = n . v (N, K) of P."""
    b = batch_from_vertices(P)
    return b.n.transpose(2, 1, 0), b.c.T


def _sat_gap(A: PolygonBatch, B: PolygonBatch) -> FloatArray:
    """Largest separating-axis gap (P,) between A[p] and B[p]."""

    def side(S: PolygonBatch, T: PolygonBatch) -> FloatArray:
        # proj[j, k, p] = n_S[k, p] . v_T[j, p]; least over T's vertices, worst over S's faces.
        Sn, TV = S.n, T.V
        proj = Sn[0][None] * TV[0][:, None]
        proj += Sn[1][None] * TV[1][:, None]
        low = proj.min(axis=0)
        low -= S.c
        return low.max(axis=0)

    return np.maximum(side(A, B), side(B, A))


def _dist2_points_to_edges(Q: np.ndarray, S: np.ndarray) -> FloatArray:
    """Least squared distance (P,) from the vertices Q (2, Kq, P) to the edges of S (2, Ks, P)."""
    d = np.roll(S, -1, axis=1) - S  # (2, Ks, P)
    wx = Q[0][:, None] - S[0][None]  # (Kq, Ks, P)
    wy = Q[1][:, None] - S[1][None]
    dd = d[0] * d[0] + d[1] * d[1]
    dd = np.where(dd > 0.0, dd, 1.0)
    t = np.clip((wx * d[0] + wy * d[1]) / dd, 0.0, 1.0)
    rx, ry = wx - t * d[0], wy - t * d[1]
    r2 = rx * rx + ry * ry
    return r2.reshape(-1, r2.shape[-1]).min(axis=0)


def _distance(A: PolygonBatch, B: PolygonBatch) -> FloatArray:
    """Euclidean distance (P,) between disjoint A[p], B[p] (vertex-edge closest pairs)."""
    return np.sqrt(np.minimum(_dist2_points_to_edges(A.V, B.V), _dist2_points_to_edges(B.V, A.V)))


def polygon_distance_paired(A: ArrayLike, B: ArrayLike) -> FloatArray:
    """Euclidean distance (N,) between convex polygons A[i] and B[i] (0 if they intersect)."""
    a, b = batch_from_vertices(A), batch_from_vertices(B)
    if a.size != b.size:
        raise ValueError(f"paired polygons need equal N, got {a.size} and {b.size}")
    return np.where(_sat_gap(a, b) < 0.0, 0.0, _distance(a, b))


def polygon_penetration_paired(A: ArrayLike, B: ArrayLike) -> FloatArray:
    """(N,) penetration depth of convex polygons A[i] and B[i]: minus the largest
    separating-axis gap over the edge normals of both (> 0 iff they overlap; for touching
    polygons about 0, which lets a caller count contacts within a tolerance as touching)."""
    a, b = batch_from_vertices(A), batch_from_vertices(B)
    if a.size != b.size:
        raise ValueError(f"paired polygons need equal N, got {a.size} and {b.size}")
    return -_sat_gap(a, b)


def overlap_paired_batches(A: PolygonBatch, B: PolygonBatch, margin: float) -> np.ndarray:
    """(P,) bool: gap(A[p], B[p]) < margin - GEOMETRY_TOL (no bounding-circle filter)."""
    if A.size > _PAIR_BLOCK:
        blocks = (slice(s, s + _PAIR_BLOCK) for s in range(0, A.size, _PAIR_BLOCK))
        return np.concatenate([overlap_paired_batches(A.take(sl), B.take(sl), margin) for sl in blocks])
    thresh = margin - GEOMETRY_TOL
    gap = _sat_gap(A, B)
    hit = gap < thresh
    if thresh > 0.0:
        # The SAT bound may fall short of the true gap only when it is >= 0.
        unsure = np.flatnonzero(hit & (gap >= -GEOMETRY_TOL))
        if unsure.size:
            hit[unsure] = _distance(A.take(unsure), B.take(unsure)) < thresh
    return hit


def _near_pairs(
    A: PolygonBatch, B: PolygonBatch, margin: float, start: int, stop: int
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), i in [start, stop), whose bounding circles come within `margin`.

    |a - b|^2 < R_j^2  <=>  a.b - |a|^2 / 2 > (|b|^2 - R_j^2) / 2, so the whole (n, M) test is
    one small matrix product and one comparison.  R_j uses the largest radius in A[start:stop]
    (exact for a batch of one shape at many poses, conservative otherwise), widened by
    `_CIRCLE_SLACK` to absorb the rounding of the expansion.
    """
    ca = A.centre[:, start:stop]
    G = np.empty((3, ca.shape[1]))
    G[:2] = ca
    np.multiply(ca[0], ca[0], out=G[2])
    G[2] += ca[1] * ca[1]
    H, bb = B.prefilter_terms()
    reach = B.radius + (float(A.radius[start:stop].max()) + margin + _CIRCLE_SLACK)
    reach *= reach
    thresh = bb - reach
    thresh *= 0.5
    i, j = np.nonzero(_matmul(G.T, H) > thresh)
    if start:
        i += start
    return i, j


def overlap_pairwise_batches(A: PolygonBatch, B: PolygonBatch, margin: float) -> np.ndarray:
    """(N, M) bool: gap(A[i], B[j]) < margin - GEOMETRY_TOL, for every pair."""
    N, M = A.size, B.size
    out = np.zeros((N, M), dtype=bool)
    if N == 0 or M == 0:
        return out
    step = max(1, _PREFILTER_BLOCK // M)
    for s in range(0, N, step):
        i, j = _near_pairs(A, B, margin, s, s + step)
        if i.size:
            out[i, j] = overlap_paired_batches(A.take(i), B.take(j), margin)
    return out


def overlap_any(parts: Sequence[PolygonBatch], B: PolygonBatch, margin: float) -> np.ndarray:
    """(N,) bool: does row n of any of `parts` (batches of equal size N) overlap any of B?

    The near pairs of all parts go through one narrow phase when their vertex counts agree
    (robot footprint and a square object: both 4), which saves numpy call overhead.
    """
    N = parts[0].size
    hit = np.zeros(N, dtype=bool)
    if N == 0 or B.size == 0:
        return hit
    step = max(1, _PREFILTER_BLOCK // B.size)
    for s in range(0, N, step):
        groups: dict[int, list[tuple[np.ndarray, PolygonBatch, PolygonBatch]]] = {}
        for part in parts:
            i, j = _near_pairs(part, B, margin, s, s + step)
            if i.size:
                groups.setdefault(part.K, []).append((i, part.take(i), B.take(j)))
        for group in groups.values():
            if len(group) == 1:
                rows, a, b = group[0]
            else:
                rows = np.concatenate([g[0] for g in group])
                a = PolygonBatch.concat([g[1] for g in group])
                b = PolygonBatch.concat([g[2] for g in group])
            hit[rows[overlap_paired_batches(a, b, margin)]] = True
    return hit


def _check_margin(margin: float) -> float:
    margin = float(margin)
    if not (margin >= 0.0 and np.isfinite(margin)):
        raise ValueError(f"margin must be finite and >= 0, got {margin}")
    return margin


def polygons_overlap(A: ArrayLike, B: ArrayLike, margin: float = 0.0) -> np.ndarray:
    """(N, M) bool: does A[i] (N, Ka, 2) come closer than `margin` to B[j] (M, Kb, 2)?

    Exact up to `GEOMETRY_TOL` (see the module docstring); touching at margin 0 is not
    overlap.  Memory stays bounded for large batches (blocked prefilter and narrow phase).
    """
    margin = _check_margin(margin)
    return overlap_pairwise_batches(batch_from_vertices(A), batch_from_vertices(B), margin)


def polygons_overlap_paired(A: ArrayLike, B: ArrayLike, margin: float = 0.0) -> np.ndarray:
    """(N,) bool: does A[i] come closer than `margin` to B[i]?  Same semantics as
    `polygons_overlap`, for matched lists."""
    margin = _check_margin(margin)
    a, b = batch_from_vertices(A), batch_from_vertices(B)
    if a.size != b.size:
        raise ValueError(f"paired polygons need equal N, got {a.size} and {b.size}")
    return overlap_paired_batches(a, b, margin)


def polygons_inside_rect(P: ArrayLike, bounds: Sequence[float], margin: float = 0.0) -> np.ndarray:
    """(N,) bool: is every vertex of P[i] (N, K, 2) inside `bounds` = (xmin, ymin, xmax, ymax)
    shrunk by `margin`?

    Exact for convex polygons (the hull of the vertices is the polygon) and equivalent to
    "the polygon inflated by `margin` stays in the rectangle".  Touching the shrunk boundary
    counts as inside (tolerance `GEOMETRY_TOL`).
    """
    P = np.asarray(P, dtype=float)
    if P.ndim < 2 or P.shape[-1] != 2:
        raise ValueError(f"P must have shape (N, K, 2), got {P.shape}")
    lo, hi = rect_limits(bounds, _check_margin(margin))
    ok = np.all(P.min(axis=-2) >= lo[:, 0], axis=-1)
    ok &= np.all(P.max(axis=-2) <= hi[:, 0], axis=-1)
    return ok


def rect_limits(bounds: Sequence[float], margin: float) -> tuple[FloatArray, FloatArray]:
    """Lower and upper (x, y) limits (2, 1) of the shrunk rectangle, tolerance included."""
    xmin, ymin, xmax, ymax = (float(b) for b in bounds)
    lo = np.array([[xmin], [ymin]]) + (margin - GEOMETRY_TOL)
    hi = np.array([[xmax], [ymax]]) - (margin - GEOMETRY_TOL)
    return lo, hi


def pad_polygons(polygons: Sequence[ArrayLike]) -> FloatArray:
    """Stack polygons with different vertex counts into (M, Kmax, 2) by repeating the last
    vertex, which the collision functions treat as a harmless zero-length edge."""
    arrays = [np.asarray(p, dtype=float) for p in polygons]
    if not arrays:
        return np.zeros((0, 3, 2))
    k = max(a.shape[0] if a.ndim == 2 else 0 for a in arrays)
    out = np.empty((len(arrays), k, 2))
    for i, a in enumerate(arrays):
        if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 3:
            raise ValueError(f"polygon {i} must have shape (K, 2) with K >= 3, got {a.shape}")
        out[i, : a.shape[0]] = a
        out[i, a.shape[0] :] = a[-1]
    return out
