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

import math

import numpy as np

#: (first turn, last turn) of each CSC word code
CSC_TURNS = {0: (1, 1), 1: (1, -1), 2: (-1, 1), 3: (-1, -1)}
TURNS_CSC = {v: k for k, v in CSC_TURNS.items()}
TWO_PI = 2.0 * math.pi
#: raw arc angles this close below 2π count as 0 (the primitive's WRAP_TOL)
WRAP_TOL = 1e-10
#: below this |V|^2 - 4 (normalised) an LSR / RSL straight is continued linearly in
#: |V|^2 - 4 instead of by the square root, whose gradient is infinite at tangency (the
#: optimiser keeps these words at |V|^2 - 4 >= 1e-4, so feasible points are exact)
P2_FLOOR = 2.5e-5


def flip(word: int, arc: int) -> int:
    """The CSC word with the turn direction of its first (arc = 0) or last (arc = 1) arc
    reversed (the neighbour across that arc's zero)."""
    t1, t3 = CSC_TURNS[word]
    return TURNS_CSC[(-t1, t3) if arc == 0 else (t1, -t3)]


def _wrap_pi(a: float) -> float:
    return a - TWO_PI * math.floor((a + math.pi) / TWO_PI)


def _on_branch(raw: float, ref: float | None) -> float:
    """The arc angle on the branch (ref − π, ref + π], or in [0, 2π) without a reference."""
    if ref is None:
        a = raw % TWO_PI
        return 0.0 if a > TWO_PI - WRAP_TOL else a
    return ref + _wrap_pi(raw - ref)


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
    Jacobians and gradients are None), for choosing a word.
    """
    r = radius
    t1, t3 = CSC_TURNS[word]
    ca, sa = math.cos(A[2]), math.sin(A[2])
    cb, sb = math.cos(B[2]), math.sin(B[2])
    # V = C_B - C_A (normalised), C = p / r + t n(θ)
    Vx = (B[0] - A[0]) / r + t3 * (-sb) - t1 * (-sa)
    Vy = (B[1] - A[1]) / r + t3 * cb - t1 * ca
    # dV/d(xa, ya, θa) and dV/d(xb, yb, θb): columns
    dVa = ((-1.0 / r, 0.0, t1 * ca), (0.0, -1.0 / r, t1 * sa))
    dVb = ((1.0 / r, 0.0, -t3 * cb), (0.0, 1.0 / r, -t3 * sb))
    S2 = Vx * Vx + Vy * Vy
    S2 = max(S2, 1e-24)
    phi = math.atan2(Vy, Vx)
    # dφ/dV = (−Vy, Vx) / S²
    gphi = (-Vy / S2, Vx / S2)
    zero = np.zeros(3)
    if t1 == t3:
        S = math.sqrt(S2)
        p = S
        gp = (Vx / S, Vy / S)
        psi = phi
        gpsi = gphi
        exist, dexA, dexB = 1.0, zero, zero
    else:
        p2 = S2 - 4.0
        if p2 >= P2_FLOOR:
            p = math.sqrt(p2)
            dp = 1.0 / p  # dp/dV = (dp/dp2) dp2/dV = V / p
        else:  # beyond the tangency: continued linearly in p2 (bounded gradients)
            root = math.sqrt(P2_FLOOR)
            p = root + (p2 - P2_FLOOR) / (2.0 * root)
            dp = 1.0 / root
        gp = (Vx * dp, Vy * dp)
        # ψ = φ + t1 atan2(2, p); d atan2(2, p)/dp = −2 / (p² + 4) = −2 / S²
        psi = phi + t1 * math.atan2(2.0, p)
        k = -2.0 * t1 / (p * p + 4.0)
        gpsi = (gphi[0] + k * gp[0], gphi[1] + k * gp[1])
        exist = p2
        if derivatives:
            dexA = np.array([2 * (Vx * dVa[0][i] + Vy * dVa[1][i]) for i in range(3)])
            dexB = np.array([2 * (Vx * dVb[0][i] + Vy * dVb[1][i]) for i in range(3)])
    ref1, ref3 = branch if branch is not None else (None, None)
    a1 = _on_branch(t1 * (psi - A[2]), ref1)
    a3 = _on_branch(t3 * (B[2] - psi), ref3)
    seg = np.array([r * a1, r * p, r * a3])
    if not derivatives:
        return seg, None, None, exist, None, None
    dA = np.empty((3, 3))
    dB = np.empty((3, 3))
    for i in range(3):
        dpsi_a = gpsi[0] * dVa[0][i] + gpsi[1] * dVa[1][i]
        dpsi_b = gpsi[0] * dVb[0][i] + gpsi[1] * dVb[1][i]
        dA[0, i] = r * t1 * (dpsi_a - (1.0 if i == 2 else 0.0))
        dB[0, i] = r * t1 * dpsi_b
        dA[1, i] = r * (gp[0] * dVa[0][i] + gp[1] * dVa[1][i])
        dB[1, i] = r * (gp[0] * dVb[0][i] + gp[1] * dVb[1][i])
        dA[2, i] = -r * t3 * dpsi_a
        dB[2, i] = r * t3 * ((1.0 if i == 2 else 0.0) - dpsi_b)
    return seg, dA, dB, exist, dexA, dexB


def best_csc(A: np.ndarray, B: np.ndarray, radius: float) -> tuple[int, float]:
    """The shortest CSC word from A to B and its length (ties: the lower code)."""
    best, length = 0, math.inf
    for w in range(4):
        seg, _, _, exist, _, _ = csc(A, B, radius, w, derivatives=False)
        total = float(seg.sum()) if exist >= 0.0 else math.inf
        if total < length - 1e-12:
            best, length = w, total
    return best, length
