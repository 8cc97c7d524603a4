"""Planar rigid transforms SE(2), batched over leading axes.

Poses are float arrays `(..., 3)` = (x, y, theta), read in Drake's monogram notation:
`X_AB` is the pose of frame B measured in frame A, `p_BQ` is point Q expressed in frame B.
Every function broadcasts over leading axes so hot loops stay in numpy.  Input angles may be
unwrapped (integrators accumulate heading); outputs of `compose`/`inverse` are wrapped to
(-pi, pi].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi

FloatArray = NDArray[np.float64]


def wrap_angle(a: ArrayLike) -> FloatArray:
    """Wrap angles to (-pi, pi], so that equal headings compare equal after any number of turns."""
    a = np.asarray(a, dtype=float)
    r = np.pi - np.mod(np.pi - a, TWO_PI)
    # np.mod can round up to exactly 2*pi for tiny negative inputs, which would give -pi.
    return np.where(r <= -np.pi, r + TWO_PI, r)


def angle_distance(a: ArrayLike, b: ArrayLike, symmetry_period: ArrayLike = TWO_PI) -> FloatArray:
    """Smallest |a - b| modulo `symmetry_period` (a number, or one per element), in
    [0, period/2].

    With `symmetry_period = polygon.symmetry_period` this is the heading error to the nearest
    symmetric orientation of the object (a square goal is met in 4 headings).
    """
    period = np.asarray(symmetry_period, dtype=float)
    if not np.all(period > 0):
        raise ValueError(f"symmetry_period must be positive, got {symmetry_period}")
    d = np.mod(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), period)
    return np.minimum(d, period - d)


def unit_vector(theta: ArrayLike) -> FloatArray:
    """Heading direction u(theta) = (cos theta, sin theta), shape (..., 2)."""
    theta = np.asarray(theta, dtype=float)
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def rotate(theta: ArrayLike, v: ArrayLike) -> FloatArray:
    """Rotate vectors `v` (..., 2) by angles `theta` (...), broadcasting."""
    theta = np.asarray(theta, dtype=float)
    v = np.asarray(v, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def _check_pose(X: ArrayLike, name: str) -> FloatArray:
    X = np.asarray(X, dtype=float)
    if X.ndim == 0 or X.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3) = (x, y, theta), got {X.shape}")
    return X


def compose(X_AB: ArrayLike, X_BC: ArrayLike) -> FloatArray:
    """X_AC = X_AB * X_BC, broadcasting the leading axes of both arguments."""
    X_AB = _check_pose(X_AB, "X_AB")
    X_BC = _check_pose(X_BC, "X_BC")
    th = X_AB[..., 2]
    c, s = np.cos(th), np.sin(th)
    x = X_AB[..., 0] + c * X_BC[..., 0] - s * X_BC[..., 1]
    y = X_AB[..., 1] + s * X_BC[..., 0] + c * X_BC[..., 1]
    return np.stack([x, y, wrap_angle(th + X_BC[..., 2])], axis=-1)


def inverse(X_AB: ArrayLike) -> FloatArray:
    """X_BA = X_AB^-1."""
    X_AB = _check_pose(X_AB, "X_AB")
    th = X_AB[..., 2]
    c, s = np.cos(th), np.sin(th)
    x, y = X_AB[..., 0], X_AB[..., 1]
    return np.stack([-(c * x + s * y), s * x - c * y, wrap_angle(-th)], axis=-1)


def transform_points(X_WB: ArrayLike, p_BQ: ArrayLike) -> FloatArray:
    """p_WQ for body points `p_BQ` (K, 2) at poses `X_WB` (..., 3): shape (..., K, 2).

    `p_BQ` may also carry leading axes that broadcast against those of `X_WB`.
    """
    X_WB = _check_pose(X_WB, "X_WB")
    p_BQ = np.asarray(p_BQ, dtype=float)
    if p_BQ.ndim < 2 or p_BQ.shape[-1] != 2:
        raise ValueError(f"p_BQ must have shape (K, 2), got {p_BQ.shape}")
    th = X_WB[..., 2, None]
    c, s = np.cos(th), np.sin(th)
    qx, qy = p_BQ[..., 0], p_BQ[..., 1]
    out_x = X_WB[..., 0, None] + c * qx - s * qy
    out_y = X_WB[..., 1, None] + s * qx + c * qy
    return np.stack([out_x, out_y], axis=-1)


def pose_distance(X_A: ArrayLike, X_B: ArrayLike, symmetry_period: float = TWO_PI) -> tuple[FloatArray, FloatArray]:
    """(translation distance, heading distance modulo `symmetry_period`), for tests and goals."""
    X_A = _check_pose(X_A, "X_A")
    X_B = _check_pose(X_B, "X_B")
    d = np.hypot(X_A[..., 0] - X_B[..., 0], X_A[..., 1] - X_B[..., 1])
    return d, angle_distance(X_A[..., 2], X_B[..., 2], symmetry_period)
