"""Shortest Reeds-Shepp paths: batched numpy lengths and a plain-Python single-pair path.

The formulas are those of Reeds & Shepp (1990), section 8, with the corrections used by
OMPL's `ReedsSheppStateSpace` (formulas 8.1-8.4 and 8.7-8.11 with the time-flip,
reflection and backwards symmetries: 44 formula evaluations that cover the paper's 48
words CSC, CCC, CCCC, CCSC and CCSCC), so the lengths agree with
`ompl.base.ReedsSheppStateSpace(radius).distance` (which is in metres: rho times the
normalised length).  Inside this module lengths are in units of the turning radius; the
public functions take and return metres.

The numpy version evaluates every base formula once on a stack of the transformed targets
(identity, time-flip, reflection, both, and the backwards variants); the scalar twin in
`math` is about 5x faster for one pair and gives the pieces.  Ties between words resolve
as in OMPL (first in OMPL's order).

Public API
----------
* `reeds_shepp_length(start, goal, radius)` -> (N,) shortest lengths for (N, 3) / (3,) poses.
* `reeds_shepp_distance(start, goal, radius, cutoff=None)` -> float, the same for one pair;
  with `cutoff` it may stop early at any word no longer than the cutoff.
* `reeds_shepp_path(start, goal, radius)` -> `ReedsSheppPath` (length, word, pieces) for one
  pair of poses; `pieces` are `PathPiece`s (curvature +-1/radius or 0, gear +-1, length m)
  with zero-length letters dropped.
* `reeds_shepp_words()` -> the candidate words in evaluation order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from relotamp.geometry.segments import PathPiece

__all__ = [
    "ReedsSheppPath",
    "reeds_shepp_distance",
    "reeds_shepp_length",
    "reeds_shepp_path",
    "reeds_shepp_words",
]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
#: Tolerance on the sign conditions of the formulas (as in OMPL: 10 machine epsilons).
_ZERO = 10.0 * np.finfo(float).eps

# Segment letters: +1 = L, 0 = S, -1 = R (the curvature sign); a word is a tuple of letters.
_L, _S, _R = 1, 0, -1


def _mod2pi(a: np.ndarray) -> np.ndarray:
    """Wrap to [-pi, pi] exactly as OMPL does (C fmod, then one correction)."""
    v = np.fmod(a, _TWO_PI)
    np.subtract(v, _TWO_PI, out=v, where=v > _PI)
    np.add(v, _TWO_PI, out=v, where=v < -_PI)
    return v


def _tau_omega(u, v, xi, eta, phi):
    delta = _mod2pi(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = np.where(t2 < 0.0, _mod2pi(t1 + _PI), _mod2pi(t1))
    omega = _mod2pi(tau - u + v - phi)
    return tau, omega


class _Ctx:
    """Sub-expressions shared by the base formulas, for a stack of normalised targets."""

    __slots__ = ("x", "y", "phi", "xi_m", "eta_m", "r_m", "th_m", "xi_p", "eta_p", "r2_p")

    def __init__(self, x, y, phi):
        s, c = np.sin(phi), np.cos(phi)
        self.x, self.y, self.phi = x, y, phi
        self.xi_m = x - s  # centre offsets of formulas 8.1, 8.3, 8.9
        self.eta_m = y - 1.0 + c
        self.r_m = np.hypot(self.xi_m, self.eta_m)
        self.th_m = np.arctan2(self.eta_m, self.xi_m)
        self.xi_p = x + s  # ... and of formulas 8.2, 8.7, 8.8, 8.10, 8.11
        self.eta_p = y - 1.0 - c
        self.r2_p = self.xi_p * self.xi_p + self.eta_p * self.eta_p

    def head(self, m: int) -> _Ctx:
        """The context of the first `m` targets (views, no recomputation)."""
        out = object.__new__(_Ctx)
        for name in _Ctx.__slots__:
            setattr(out, name, getattr(self, name)[:m])
        return out


# Each base formula maps a context to (valid, segments (n, k)) where the segments are the
# signed normalised lengths of the word's letters in driving order.


def _lp_sp_lp(c: _Ctx):  # formula 8.1, word L+ S+ L+
    t = c.th_m
    v = _mod2pi(c.phi - t)
    valid = (t >= -_ZERO) & (v >= -_ZERO)
    return valid, (t, c.r_m, v)


def _lp_sp_rp(c: _Ctx):  # formula 8.2, word L+ S+ R+
    ok = c.r2_p >= 4.0
    u = np.sqrt(np.where(ok, c.r2_p - 4.0, 0.0))
    t = _mod2pi(np.arctan2(c.eta_p, c.xi_p) + np.arctan2(2.0, u))
    v = _mod2pi(t - c.phi)
    valid = ok & (t >= -_ZERO) & (v >= -_ZERO)
    return valid, (t, u, v)


def _lp_rm_l(c: _Ctx):  # formula 8.3/8.4, word L+ R- L
    ok = c.r_m <= 4.0
    u = -2.0 * np.arcsin(np.minimum(0.25 * c.r_m, 1.0))
    t = _mod2pi(c.th_m + 0.5 * u + _PI)
    v = _mod2pi(c.phi - t + u)
    valid = ok & (t >= -_ZERO) & (u <= _ZERO)
    return valid, (t, u, v)


def _lp_rup_lum_rm(c: _Ctx):  # formula 8.7, word L+ R+ L- R-
    rho = 0.25 * (2.0 + np.sqrt(c.r2_p))
    ok = rho <= 1.0
    u = np.arccos(np.minimum(rho, 1.0))
    t, v = _tau_omega(u, -u, c.xi_p, c.eta_p, c.phi)
    valid = ok & (t >= -_ZERO) & (v <= _ZERO)
    return valid, (t, u, -u, v)


def _lp_rum_lum_rp(c: _Ctx):  # formula 8.8, word L+ R- L- R+
    rho = (20.0 - c.r2_p) / 16.0
    ok = (rho >= 0.0) & (rho <= 1.0)
    u = -np.arccos(np.clip(rho, 0.0, 1.0))
    ok &= u >= -0.5 * _PI
    t, v = _tau_omega(u, u, c.xi_p, c.eta_p, c.phi)
    valid = ok & (t >= -_ZERO) & (v >= -_ZERO)
    return valid, (t, u, u, v)


def _lp_rm_sm_lm(c: _Ctx):  # formula 8.9, word L+ R-(pi/2) S- L-
    ok = c.r_m >= 2.0
    r = np.sqrt(np.where(ok, c.r_m * c.r_m - 4.0, 0.0))
    u = 2.0 - r
    t = _mod2pi(c.th_m + np.arctan2(r, -2.0))
    v = _mod2pi(c.phi - 0.5 * _PI - t)
    valid = ok & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO)
    return valid, (t, -_HALF_PI, u, v)


def _lp_rm_sm_rm(c: _Ctx):  # formula 8.10, word L+ R-(pi/2) S- R-
    rho = np.sqrt(c.r2_p)
    ok = rho >= 2.0
    t = np.arctan2(c.xi_p, -c.eta_p)
    u = 2.0 - rho
    v = _mod2pi(t + 0.5 * _PI - c.phi)
    valid = ok & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO)
    return valid, (t, -_HALF_PI, u, v)


def _lp_rm_s_lm_rp(c: _Ctx):  # formula 8.11, word L+ R-(pi/2) S- L-(pi/2) R+
    ok = c.r2_p >= 4.0
    u = 4.0 - np.sqrt(np.where(ok, c.r2_p - 4.0, 0.0))
    ok &= u <= _ZERO
    xi, eta = c.xi_p, c.eta_p
    t = _mod2pi(np.arctan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _mod2pi(t - c.phi)
    valid = ok & (t >= -_ZERO) & (v >= -_ZERO)
    return valid, (t, -_HALF_PI, u, -_HALF_PI, v)


# (formula, word letters, try the "backwards" symmetry); order as in OMPL so ties resolve alike.
_FAMILIES = (
    (_lp_sp_lp, (_L, _S, _L), False),
    (_lp_sp_rp, (_L, _S, _R), False),
    (_lp_rm_l, (_L, _R, _L), True),
    (_lp_rup_lum_rm, (_L, _R, _L, _R), False),
    (_lp_rum_lum_rp, (_L, _R, _L, _R), False),
    (_lp_rm_sm_lm, (_L, _R, _S, _L), True),
    (_lp_rm_sm_rm, (_L, _R, _S, _R), True),
    (_lp_rm_s_lm_rp, (_L, _R, _S, _L, _R), False),
)

#: The symmetries applied to the target: (sign of x, sign of y, sign of phi, time-flip, reflect).
_SYMMETRIES = (
    (1.0, 1.0, 1.0, False, False),  # identity
    (-1.0, 1.0, -1.0, True, False),  # time-flip: drive the word in reverse
    (1.0, -1.0, -1.0, False, True),  # reflect: swap L and R
    (-1.0, -1.0, 1.0, True, True),  # time-flip + reflect
)
_SX = np.array([s[0] for s in _SYMMETRIES])[:, None]
_SY = np.array([s[1] for s in _SYMMETRIES])[:, None]
_SP = np.array([s[2] for s in _SYMMETRIES])[:, None]


@dataclass(frozen=True)
class _Candidate:
    family: int
    backwards: bool
    symmetry: int
    word: tuple[int, ...]  # letters after the symmetry (and reversal) are applied


def _build_candidates() -> tuple[_Candidate, ...]:
    out = []
    for fi, (_, letters, has_back) in enumerate(_FAMILIES):
        for backwards in (False, True) if has_back else (False,):
            for si, (_, _, _, _, reflect) in enumerate(_SYMMETRIES):
                word = tuple(-c for c in letters) if reflect else letters
                if backwards:
                    word = word[::-1]
                out.append(_Candidate(fi, backwards, si, word))
    return tuple(out)


_CANDIDATES = _build_candidates()


def reeds_shepp_words() -> tuple[str, ...]:
    """The candidate words in evaluation order, e.g. 'L+S+L+' (signs for the base formula)."""
    names = []
    for c in _CANDIDATES:
        names.append("".join({_L: "L", _S: "S", _R: "R"}[a] for a in c.word))
    return tuple(names)


def _normalised_target(start: np.ndarray, goal: np.ndarray, radius: float):
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    start, goal = np.broadcast_arrays(start, goal)
    start = start.reshape(-1, 3)
    goal = goal.reshape(-1, 3)
    dx = goal[:, 0] - start[:, 0]
    dy = goal[:, 1] - start[:, 1]
    c = np.cos(start[:, 2])
    s = np.sin(start[:, 2])
    x = (c * dx + s * dy) / radius
    y = (-s * dx + c * dy) / radius
    phi = goal[:, 2] - start[:, 2]
    return x, y, phi


def _evaluate(x: np.ndarray, y: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Normalised lengths (C, N) of every candidate word (inf where it does not exist)."""
    n = x.shape[0]
    # The 4 symmetric targets, then their "backwards" versions: one (8N,) stack.
    phi = _mod2pi(phi)
    cphi, sphi = np.cos(phi), np.sin(phi)
    xb = x * cphi + y * sphi
    yb = x * sphi - y * cphi
    xs = np.concatenate(((_SX * x).ravel(), (_SX * xb).ravel()))
    ys = np.concatenate(((_SY * y).ravel(), (_SY * yb).ravel()))
    ps = np.tile((_SP * phi).ravel(), 2)
    full = _Ctx(xs, ys, ps)
    half = full.head(4 * n)
    lengths = []
    with np.errstate(invalid="ignore", divide="ignore"):
        for func, _, has_back in _FAMILIES:
            valid, seg = func(full if has_back else half)
            total = np.abs(seg[0])
            for s in seg[1:]:
                total = total + np.abs(s)
            total = np.where(valid & np.isfinite(total), total, np.inf)
            lengths.append(total.reshape(-1, n))  # (4 or 8, N), candidate order
    return np.concatenate(lengths, axis=0)


def reeds_shepp_length(start: np.ndarray, goal: np.ndarray, radius: float) -> np.ndarray:
    """Shortest Reeds-Shepp lengths (m) between poses, batched.

    `start` and `goal` are (3,) or (N, 3) arrays (x, y, theta) and broadcast against each
    other; `radius` > 0 is the minimum turning radius.  Returns an (N,) array.
    """
    if not radius > 0:
        raise ValueError("radius must be positive")
    x, y, phi = _normalised_target(start, goal, radius)
    return radius * _evaluate(x, y, phi).min(axis=0)


# ---------------------------------------------------------------------------------------
# Scalar twin of the formulas above in plain `math`, ~5x faster than numpy for one pair.
# Each returns the signed normalised letter lengths or None.


def _smod2pi(a: float) -> float:
    v = math.fmod(a, _TWO_PI)
    if v < -_PI:
        v += _TWO_PI
    elif v > _PI:
        v -= _TWO_PI
    return v


def _stau_omega(u, v, xi, eta, phi):
    delta = _smod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _smod2pi(t1 + _PI) if t2 < 0.0 else _smod2pi(t1)
    return tau, _smod2pi(tau - u + v - phi)


def _s_lp_sp_lp(x, y, phi, s, c):
    xi, eta = x - s, y - 1.0 + c
    t = math.atan2(eta, xi)
    if t >= -_ZERO:
        v = _smod2pi(phi - t)
        if v >= -_ZERO:
            return (t, math.hypot(xi, eta), v)
    return None


def _s_lp_sp_rp(x, y, phi, s, c):
    xi, eta = x + s, y - 1.0 - c
    u1 = xi * xi + eta * eta
    if u1 >= 4.0:
        u = math.sqrt(u1 - 4.0)
        t = _smod2pi(math.atan2(eta, xi) + math.atan2(2.0, u))
        v = _smod2pi(t - phi)
        if t >= -_ZERO and v >= -_ZERO:
            return (t, u, v)
    return None


def _s_lp_rm_l(x, y, phi, s, c):
    xi, eta = x - s, y - 1.0 + c
    u1 = math.hypot(xi, eta)
    if u1 <= 4.0:
        u = -2.0 * math.asin(0.25 * u1)
        t = _smod2pi(math.atan2(eta, xi) + 0.5 * u + _PI)
        v = _smod2pi(phi - t + u)
        if t >= -_ZERO and u <= _ZERO:
            return (t, u, v)
    return None


def _s_lp_rup_lum_rm(x, y, phi, s, c):
    xi, eta = x + s, y - 1.0 - c
    rho = 0.25 * (2.0 + math.sqrt(xi * xi + eta * eta))
    if rho <= 1.0:
        u = math.acos(rho)
        t, v = _stau_omega(u, -u, xi, eta, phi)
        if t >= -_ZERO and v <= _ZERO:
            return (t, u, -u, v)
    return None


def _s_lp_rum_lum_rp(x, y, phi, s, c):
    xi, eta = x + s, y - 1.0 - c
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if 0.0 <= rho <= 1.0:
        u = -math.acos(rho)
        if u >= -0.5 * _PI:
            t, v = _stau_omega(u, u, xi, eta, phi)
            if t >= -_ZERO and v >= -_ZERO:
                return (t, u, u, v)
    return None


def _s_lp_rm_sm_lm(x, y, phi, s, c):
    xi, eta = x - s, y - 1.0 + c
    rho = math.hypot(xi, eta)
    if rho >= 2.0:
        r = math.sqrt(rho * rho - 4.0)
        u = 2.0 - r
        t = _smod2pi(math.atan2(eta, xi) + math.atan2(r, -2.0))
        v = _smod2pi(phi - 0.5 * _PI - t)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return (t, -_HALF_PI, u, v)
    return None


def _s_lp_rm_sm_rm(x, y, phi, s, c):
    xi, eta = x + s, y - 1.0 - c
    rho = math.hypot(-eta, xi)
    if rho >= 2.0:
        t = math.atan2(xi, -eta)
        u = 2.0 - rho
        v = _smod2pi(t + 0.5 * _PI - phi)
        if t >= -_ZERO and u <= _ZERO and v <= _ZERO:
            return (t, -_HALF_PI, u, v)
    return None


def _s_lp_rm_s_lm_rp(x, y, phi, s, c):
    xi, eta = x + s, y - 1.0 - c
    r2 = xi * xi + eta * eta
    if r2 >= 4.0:
        u = 4.0 - math.sqrt(r2 - 4.0)
        if u <= _ZERO:
            t = _smod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
            v = _smod2pi(t - phi)
            if t >= -_ZERO and v >= -_ZERO:
                return (t, -_HALF_PI, u, -_HALF_PI, v)
    return None


_SCALAR_FAMILIES = (
    _s_lp_sp_lp,
    _s_lp_sp_rp,
    _s_lp_rm_l,
    _s_lp_rup_lum_rm,
    _s_lp_rum_lum_rp,
    _s_lp_rm_sm_lm,
    _s_lp_rm_sm_rm,
    _s_lp_rm_s_lm_rp,
)


#: The fixed letters' total length of each family (CCSC: pi/2, CCSCC: pi), for pruning.
_FIXED_LENGTH = (0.0, 0.0, 0.0, 0.0, 0.0, _HALF_PI, _HALF_PI, _PI)


def _best_scalar(x: float, y: float, phi: float, cutoff: float = -1.0):
    """(normalised length, candidate index, signed letter lengths) of the shortest word.

    With `cutoff` >= 0 the search may stop early, as soon as a word no longer than `cutoff`
    is found; the result is then an upper bound (<= cutoff) instead of the minimum.
    """
    phi = _smod2pi(phi)
    s, c = math.sin(phi), math.cos(phi)
    xb = x * c + y * s
    yb = x * s - y * c
    # (x, y, phi, sin, cos) of the 4 symmetric targets, forwards and backwards.
    fwd = (
        (x, y, phi, s, c),
        (-x, y, -phi, -s, c),
        (x, -y, -phi, -s, c),
        (-x, -y, phi, s, c),
    )
    back = (
        (xb, yb, phi, s, c),
        (-xb, yb, -phi, -s, c),
        (xb, -yb, -phi, -s, c),
        (-xb, -yb, phi, s, c),
    )
    best_len = math.inf
    best_c = -1
    best_seg = None
    ci = 0
    for fi, func in enumerate(_SCALAR_FAMILIES):
        n_targets = 8 if _FAMILIES[fi][2] else 4
        if best_len <= cutoff:
            break
        if best_len <= _FIXED_LENGTH[fi]:
            ci += n_targets  # every word of this family is at least that long
            continue
        for targets in (fwd, back) if _FAMILIES[fi][2] else (fwd,):
            for si in range(4):
                seg = func(*targets[si])
                if seg is not None:
                    total = 0.0
                    for t in seg:
                        total += abs(t)
                    if total < best_len:
                        best_len, best_c, best_seg = total, ci, seg
                ci += 1
    if best_c < 0:  # pragma: no cover - some word always exists
        raise RuntimeError("no Reeds-Shepp word found")
    cand = _CANDIDATES[best_c]
    out = [-t for t in best_seg] if _SYMMETRIES[cand.symmetry][3] else list(best_seg)
    return best_len, best_c, out[::-1] if cand.backwards else out


def _scalar_target(start, goal, radius):
    x1, y1, th1 = (float(v) for v in start)
    x2, y2, th2 = (float(v) for v in goal)
    dx, dy = x2 - x1, y2 - y1
    c, s = math.cos(th1), math.sin(th1)
    return (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, th2 - th1


def _solve(start, goal, radius: float, cutoff: float | None = None):
    """(normalised length, candidate index, signed letter lengths) for one pair of poses."""
    cut = -1.0 if cutoff is None else float(cutoff) / radius
    return _best_scalar(*_scalar_target(start, goal, radius), cut)


def reeds_shepp_distance(start, goal, radius: float, cutoff: float | None = None) -> float:
    """Shortest Reeds-Shepp length (m) for one pair of (3,) poses (plain-Python fast path).

    With `cutoff` (m), the evaluation stops as soon as some word no longer than `cutoff` is
    found, and then returns that word's length: a value in [shortest, cutoff].  Use it for
    max(other bound, Reeds-Shepp) where only lengths above `cutoff` matter.
    """
    if not radius > 0:
        raise ValueError("radius must be positive")
    return radius * _solve(start, goal, radius, cutoff)[0]


@dataclass(frozen=True)
class ReedsSheppPath:
    """One shortest Reeds-Shepp path.

    `length` in metres; `word` such as 'L+R-L+' (the letters and gears actually driven,
    zero-length letters dropped); `pieces` the `PathPiece` chain from start to goal.
    """

    length: float
    word: str
    pieces: tuple[PathPiece, ...]


def _make_path(total: float, best: int, seg: list[float], radius: float) -> ReedsSheppPath:
    word = _CANDIDATES[best].word
    pieces: list[PathPiece] = []
    letters = []
    for letter, t in zip(word, seg, strict=True):
        if t == 0.0:
            continue
        gear = 1 if t > 0 else -1
        curvature = letter / radius
        length = abs(t) * radius
        if pieces and pieces[-1].curvature == curvature and pieces[-1].gear == gear:
            pieces[-1] = PathPiece(curvature, gear, pieces[-1].length + length)
            continue
        pieces.append(PathPiece(float(curvature), gear, length))
        letters.append({_L: "L", _S: "S", _R: "R"}[letter] + ("+" if gear > 0 else "-"))
    return ReedsSheppPath(length=float(radius * total), word="".join(letters), pieces=tuple(pieces))


def reeds_shepp_path(start: np.ndarray, goal: np.ndarray, radius: float) -> ReedsSheppPath:
    """The shortest Reeds-Shepp path from `start` to `goal` (both (3,)) at `radius`."""
    if not radius > 0:
        raise ValueError("radius must be positive")
    start = np.asarray(start, dtype=float).reshape(3)
    goal = np.asarray(goal, dtype=float).reshape(3)
    return _make_path(*_solve(start, goal, radius), radius)
