"""Micro-benchmark of a `MotionPrimitive`'s batched `shortest`, optionally against OMPL.

Used by the CLI command `relotamp bench-primitives`.  The primitive is passed in as an
instance, so this module depends only on the interface.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from relotamp.interfaces.motion_primitive import MotionPrimitive

__all__ = ["benchmark_primitive", "format_rows", "random_poses"]

#: The benchmark room (metres), as in the paper's experiments.
ROOM_X = 4.0
ROOM_Y = 5.2


def random_poses(n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` uniformly random poses (x, y, theta) in the 4 x 5.2 m room."""
    return np.column_stack(
        [
            rng.uniform(0.0, ROOM_X, n),
            rng.uniform(0.0, ROOM_Y, n),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )


def _best_time(fn, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _repeats_for(n: int) -> int:
    # More repeats for small batches (noisier), at least 3.
    return max(3, min(50, 2_000_000 // max(n, 1) // 20))


def _ompl_us_per_pair(A: np.ndarray, B: np.ndarray, radius: float) -> float | None:
    """OMPL's DubinsStateSpace.distance called once per pair from Python, µs per pair."""
    try:
        from ompl import base as ob
    except ImportError:
        return None
    space = ob.DubinsStateSpace(radius)
    states = []
    for X in (A, B):
        column = []
        for x, y, th in X:
            s = space.allocState()
            s.setX(float(x))
            s.setY(float(y))
            s.setYaw(float(th))
            column.append(s)
        states.append(column)
    pairs = list(zip(states[0], states[1], strict=True))
    distance = space.distance

    def run():
        for a, b in pairs:
            distance(a, b)

    best = _best_time(run, 3)
    return best / len(A) * 1e6


def benchmark_primitive(
    primitive: MotionPrimitive,
    sizes: tuple[int, ...] = (1000, 10000, 100000),
    radius: float = 1.43,
    seed: int = 0,
    ompl_pairs: int = 2000,
) -> list[dict[str, Any]]:
    """Time `primitive.shortest` per pose pair at each batch size (best of a few repeats).

    Poses are uniformly random in a 4 x 5.2 m room.  If the `ompl` Python bindings are
    importable, also time OMPL's `DubinsStateSpace.distance` called once per pair from
    Python on `ompl_pairs` pairs, and report each batch size's ratio ours / OMPL.

    Returns one row per measurement: `{"implementation", "pairs", "repeats", "total_ms",
    "us_per_pair", "ratio_vs_ompl"}` (ratio is None for the OMPL row or without OMPL).
    """
    rng = np.random.default_rng(seed)
    name = type(primitive).__name__
    rows: list[dict[str, Any]] = []
    for n in sizes:
        n = int(n)
        if n <= 0:
            raise ValueError(f"batch sizes must be positive, got {n}")
        A = random_poses(n, rng)
        B = random_poses(n, rng)
        primitive.shortest(A[:10], B[:10], radius)  # warm-up
        repeats = _repeats_for(n)
        best = _best_time(lambda A=A, B=B: primitive.shortest(A, B, radius), repeats)
        rows.append(
            {
                "implementation": f"{name}.shortest (batched)",
                "pairs": n,
                "repeats": repeats,
                "total_ms": best * 1e3,
                "us_per_pair": best / n * 1e6,
                "ratio_vs_ompl": None,
            }
        )
    if ompl_pairs > 0:
        A = random_poses(int(ompl_pairs), rng)
        B = random_poses(int(ompl_pairs), rng)
        us = _ompl_us_per_pair(A, B, radius)
        if us is not None:
            for row in rows:
                row["ratio_vs_ompl"] = row["us_per_pair"] / us
            rows.append(
                {
                    "implementation": "ompl DubinsStateSpace.distance (per call)",
                    "pairs": int(ompl_pairs),
                    "repeats": 3,
                    "total_ms": us * ompl_pairs * 1e-3,
                    "us_per_pair": us,
                    "ratio_vs_ompl": None,
                }
            )
    return rows


def format_rows(rows: list[dict[str, Any]]) -> str:
    """A plain-text table of `benchmark_primitive` rows."""
    header = ("implementation", "pairs", "total ms", "us/pair", "ours/ompl")
    body = []
    for row in rows:
        ratio = row.get("ratio_vs_ompl")
        body.append(
            (
                str(row["implementation"]),
                f"{row['pairs']:d}",
                f"{row['total_ms']:.3f}",
                f"{row['us_per_pair']:.4f}",
                "-" if ratio is None else f"{ratio:.3f}",
            )
        )
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(header)]

    def line(cells):
        first = cells[0].ljust(widths[0])
        rest = [c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join([first, *rest])

    out = [line(header), "  ".join("-" * w for w in widths)]
    out.extend(line(b) for b in body)
    return "\n".join(out)
