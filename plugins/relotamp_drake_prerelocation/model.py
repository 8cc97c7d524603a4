"""The prerelocation program in numpy: cost, gradient and smooth constraints (no pydrake).

Decision variables z = o_pre = (x, y, theta), the object's intermediate pose.  Every pose the
program talks about is a rigid offset of z: the pushing pose of face f is
X_WR = compose(z, X_OR_f) and a body point q (object vertex, robot corner, disc centre in
the object frame) is at (x, y) + R(theta) q.  So each is affine in (x, y) and trigonometric
in theta, and its Jacobian is closed-form.

Cost (paper eq. 1-3), with the Dubins words w1, w2 held fixed (smooth within a word):

    f(z) = L_w1(p_s, A(z)) + L_w2(B(z), p_g),   A(z) = z * X_OR_k,   B(z) = z * X_OR_b

and, by the chain rule through the primitive's analytic end-pose gradient,

    grad f = J_k(z)^T dL_w1/dX_end + J_b(z)^T dL_w2/dX_start.

Constraints (smooth surrogates of eq. 4-5 at the two contacts; the whole sweeps are
checked exactly afterwards):

* the object's centre in the room shrunk by its circumradius (a bounding box on x, y);
* the object's vertices and the robot's footprint corners at A(z) and B(z) in the room
  (exact containment of these convex shapes, smooth);
* the object's bounding disc and a three-disc cover of the robot at A(z) and B(z) clear of
  every other object's bounding disc: |c_d(z) - c_i|^2 >= (r_d + r_i)^2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relotamp.interfaces import MotionPrimitive

#: robot footprint covered by this many discs along its length
ROBOT_DISCS = 3
#: stand-in value where a fixed word does not exist (keeps the solvers' arithmetic finite)
NO_WORD_COST = 1e3


def rigid_points(z: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions (n, 2) of object-frame points q (n, 2) at pose z, and their
    derivative w.r.t. theta (n, 2) (w.r.t. x and y it is the identity)."""
    c, s = np.cos(z[2]), np.sin(z[2])
    qx, qy = q[:, 0], q[:, 1]
    pos = np.stack([z[0] + c * qx - s * qy, z[1] + s * qx + c * qy], axis=1)
    dth = np.stack([-s * qx - c * qy, c * qx - s * qy], axis=1)
    return pos, dth


def offset_pose(z: np.ndarray, X_OR: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """compose(z, X_OR) (3,) without angle wrapping, and its Jacobian (3, 3) w.r.t. z."""
    pos, dth = rigid_points(z, X_OR[None, :2])
    J = np.eye(3)
    J[:2, 2] = dth[0]
    return np.array([pos[0, 0], pos[0, 1], z[2] + X_OR[2]]), J


@dataclass
class CostModel:
    """L(P1) + L(P2) as a function of o_pre for one (start face k, departure face b) and
    one pair of robot poses p_s (start pushing pose) and p_g (goal pushing pose)."""

    primitive: MotionPrimitive
    radius: float
    p_s: np.ndarray
    p_g: np.ndarray
    X_OR_k: np.ndarray
    X_OR_b: np.ndarray

    def end_poses(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A, JA = offset_pose(z, self.X_OR_k)
        B, JB = offset_pose(z, self.X_OR_b)
        return A, JA, B, JB

    def fixed(self, z: np.ndarray, w1: int, w2: int) -> tuple[float, np.ndarray]:
        """Fixed-word cost and its analytic gradient (3,); NaN gradient entries where the
        length is not differentiable, `NO_WORD_COST` where a word does not exist."""
        A, JA, B, JB = self.end_poses(np.asarray(z, dtype=float))
        L1, _, dA1 = self.primitive.word_length_gradient(self.p_s, A, w1, self.radius)
        L2, dA2, _ = self.primitive.word_length_gradient(B, self.p_g, w2, self.radius)
        total = float(L1[0] + L2[0])
        if not np.isfinite(total):
            return NO_WORD_COST, np.zeros(3)
        return total, JA.T @ dA1[0] + JB.T @ dA2[0]

    def fixed_lengths(self, Z: np.ndarray, w1: int, w2: int) -> np.ndarray:
        """Fixed-word costs (N,) of many o_pre (N, 3) (inf where a word does not exist)."""
        A, B = self.batch_end_poses(Z)
        return self.primitive.word_length(self.p_s, A, w1, self.radius)[0] + self.primitive.word_length(
            B, self.p_g, w2, self.radius
        )[0]

    def batch_end_poses(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Z = np.asarray(Z, dtype=float).reshape(-1, 3)
        out = []
        for X_OR in (self.X_OR_k, self.X_OR_b):
            c, s = np.cos(Z[:, 2]), np.sin(Z[:, 2])
            out.append(
                np.stack(
                    [
                        Z[:, 0] + c * X_OR[0] - s * X_OR[1],
                        Z[:, 1] + s * X_OR[0] + c * X_OR[1],
                        Z[:, 2] + X_OR[2],
                    ],
                    axis=1,
                )
            )
        return out[0], out[1]

    def shortest(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shortest-path cost (N,) of many o_pre (N, 3) and the words (N,), (N,) of P1, P2."""
        A, B = self.batch_end_poses(Z)
        p1 = self.primitive.shortest(np.broadcast_to(self.p_s, A.shape), A, self.radius)
        p2 = self.primitive.shortest(B, np.broadcast_to(self.p_g, B.shape), self.radius)
        return p1.length + p2.length, p1.word, p2.word


@dataclass
class ConstraintModel:
    """The smooth constraints of one (k, b) problem as lo <= g(z) <= hi, with g's Jacobian."""

    points: np.ndarray  # (n, 2) object-frame points that must stay in the room
    room: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax (margin applied)
    discs: np.ndarray  # (d, 2) object-frame disc centres
    disc_radii: np.ndarray  # (d,)
    obstacles: np.ndarray  # (o, 2) obstacle disc centres (world)
    obstacle_radii: np.ndarray  # (o,)

    @property
    def size(self) -> int:
        return 2 * len(self.points) + len(self.discs) * len(self.obstacles)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        xmin, ymin, xmax, ymax = self.room
        n = len(self.points)
        lo = np.concatenate([np.full(n, xmin), np.full(n, ymin)])
        hi = np.concatenate([np.full(n, xmax), np.full(n, ymax)])
        need = (self.disc_radii[:, None] + self.obstacle_radii[None, :]) ** 2
        return np.concatenate([lo, need.ravel()]), np.concatenate([hi, np.full(need.size, np.inf)])

    def evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g(z) (size,) and dg/dz (size, 3)."""
        z = np.asarray(z, dtype=float)
        n = len(self.points)
        pos, dth = rigid_points(z, self.points)
        J = np.zeros((self.size, 3))
        J[:n, 0] = 1.0
        J[n : 2 * n, 1] = 1.0
        J[:n, 2] = dth[:, 0]
        J[n : 2 * n, 2] = dth[:, 1]
        values = [pos[:, 0], pos[:, 1]]
        if len(self.obstacles) and len(self.discs):
            cpos, cdth = rigid_points(z, self.discs)
            d = cpos[:, None, :] - self.obstacles[None, :, :]  # (d, o, 2)
            values.append((d**2).sum(-1).ravel())
            rows = slice(2 * n, None)
            J[rows, 0] = (2 * d[..., 0]).ravel()
            J[rows, 1] = (2 * d[..., 1]).ravel()
            J[rows, 2] = (2 * (d * cdth[:, None, :]).sum(-1)).ravel()
        return np.concatenate(values), J

    def violation(self, Z: np.ndarray) -> np.ndarray:
        """Largest constraint violation (N,) of many o_pre (N, 3) (0 when feasible)."""
        lo, hi = self.bounds()
        out = []
        for z in np.asarray(Z, dtype=float).reshape(-1, 3):
            g, _ = self.evaluate(z)
            out.append(max(0.0, float(np.max(lo - g, initial=0.0)), float(np.max(g - hi, initial=0.0))))
        return np.array(out)


def robot_discs(rear: float, front: float, width: float, count: int = ROBOT_DISCS) -> tuple[np.ndarray, float]:
    """Centres (count, 2) in the robot frame and the common radius of discs covering the
    footprint rectangle x in [-rear, front], |y| <= width / 2."""
    length = rear + front
    half = length / (2 * count)
    xs = -rear + half * (2 * np.arange(count) + 1)
    return np.stack([xs, np.zeros(count)], axis=1), float(np.hypot(half, 0.5 * width))


def in_object_frame(X_OR: np.ndarray, p_R: np.ndarray) -> np.ndarray:
    """Robot-frame points p_R (n, 2) of a robot at X_OR (pose in the object frame)."""
    c, s = np.cos(X_OR[2]), np.sin(X_OR[2])
    return X_OR[:2] + p_R @ np.array([[c, s], [-s, c]])
