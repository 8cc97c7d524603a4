"""The prerelocation program: cost, gradient and smooth constraints (no pydrake).

Decision variables z = o_pre = (x, y, θ), the object's intermediate pose.  The arrival and
departure pushing poses are rigid offsets of z, A(z) = z * X_OR_k and B(z) = z * X_OR_b
(`offset_pose`), so their Jacobians are closed-form.

Cost (paper eq. 1-3), with the Dubins words w1, w2 of the two pushes held fixed:

    f(z) = L_w1(p_s, A(z)) + L_w2(B(z), p_g)

and, by the chain rule through the end-pose gradients of the word lengths,

    grad f = J_A(z)^T dL_w1/dX_end + J_B(z)^T dL_w2/dX_start.

The word lengths are evaluated segment by segment (`words.csc`, checked against the
primitive's `word_length_gradient`), so that each arc is continuous through zero and can
be constrained (constraint rows, all lo <= g(z) <= hi):

* word rows: the four arcs >= 0 (P1 first, P1 last, P2 first, P2 last), L(P1) >= min_push
  (the object must move: at L(P1) = 0 the cost has a cone point) and, for LSR / RSL,
  the existence margin |V|^2 - 4 >= EXIST_MARGIN (a straight of at least 1 % of ρ);
* room rows (paper eq. 4): the robot's footprint corners and the carried object's vertices
  inside the room at poses sampled along both pushes (at fixed fractions of each segment,
  so every sample is a smooth function of z; a straight segment needs only its end, the
  room being convex).  The first sample of P2 and the last of P1 are the two contacts;
* clearance rows (paper eq. 5): discs covering the robot (three) and the carried object
  (one) at the same samples clear of an obstacle's bounding disc, r + r_i - |c(z) - c_i| <= 0,
  for the obstacles the caller selects.

The sampled values are aggregated by a smooth maximum (Kreisselmeier-Steinhauser) into one
row per wall and push and one per obstacle and push, which keeps the program small (the
AutoDiff round trip through Python costs about 1.5 us per row).  Samples and discs are
surrogates for the exact sweep, which is checked afterwards.  The arithmetic of one
evaluation is compiled (`kernel`); this module holds the program's data, words and layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from relotamp.interfaces import MotionPrimitive
from relotamp_drake_prerelocation import kernel
from relotamp_drake_prerelocation.words import CSC_TURNS, best_csc, csc

#: robot footprint covered by this many discs along its length
ROBOT_DISCS = 3
#: samples of an arc: one per this many metres (at least one, at most MAX_ARC_SAMPLES)
ARC_SPACING = 0.4
MAX_ARC_SAMPLES = 8
#: sharpness (1/m) of the smooth maximum that aggregates the sampled room and clearance
#: constraints into one row per wall and per obstacle (conservative by <= log(n)/sharpness)
KS_SHARPNESS = 100.0
#: LSR and RSL exist only where their turning circles are far enough apart
OPPOSITE_WORDS = (1, 2)
#: ... and the program keeps them off the tangency |V| = 2 (straight of length 0), where
#: the straight's and arcs' gradients are singular: |V|^2 - 4 >= this, i.e. a straight of
#: at least 1 % of the turning radius
EXIST_MARGIN = 1e-4


def offset_pose(z: np.ndarray, X_OR: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """compose(z, X_OR) (3,) without angle wrapping, and its Jacobian (3, 3) w.r.t. z."""
    out, J = np.empty(3), np.empty((3, 3))
    kernel.offset_pose_into(np.asarray(z, dtype=float), np.asarray(X_OR, dtype=float), out, J)
    return out, J


def sample_counts(seg: np.ndarray, straight_spacing: float = math.inf) -> tuple[int, int, int]:
    """Samples per segment for segment lengths `seg` (3,): arcs every ARC_SPACING m, the
    straight every `straight_spacing` m (inf: at its end only, which is all the room rows
    need, the room being convex; the clearance rows also need its middle, where an obstacle
    the pushes cross is otherwise invisible to the program)."""

    def spaced(length: float, spacing: float) -> int:
        return int(min(MAX_ARC_SAMPLES, max(1, np.ceil(abs(length) / spacing))))

    straight = 1 if math.isinf(straight_spacing) else spaced(seg[1], straight_spacing)
    return spaced(seg[0], ARC_SPACING), straight, spaced(seg[2], ARC_SPACING)


@dataclass(frozen=True)
class Body:
    """What moves with the robot during one push, in the robot frame: points that must stay
    in the room (footprint corners, carried object's vertices) and covering discs."""

    points: np.ndarray  # (n, 2)
    discs: np.ndarray  # (d, 2)
    radii: np.ndarray  # (d,)


@dataclass(frozen=True)
class _Index:
    """Per word pair and layout, the fixed arrays of the compiled evaluation (`_index`)."""

    turns: np.ndarray  # (4,) P1 first, P1 last, P2 first, P2 last: +1 left, -1 right
    opposite: np.ndarray  # (2,) which words are LSR / RSL (with an existence row)
    kappa6: np.ndarray  # (6,) curvature of the six segments
    counts: np.ndarray  # (6,) samples per segment
    Q1: np.ndarray  # (n + d, 2) body points then disc centres while pushing P1
    Q2: np.ndarray


@dataclass(frozen=True)
class Layout:
    """How one local solve samples the two pushes (fixed during the solve)."""

    counts1: tuple[int, int, int]
    counts2: tuple[int, int, int]


@dataclass(frozen=True)
class Evaluation:
    """Everything a local solve needs at one z, for one fixed word pair, branch and layout."""

    cost: float  # L(P1) + L(P2) (m), arcs counted as |arc|
    grad: np.ndarray  # (3,)
    arcs: np.ndarray  # (4,) signed arc lengths (m): P1 first, P1 last, P2 first, P2 last
    arcs_jac: np.ndarray  # (4, 3)
    exist: np.ndarray  # (2,) existence margins of the two words
    exist_jac: np.ndarray  # (2, 3)
    g: np.ndarray  # every constraint row (word, room, clearance)
    J: np.ndarray  # (rows, 3)
    worst: np.ndarray  # per row, the exact worst violation (> 0 violated), not aggregated


@dataclass
class PrerelocationProgram:
    """L(P1) + L(P2) and the constraints as functions of o_pre, for one (start face k,
    departure face b) and the robot poses p_s (start pushing pose) and p_g (goal pushing
    pose)."""

    primitive: MotionPrimitive
    radius: float
    p_s: np.ndarray
    p_g: np.ndarray
    X_OR_k: np.ndarray
    X_OR_b: np.ndarray
    room: tuple[float, float, float, float]
    body1: Body  # carrying on face k
    body2: Body  # carrying on face b
    obstacles: np.ndarray  # (o, 2) bounding-disc centres
    obstacle_radii: np.ndarray  # (o,)
    #: the prerelocation push P1 is at least this long (m): o_pre must not be the start
    #: pose, where P1 has zero length and the cost a cone point
    min_push: float = 0.0
    #: False: the word rows only (the cost's own program, paper eq. 1-3)
    constrained: bool = True
    #: samples of a push's straight segment, one per this many metres (`sample_counts`)
    straight_spacing: float = math.inf
    #: memos of what depends only on the words, layout and z (not on the obstacles or
    #: `constrained`), shared by the programs made with `unconstrained` / `with_obstacles`
    _indices: dict = field(default_factory=dict, repr=False)
    _words: dict = field(default_factory=dict, repr=False)
    _room: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        # the compiled evaluation takes contiguous float arrays
        for name in ("p_s", "p_g", "X_OR_k", "X_OR_b", "obstacle_radii"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=float).reshape(-1))
        self.obstacles = np.ascontiguousarray(self.obstacles, dtype=float).reshape(-1, 2)
        self._room = np.asarray(self.room, dtype=float)

    def unconstrained(self) -> PrerelocationProgram:
        """The same cost with the word rows only (no room, no clearance)."""
        return replace(self, constrained=False)

    def with_obstacles(self, centres: np.ndarray, radii: np.ndarray) -> PrerelocationProgram:
        return replace(self, obstacles=np.asarray(centres, float).reshape(-1, 2), obstacle_radii=np.asarray(radii))

    # --- words ------------------------------------------------------------------------
    def end_poses(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A, JA = offset_pose(z, self.X_OR_k)
        B, JB = offset_pose(z, self.X_OR_b)
        return A, JA, B, JB

    def best_words(self, z: np.ndarray) -> tuple[int, int]:
        """The shortest CSC word of each push at z."""
        z = np.asarray(z, dtype=float)
        key = z.tobytes()
        words = self._words.get(key)
        if words is None:
            A, _, B, _ = self.end_poses(z)
            words = best_csc(self.p_s, A, self.radius)[0], best_csc(B, self.p_g, self.radius)[0]
            if len(self._words) > 4096:
                self._words.clear()
            self._words[key] = words
        return words

    def segments(self, z: np.ndarray, words: tuple[int, int], branch=None):
        A, JA, B, JB = self.end_poses(np.asarray(z, dtype=float))
        b1 = None if branch is None else (branch[0], branch[1])
        b2 = None if branch is None else (branch[2], branch[3])
        seg1, _, d1B, ex1, _, dex1B = csc(self.p_s, A, self.radius, words[0], b1)
        seg2, d2A, _, ex2, dex2A, _ = csc(B, self.p_g, self.radius, words[1], b2)
        return (A, JA, B, JB), (seg1, d1B @ JA, ex1, dex1B @ JA), (seg2, d2A @ JB, ex2, dex2A @ JB)

    def layout(self, z: np.ndarray, words: tuple[int, int], branch=None) -> Layout:
        _, (seg1, *_), (seg2, *_) = self.segments(z, words, branch)
        return Layout(sample_counts(seg1, self.straight_spacing), sample_counts(seg2, self.straight_spacing))

    # --- constraints -------------------------------------------------------------------
    def bounds(self, words: tuple[int, int], layout: Layout | None = None) -> tuple[np.ndarray, np.ndarray]:
        """lo, hi of the rows of `evaluate`: word rows >= 0, aggregated rows <= 0."""
        exist = sum(w in OPPOSITE_WORDS for w in words)
        ks = 2 * (4 + len(self.obstacles)) if self.constrained else 0
        lo = np.concatenate([np.zeros(4), [self.min_push], np.full(exist, EXIST_MARGIN), np.full(ks, -np.inf)])
        hi = np.concatenate([np.full(5 + exist, np.inf), np.zeros(ks)])
        return lo, hi

    def _index(self, words: tuple[int, int], layout: Layout) -> _Index:
        """The fixed arrays of the compiled evaluation for one word pair and layout (memoised)."""
        key = (words, layout)
        cached = self._indices.get(key)
        if cached is None:
            turns = np.array([*CSC_TURNS[words[0]], *CSC_TURNS[words[1]]], dtype=float)
            cached = _Index(
                turns=turns,
                opposite=np.array([w in OPPOSITE_WORDS for w in words]),
                kappa6=np.array([turns[0], 0.0, turns[1], turns[2], 0.0, turns[3]]) / self.radius,
                counts=np.array(layout.counts1 + layout.counts2, dtype=np.int64),
                Q1=np.ascontiguousarray(np.concatenate([self.body1.points, self.body1.discs]), dtype=float),
                Q2=np.ascontiguousarray(np.concatenate([self.body2.points, self.body2.discs]), dtype=float),
            )
            if len(self._indices) > 64:
                self._indices.clear()
            self._indices[key] = cached
        return cached

    def evaluate(self, z: np.ndarray, words: tuple[int, int], branch, layout: Layout) -> Evaluation:
        """Cost, its analytic gradient, and every constraint row with its Jacobian at z
        (compiled: `kernel.evaluate`).  `branch` holds the reference arc angles (rad) that
        keep the arcs continuous (None: arcs in [0, 2π)).  Rows: the four arcs, L(P1), the
        existence margins of LSR / RSL words, then (when constrained) the room rows of P1
        and P2, the clearance rows of P1 and P2."""
        cost, grad, seg6, dseg6, exist, dexist, g, J, worst = self.kernel_evaluate(z, words, branch, layout)
        arcs = seg6[[0, 2, 3, 5]]
        return Evaluation(
            cost=float(cost),
            grad=grad,
            arcs=arcs,
            arcs_jac=dseg6[[0, 2, 3, 5]],
            exist=exist,
            exist_jac=dexist,
            g=g,
            J=J,
            worst=worst,
        )

    def kernel_evaluate(self, z: np.ndarray, words: tuple[int, int], branch, layout: Layout) -> tuple:
        """`evaluate` as the compiled kernel returns it, (cost, grad, seg6, dseg6, exist,
        dexist, g, J, worst), without building an `Evaluation` (a local solve's callbacks
        need only cost, grad, g and J, at 30-60 points per solve)."""
        ix = self._index(words, layout)
        return kernel.evaluate(
            *self._push_arguments(z, ix, branch),
            ix.opposite,
            float(self.min_push),
            EXIST_MARGIN,
            self.constrained,
            ix.kappa6,
            ix.counts,
            ix.Q1,
            ix.Q2,
            len(self.body1.points),
            self.body1.radii,
            self.body2.radii,
            self._room,
            self.obstacles,
            self.obstacle_radii,
            KS_SHARPNESS,
        )

    def sample_poses(self, z: np.ndarray, words: tuple[int, int], branch, layout: Layout):
        """Robot poses (S, 3) sampled along both pushes at z (P1's, then P2's from its
        departure pose), their Jacobians (S, 3, 3), and the number of P1 samples."""
        ix = self._index(words, layout)
        B, JB, seg6, dseg6, _, _ = kernel.pushes(*self._push_arguments(z, ix, branch))
        P, JP, S1 = kernel.samples(self.p_s, B, JB, seg6, dseg6, ix.kappa6, ix.counts)
        return P, JP, int(S1)

    def _push_arguments(self, z: np.ndarray, ix: _Index, branch) -> tuple:
        """The leading arguments of `kernel.pushes` (and `kernel.evaluate`) at z."""
        use_branch = branch is not None
        return (
            np.asarray(z, dtype=float),
            self.p_s,
            self.p_g,
            self.X_OR_k,
            self.X_OR_b,
            float(self.radius),
            ix.turns,
            use_branch,
            np.asarray(branch if use_branch else (0.0, 0.0, 0.0, 0.0), dtype=float),
        )

    def violation(self, z: np.ndarray, words: tuple[int, int] | None = None) -> float:
        """Largest constraint violation at z with the shortest CSC words there (0 when
        feasible), measured on the unaggregated samples."""
        words = words or self.best_words(z)
        e = self.evaluate(z, words, None, self.layout(z, words))
        return max(0.0, float(e.worst.max()))

    def obstacles_near(self, z: np.ndarray, distance: float) -> np.ndarray:
        """(o,) which obstacles come within `distance` (m) of the surrogate discs along the
        pushes at z (shortest CSC words at z)."""
        return self.near_and_violation(z, distance)[0]

    def near_and_violation(self, z: np.ndarray, distance: float) -> tuple[np.ndarray, float]:
        """`obstacles_near(z, distance)` and `violation(z)` from one evaluation.  With
        distance >= 0 the violation is also that of any program whose obstacles include the
        near ones (the others' rows are below -distance <= 0 at z)."""
        near, violation, _ = self.near_and_violations(z, distance)
        return near, violation

    def near_and_violations(self, z: np.ndarray, distance: float) -> tuple[np.ndarray, float, float]:
        """`near_and_violation` and the violation of the rows that are not clearance rows
        (words and room: what no obstacle changes), from one evaluation."""
        o = len(self.obstacles)
        words = self.best_words(z)
        e = self.evaluate(z, words, None, self.layout(z, words))
        near = (e.worst[-2 * o :].reshape(2, o) > -distance).any(axis=0) if o else np.zeros(0, dtype=bool)
        fixed = e.worst[: len(e.worst) - 2 * o]
        return near, max(0.0, float(e.worst.max())), max(0.0, float(fixed.max()) if fixed.size else 0.0)

    def obstacles_hit(self, z: np.ndarray) -> np.ndarray:
        """(o,) which obstacles the surrogate discs along the pushes at z overlap."""
        return self.obstacles_near(z, -1e-9)

    # --- the true cost ---------------------------------------------------------------------
    def batch_end_poses(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Z = np.asarray(Z, dtype=float).reshape(-1, 3)
        out = []
        c, s = np.cos(Z[:, 2]), np.sin(Z[:, 2])
        for X_OR in (self.X_OR_k, self.X_OR_b):
            out.append(
                np.stack(
                    [Z[:, 0] + c * X_OR[0] - s * X_OR[1], Z[:, 1] + s * X_OR[0] + c * X_OR[1], Z[:, 2] + X_OR[2]],
                    axis=1,
                )
            )
        return out[0], out[1]

    def shortest(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The true cost (N,) of many o_pre (N, 3): shortest paths of the motion primitive
        (every word), with the words (N,), (N,) of P1 and P2."""
        Z = np.asarray(Z, dtype=float).reshape(-1, 3)
        key = b"shortest" + Z.tobytes() if len(Z) == 1 else None  # single points recur (seed, solve ends)
        cached = self._words.get(key) if key is not None else None
        if cached is not None:
            return cached
        A, B = self.batch_end_poses(Z)
        # both pushes in one batch of the primitive (its cost is mostly per call here)
        n = len(Z)
        starts = np.concatenate([np.broadcast_to(self.p_s, A.shape), B])
        ends = np.concatenate([A, np.broadcast_to(self.p_g, B.shape)])
        paths = self.primitive.shortest(starts, ends, self.radius)
        out = paths.length[:n] + paths.length[n:], paths.word[:n], paths.word[n:]
        if key is not None:
            if len(self._words) > 4096:
                self._words.clear()
            self._words[key] = out
        return out


def robot_discs(rear: float, front: float, width: float, count: int = ROBOT_DISCS) -> tuple[np.ndarray, float]:
    """Centres (count, 2) in the robot frame and the common radius of discs covering the
    footprint rectangle x in [-rear, front], |y| <= width / 2."""
    length = rear + front
    half = length / (2 * count)
    xs = -rear + half * (2 * np.arange(count) + 1)
    return np.stack([xs, np.zeros(count)], axis=1), float(np.hypot(half, 0.5 * width))


def carried_points(X_RO: np.ndarray, p_O: np.ndarray) -> np.ndarray:
    """Object-frame points p_O (n, 2) of the object carried at X_RO, in the robot frame."""
    c, s = np.cos(X_RO[2]), np.sin(X_RO[2])
    return X_RO[:2] + p_O @ np.array([[c, s], [-s, c]])
