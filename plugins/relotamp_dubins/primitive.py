"""Shortest forward Dubins paths, batched over pose pairs with numpy.

Formulation
-----------
Everything is computed in units of the turning radius ``r``: with ``u = (x_B - x_A) / r``
and ``v = (y_B - y_A) / r`` the turning circles of a pose ``(x, y, theta)`` have centres
``(x, y) / r + (-sin theta, cos theta)`` (left) and ``(x, y) / r + (sin theta, -cos theta)``
(right).  Every word is written in terms of the vector ``V`` between the two circle centres
it connects, in the world frame:

* LSL / RSR (``V`` = centre of B's circle minus centre of A's circle, same turn
  direction):  straight length ``|V|``, straight heading ``psi = atan2(V)``.
* LSR / RSL (opposite turn directions): straight length ``p = sqrt(|V|^2 - 4)``, heading
  ``psi = atan2(V) +- atan2(2, p)`` (exists iff ``|V| >= 2``).
* RLR / LRL (same ``V`` as RSR / LSL): middle arc ``p = 2 pi - acos(1 - |V|^2 / 8)``
  (exists iff ``0 < |V| <= 4``).

The arc angles are the heading differences between the end poses and ``psi`` taken mod
2 pi.  This is the classical normalised formulation (``d``, ``alpha``, ``beta``, see Shkel &
Lumelsky 2001 and OMPL's ``DubinsStateSpace``) rotated back into the world frame, so it
gives exactly the same words, segment lengths and lengths, but needs no ``atan2`` for the
baseline direction and shares ``V`` and ``atan2(V)`` between RSR/RLR and LSL/LRL.

Numerical tolerances
--------------------
* Arc angles within ``WRAP_TOL`` (1e-10 rad) below 2 pi are snapped to 0 (and tiny
  negative remainders are clamped to 0), so tangent configurations that are exact in
  theory never gain a spurious full loop.
* ``|V| < CENTRE_TOL`` for LSL/RSR (coincident turning circles) takes ``psi`` equal to the
  start heading, i.e. the path is a pure turn (length 0 for coincident poses).
* For LSR/RSL, ``p^2 < TANGENCY_TOL`` is snapped to ``p = 0`` (the length is stationary in
  ``p`` there, so the length error is O(p^3)) and the word exists for
  ``p^2 >= -TANGENCY_TOL``.  CCC words exist for ``1 - |V|^2/8 >= -1 - TANGENCY_TOL``; the
  ``acos`` argument is clipped to [-1, 1].

The end pose of every returned path reproduces the target pose to ~1e-10 r at worst
(at the snap boundaries), normally to rounding error.
"""

from __future__ import annotations

import operator

import numpy as np

from relotamp.geometry.segments import PathPiece, integrate_pieces
from relotamp.interfaces.motion_primitive import MotionPrimitive, PathBatch

__all__ = ["DubinsPrimitive", "WORD_NAMES", "WORD_TURNS"]

#: Word names, indexed by word code.
WORD_NAMES: tuple[str, ...] = ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")
LSL, LSR, RSL, RSR, RLR, LRL = range(6)

#: Turn sign (+1 left, 0 straight, -1 right) of each segment of each word, shape (6, 3).
WORD_TURNS = np.array([[1, 0, 1], [1, 0, -1], [-1, 0, 1], [-1, 0, -1], [-1, 1, -1], [1, -1, 1]], dtype=float)
WORD_TURNS.setflags(write=False)

TWO_PI = 2.0 * np.pi
_INV_TWO_PI = 1.0 / TWO_PI
WRAP_TOL = 1e-10
CENTRE_TOL = 1e-10
TANGENCY_TOL = 1e-10

#: Pairs processed per block in `shortest` (keeps temporaries in cache).
_BLOCK = 8192


# --------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------


def _check_radius(radius) -> float:
    try:
        r = float(radius)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"radius must be a positive number, got {radius!r}") from exc
    if not np.isfinite(r) or r <= 0.0:
        raise ValueError(f"radius must be a positive finite number, got {radius!r}")
    return r


def _as_poses(X, name: str) -> np.ndarray:
    try:
        A = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of poses (x, y, theta)") from exc
    if A.ndim == 1:
        A = A.reshape(1, -1)
    if A.ndim != 2 or A.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {np.shape(X)}")
    if not np.isfinite(A).all():
        raise ValueError(f"{name} contains non-finite values")
    return A


def _as_pairs(X_WA, X_WB) -> tuple[np.ndarray, np.ndarray]:
    A = _as_poses(X_WA, "X_WA")
    B = _as_poses(X_WB, "X_WB")
    if A.shape[0] != B.shape[0]:
        if A.shape[0] == 1:
            A = np.broadcast_to(A, B.shape)
        elif B.shape[0] == 1:
            B = np.broadcast_to(B, A.shape)
        else:
            raise ValueError(f"X_WA and X_WB hold different numbers of poses ({A.shape[0]} vs {B.shape[0]})")
    return A, B


#: Largest |coordinate| / radius accepted (squares of larger values overflow float64).
_MAX_SCALE = 1e150


def _check_scale(A: np.ndarray, B: np.ndarray, r: float) -> None:
    if not A.size:
        return
    limit = _MAX_SCALE * r
    if np.abs(A).max() <= limit and np.abs(B).max() <= limit:  # fast path (all columns)
        return
    if max(np.abs(A[:, :2]).max(), np.abs(B[:, :2]).max()) > limit:
        raise ValueError("pose coordinates are too large relative to the radius (overflow)")


def _check_word(word) -> int:
    if isinstance(word, str):
        try:
            return WORD_NAMES.index(word.upper())
        except ValueError:
            raise ValueError(f"unknown Dubins word {word!r}; expected one of {WORD_NAMES}") from None
    try:
        w = operator.index(word)
    except TypeError:
        raise ValueError(f"word must be an int code 0..5 or a name, got {word!r}") from None
    if not 0 <= w < len(WORD_NAMES):
        raise ValueError(f"word code must be in 0..{len(WORD_NAMES) - 1}, got {w}")
    return w


# --------------------------------------------------------------------------------------
# kernels (normalised units: lengths in radii, angles in radians)
# --------------------------------------------------------------------------------------


def _mod2pi(x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """x mod 2 pi in [-WRAP_TOL, 2 pi - WRAP_TOL): values just below 2 pi map to ~0.

    The tiny negative results are clamped by the callers on the final segments.  `x` may be
    overwritten when `out` is `x`.
    """
    k = x + WRAP_TOL
    k *= _INV_TWO_PI
    np.floor(k, out=k)
    k *= TWO_PI
    return np.subtract(x, k, out=out)


def _trig(A: np.ndarray, B: np.ndarray, r: float):
    u = B[:, 0] - A[:, 0]
    u /= r
    v = B[:, 1] - A[:, 1]
    v /= r
    thA = A[:, 2]
    thB = B[:, 2]
    return (u, v, thA, thB, *_cos_sin(thA), *_cos_sin(thB))


def _cos_sin(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin through the half-angle tangent: one `tan` instead of `cos` + `sin`
    (about 5x faster in numpy, same accuracy: |tan(theta / 2)| <= ~1.6e16, no overflow)."""
    h = np.multiply(theta, 0.5)
    np.tan(h, out=h)
    h2 = h * h
    den = h2 + 1.0
    np.divide(1.0, den, out=den)
    c = np.subtract(1.0, h2, out=h2)
    c *= den
    h *= 2.0
    h *= den
    return c, h


def _centre_vectors(u, v, cA, sA, cB, sB):
    """V for same-direction (L->L, R->R) and opposite-direction (L->R, R->L) circle pairs."""
    dS = sB - sA
    dC = cB - cA
    pS = sB + sA
    pC = cB + cA
    return (
        (u - dS, v + dC),  # LL: LSL, LRL
        (u + dS, v - dC),  # RR: RSR, RLR
        (u + pS, v - pC),  # LR: LSR
        (u - pS, v + pC),  # RL: RSL
    )


def _same_direction(Vx, Vy, thA, thB, left: bool):
    """Shared part of CSC (LSL/RSR) and CCC (LRL/RLR): |V|^2, |V|, raw angle differences.

    Returns `(S2, S, a, b)` with `a`, `b` the raw (not yet wrapped) first and last arc angles
    of the CSC word; the CCC word adds half its middle arc to both.
    """
    S2 = Vx * Vx
    S2 += Vy * Vy
    S = np.sqrt(S2)
    psi = np.arctan2(Vy, Vx)
    degenerate = S < CENTRE_TOL
    if degenerate.any():
        psi = np.where(degenerate, thA, psi)
    if left:
        a = psi - thA
        b = thB - psi
    else:
        a = thA - psi
        b = psi - thB
    return S2, S, a, b


def _ccc_middle(S2):
    """Middle arc of RLR/LRL from |V|^2, and existence mask."""
    c = S2 * -0.125
    c += 1.0
    exists = (c >= -1.0 - TANGENCY_TOL) & (c < 1.0)
    np.clip(c, -1.0, 1.0, out=c)
    pm = np.arccos(c)
    np.subtract(TWO_PI, pm, out=pm)
    return pm, exists, c


def _opposite_direction(Vx, Vy, thA, thB, left: bool):
    """LSR (left=True) / RSL: returns `(t, p, q, exists, D2)` with t, q raw (not wrapped)."""
    D2 = Vx * Vx
    D2 += Vy * Vy
    p2 = D2 - 4.0
    exists = p2 >= -TANGENCY_TOL
    p2[p2 < TANGENCY_TOL] = 0.0
    p = np.sqrt(p2, out=p2)
    # Rotate V by +-atan2(2, p): (p Vx -+ 2 Vy, p Vy +- 2 Vx) / |V|.
    if left:
        psi = np.arctan2(p * Vy + 2.0 * Vx, p * Vx - 2.0 * Vy)
        t = psi - thA
        q = psi - thB
    else:
        psi = np.arctan2(p * Vy - 2.0 * Vx, p * Vx + 2.0 * Vy)
        t = thA - psi
        q = thB - psi
    return t, p, q, exists, D2


def _word_normalised(word: int, A: np.ndarray, B: np.ndarray, r: float):
    """One word for all pairs: normalised (t, p, q) wrapped, existence, and gradient helpers."""
    u, v, thA, thB, cA, sA, cB, sB = _trig(A, B, r)
    LL, RR, LR, RL = _centre_vectors(u, v, cA, sA, cB, sB)
    left = word in (LSL, LSR, LRL)
    aux = {"cA": cA, "sA": sA, "cB": cB, "sB": sB, "left": left}
    if word in (LSL, RSR, LRL, RLR):
        Vx, Vy = LL if word in (LSL, LRL) else RR
        S2, S, a, b = _same_direction(Vx, Vy, thA, thB, left)
        if word in (LSL, RSR):
            t, p, q = a, S, b
            exists = np.ones(u.shape, dtype=bool)
        else:
            p, exists, c = _ccc_middle(S2)
            half = 0.5 * p
            t = a + half
            q = b + half
            aux["c"] = c
        aux["S"] = S
    else:
        Vx, Vy = LR if word == LSR else RL
        t, p, q, exists, D2 = _opposite_direction(Vx, Vy, thA, thB, left)
        aux["D2"] = D2
    aux["Vx"], aux["Vy"] = Vx, Vy
    _mod2pi(t, out=t)
    _mod2pi(q, out=q)
    seg = np.stack([t, p, q], axis=1)
    np.maximum(seg, 0.0, out=seg)
    return seg, exists, aux


def _shortest_block(A: np.ndarray, B: np.ndarray, r: float, seg6: np.ndarray, tot: np.ndarray):
    """All six words for one block; fills seg6 (6, 3, n) and tot (6, n) (normalised)."""
    u, v, thA, thB, cA, sA, cB, sB = _trig(A, B, r)
    LL, RR, LR, RL = _centre_vectors(u, v, cA, sA, cB, sB)

    for Vx_Vy, csc, ccc, left in ((LL, LSL, LRL, True), (RR, RSR, RLR, False)):
        S2, S, a, b = _same_direction(Vx_Vy[0], Vx_Vy[1], thA, thB, left)
        pm, exists, _ = _ccc_middle(S2)
        half = 0.5 * pm
        # CCC first (needs a, b before they are wrapped in place).
        _mod2pi(a + half, out=seg6[ccc, 0])
        seg6[ccc, 1] = pm
        _mod2pi(b + half, out=seg6[ccc, 2])
        np.add(seg6[ccc, 0], pm, out=tot[ccc])
        tot[ccc] += seg6[ccc, 2]
        tot[ccc][~exists] = np.inf
        # CSC
        _mod2pi(a, out=seg6[csc, 0])
        seg6[csc, 1] = S
        _mod2pi(b, out=seg6[csc, 2])
        np.add(seg6[csc, 0], S, out=tot[csc])
        tot[csc] += seg6[csc, 2]

    for Vx_Vy, w, left in ((LR, LSR, True), (RL, RSL, False)):
        t, p, q, exists, _ = _opposite_direction(Vx_Vy[0], Vx_Vy[1], thA, thB, left)
        _mod2pi(t, out=seg6[w, 0])
        seg6[w, 1] = p
        _mod2pi(q, out=seg6[w, 2])
        np.add(seg6[w, 0], p, out=tot[w])
        tot[w] += seg6[w, 2]
        tot[w][~exists] = np.inf


# --------------------------------------------------------------------------------------
# the primitive
# --------------------------------------------------------------------------------------


class DubinsPrimitive(MotionPrimitive):
    """Shortest forward-only Dubins paths (LSL, LSR, RSL, RSR, RLR, LRL), batched numpy.

    All methods accept pose arrays of shape (N, 3) or single poses (3,); a single pose is
    broadcast against the other argument (two single poses give N = 1).  Word codes index
    `word_names`.  Segment lengths are returned in metres.
    """

    word_names: tuple[str, ...] = WORD_NAMES

    # ---------------------------------------------------------------- shortest paths
    def shortest(self, X_WA: np.ndarray, X_WB: np.ndarray, radius: float) -> PathBatch:
        """Shortest Dubins path for every pair: all six words evaluated, minimum taken.

        Ties are broken towards the lower word code.  Never NaN for finite input.
        """
        r = _check_radius(radius)
        A, B = _as_pairs(X_WA, X_WB)
        _check_scale(A, B, r)
        n = A.shape[0]
        length = np.empty(n)
        word = np.empty(n, dtype=np.int64)
        segments = np.empty((n, 3))
        cols = np.arange(min(n, _BLOCK))
        for i0 in range(0, n, _BLOCK):
            i1 = min(i0 + _BLOCK, n)
            m = i1 - i0
            seg6 = np.empty((6, 3, m))
            tot = np.empty((6, m))
            _shortest_block(A[i0:i1], B[i0:i1], r, seg6, tot)
            w = tot.argmin(axis=0)
            word[i0:i1] = w
            # gather the chosen word's segments: flat index w * 3m + k * m + i
            idx = w * (3 * m)
            idx += cols[:m]
            flat = seg6.reshape(-1)
            out = segments[i0:i1]
            for k in range(3):
                out[:, k] = flat.take(idx)
                idx += m
        np.maximum(segments, 0.0, out=segments)
        segments *= r
        np.add(segments[:, 0], segments[:, 1], out=length)
        length += segments[:, 2]
        return PathBatch(length=length, word=word, segments=segments)

    # ---------------------------------------------------------------- fixed words
    def word_length(
        self, X_WA: np.ndarray, X_WB: np.ndarray, word: int, radius: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Length (N,) and segments (N, 3) in metres of one word; inf where it does not exist."""
        r = _check_radius(radius)
        w = _check_word(word)
        A, B = _as_pairs(X_WA, X_WB)
        _check_scale(A, B, r)
        seg, exists, _ = _word_normalised(w, A, B, r)
        seg *= r
        seg[~exists] = np.inf
        return seg.sum(axis=1), seg

    def word_length_gradient(
        self, X_WA: np.ndarray, X_WB: np.ndarray, word: int, radius: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fixed-word length and its analytic gradient w.r.t. both poses.

        Returns `(length (N,), dL/dX_WA (N, 3), dL/dX_WB (N, 3))`, derivatives w.r.t.
        (x, y, theta).  Closed form (chain rule through the circle-centre vector V):

        * LSL/RSR: L/r = |V| + s (theta_B - theta_A) + 2 pi k, s = +1 (L) / -1 (R), so
          dL/dV = V / |V|.
        * LSR/RSL: L/r = p + s (2 psi - theta_A - theta_B) + 2 pi k, which gives
          dL/dV = (p V + 2 s perp(V)) / |V|^2 with perp(V) = (-V_y, V_x); finite at
          tangency (p = 0).
        * LRL/RLR: L/r = s (theta_B - theta_A) + 2 p_mid + 2 pi k, p_mid = 2 pi - acos(c),
          c = 1 - |V|^2/8, so dL/dV = -V / (2 sqrt(1 - c^2)).

        V depends on the positions through (x_B - x_A, y_B - y_A) / r and on the headings
        through the circle-centre offsets, which closes the chain rule.

        The arc angles are taken mod 2 pi: the gradient is that of the smooth branch the
        pair is on and is valid away from the wrap points (an arc angle at 0 / 2 pi), where
        the fixed-word length jumps by 2 pi r.  Gradients are NaN where the word does not
        exist and where the length is not differentiable (coincident turning circles for
        LSL/RSR, the CCC tangency |V| = 4).
        """
        r = _check_radius(radius)
        w = _check_word(word)
        A, B = _as_pairs(X_WA, X_WB)
        _check_scale(A, B, r)
        seg, exists, aux = _word_normalised(w, A, B, r)
        seg *= r
        length = seg.sum(axis=1)
        length[~exists] = np.inf
        Vx, Vy = aux["Vx"], aux["Vy"]
        cA, sA, cB, sB = aux["cA"], aux["sA"], aux["cB"], aux["sB"]
        s = 1.0 if aux["left"] else -1.0
        valid = exists.copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            if w in (LSL, RSR):
                S = aux["S"]
                valid &= S >= CENTRE_TOL
                gx = Vx / S
                gy = Vy / S
                same = True
            elif w in (LRL, RLR):
                den = np.sqrt(1.0 - aux["c"] ** 2)
                valid &= den > 0.0
                gx = -0.5 * Vx / den
                gy = -0.5 * Vy / den
                same = True
            else:
                D2 = aux["D2"]
                p = seg[:, 1] / r
                gx = (p * Vx - 2.0 * s * Vy) / D2
                gy = (p * Vy + 2.0 * s * Vx) / D2
                same = False
            # dV/dtheta_A = s (cos, sin)(theta_A) for every word; dV/dtheta_B is
            # -s (cos, sin)(theta_B) for same-direction pairs and +s (...) for opposite.
            dthA = s * (gx * cA + gy * sA - 1.0)
            dthB = gx * cB + gy * sB - 1.0
            dthB *= -s if same else s
        dA = np.stack([-gx, -gy, r * dthA], axis=1)
        dB = np.stack([gx, gy, r * dthB], axis=1)
        dA[~valid] = np.nan
        dB[~valid] = np.nan
        return length, dA, dB

    # ---------------------------------------------------------------- path geometry
    def pieces(self, word: int, segments: np.ndarray, radius: float) -> list[PathPiece]:
        """The three forward pieces of one path (zero-length pieces are kept, so the list
        always matches the word letter by letter)."""
        r = _check_radius(radius)
        w = _check_word(word)
        seg = np.asarray(segments, dtype=float).reshape(-1)
        if seg.shape != (3,):
            raise ValueError(f"segments must have 3 entries, got shape {np.shape(segments)}")
        if not np.isfinite(seg).all() or (seg < 0.0).any():
            raise ValueError("segments must be finite and non-negative")
        return [PathPiece(curvature=float(WORD_TURNS[w, k]) / r, gear=1, length=float(seg[k])) for k in range(3)]

    def sample_batch(
        self,
        X_WA: np.ndarray,
        word: np.ndarray,
        segments: np.ndarray,
        radius: float,
        spacing: float,
    ) -> np.ndarray:
        """Poses along N paths, `(N, S, 3)`, at S = max(2, ceil(max_len / spacing) + 1)
        uniform arc-length stations per path (step L_i / (S - 1) <= spacing).

        The first pose is the start pose exactly, the last is the path's end pose.  Headings
        are continuous along each path (not wrapped).
        """
        r = _check_radius(radius)
        try:
            h = float(spacing)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"spacing must be a positive number, got {spacing!r}") from exc
        if not np.isfinite(h) or h <= 0.0:
            raise ValueError(f"spacing must be a positive finite number, got {spacing!r}")
        A = _as_poses(X_WA, "X_WA")
        n = A.shape[0]
        w = np.asarray(word)
        if w.ndim == 0:
            w = w.reshape(1)
        if w.shape != (n,) or not (np.issubdtype(w.dtype, np.integer) or (w.size == 0 and w.dtype == float)):
            raise ValueError(f"word must be an integer array of shape ({n},), got {w.shape}")
        w = w.astype(np.intp)
        if ((w < 0) | (w >= len(WORD_NAMES))).any():
            raise ValueError("word codes must be in 0..5")
        seg = np.asarray(segments, dtype=float)
        if seg.ndim == 1:
            seg = seg.reshape(1, -1)
        if seg.shape != (n, 3):
            raise ValueError(f"segments must have shape ({n}, 3), got {np.shape(segments)}")
        if not np.isfinite(seg).all() or (seg < 0.0).any():
            raise ValueError("segments must be finite and non-negative (does the word exist?)")

        total = seg.sum(axis=1)
        max_len = float(total.max()) if n else 0.0
        S = max(2, int(np.ceil(max_len / h)) + 1)
        s = total[:, None] * np.linspace(0.0, 1.0, S)[None, :]  # (N, S), last column = total

        kappa = WORD_TURNS[w] / r  # (N, 3)
        starts = np.empty((n, 3, 3))
        starts[:, 0] = A
        starts[:, 1] = integrate_pieces(A, kappa[:, 0], seg[:, 0])
        starts[:, 2] = integrate_pieces(starts[:, 1], kappa[:, 1], seg[:, 1])
        c1 = seg[:, :1]
        c2 = c1 + seg[:, 1:2]
        k = (s > c1).astype(np.intp)
        k += s > c2
        cum = np.concatenate([np.zeros((n, 1)), c1, c2], axis=1)  # (N, 3)
        local = s - np.take_along_axis(cum, k, axis=1)
        np.maximum(local, 0.0, out=local)
        k_start = np.take_along_axis(starts, k[:, :, None], axis=1)  # (N, S, 3)
        k_kappa = np.take_along_axis(kappa, k, axis=1)
        return integrate_pieces(k_start, k_kappa, local)
