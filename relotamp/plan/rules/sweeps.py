"""Rules sample by sample along an action: the robot footprint and the carried object
overlap no other object (collision) and stay inside the room (workspace).  Touching is not
overlapping: a penetration up to `CONTACT_TOL` counts as contact."""

from __future__ import annotations

import numpy as np

from relotamp.geometry.collision import pad_polygons, polygon_penetration_paired, polygons_inside_rect, polygons_overlap
from relotamp.geometry.se2 import transform_points
from relotamp.plan.violations import CONTACT_TOL, Violation, runs


def overlaps(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(N, M) bool: A[i] penetrates B[j] deeper than CONTACT_TOL.

    `polygons_overlap` (exact, batched) finds the intersecting pairs; only those few get the
    penetration depth, so contacts within the pose tolerances count as touching.
    """
    N, M = A.shape[0], B.shape[0]
    if N == 0 or M == 0:
        return np.zeros((N, M), dtype=bool)
    hit = polygons_overlap(A, B)
    i, j = np.nonzero(hit)
    if i.size:
        hit[i, j] = polygon_penetration_paired(A[i], B[j]) > CONTACT_TOL
    return hit


def sweep_violations(
    ai: int,
    P: np.ndarray,
    seg_of: np.ndarray,
    s_of: np.ndarray,
    footprint: np.ndarray,
    names: list[str],
    polys,
    state,
    carried: int | None,
    X_carried: np.ndarray | None,
    loose: tuple[float, float, float, float],
    room=None,
) -> list[Violation]:
    """Collision, workspace and obstacle violations of action `ai` (robot poses P), the
    other objects where `state` has them and the fixed pieces of `room` (a
    `relotamp.geometry.room.Room`); consecutive samples of one violation are one `Violation`."""
    from relotamp.plan.rules.fixed import fixed_violations

    others = [j for j in range(len(names)) if j != carried]
    B = pad_polygons([polys[j].at(state[j]) for j in others]) if others else np.zeros((0, 3, 2))
    parts = [("robot footprint", transform_points(P, footprint))]
    if X_carried is not None:
        parts.append((f"pushed object {names[carried]}", polys[carried].at(X_carried)))

    def place(k: int, n: int, rule: str, msg: str, objs: tuple[str, ...]) -> Violation:
        return Violation(
            rule,
            msg,
            action=ai,
            segment=int(seg_of[k]),
            s=float(s_of[k]),
            x=float(P[k, 0]),
            y=float(P[k, 1]),
            count=n,
            objects=objs,
        )

    out = []
    for label, V in parts:
        hit = overlaps(V, B)
        for col in np.flatnonzero(hit.any(axis=0)):
            other = names[others[col]]
            for k, n in runs(hit[:, col]):
                objs = (other,) if label == "robot footprint" else (names[carried], other)
                out.append(place(k, n, "collision", f"{label} overlaps object {other}", objs))
        inside = polygons_inside_rect(V, loose)
        for k, n in runs(~inside):
            objs = () if label == "robot footprint" else (names[carried],)
            out.append(place(k, n, "workspace", f"{label} leaves the workspace", objs))
        if room is not None and room.has_fixed:
            who = None if label == "robot footprint" else names[carried]
            out += fixed_violations(label, V, room.pieces, room.fixed_vertices, who, place)
    return out
