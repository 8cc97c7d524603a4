"""Optimisation seeds: the paper's two BOSS constructions (§IV-D) and BO's uninformed start.

Notation: p_s = (x_s, y_s, θ_s) the start pushing pose (face k), p_g = (x_g, y_g, θ_g) the
goal pushing pose (face l), u(θ) = (cos θ, sin θ).  At o_pre = (c, θ) the arrival pose on
face k is A = c + R(θ) r_k with heading θ_A = θ + φ_k and the departure pose on face b is
B = c + R(θ) r_b with heading θ_B = θ + φ_b, where X_OR_f = (r_f, φ_f) are the pushing
poses in the object frame.  Between the two pushes the heading jumps by δ = φ_b − φ_k.

Three-point form.  Rotating P2 and p_g about o_pre by −δ maps B onto the ray of A (onto A
itself when the two faces have the same apothem, as for every regular polygon), so P1 and
the rotated P2 join into one curve of continuous heading from p_s to the rotated goal p_g'
through A: a three-point Dubins path (3PDP).  Along it the object must turn by

    Δ = θ_g − δ − θ_s  (mod 2π, to the left or to the right),

and any prerelocation needs at least one arc of ρ·Δ (the paper's Theorem IV.1).  The two
seeds are the S-C-S curves of that 3PDP with the single arc placed

* ``sc-s`` (o_pre,1):  in P1.  P1 = S C ending at A, P2 = S (straight into p_g), so
  θ_B = θ_g;
* ``s-cs`` (o_pre,2):  in P2.  P1 = S (straight from p_s), P2 = C S, so θ_A = θ_s.

Either way θ is fixed and the two straight lengths (σ1, σ2) solve the 2×2 linear system

    σ1 u(θ_s) + σ2 u(θ_g) = p_g − p_s − D − R(θ)(r_b − r_k),

D being the displacement of the arc (which is the same curve in both frames); a seed
exists when σ1, σ2 >= 0.  Its cost is σ1 + ρΔ + σ2, and by the theorem it exceeds the
optimum by at most L(S1) + L(S2) = σ1 + σ2 (when Δ is the shorter way round).

Virtual seeds.  When a construction needs a negative straight it does not exist, yet the
pose that solves the same system is still informed when one straight is non-negative: that
half of the construction is exact there (e.g. ``s-cs`` with σ2 < 0: o_pre lies σ1 along the
start's push line with the object's orientation; ``sc-s`` with σ1 < 0: the departure is σ2
behind the goal on the goal's push line), and only the other push has to become a general
Dubins path.  `boss_seeds(virtual=True)` returns that pose as ``sc-s-virtual`` /
``s-cs-virtual`` for a construction with no real seed (for either turn), with no theorem
bound (its `bound` is NaN), so that a face without a construction is still optimised.
A missing ``s-cs`` also gives ``s-cs-clipped-virtual``: the construction with σ1 clipped
to the shortest push (`min_push`), i.e. the object pushed one step along the start's push
line, orientation unchanged, and P2 left general (where σ1 < 0 the unclipped pose lies
behind the object, which P1 could only reach by a loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
#: suffix of the seed kind of a construction that needs a negative straight
VIRTUAL = "-virtual"
#: |sin| between the two push directions below which the linear system is singular
PARALLEL_TOL = 1e-9


@dataclass(frozen=True)
class Seed:
    """A start for the optimiser.  `kind` is "sc-s", "s-cs" (BOSS), "sc-s-virtual",
    "s-cs-virtual" (BOSS, a construction with a negative straight) or "start" (BO); for
    BOSS seeds `straights` = (σ1, σ2) (one negative for a virtual seed), `arc` = ρΔ (m) and
    `turn` = +1 left / −1 right.  A virtual seed's `cost` is NaN: no S-C-S curve exists."""

    kind: str
    z: np.ndarray
    cost: float = float("nan")
    straights: tuple[float, float] = (float("nan"), float("nan"))
    arc: float = float("nan")
    turn: int = 0

    @property
    def virtual(self) -> bool:
        """A construction with a negative straight: an informed start, no theorem bound."""
        return self.kind.endswith(VIRTUAL)

    @property
    def bound(self) -> float:
        """The theorem's bound on the seed's excess over the optimum, L(S1) + L(S2) (NaN for
        a virtual seed, to which the theorem does not apply)."""
        if self.virtual:
            return float("nan")
        return float(self.straights[0] + self.straights[1])


def _u(theta: float) -> np.ndarray:
    return np.array([np.cos(theta), np.sin(theta)])


def _n(theta: float) -> np.ndarray:
    return np.array([-np.sin(theta), np.cos(theta)])


def _rot(theta: float, v: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def arc_displacement(theta0: float, theta1: float, radius: float, turn: int) -> tuple[np.ndarray, float]:
    """Displacement (2,) and angle (rad, in [0, 2π)) of the arc that turns heading theta0
    into theta1, to the left (turn = +1) or to the right (turn = −1)."""
    angle = float(np.mod(turn * (theta1 - theta0), TWO_PI))
    if angle > TWO_PI - 1e-12:
        angle = 0.0
    return turn * radius * (_n(theta0) - _n(theta0 + turn * angle)), angle


def required_turn(p_s: np.ndarray, p_g: np.ndarray, X_OR_k: np.ndarray, X_OR_b: np.ndarray, turn: int) -> float:
    """The object's unavoidable rotation Δ (rad, in [0, 2π)) to the left or right."""
    delta = X_OR_b[2] - X_OR_k[2]
    return arc_displacement(p_s[2], p_g[2] - delta, 1.0, turn)[1]


#: straights this much below zero (m) are rounding, not a missing construction
STRAIGHT_TOL = 1e-9


def _solve_straights(p_s, p_g, rhs, tol: float = STRAIGHT_TOL) -> tuple[float, float] | None:
    us, ug = _u(p_s[2]), _u(p_g[2])
    det = us[0] * ug[1] - us[1] * ug[0]
    if abs(det) < PARALLEL_TOL:
        # parallel push directions: a seed exists only if rhs lies on the line; take it in S1
        along = float(rhs @ us)
        if abs(rhs[0] * us[1] - rhs[1] * us[0]) > 1e-9 or along < -tol:
            return None
        return max(along, 0.0), 0.0
    s1 = (rhs[0] * ug[1] - rhs[1] * ug[0]) / det
    s2 = (us[0] * rhs[1] - us[1] * rhs[0]) / det
    return float(s1), float(s2)


def boss_seed(
    kind: str,
    p_s: np.ndarray,
    p_g: np.ndarray,
    X_OR_k: np.ndarray,
    X_OR_b: np.ndarray,
    radius: float,
    turn: int,
    virtual: bool = False,
    straight_tol: float = STRAIGHT_TOL,
) -> Seed | None:
    """One BOSS construction ("sc-s" or "s-cs") turning left or right, or None when its
    straight segments would have negative length.  `virtual`: then return the pose that
    solves the construction's system anyway when one straight is non-negative, as kind +
    "-virtual" (None when both are negative or the push directions are parallel).
    `straight_tol` (m): a straight this little below zero counts as zero (0: as before
    relopush-boss-v2, when a single-arc push that came out at -1e-16 had no seed)."""
    p_s, p_g = np.asarray(p_s, float), np.asarray(p_g, float)
    if kind == "sc-s":
        theta = p_g[2] - X_OR_b[2]  # P2 straight: the departure heading is the goal's
        D, angle = arc_displacement(p_s[2], theta + X_OR_k[2], radius, turn)
    elif kind == "s-cs":
        theta = p_s[2] - X_OR_k[2]  # P1 straight: the arrival heading is the start's
        D, angle = arc_displacement(theta + X_OR_b[2], p_g[2], radius, turn)
    else:
        raise ValueError(f"unknown BOSS seed kind {kind!r}")
    faces = _rot(theta, X_OR_b[:2] - X_OR_k[:2])
    straights = _solve_straights(p_s, p_g, p_g[:2] - p_s[:2] - D - faces, straight_tol)
    if straights is None:
        return None
    # a straight of exactly zero (a single-arc push) comes out as +-1e-16: keep it, as zero
    real = min(straights) >= -straight_tol
    if not (real or (virtual and max(straights) >= 0.0)):
        return None
    s1, s2 = (max(s, 0.0) for s in straights) if real else straights
    # unclipped, s1 keeps both halves of the system: the half with the non-negative
    # straight is exact at this pose (o_pre is the same point seen from P1 or from P2)
    arrive = p_s[:2] + s1 * _u(p_s[2]) + (D if kind == "sc-s" else 0.0)
    centre = arrive - _rot(theta, X_OR_k[:2])
    z = np.array([centre[0], centre[1], float(np.pi - np.mod(np.pi - theta, TWO_PI))])
    if real:
        return Seed(kind, z, s1 + radius * angle + s2, (s1, s2), radius * angle, turn)
    return Seed(kind + VIRTUAL, z, float("nan"), (float(s1), float(s2)), radius * angle, turn)


def _backwards(seed: Seed) -> float:
    """How far (m) a virtual seed's straights run backwards: the smaller, the nearer the
    construction is to existing."""
    return float(-min(seed.straights[0], 0.0) - min(seed.straights[1], 0.0))


def clipped_seed(p_s: np.ndarray, X_OR_k: np.ndarray, min_push: float) -> Seed:
    """``s-cs`` with σ1 clipped to `min_push` (m): P1 the shortest straight from the start
    pushing pose, the object's orientation unchanged (θ_A = θ_s), P2 whatever it must be."""
    p_s = np.asarray(p_s, float)
    theta = p_s[2] - X_OR_k[2]
    centre = p_s[:2] + min_push * _u(p_s[2]) - _rot(theta, X_OR_k[:2])
    z = np.array([centre[0], centre[1], float(np.pi - np.mod(np.pi - theta, TWO_PI))])
    return Seed("s-cs-clipped" + VIRTUAL, z, float("nan"), (float(min_push), float("nan")), 0.0, 0)


def boss_seeds(
    p_s,
    p_g,
    X_OR_k,
    X_OR_b,
    radius: float,
    virtual: bool = False,
    min_push: float = 0.0,
    straight_tol: float = STRAIGHT_TOL,
) -> list[Seed]:
    """The two constructions o_pre,1 ("sc-s") and o_pre,2 ("s-cs"), each with the cheaper of
    the left and right turns that exists; zero, one or two seeds.  `virtual`: a construction
    that exists for neither turn gives its virtual seeds instead (a missing "s-cs" also its
    clipped seed, P1 = `min_push` m, last), both turns, the one whose
    straights run the shorter distance backwards first (both: on the failing edges of BOSS
    m=8 #34 it was sometimes the other turn that descended to a verified optimum).
    `straight_tol`: as in `boss_seed`."""
    out = []
    for kind in ("sc-s", "s-cs"):
        options = [
            s for turn in (1, -1) if (s := boss_seed(kind, p_s, p_g, X_OR_k, X_OR_b, radius, turn, False, straight_tol))
        ]
        if options:
            out.append(min(options, key=lambda s: (s.cost, -s.turn)))
        elif virtual:
            options = [
                s
                for turn in (1, -1)
                if (s := boss_seed(kind, p_s, p_g, X_OR_k, X_OR_b, radius, turn, True, straight_tol))
            ]
            options.sort(key=lambda s: (_backwards(s), s.arc, -s.turn))
            if kind == "s-cs":
                options.append(clipped_seed(p_s, X_OR_k, min_push))
            for seed in options:
                if not any(np.allclose(seed.z, other.z, atol=1e-9) for other in out):
                    out.append(seed)  # (both turns can give one pose, e.g. when an arc is 0)
    return out


def rotated_goal(z: np.ndarray, p_g: np.ndarray, X_OR_k: np.ndarray, X_OR_b: np.ndarray) -> np.ndarray:
    """p_g' (3,): the goal pushing pose rotated about o_pre = z by −δ (the three-point form,
    in which P1 and the rotated P2 are one curve of continuous heading)."""
    delta = X_OR_b[2] - X_OR_k[2]
    xy = z[:2] + _rot(-delta, np.asarray(p_g[:2], float) - z[:2])
    return np.array([xy[0], xy[1], p_g[2] - delta])


def start_seed(object_pose: np.ndarray, start_pose: np.ndarray, nudge: float = 0.0) -> Seed:
    """BO's uninformed start: the object's current pose, pushed `nudge` m along the push
    direction of the start pushing pose `start_pose` (a P1 of length zero has no gradient)."""
    z = np.array(object_pose, dtype=float)
    z[:2] += nudge * _u(float(start_pose[2]))
    return Seed("start", z)
