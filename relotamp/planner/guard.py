"""The boundary between the planner and its components (plugins): an exception raised by a
component ends the run with a `ComponentError` naming the component (kind, name), the
plugin and distribution that provide it, and the exception; what a component returns is
checked before the planner uses it (finite numbers, poses inside the room).

The checks only refuse answers that no plan could use (they never change a valid one), so
plans stay the same.  The CLI prints a `ComponentError` as one message, exit code 1; the
traceback with `--debug`.
"""

from __future__ import annotations

import contextlib
import math
import traceback
from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from relotamp.errors import ComponentError, RelotampError

if TYPE_CHECKING:
    from relotamp.registry import ComponentEntry


def describe(entry: ComponentEntry | None, kind: str, name: str | None = None) -> str:
    """ "optimizer 'drake-boss' (plugin 'drake_prerelocation', relotamp 0.1.0)"."""
    if entry is None:
        return f"{kind.replace('_', ' ')} '{name or '?'}'"
    return (
        f"{entry.kind.replace('_', ' ')} '{entry.name}' "
        f"(plugin '{entry.plugin}', distribution {entry.distribution} {entry.version})"
    )


def _package(entry: ComponentEntry) -> str:
    return (getattr(entry.factory, "__module__", None) or "").split(".")[0]


def culprit(exc: BaseException, called: ComponentEntry | None, others: Iterable[Any] = ()) -> ComponentEntry | None:
    """The component whose code raised `exc`: the innermost traceback frame in the package
    of `called` or of one of `others` (a sequencer's exception may come from the motion
    primitive it called); `called` when no frame is in any of them."""
    candidates = [e for e in (called, *others) if e is not None and _package(e) not in ("", "relotamp")]
    frames = [f.f_globals.get("__name__", "") for f, _ in traceback.walk_tb(exc.__traceback__)]
    for module in reversed(frames):
        top = module.split(".")[0]
        found = [e for e in candidates if _package(e) == top]
        if found:
            return called if called in found else found[0]
    return called


@contextlib.contextmanager
def component_call(
    entry: ComponentEntry | None, kind: str, call: str, name: str | None = None, others: Iterable[Any] = ()
) -> Iterator[None]:
    """Run a call into a component; any exception but relotamp's own errors (which already
    say what went wrong) becomes a `ComponentError` naming the component that raised it
    (`culprit`: the called one, or one of `others` it called in turn)."""
    try:
        yield
    except RelotampError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plugin may raise anything
        blamed = culprit(exc, entry, others)
        where = f"in {call}" if blamed is entry else f"(called from {describe(entry, kind, name)} {call})"
        who = describe(blamed, blamed.kind if blamed is not None else kind, name)
        raise ComponentError(f"{who} failed {where}: {type(exc).__name__}: {exc}", component=who) from exc


def bad_result(
    entry: ComponentEntry | None, kind: str, call: str, problem: str, name: str | None = None
) -> ComponentError:
    """The error for a component that returned something the planner cannot use."""
    return ComponentError(
        f"{describe(entry, kind, name)} returned an invalid answer from {call}: {problem}",
        component=describe(entry, kind, name),
    )


def _finite(values: Any) -> bool:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        return False
    return bool(np.all(np.isfinite(arr)))


def prerelocation_problem(result: Any, bounds: tuple[float, float, float, float], n_faces: int) -> str | None:
    """Why an optimiser's `PrerelocationResult` cannot be used (None: it can)."""
    from relotamp.interfaces.prerelocation import PrerelocationResult

    if not isinstance(result, PrerelocationResult):
        return f"expected a PrerelocationResult, got {type(result).__name__}"
    if not result.success:
        return None
    for label, res in [("the result", result)] + [(f"alternative {i}", a) for i, a in enumerate(result.alternatives)]:
        if not isinstance(res, PrerelocationResult) or not res.success:
            return f"{label} is not a successful PrerelocationResult"
        o_pre = np.asarray(res.o_pre, dtype=float) if res.o_pre is not None else None
        if o_pre is None or o_pre.shape != (3,) or not _finite(o_pre):
            return f"{label}: o_pre must be 3 finite numbers (x, y, theta), got {res.o_pre!r}"
        x0, y0, x1, y1 = bounds
        if not (x0 <= o_pre[0] <= x1 and y0 <= o_pre[1] <= y1):
            return f"{label}: o_pre ({o_pre[0]:.3f}, {o_pre[1]:.3f}) is outside the room [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]"
        if not (isinstance(res.departure_face, int | np.integer) and 0 <= res.departure_face < n_faces):
            return f"{label}: departure_face {res.departure_face!r} is not a face index 0..{n_faces - 1}"
        if not (isinstance(res.cost, int | float) and math.isfinite(res.cost) and res.cost >= 0):
            return f"{label}: cost {res.cost!r} is not a finite non-negative number"
        for push in ("p1", "p2"):
            path = getattr(res, push)
            if path is None or len(path) != 2 or not _finite(path[1]):
                return f"{label}: {push} must be (word, finite segment lengths), got {path!r}"
    return None


def transit_problem(result: Any) -> str | None:
    """Why a transit planner's `TransitResult` cannot be used (None: it can)."""
    from relotamp.interfaces.transit_planner import TransitResult

    if not isinstance(result, TransitResult):
        return f"expected a TransitResult, got {type(result).__name__}"
    if not result.success:
        return None
    if not (isinstance(result.length, int | float) and math.isfinite(result.length) and result.length >= 0):
        return f"length {result.length!r} is not a finite non-negative number"
    for i, piece in enumerate(result.pieces):
        numbers = (getattr(piece, "curvature", None), getattr(piece, "length", None))
        if not _finite(numbers) or piece.length < 0:
            return (
                f"piece {i} has curvature {numbers[0]!r} and length {numbers[1]!r}; both must be finite (length >= 0)"
            )
    return None
