"""Motion primitive interface: shortest push paths between robot poses (e.g. Dubins)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from relotamp.geometry.segments import PathPiece


@dataclass(frozen=True)
class PathBatch:
    """Shortest forward-only paths for N pose pairs.

    `length` (N,) metres (inf where no path exists); `word` (N,) integer word codes of the
    primitive (see `MotionPrimitive.word_names`); `segments` (N, 3) segment lengths in metres.
    """

    length: np.ndarray
    word: np.ndarray
    segments: np.ndarray


class MotionPrimitive(ABC):
    """Forward-only bounded-curvature paths, batched over pose pairs.

    Contract: poses are arrays `(..., 3)` of (x, y, theta) in metres and radians in the
    workspace frame; `radius` is the minimum turning radius in metres (> 0).  Methods never
    raise for geometric degeneracy (coincident poses, tangencies): they return a valid,
    possibly zero-length path.  They raise `ValueError` for malformed arrays or a
    non-positive radius.
    """

    #: Names of the word codes, indexed by code (e.g. ("LSL", "LSR", ...)).
    word_names: tuple[str, ...] = ()

    @abstractmethod
    def shortest(self, X_WA: np.ndarray, X_WB: np.ndarray, radius: float) -> PathBatch:
        """Shortest path from every pose in `X_WA` (N, 3) to the matching pose in `X_WB`."""

    @abstractmethod
    def word_length(
        self, X_WA: np.ndarray, X_WB: np.ndarray, word: int, radius: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Length of one fixed word for N pairs: `(length (N,), segments (N, 3))`.

        Length is inf where the word does not exist for that pair.
        """

    @abstractmethod
    def word_length_gradient(
        self, X_WA: np.ndarray, X_WB: np.ndarray, word: int, radius: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fixed-word length and its analytic gradient: `(length (N,), dL/dX_WA (N, 3),
        dL/dX_WB (N, 3))`.  Gradients are NaN where the word does not exist."""

    @abstractmethod
    def pieces(self, word: int, segments: np.ndarray, radius: float) -> list[PathPiece]:
        """The constant-curvature pieces (all forward) of one path."""

    @abstractmethod
    def sample_batch(
        self,
        X_WA: np.ndarray,
        word: np.ndarray,
        segments: np.ndarray,
        radius: float,
        spacing: float,
    ) -> np.ndarray:
        """Poses along N paths: `(N, S, 3)`, S shared by the batch so that every path is
        sampled at uniform arc length with step <= `spacing`, first and last pose included."""
