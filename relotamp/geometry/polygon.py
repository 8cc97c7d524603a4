"""Convex polygons in their body frame: the shape of objects and of the robot footprint."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from relotamp.geometry.se2 import TWO_PI, FloatArray, rotate, transform_points, wrap_angle

# Relative tolerances of the validation (scale-free: lengths relative to the polygon size,
# turning angles as sines).
_ZERO_EDGE_RTOL = 1e-12
_COLLINEAR_SIN_TOL = 1e-9
_ORIGIN_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class ConvexPolygon:
    """A strictly convex polygon, vertices (K, 2) counter-clockwise in the body frame B.

    The body origin is the object's reference point (its pose is the pose of B), so it is
    never moved silently; it must lie strictly inside the polygon.  Face k is the edge from
    vertex k to vertex k+1 (mod K).  Construction validates and canonicalises the vertices
    (clockwise input is reordered, keeping vertex 0 first), so every instance is valid.
    Instances are immutable (the vertex array is read-only) and compare by value.
    """

    vertices: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _validated_vertices(self.vertices))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_vertices(cls, vertices: ArrayLike) -> ConvexPolygon:
        """Validate `vertices` (K, 2) in the body frame; CW order is accepted and reordered.

        Raises ValueError for fewer than 3 vertices, non-finite values, coincident or
        collinear vertices, a non-convex or self-intersecting outline, or a body origin that
        is not strictly inside.
        """
        return cls(vertices)

    @classmethod
    def rectangle(cls, length_x: float, width_y: float) -> ConvexPolygon:
        """Axis-aligned rectangle centred at the origin; face 0 has outward normal +x."""
        if not (length_x > 0 and width_y > 0 and np.isfinite(length_x + width_y)):
            raise ValueError(f"rectangle sides must be positive, got {length_x}, {width_y}")
        hx, hy = 0.5 * length_x, 0.5 * width_y
        return cls(np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]]))

    @classmethod
    def square(cls, side: float) -> ConvexPolygon:
        """Axis-aligned square centred at the origin (the default 0.15 m block)."""
        return cls.rectangle(side, side)

    @classmethod
    def regular(cls, num_sides: int, side: float) -> ConvexPolygon:
        """Regular `num_sides`-gon of edge length `side`, centred; face 0 has normal +x.

        `regular(4, s)` equals `square(s)`, vertex for vertex.
        """
        if int(num_sides) != num_sides or num_sides < 3:
            raise ValueError(f"a regular polygon needs an integer num_sides >= 3, got {num_sides}")
        if not (side > 0 and np.isfinite(side)):
            raise ValueError(f"side must be positive, got {side}")
        n = int(num_sides)
        radius = side / (2.0 * np.sin(np.pi / n))
        ang = (2.0 * np.arange(n) - 1.0) * np.pi / n
        return cls(radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1))

    # ------------------------------------------------------------------ value semantics
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConvexPolygon):
            return NotImplemented
        return self.vertices.shape == other.vertices.shape and bool(np.array_equal(self.vertices, other.vertices))

    def __hash__(self) -> int:
        return hash(self.vertices.tobytes())

    def __repr__(self) -> str:
        return f"ConvexPolygon(vertices={np.array2string(self.vertices, separator=', ')})"

    def __getstate__(self) -> dict[str, Any]:  # drop cached properties when pickling
        return {"vertices": self.vertices}

    def __setstate__(self, state: dict[str, Any]) -> None:
        object.__setattr__(self, "vertices", _validated_vertices(state["vertices"]))

    # ------------------------------------------------------------------ properties
    @property
    def num_faces(self) -> int:
        """K, the number of faces (= vertices); each face is a candidate pushing face."""
        return int(self.vertices.shape[0])

    @cached_property
    def face_normals(self) -> FloatArray:
        """Outward unit normals (K, 2) of the faces, body frame."""
        e = np.roll(self.vertices, -1, axis=0) - self.vertices
        n = np.stack([e[:, 1], -e[:, 0]], axis=-1) / np.hypot(e[:, 0], e[:, 1])[:, None]
        return _readonly(n + 0.0)  # no signed zeros, so the angles land in (-pi, pi]

    @cached_property
    def face_normal_angles(self) -> FloatArray:
        """Angles (K,) of the outward normals in the body frame, in (-pi, pi]."""
        n = self.face_normals
        return _readonly(wrap_angle(np.arctan2(n[:, 1], n[:, 0])))

    @cached_property
    def face_midpoints(self) -> FloatArray:
        """Midpoints (K, 2) of the face segments, body frame."""
        return _readonly(0.5 * (self.vertices + np.roll(self.vertices, -1, axis=0)))

    @cached_property
    def apothems(self) -> FloatArray:
        """Distances (K,) from the body origin to each face line (all > 0)."""
        return _readonly(np.einsum("kd,kd->k", self.face_normals, self.vertices))

    @cached_property
    def contact_points(self) -> FloatArray:
        """Pushing contact points (K, 2): foot of the perpendicular from the origin to face k.

        `apothems[k] * face_normals[k]`; the push line through it passes through the
        reference point.  Equal to `face_midpoints` for regular polygons and rectangles
        (any polygon whose origin is equidistant from each face's two end vertices).
        """
        return _readonly(self.apothems[:, None] * self.face_normals)

    @cached_property
    def contact_on_face(self) -> np.ndarray:
        """(K,) bool: does `contact_points[k]` lie on face k's segment (end points included)?

        Always true for regular polygons, rectangles and any face whose angles at both ends
        seen from the origin are acute; false for some faces of lopsided polygons, where a
        bumper centred on the push line would miss the face.
        """
        v0, v1 = self.vertices, np.roll(self.vertices, -1, axis=0)
        e = v1 - v0
        t = np.einsum("kd,kd->k", self.contact_points - v0, e) / np.einsum("kd,kd->k", e, e)
        return _readonly((t >= -1e-12) & (t <= 1 + 1e-12))

    @cached_property
    def circumradius(self) -> float:
        """Largest distance from the body origin to a vertex (bounding-circle radius)."""
        return float(np.max(np.hypot(self.vertices[:, 0], self.vertices[:, 1])))

    @cached_property
    def bounding_circle(self) -> tuple[FloatArray, float]:
        """(centre (2,), radius) of a circle enclosing the polygon, centred at the vertex mean.

        Not the smallest one, but tight for the symmetric shapes used here; the collision
        checks use it to skip far pairs.
        """
        centre = _readonly(self.vertices.mean(axis=0))
        d = self.vertices - centre
        return centre, float(np.max(np.hypot(d[:, 0], d[:, 1])))

    @cached_property
    def area(self) -> float:
        """Area (shoelace formula), m^2."""
        return _signed_area(self.vertices)

    def symmetry_angles(self, tol: float = 1e-9) -> FloatArray:
        """Rotations about the body origin in [0, 2 pi) that map the polygon onto itself.

        Sorted, starting with 0.  4 for a square, 2 for a non-square rectangle, K for a
        regular K-gon, 1 for a generic polygon.  `tol` is relative to the circumradius.
        """
        v = self.vertices
        K = self.num_faces
        scale = tol * self.circumradius
        base = np.arctan2(v[0, 1], v[0, 0])
        angles = []
        for j in range(K):
            alpha = float(np.mod(np.arctan2(v[j, 1], v[j, 0]) - base, TWO_PI))
            rotated = rotate(alpha, v)
            err = np.hypot(*(rotated - np.roll(v, -j, axis=0)).T)
            if np.all(err <= scale):
                angles.append(0.0 if j == 0 else alpha)
        return np.array(sorted(angles))

    @cached_property
    def symmetry_period(self) -> float:
        """2 pi / number of symmetries: headings equal modulo this are the same placement."""
        return TWO_PI / len(self.symmetry_angles())

    def at(self, X_WB: ArrayLike) -> FloatArray:
        """World vertices (..., K, 2) of the polygon at poses X_WB (..., 3); stays CCW."""
        return transform_points(X_WB, self.vertices)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


#: validated vertex arrays by their input bytes: a task's objects mostly share a few shapes,
#: and the result is read-only, so instances may share it (bounded: cleared when full)
_VALIDATED: dict[tuple[tuple[int, ...], bytes], FloatArray] = {}
_VALIDATED_MAX = 4096


def _validated_vertices(vertices: ArrayLike) -> FloatArray:
    """Check convexity etc. and return a read-only CCW copy (vertex 0 kept first); the same
    input gives the same (shared, read-only) array."""
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"polygon vertices must be a numeric (K, 2) array: {exc}") from None
    key = (v.shape, v.tobytes())
    done = _VALIDATED.get(key)
    if done is None:
        done = _checked_vertices(v)
        if len(_VALIDATED) >= _VALIDATED_MAX:
            _VALIDATED.clear()
        _VALIDATED[key] = done
    return done


def _checked_vertices(v: np.ndarray) -> FloatArray:
    """`_validated_vertices` without the memo: raises ValueError naming what is wrong."""
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(f"polygon vertices must have shape (K, 2), got {v.shape}")
    K = v.shape[0]
    if K < 3:
        raise ValueError(f"a polygon needs at least 3 vertices, got {K}")
    if not np.all(np.isfinite(v)):
        raise ValueError("polygon vertices must be finite (found NaN or inf)")

    # Report indices in the caller's order even after reordering CW -> CCW.
    order = np.arange(K)
    scale = max(float(np.max(np.abs(v))), np.finfo(float).tiny)
    e = np.roll(v, -1, axis=0) - v
    length = np.hypot(e[:, 0], e[:, 1])
    short = np.flatnonzero(length <= _ZERO_EDGE_RTOL * scale)
    if short.size:
        i = int(short[0])
        raise ValueError(f"polygon vertices {i} and {(i + 1) % K} coincide (zero-length face): {v[i].tolist()}")
    if _signed_area(v) < 0:
        order = (-np.arange(K)) % K  # reverse, keeping vertex 0 first
        v = v[order]
        e = np.roll(v, -1, axis=0) - v
        length = np.hypot(e[:, 0], e[:, 1])

    # Sine of the turn at vertex i, between edge i-1 (into i) and edge i (out of i).
    e_in = np.roll(e, 1, axis=0)
    len_in = np.roll(length, 1)
    sin_turn = (e_in[:, 0] * e[:, 1] - e_in[:, 1] * e[:, 0]) / (len_in * length)
    flat = np.flatnonzero(np.abs(sin_turn) <= _COLLINEAR_SIN_TOL)
    if flat.size:
        i = int(order[flat[0]])
        raise ValueError(f"polygon vertex {i} is collinear with its neighbours (degenerate face); remove it")
    reflex = np.flatnonzero(sin_turn < 0)
    if reflex.size:
        i = int(order[reflex[0]])
        raise ValueError(f"polygon is not convex: reflex angle at vertex {i}")
    # All turns are left turns; a simple convex outline turns exactly once (2 pi) in total.
    turn = np.arctan2(sin_turn, np.einsum("kd,kd->k", e_in, e) / (len_in * length))
    windings = float(np.sum(turn)) / TWO_PI
    if windings > 1.5:
        raise ValueError(
            f"polygon outline is self-intersecting (winds {windings:.0f} times); list the vertices in boundary order"
        )

    n = np.stack([e[:, 1], -e[:, 0]], axis=-1) / length[:, None]
    apothem = np.einsum("kd,kd->k", n, v)
    outside = np.flatnonzero(apothem <= _ORIGIN_RTOL * scale)
    if outside.size:
        i = int(outside[0])
        # Face i of the reordered outline is face (-i - 1) mod K of a reversed input.
        k = i if order[1] == 1 else (-i - 1) % K
        raise ValueError(
            f"the body origin (0, 0) must lie strictly inside the polygon (it is on or "
            f"beyond face {k}); "
            "the origin is the object's reference point, so express the vertices relative "
            "to it (e.g. subtract the centroid)"
        )
    return _readonly(v)
