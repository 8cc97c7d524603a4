"""The prerelocation program's inner loop, compiled with Numba.

Why compiled: a local solve evaluates the program at 30-60 points, one at a time (SNOPT
asks for one point per call), and each evaluation is a few hundred small operations on
3-vectors and 3x3 Jacobians: two CSC words with their gradients, the poses sampled along
both pushes, the room and clearance values at every body point and their smooth maxima.
In numpy each of those operations costs a microsecond of interpreter and dispatch, about
0.4 ms per evaluation, which was two thirds of the optimiser's time.  The same arithmetic in
scalar loops, compiled once (``cache=True`` keeps the machine code beside this file), takes
a few microseconds.  This module is the only implementation: `words.csc` and
`model.PrerelocationProgram.evaluate` call it.  With ``NUMBA_DISABLE_JIT=1`` it runs as
plain Python (slowly), which is how a debugger can step through it.

Conventions are those of `words` (CSC word turns t = +1 left / -1 right, turning circles
of a pose p at radius r centred at p / r + t n(θ)) and `model` (the rows and their order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
#: raw arc angles this close below 2π count as 0 (the primitive's WRAP_TOL)
WRAP_TOL = 1e-10
#: below this |V|^2 - 4 (normalised) an LSR / RSL straight is continued linearly in
#: |V|^2 - 4 instead of by the square root, whose gradient is infinite at tangency (the
#: optimiser keeps these words at |V|^2 - 4 >= 1e-4, so feasible points are exact)
P2_FLOOR = 2.5e-5
#: (first turn, last turn) of each CSC word code LSL 0, LSR 1, RSL 2, RSR 3 (+1 left)
CSC_TURN_TABLE = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])


@njit(cache=True)
def _wrap_pi(a: float) -> float:
    return a - TWO_PI * math.floor((a + math.pi) / TWO_PI)


@njit(cache=True)
def _on_branch(raw: float, use_ref: bool, ref: float) -> float:
    """The arc angle on the branch (ref - π, ref + π], or in [0, 2π) without a reference."""
    if not use_ref:
        a = raw % TWO_PI
        return 0.0 if a > TWO_PI - WRAP_TOL else a
    return ref + _wrap_pi(raw - ref)


@njit(cache=True)
def csc_into(A, B, r, t1, t3, use_ref, ref1, ref3, seg, dA, dB, dexA, dexB) -> float:
    """One CSC word (first turn t1, last turn t3) from pose A to pose B: writes the segment
    lengths (m, arcs signed on the branch `ref1`, `ref3` when `use_ref`) into seg (3,),
    their Jacobians w.r.t. A and B into dA, dB (3, 3) and the existence margin's gradients
    into dexA, dexB (3,); returns the margin (|V|^2 - 4 for LSR / RSL, 1 otherwise)."""
    ca, sa = math.cos(A[2]), math.sin(A[2])
    cb, sb = math.cos(B[2]), math.sin(B[2])
    # V = C_B - C_A (normalised); dV/d(xa, ya, θa) and dV/d(xb, yb, θb) by rows x, y
    Vx = (B[0] - A[0]) / r - t3 * sb + t1 * sa
    Vy = (B[1] - A[1]) / r + t3 * cb - t1 * ca
    dVa_x0, dVa_x1, dVa_x2 = -1.0 / r, 0.0, t1 * ca
    dVa_y0, dVa_y1, dVa_y2 = 0.0, -1.0 / r, t1 * sa
    dVb_x0, dVb_x1, dVb_x2 = 1.0 / r, 0.0, -t3 * cb
    dVb_y0, dVb_y1, dVb_y2 = 0.0, 1.0 / r, -t3 * sb
    S2 = max(Vx * Vx + Vy * Vy, 1e-24)
    phi = math.atan2(Vy, Vx)
    gphi0, gphi1 = -Vy / S2, Vx / S2  # dφ/dV
    if t1 == t3:
        p = math.sqrt(S2)
        gp0, gp1 = Vx / p, Vy / p
        psi = phi
        gpsi0, gpsi1 = gphi0, gphi1
        exist = 1.0
        for i in range(3):
            dexA[i] = 0.0
            dexB[i] = 0.0
    else:
        p2 = S2 - 4.0
        if p2 >= P2_FLOOR:
            p = math.sqrt(p2)
            dp = 1.0 / p
        else:  # beyond the tangency: continued linearly in p2 (bounded gradients)
            root = math.sqrt(P2_FLOOR)
            p = root + (p2 - P2_FLOOR) / (2.0 * root)
            dp = 1.0 / root
        gp0, gp1 = Vx * dp, Vy * dp
        # ψ = φ + t1 atan2(2, p); d atan2(2, p)/dp = -2 / (p^2 + 4)
        psi = phi + t1 * math.atan2(2.0, p)
        k = -2.0 * t1 / (p * p + 4.0)
        gpsi0, gpsi1 = gphi0 + k * gp0, gphi1 + k * gp1
        exist = p2
        dexA[0] = 2.0 * (Vx * dVa_x0 + Vy * dVa_y0)
        dexA[1] = 2.0 * (Vx * dVa_x1 + Vy * dVa_y1)
        dexA[2] = 2.0 * (Vx * dVa_x2 + Vy * dVa_y2)
        dexB[0] = 2.0 * (Vx * dVb_x0 + Vy * dVb_y0)
        dexB[1] = 2.0 * (Vx * dVb_x1 + Vy * dVb_y1)
        dexB[2] = 2.0 * (Vx * dVb_x2 + Vy * dVb_y2)
    a1 = _on_branch(t1 * (psi - A[2]), use_ref, ref1)
    a3 = _on_branch(t3 * (B[2] - psi), use_ref, ref3)
    seg[0], seg[1], seg[2] = r * a1, r * p, r * a3
    dVa_x = (dVa_x0, dVa_x1, dVa_x2)
    dVa_y = (dVa_y0, dVa_y1, dVa_y2)
    dVb_x = (dVb_x0, dVb_x1, dVb_x2)
    dVb_y = (dVb_y0, dVb_y1, dVb_y2)
    for i in range(3):
        dpsi_a = gpsi0 * dVa_x[i] + gpsi1 * dVa_y[i]
        dpsi_b = gpsi0 * dVb_x[i] + gpsi1 * dVb_y[i]
        own = 1.0 if i == 2 else 0.0
        dA[0, i] = r * t1 * (dpsi_a - own)
        dB[0, i] = r * t1 * dpsi_b
        dA[1, i] = r * (gp0 * dVa_x[i] + gp1 * dVa_y[i])
        dB[1, i] = r * (gp0 * dVb_x[i] + gp1 * dVb_y[i])
        dA[2, i] = -r * t3 * dpsi_a
        dB[2, i] = r * t3 * (own - dpsi_b)
    return exist


@njit(cache=True)
def offset_pose_into(z, X_OR, out, J) -> None:
    """out = compose(z, X_OR) (3,) without angle wrapping, J (3, 3) its Jacobian w.r.t. z."""
    c, s = math.cos(z[2]), math.sin(z[2])
    qx, qy = X_OR[0], X_OR[1]
    out[0] = z[0] + c * qx - s * qy
    out[1] = z[1] + s * qx + c * qy
    out[2] = z[2] + X_OR[2]
    J[0, 0], J[0, 1], J[0, 2] = 1.0, 0.0, -s * qx - c * qy
    J[1, 0], J[1, 1], J[1, 2] = 0.0, 1.0, c * qx - s * qy
    J[2, 0], J[2, 1], J[2, 2] = 0.0, 0.0, 1.0


@njit(cache=True)
def _matmul33(a, b, out) -> None:
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _vecmat3(v, m, out) -> None:
    for j in range(3):
        out[j] = v[0] * m[0, j] + v[1] * m[1, j] + v[2] * m[2, j]


@njit(cache=True)
def pushes(z, p_s, p_g, X_OR_k, X_OR_b, r, turns, use_branch, branch):
    """Both pushes at o_pre = z for the word pair of `turns` (4,) = (P1 first, P1 last,
    P2 first, P2 last): the departure pose B (3,) and its Jacobian JB (3, 3), the six
    segment lengths (6,) and their Jacobians w.r.t. z (6, 3), the two existence margins
    (2,) and their gradients (2, 3)."""
    A = np.empty(3)
    JA = np.empty((3, 3))
    B = np.empty(3)
    JB = np.empty((3, 3))
    offset_pose_into(z, X_OR_k, A, JA)
    offset_pose_into(z, X_OR_b, B, JB)
    seg6 = np.empty(6)
    dseg6 = np.empty((6, 3))
    exist = np.empty(2)
    dexist = np.empty((2, 3))
    seg = np.empty(3)
    dA = np.empty((3, 3))
    dB = np.empty((3, 3))
    dexA = np.empty(3)
    dexB = np.empty(3)
    J = np.empty((3, 3))
    g = np.empty(3)
    # P1: from the fixed p_s to A(z)
    exist[0] = csc_into(p_s, A, r, turns[0], turns[1], use_branch, branch[0], branch[1], seg, dA, dB, dexA, dexB)
    _matmul33(dB, JA, J)
    _vecmat3(dexB, JA, g)
    for i in range(3):
        seg6[i] = seg[i]
        dexist[0, i] = g[i]
        for c in range(3):
            dseg6[i, c] = J[i, c]
    # P2: from B(z) to the fixed p_g
    exist[1] = csc_into(B, p_g, r, turns[2], turns[3], use_branch, branch[2], branch[3], seg, dA, dB, dexA, dexB)
    _matmul33(dA, JB, J)
    _vecmat3(dexA, JB, g)
    for i in range(3):
        seg6[3 + i] = seg[i]
        dexist[1, i] = g[i]
        for c in range(3):
            dseg6[3 + i, c] = J[i, c]
    return B, JB, seg6, dseg6, exist, dexist


@njit(cache=True)
def _drive(X, dX, kap, L, dL, P, JP) -> None:
    """The pose P (3,) after driving L (m) at curvature kap from pose X, and its Jacobian JP
    (3, 3) w.r.t. z from X's (dX) and L's (dL, (3,)).  P and JP may be X and dX."""
    th = X[2]
    th1 = th + kap * L
    c0, s0 = math.cos(th), math.sin(th)
    c1, s1 = math.cos(th1), math.sin(th1)
    if kap != 0.0:
        dx, dy = (s1 - s0) / kap, -(c1 - c0) / kap
    else:
        dx, dy = L * c0, L * s0
    for d in range(3):  # column by column, so that JP may be dX
        dth = dX[2, d]
        JP[0, d] = dX[0, d] - dy * dth + c1 * dL[d]
        JP[1, d] = dX[1, d] + dx * dth + s1 * dL[d]
        JP[2, d] = dth + kap * dL[d]
    P[0], P[1], P[2] = X[0] + dx, X[1] + dy, th1


@njit(cache=True)
def samples(p_s, B, JB, seg6, dseg6, kappa6, counts):
    """Robot poses (S, 3) sampled along both pushes and their Jacobians (S, 3, 3) w.r.t. z:
    `counts` (6,) samples per segment, each at fractions 1/n, 2/n, ..., 1 of it; P1's
    samples first, then the departure pose B, then P2's.  Returns the poses, Jacobians and
    the number of P1 samples S1."""
    S1 = counts[0] + counts[1] + counts[2]
    S = S1 + 1 + counts[3] + counts[4] + counts[5]
    P = np.empty((S, 3))
    JP = np.empty((S, 3, 3))
    X = np.empty(3)
    dX = np.empty((3, 3))
    dL = np.empty(3)
    i = 0
    for push in range(2):
        if push == 0:
            for c in range(3):
                X[c] = p_s[c]
                for d in range(3):
                    dX[c, d] = 0.0
        else:
            for c in range(3):
                X[c] = B[c]
                for d in range(3):
                    dX[c, d] = JB[c, d]
                    JP[i, c, d] = JB[c, d]
                P[i, c] = B[c]
            i += 1
        for k in range(3):
            s = 3 * push + k
            n = counts[s]
            for m in range(1, n + 1):
                f = m / n
                for d in range(3):
                    dL[d] = f * dseg6[s, d]
                _drive(X, dX, kappa6[s], f * seg6[s], dL, P[i], JP[i])
                i += 1
            # the segment's end is the next one's start
            _drive(X, dX, kappa6[s], seg6[s], dseg6[s], X, dX)
    return P, JP, S1


@njit(cache=True)
def _smooth_max(values, jac, start, stop, sharpness, g, J, worst, row) -> None:
    """Kreisselmeier-Steinhauser aggregate of values[start:stop] (a smooth upper bound of
    their maximum, by at most log(n) / sharpness) into g[row], its gradient (from jac
    (n, 3)) into J[row] and the exact maximum into worst[row]."""
    top = -np.inf
    for i in range(start, stop):
        if values[i] > top:
            top = values[i]
    total = 0.0
    g0 = g1 = g2 = 0.0
    for i in range(start, stop):
        w = math.exp(sharpness * (values[i] - top))
        total += w
        g0 += w * jac[i, 0]
        g1 += w * jac[i, 1]
        g2 += w * jac[i, 2]
    g[row] = top + math.log(total) / sharpness
    J[row, 0], J[row, 1], J[row, 2] = g0 / total, g1 / total, g2 / total
    worst[row] = top


@njit(cache=True)
def sampled_rows(P, JP, S1, Q1, Q2, n_points, radii1, radii2, room, obstacles, obstacle_radii, sharpness):
    """The aggregated room rows (P1: xmin, ymin, xmax, ymax, then P2's) and clearance rows
    (P1: one per obstacle, then P2's) from the samples: values (rows,), Jacobians (rows, 3)
    and the exact worst values (rows,).  Q1, Q2 (n_points + discs, 2) are the body points
    then the disc centres of each push, in the robot frame; radii1, radii2 the discs'."""
    S = P.shape[0]
    n = n_points
    d = Q1.shape[0] - n
    o = obstacles.shape[0]
    rows = 8 + 2 * o
    g = np.empty(rows)
    J = np.empty((rows, 3))
    worst = np.empty(rows)
    wall_v = np.empty((4, S * n))
    wall_J = np.empty((4, S * n, 3))
    clear_v = np.empty((o, S * d))
    clear_J = np.empty((o, S * d, 3))
    xmin, ymin, xmax, ymax = room[0], room[1], room[2], room[3]
    for i in range(S):
        Q = Q1 if i < S1 else Q2
        radii = radii1 if i < S1 else radii2
        c, s = math.cos(P[i, 2]), math.sin(P[i, 2])
        for q in range(n + d):
            rx = c * Q[q, 0] - s * Q[q, 1]
            ry = s * Q[q, 0] + c * Q[q, 1]
            wx, wy = P[i, 0] + rx, P[i, 1] + ry
            if q < n:
                col = i * n + q
                wall_v[0, col], wall_v[1, col] = xmin - wx, ymin - wy
                wall_v[2, col], wall_v[3, col] = wx - xmax, wy - ymax
                for k in range(3):
                    jx = JP[i, 0, k] - ry * JP[i, 2, k]
                    jy = JP[i, 1, k] + rx * JP[i, 2, k]
                    wall_J[0, col, k], wall_J[1, col, k] = -jx, -jy
                    wall_J[2, col, k], wall_J[3, col, k] = jx, jy
            else:
                col = i * d + (q - n)
                jx0 = JP[i, 0, 0] - ry * JP[i, 2, 0]
                jx1 = JP[i, 0, 1] - ry * JP[i, 2, 1]
                jx2 = JP[i, 0, 2] - ry * JP[i, 2, 2]
                jy0 = JP[i, 1, 0] + rx * JP[i, 2, 0]
                jy1 = JP[i, 1, 1] + rx * JP[i, 2, 1]
                jy2 = JP[i, 1, 2] + rx * JP[i, 2, 2]
                for b in range(o):
                    dx = wx - obstacles[b, 0]
                    dy = wy - obstacles[b, 1]
                    dist = math.sqrt(dx * dx + dy * dy + 1e-12)
                    clear_v[b, col] = radii[q - n] + obstacle_radii[b] - dist
                    clear_J[b, col, 0] = -(dx * jx0 + dy * jy0) / dist
                    clear_J[b, col, 1] = -(dx * jx1 + dy * jy1) / dist
                    clear_J[b, col, 2] = -(dx * jx2 + dy * jy2) / dist
    for w in range(4):
        _smooth_max(wall_v[w], wall_J[w], 0, S1 * n, sharpness, g, J, worst, w)
        _smooth_max(wall_v[w], wall_J[w], S1 * n, S * n, sharpness, g, J, worst, 4 + w)
    for b in range(o):
        _smooth_max(clear_v[b], clear_J[b], 0, S1 * d, sharpness, g, J, worst, 8 + b)
        _smooth_max(clear_v[b], clear_J[b], S1 * d, S * d, sharpness, g, J, worst, 8 + o + b)
    return g, J, worst


@njit(cache=True)
def evaluate(
    z,
    p_s,
    p_g,
    X_OR_k,
    X_OR_b,
    r,
    turns,
    use_branch,
    branch,
    opposite,
    min_push,
    exist_margin,
    constrained,
    kappa6,
    counts,
    Q1,
    Q2,
    n_points,
    radii1,
    radii2,
    room,
    obstacles,
    obstacle_radii,
    sharpness,
):
    """Cost, gradient and every constraint row at z (see `model.PrerelocationProgram.evaluate`
    for the rows).  `opposite` (2,) says which of the two words are LSR / RSL (with an
    existence row).  Returns (cost, grad, seg6, dseg6, exist, dexist, g, J, worst)."""
    B, JB, seg6, dseg6, exist, dexist = pushes(z, p_s, p_g, X_OR_k, X_OR_b, r, turns, use_branch, branch)
    # a turn is never of negative length: where arc >= 0 is violated the cost counts |arc|,
    # so that the solver gains nothing by violating it
    sg = np.ones(6)
    for i in (0, 2, 3, 5):
        if seg6[i] < 0.0:
            sg[i] = -1.0
    cost = 0.0
    grad = np.zeros(3)
    push1 = 0.0
    dpush1 = np.zeros(3)
    for i in range(6):
        cost += sg[i] * seg6[i]
        for c in range(3):
            grad[c] += sg[i] * dseg6[i, c]
        if i < 3:
            push1 += sg[i] * seg6[i]
            for c in range(3):
                dpush1[c] += sg[i] * dseg6[i, c]
    n_exist = int(opposite[0]) + int(opposite[1])
    if constrained:
        P, JP, S1 = samples(p_s, B, JB, seg6, dseg6, kappa6, counts)
        rg, rJ, rw = sampled_rows(
            P, JP, S1, Q1, Q2, n_points, radii1, radii2, room, obstacles, obstacle_radii, sharpness
        )
    else:
        rg, rJ, rw = np.empty(0), np.empty((0, 3)), np.empty(0)
    rows = 5 + n_exist + rg.shape[0]
    g = np.empty(rows)
    J = np.empty((rows, 3))
    worst = np.empty(rows)
    arc_index = (0, 2, 3, 5)
    for a in range(4):
        s = arc_index[a]
        g[a] = seg6[s]
        worst[a] = -seg6[s]
        for c in range(3):
            J[a, c] = dseg6[s, c]
    g[4] = push1
    worst[4] = min_push - push1
    for c in range(3):
        J[4, c] = dpush1[c]
    row = 5
    for w in range(2):
        if opposite[w]:
            g[row] = exist[w]
            worst[row] = exist_margin - exist[w]
            for c in range(3):
                J[row, c] = dexist[w, c]
            row += 1
    for i in range(rg.shape[0]):
        g[row + i] = rg[i]
        worst[row + i] = rw[i]
        for c in range(3):
            J[row + i, c] = rJ[i, c]
    return cost, grad, seg6, dseg6, exist, dexist, g, J, worst


@njit(cache=True)
def best_csc(A, B, r) -> tuple[int, float]:
    """The shortest CSC word code from A to B (LSL 0, LSR 1, RSL 2, RSR 3) and its length
    (ties: the lower code); arcs in [0, 2π)."""
    seg = np.empty(3)
    dA = np.empty((3, 3))
    dB = np.empty((3, 3))
    dexA = np.empty(3)
    dexB = np.empty(3)
    best, length = 0, np.inf
    for w in range(4):
        exist = csc_into(A, B, r, CSC_TURN_TABLE[w, 0], CSC_TURN_TABLE[w, 1], False, 0.0, 0.0, seg, dA, dB, dexA, dexB)
        total = seg[0] + seg[1] + seg[2] if exist >= 0.0 else np.inf
        if total < length - 1e-12:
            best, length = w, total
    return best, length
