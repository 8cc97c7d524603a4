"""CSC Dubins words segment by segment, on a continuous branch, with analytic gradients.

Why not only `MotionPrimitive.word_length_gradient`?  It gives the *wrapped* total length of
a word: each arc angle is taken mod 2π, so the length jumps by 2πρ where an arc passes
through zero.  Every BOSS seed sits exactly there (its pushes are S, S C or C S, i.e. arcs of
length zero), and so do most optima (a straight push into the goal).  A local solve needs
the three segments separately, with each arc angle followed continuously through zero (a
"signed" arc), so that the program can hold a word, keep its arcs non-negative as
constraints (arc >= 0), and switch the turn direction of an arc whose constraint is active
with a positive multiplier.  This module evaluates exactly that for the four CSC words; it
agrees with the primitive's `word_length` / `word_length_gradient` wherever the arcs lie in
(0, 2π) (tested).  CCC words are left to the exact check: the optimiser moves o_pre within
the CSC family, as the paper's analysis does (§IV-D), and the shortest path at the result,
whatever its word, is what gets checked and costed.

Conventions (those of `relotamp_dubins`): word codes LSL = 0, LSR = 1, RSL = 2, RSR = 3;
turning circles of a pose p = (x, y, θ) at radius r have centres (x, y)/r + t n(θ),
n(θ) = (−sin θ, cos θ), t = +1 left / −1 right.
"""

from __future__ import annotations

import numpy as np

from relotamp_drake_prerelocation import kernel
from relotamp_drake_prerelocation.kernel import csc_into

#: (first turn, last turn) of each CSC word code
CSC_TURNS = {w: (int(t1), int(t3)) for w, (t1, t3) in enumerate(kernel.CSC_TURN_TABLE)}
TURNS_CSC = {v: k for k, v in CSC_TURNS.items()}


def flip(word: int, arc: int) -> int:
    """The CSC word with the turn direction of its first (arc = 0) or last (arc = 1) arc
    reversed (the neighbour across that arc's zero)."""
    t1, t3 = CSC_TURNS[word]
    return TURNS_CSC[(-t1, t3) if arc == 0 else (t1, -t3)]


def csc(
    A: np.ndarray,
    B: np.ndarray,
    radius: float,
    word: int,
    branch: tuple[float, float] | None = None,
    derivatives: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """One CSC word from pose A to pose B.

    Returns `(seg (3,), dseg_dA (3, 3), dseg_dB (3, 3), exist, dexist_dA (3,), dexist_dB (3,))`:
    the segment lengths in metres (arcs signed on `branch`, which holds reference arc
    angles in radians; None = [0, 2π)), their Jacobians w.r.t. (x, y, θ) of both poses, and
    the existence margin `exist` (|V|^2 − 4 for LSR / RSL, which must be >= 0; 1 for the
    others) with its gradients.  `derivatives=False`: the lengths and margin only (the
    Jacobians and gradients are None), for choosing a word.  (The arithmetic is
    `kernel.csc_into`, shared with the compiled program evaluation.)
    """
    t1, t3 = CSC_TURNS[word]
    seg, dA, dB = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    dexA, dexB = np.empty(3), np.empty(3)
    ref1, ref3 = (0.0, 0.0) if branch is None else (float(branch[0]), float(branch[1]))
    exist = csc_into(
        np.asarray(A, dtype=float),
        np.asarray(B, dtype=float),
        float(radius),
        float(t1),
        float(t3),
        branch is not None,
        ref1,
        ref3,
        seg,
        dA,
        dB,
        dexA,
        dexB,
    )
    if not derivatives:
        return seg, None, None, exist, None, None
    return seg, dA, dB, exist, dexA, dexB


def best_csc(A: np.ndarray, B: np.ndarray, radius: float) -> tuple[int, float]:
    """The shortest CSC word from A to B and its length (ties: the lower code)."""
    word, length = kernel.best_csc(np.asarray(A, dtype=float), np.asarray(B, dtype=float), float(radius))
    return int(word), float(length)
