"""The prerelocation program in numpy: cost, gradient and smooth constraints (no pydrake).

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
surrogates for the exact sweep, which is checked afterwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from relotamp.interfaces import MotionPrimitive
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
    c, s = math.cos(z[2]), math.sin(z[2])
    qx, qy = X_OR[0], X_OR[1]
    J = np.array([[1.0, 0.0, -s * qx - c * qy], [0.0, 1.0, c * qx - s * qy], [0.0, 0.0, 1.0]])
    return np.array([z[0] + c * qx - s * qy, z[1] + s * qx + c * qy, z[2] + X_OR[2]]), J


def _advance(X: np.ndarray, dX: np.ndarray, lengths: np.ndarray, dlengths: np.ndarray, kappa: np.ndarray, turning, inv):
    """Poses (n, 3) after driving lengths[i] at curvature kappa[i] from X[i] (n, 3), and
    their Jacobians (n, 3, 3) w.r.t. z given dX/dz (n, 3, 3) and dlengths/dz (n, 3);
    `turning` (kappa != 0) and `inv` (1 / kappa, 0 on straights) are the layout's."""
    th = X[:, 2]
    th1 = th + kappa * lengths
    c0, s0 = np.cos(th), np.sin(th)
    c1, s1 = np.cos(th1), np.sin(th1)
    dx = np.where(turning, (s1 - s0) * inv, lengths * c0)
    dy = np.where(turning, -(c1 - c0) * inv, lengths * s0)
    P = np.empty(X.shape)  # filled column by column: cheaper than np.stack at this size
    P[:, 0] = X[:, 0] + dx
    P[:, 1] = X[:, 1] + dy
    P[:, 2] = th1
    # d/dθ of the displacement is the displacement rotated by +90 degrees
    dth = dX[:, 2, :]
    J = dX.copy()
    J[:, 0, :] += -dy[:, None] * dth + c1[:, None] * dlengths
    J[:, 1, :] += dx[:, None] * dth + s1[:, None] * dlengths
    J[:, 2, :] += kappa[:, None] * dlengths
    return P, J


def _segment_starts(p_s, B, JB, seg6, dseg6, kappa6):
    """Start poses (6, 3) and their Jacobians (6, 3, 3) of the six segments of P1 (from
    the fixed p_s) and P2 (from B(z)), in plain Python floats (two steps each)."""
    seg, dseg, kappa = seg6.tolist(), dseg6.tolist(), kappa6.tolist()
    starts, jacs = [], []
    for push, (X0, dX0) in enumerate(((p_s, None), (B, JB))):
        x, y, th = float(X0[0]), float(X0[1]), float(X0[2])
        dX = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]] if dX0 is None else dX0.tolist()
        for k in range(3):
            i = 3 * push + k
            starts.append((x, y, th))
            jacs.append(dX)
            if k == 2:
                break
            L, (l0, l1, l2), kap = seg[i], dseg[i], kappa[i]
            c0, s0 = math.cos(th), math.sin(th)
            th1 = th + kap * L
            c1, s1 = math.cos(th1), math.sin(th1)
            if kap != 0.0:
                dx, dy = (s1 - s0) / kap, -(c1 - c0) / kap
            else:
                dx, dy = L * c0, L * s0
            (a0, a1, a2), (b0, b1, b2), (t0, t1, t2) = dX
            dX = [
                [a0 - dy * t0 + c1 * l0, a1 - dy * t1 + c1 * l1, a2 - dy * t2 + c1 * l2],
                [b0 + dx * t0 + s1 * l0, b1 + dx * t1 + s1 * l1, b2 + dx * t2 + s1 * l2],
                [t0 + kap * l0, t1 + kap * l1, t2 + kap * l2],
            ]
            x, y, th = x + dx, y + dy, th1
    return np.array(starts), np.array(jacs)


def sample_counts(seg: np.ndarray) -> tuple[int, int, int]:
    """Samples per segment for segment lengths `seg` (3,): arcs every ARC_SPACING m, the
    straight at its end."""

    def arc(length: float) -> int:
        return int(min(MAX_ARC_SAMPLES, max(1, np.ceil(abs(length) / ARC_SPACING))))

    return arc(seg[0]), 1, arc(seg[2])


@dataclass(frozen=True)
class Body:
    """What moves with the robot during one push, in the robot frame: points that must stay
    in the room (footprint corners, carried object's vertices) and covering discs."""

    points: np.ndarray  # (n, 2)
    discs: np.ndarray  # (d, 2)
    radii: np.ndarray  # (d,)


@dataclass(frozen=True)
class _Index:
    """Per word pair and layout: how the samples of both pushes are batched (`_index`)."""

    kappa6: np.ndarray
    seg_of: np.ndarray
    frac: np.ndarray
    kappa: np.ndarray
    turning: np.ndarray
    inv: np.ndarray
    S1: int
    Q: np.ndarray
    radii: np.ndarray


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
    #: memos of what depends only on the words, layout and z (not on the obstacles or
    #: `constrained`), shared by the programs made with `unconstrained` / `with_obstacles`
    _indices: dict = field(default_factory=dict, repr=False)
    _words: dict = field(default_factory=dict, repr=False)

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
        return Layout(sample_counts(seg1), sample_counts(seg2))

    # --- constraints -------------------------------------------------------------------
    def bounds(self, words: tuple[int, int], layout: Layout | None = None) -> tuple[np.ndarray, np.ndarray]:
        """lo, hi of the rows of `evaluate`: word rows >= 0, aggregated rows <= 0."""
        exist = sum(w in OPPOSITE_WORDS for w in words)
        ks = 2 * (4 + len(self.obstacles)) if self.constrained else 0
        lo = np.concatenate([np.zeros(4), [self.min_push], np.full(exist, EXIST_MARGIN), np.full(ks, -np.inf)])
        hi = np.concatenate([np.full(5 + exist, np.inf), np.zeros(ks)])
        return lo, hi

    def _index(self, words: tuple[int, int], layout: Layout):
        """Arrays batching every sample of both pushes (memoised per words and layout): the
        curvature of the six segments; per sample its segment, fraction of it, curvature
        (with `kappa != 0` and 1 / kappa); the number of P1 samples S1 (sample S1 is the
        departure pose: segment 3 at fraction 0); the body points and discs of each sample
        (S, n + d, 2) and the discs' radii; the split of the flattened room and clearance
        values between the two pushes."""
        key = (words, layout)
        cached = self._indices.get(key)
        if cached is None:
            turns = [CSC_TURNS[w] for w in words]
            kappa6 = np.array([turns[0][0], 0.0, turns[0][1], turns[1][0], 0.0, turns[1][1]]) / self.radius
            counts = layout.counts1 + layout.counts2
            S1 = sum(layout.counts1)
            S2 = 1 + sum(layout.counts2)  # with the departure pose
            seg_of = np.repeat(np.arange(6), counts)
            frac = np.concatenate([np.arange(1, n + 1) / n for n in counts])
            seg_of = np.insert(seg_of, S1, 3)
            frac = np.insert(frac, S1, 0.0)
            kappa = kappa6[seg_of]
            turning = kappa != 0.0
            inv = np.where(turning, 1.0 / np.where(turning, kappa, 1.0), 0.0)
            q1 = np.concatenate([self.body1.points, self.body1.discs])
            q2 = np.concatenate([self.body2.points, self.body2.discs])
            Q = np.concatenate([np.repeat(q1[None], S1, 0), np.repeat(q2[None], S2, 0)])
            radii = np.concatenate([np.repeat(self.body1.radii[None], S1, 0), np.repeat(self.body2.radii[None], S2, 0)])
            cached = _Index(kappa6, seg_of, frac, kappa, turning, inv, S1, Q, radii)
            if len(self._indices) > 64:
                self._indices.clear()
            self._indices[key] = cached
        return cached

    def _sampled_rows(self, P: np.ndarray, JP: np.ndarray, S1: int, Q: np.ndarray, radii: np.ndarray):
        """Aggregated rows of both pushes from the samples P (S, 3) and their Jacobians:
        room rows (P1: xmin, ymin, xmax, ymax, then P2), then clearance rows (P1: one per
        obstacle, then P2); with Jacobians and the exact worst values."""
        n = len(self.body1.points)
        c, s = np.cos(P[:, 2])[:, None], np.sin(P[:, 2])[:, None]
        qx, qy = Q[..., 0], Q[..., 1]
        rx = c * qx - s * qy  # (S, n + d) rotated offsets
        ry = s * qx + c * qy
        wx = P[:, 0, None] + rx
        wy = P[:, 1, None] + ry
        Jx = JP[:, None, 0, :] - ry[..., None] * JP[:, None, 2, :]  # (S, n + d, 3)
        Jy = JP[:, None, 1, :] + rx[..., None] * JP[:, None, 2, :]
        xmin, ymin, xmax, ymax = self.room
        px, py, pJx, pJy = wx[:, :n], wy[:, :n], Jx[:, :n], Jy[:, :n]
        walls = np.empty((4, *px.shape))  # (4, S, n)
        walls[0], walls[1], walls[2], walls[3] = xmin - px, ymin - py, px - xmax, py - ymax
        walls_J = np.empty((4, *pJx.shape))
        walls_J[0], walls_J[1], walls_J[2], walls_J[3] = -pJx, -pJy, pJx, pJy
        walls, walls_J = walls.reshape(4, -1), walls_J.reshape(4, -1, 3)
        g, J, worst = smooth_max_split(walls, walls_J, S1 * n)
        g, J, worst = [g], [J], [worst]
        o = len(self.obstacles)
        if o:
            cx, cy, cJx, cJy = wx[:, n:], wy[:, n:], Jx[:, n:], Jy[:, n:]  # (S, d)
            d = cx.shape[1]
            dx = cx[None] - self.obstacles[:, 0, None, None]  # (o, S, d)
            dy = cy[None] - self.obstacles[:, 1, None, None]
            dist = np.sqrt(dx * dx + dy * dy + 1e-12)
            v = (radii[None] + self.obstacle_radii[:, None, None] - dist).reshape(o, -1)
            vJ = (-(dx[..., None] * cJx[None] + dy[..., None] * cJy[None]) / dist[..., None]).reshape(o, -1, 3)
            a, b, t = smooth_max_split(v, vJ, S1 * d)
            g.append(a)
            J.append(b)
            worst.append(t)
        return g, J, worst

    def evaluate(self, z: np.ndarray, words: tuple[int, int], branch, layout: Layout) -> Evaluation:
        """Cost, its analytic gradient, and every constraint row with its Jacobian at z.
        `branch` holds the reference arc angles (rad) that keep the arcs continuous.  Rows:
        the word rows, the room rows of P1 and P2, the clearance rows of P1 and P2."""
        z = np.asarray(z, dtype=float)
        (A, JA, B, JB), (seg1, J1, ex1, dex1), (seg2, J2, ex2, dex2) = self.segments(z, words, branch)
        # a turn is never of negative length: where arc >= 0 is violated the cost counts
        # |arc|, so that the solver gains nothing by violating it
        sg1 = np.array([np.sign(seg1[0]) or 1.0, 1.0, np.sign(seg1[2]) or 1.0])
        sg2 = np.array([np.sign(seg2[0]) or 1.0, 1.0, np.sign(seg2[2]) or 1.0])
        arcs = np.array([seg1[0], seg1[2], seg2[0], seg2[2]])
        arcs_jac = np.array([J1[0], J1[2], J2[0], J2[2]])
        exist = np.array([ex1, ex2])
        exist_jac = np.array([dex1, dex2])
        push1 = float(sg1 @ seg1)
        g = [arcs, [push1]]
        J = [arcs_jac, (sg1 @ J1)[None]]
        worst = [-arcs, [self.min_push - push1]]
        for i, w in enumerate(words):
            if w in OPPOSITE_WORDS:
                g.append(exist[i : i + 1])
                J.append(exist_jac[i : i + 1])
                worst.append(EXIST_MARGIN - exist[i : i + 1])
        rg, rJ, rw = self._sampled(B, JB, seg1, J1, seg2, J2, words, layout) if self.constrained else ([], [], [])
        return Evaluation(
            cost=float(sg1 @ seg1 + sg2 @ seg2),
            grad=sg1 @ J1 + sg2 @ J2,
            arcs=arcs,
            arcs_jac=arcs_jac,
            exist=exist,
            exist_jac=exist_jac,
            g=np.concatenate(g + rg),
            J=np.concatenate(J + rJ),
            worst=np.concatenate(worst + rw),
        )

    def sample_poses(self, z: np.ndarray, words: tuple[int, int], branch, layout: Layout):
        """Robot poses (S, 3) sampled along both pushes at z (P1's, then P2's from its
        departure pose), their Jacobians (S, 3, 3), and the number of P1 samples."""
        (_, _, B, JB), (seg1, J1, *_), (seg2, J2, *_) = self.segments(np.asarray(z, dtype=float), words, branch)
        return self._samples(B, JB, seg1, J1, seg2, J2, words, layout)

    def _sampled(self, B, JB, seg1, J1, seg2, J2, words, layout):
        """The room and clearance rows from poses sampled along both pushes."""
        P, JP, S1 = self._samples(B, JB, seg1, J1, seg2, J2, words, layout)
        ix = self._index(words, layout)
        return self._sampled_rows(P, JP, S1, ix.Q, ix.radii)

    def _samples(self, B, JB, seg1, J1, seg2, J2, words, layout):
        # every sample of both pushes in one batch, from the six segment starts
        ix = self._index(words, layout)
        seg6 = np.concatenate([seg1, seg2])
        dseg6 = np.concatenate([J1, J2])
        start6, dstart6 = _segment_starts(self.p_s, B, JB, seg6, dseg6, ix.kappa6)
        frac = ix.frac
        P, JP = _advance(
            start6[ix.seg_of],
            dstart6[ix.seg_of],
            frac * seg6[ix.seg_of],
            frac[:, None] * dseg6[ix.seg_of],
            ix.kappa,
            ix.turning,
            ix.inv,
        )
        return P, JP, ix.S1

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
        o = len(self.obstacles)
        words = self.best_words(z)
        e = self.evaluate(z, words, None, self.layout(z, words))
        near = (e.worst[-2 * o :].reshape(2, o) > -distance).any(axis=0) if o else np.zeros(0, dtype=bool)
        return near, max(0.0, float(e.worst.max()))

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
        p1 = self.primitive.shortest(np.broadcast_to(self.p_s, A.shape), A, self.radius)
        p2 = self.primitive.shortest(B, np.broadcast_to(self.p_g, B.shape), self.radius)
        out = p1.length + p2.length, p1.word, p2.word
        if key is not None:
            if len(self._words) > 4096:
                self._words.clear()
            self._words[key] = out
        return out


def smooth_max_rows(values: np.ndarray, jac: np.ndarray, sharpness: float = KS_SHARPNESS):
    """Kreisselmeier-Steinhauser aggregate of each row of constraint values (r, n) (m): a
    smooth upper bound of the row's maximum (by at most log(n) / sharpness), its gradient
    (r, 3) from the Jacobians (r, n, 3), and the exact maxima (r,)."""
    top = values.max(axis=1)
    w = np.exp(sharpness * (values - top[:, None]))
    total = w.sum(axis=1)
    grad = np.einsum("rn,rnk->rk", w, jac) / total[:, None]
    return top + np.log(total) / sharpness, grad, top


def smooth_max_split(values: np.ndarray, jac: np.ndarray, split: int, sharpness: float = KS_SHARPNESS):
    """`smooth_max_rows` of the two parts [:split] and [split:] of each row (r, n) at once:
    the aggregates (2 r,), their gradients (2 r, 3) and exact maxima (2 r,), part 0's rows
    first."""
    idx = [0, split]
    top = np.maximum.reduceat(values, idx, axis=1)  # (r, 2)
    w = np.exp(sharpness * (values - np.repeat(top, (split, values.shape[1] - split), axis=1)))
    total = np.add.reduceat(w, idx, axis=1)
    grad = np.add.reduceat(w[..., None] * jac, idx, axis=1) / total[..., None]  # (r, 2, 3)
    return (top + np.log(total) / sharpness).T.reshape(-1), grad.transpose(1, 0, 2).reshape(-1, 3), top.T.reshape(-1)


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
