"""The one path representation shared by every primitive, planner, verifier and executor.

A robot path is a chain of constant-curvature pieces.  Each piece is `(curvature, gear,
length)`: the car drives `length` metres (>= 0) in `gear` (+1 forward, -1 reverse) with its
steering held so that the heading changes by `curvature` rad per metre of *signed*
displacement (`dtheta = curvature * gear * ds`).  Dubins words, Reeds-Shepp words and
Hybrid A* motion primitives all reduce to this, so the verifier can re-integrate any plan
without knowing which component produced it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class PathPiece:
    """A constant-curvature piece: curvature (1/m, left positive), gear (+1/-1), length (m)."""

    curvature: float
    gear: int
    length: float


def integrate_pieces(start: np.ndarray, curvature: np.ndarray, signed_length: np.ndarray) -> np.ndarray:
    """Exact end poses of constant-curvature motion, batched.

    `start` (..., 3), `curvature` (...), `signed_length` (...) = gear * length.  Uses the
    closed form for arcs and a series-safe form near zero curvature, so straight pieces are
    exact too.
    """
    x, y, th = start[..., 0], start[..., 1], start[..., 2]
    u = np.asarray(signed_length, dtype=float)
    k = np.asarray(curvature, dtype=float)
    dth = k * u
    small = np.abs(dth) < 1e-9
    safe_k = np.where(small, 1.0, k)
    # sin(a+d)-sin(a) = 2 cos(a+d/2) sin(d/2); chord form keeps precision for small d.
    half = 0.5 * dth
    chord = np.where(small, u, 2.0 * np.sin(half) / safe_k)
    mid = th + half
    out = np.empty(np.broadcast(x, u).shape + (3,))
    out[..., 0] = x + chord * np.cos(mid)
    out[..., 1] = y + chord * np.sin(mid)
    out[..., 2] = th + dth
    return out


def sample_pieces(start: np.ndarray, pieces: list[PathPiece], spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Poses along a piece chain at most `spacing` metres of travel apart.

    Returns `(poses (S, 3), s (S,))` where `s` is the cumulative travelled length.  Every
    piece's first and last pose is included, so joins and the final pose are never skipped.
    """
    if spacing <= 0:
        raise ValueError("spacing must be positive")
    poses = [np.asarray(start, dtype=float).reshape(1, 3)]
    s_all = [np.zeros(1)]
    pose = poses[0][0]
    s0 = 0.0
    for piece in pieces:
        if piece.length <= 0:
            continue
        n = max(1, int(np.ceil(piece.length / spacing - 1e-12)))
        t = np.linspace(0.0, piece.length, n + 1)[1:]
        pts = integrate_pieces(pose[None, :], np.full(n, piece.curvature), piece.gear * t)
        poses.append(pts)
        s_all.append(s0 + t)
        pose = pts[-1]
        s0 += piece.length
    return np.concatenate(poses), np.concatenate(s_all)
