"""Turning primitive outputs into plan actions (the one place plan segments are built)."""

from __future__ import annotations

import numpy as np

from relotamp.interfaces import PathPiece, TransitResult, integrate_pieces
from relotamp.plan.model import Action, PathSegment, Piece
from relotamp.task.model import Pose2


def pose2(X: np.ndarray) -> Pose2:
    return Pose2(x=float(X[0]), y=float(X[1]), theta=float(X[2]))


def end_pose(start: np.ndarray, pieces: list[PathPiece]) -> np.ndarray:
    pose = np.asarray(start, dtype=float)
    for p in pieces:
        pose = integrate_pieces(pose, np.float64(p.curvature), np.float64(p.gear * p.length))
    return pose


def segment(
    primitive: str,
    start: np.ndarray,
    pieces: list[PathPiece],
    word: str | None = None,
    radius: float | None = None,
    segment_lengths: np.ndarray | None = None,
) -> PathSegment:
    return PathSegment(
        primitive=primitive,
        word=word,
        radius=radius,
        segment_lengths=None if segment_lengths is None else [float(v) for v in segment_lengths],
        start=pose2(start),
        pieces=[
            Piece(curvature=float(p.curvature), gear=int(p.gear), length=float(p.length))
            for p in pieces
            if p.length > 0
        ],
    )


def transit_action(start: np.ndarray, result: TransitResult, planner_name: str) -> Action:
    return Action(kind="transit", segments=[segment(planner_name, start, list(result.pieces))])


def push_action(
    kind: str,
    obj_name: str,
    face: int,
    segments: list[PathSegment],
    before: np.ndarray,
    after: np.ndarray,
    note: str = "",
) -> Action:
    return Action(
        kind=kind,
        object=obj_name,
        face=face,
        segments=segments,
        object_before=pose2(before),
        object_after=pose2(after),
        note=note,
    )
