"""Conformance checks of a `PrerelocationOptimizer` (the contract of
`relotamp/interfaces/prerelocation.py`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from relotamp.interfaces import PrerelocationOptimizer, PrerelocationProblem, PrerelocationResult
from relotamp.testing import scenes
from relotamp.testing.verify import prerelocation_problems

#: seconds an optimiser may overrun its deadline
OPTIMIZER_GRACE = 0.5
#: the deadline of one solve in the checks that are not about time
SOLVE_BUDGET = 10.0
#: (start face, goal face) pairs asked in the prerelocation rooms: the sampled optimisers
#: find prerelocations for the first two, the third has some only off the push axes, the
#: last none that is known
MAIN_PAIRS = ((0, 3), (3, 0), (3, 1), (1, 2))
#: pairs asked in the boxed-in room (none has a solution)
BOXED_PAIRS = ((0, 0), (1, 3), (2, 1))
#: pairs asked with the object at its goal: different faces, and the same face (start and
#: goal pushing poses coincide)
AT_GOAL_PAIRS = ((0, 2), (3, 1))
COINCIDENT_PAIRS = ((0, 0), (3, 3))


@dataclass
class _Case:
    """One optimiser call: the context, the world state and the problem."""

    label: str
    ctx: Any
    state: Any
    problem: PrerelocationProblem


def _cases(task, optimizer, pairs=None, obj: int = 0, seed: int | None = None, registry=None) -> list[_Case]:
    """A problem per (start face, goal face) pair of object `obj` (all pairs by default)."""
    ctx = scenes.context(task, optimizer=optimizer, seed=seed, registry=registry)
    state = ctx.start_state
    starts = ctx.pushing_poses(obj, state.poses[obj])
    goals = ctx.pushing_poses(obj, ctx.goal_poses[obj])
    pairs = ctx.goal_face_pairs(obj) if pairs is None else pairs
    return [
        _Case(
            f"{task.name} (start face {k}, goal face {g})",
            ctx,
            state,
            PrerelocationProblem(obj, k, g, starts[k], goals[g]),
        )
        for k, g in pairs
    ]


def _solve(optimizer, case: _Case, budget: float = SOLVE_BUDGET) -> Any:
    try:
        return optimizer.solve(case.ctx, case.state, case.problem, time.monotonic() + budget)
    except Exception as exc:  # the contract: raise nothing for geometric failure
        raise AssertionError(f"solve() raised on {case.label}: {type(exc).__name__}: {exc}") from exc


def _fresh(factory: Callable[[], Any]) -> PrerelocationOptimizer:
    optimizer = factory()
    assert isinstance(optimizer, PrerelocationOptimizer), (
        f"the factory must build a PrerelocationOptimizer, got {type(optimizer).__name__}"
    )
    return optimizer


def _assert_valid(case: _Case, result: Any) -> None:
    problems = prerelocation_problems(case.ctx, case.state, case.problem, result)
    assert not problems, f"on {case.label}:\n  " + "\n  ".join(problems)


def _main_cases(optimizer, registry=None, pairs=MAIN_PAIRS) -> list[_Case]:
    return _cases(scenes.prerelocation_room(), optimizer, pairs=pairs, registry=registry)


def _crowded_cases(optimizer, registry=None) -> list[_Case]:
    return _cases(scenes.crowded_prerelocation_room(), optimizer, pairs=MAIN_PAIRS, registry=registry)


def _boxed_cases(optimizer, registry=None) -> list[_Case]:
    return _cases(scenes.boxed_in_room(), optimizer, pairs=BOXED_PAIRS, registry=registry)


def check_is_an_optimizer(factory, registry=None) -> None:
    """The factory builds a `PrerelocationOptimizer` (and builds a new one each call)."""
    a, b = _fresh(factory), _fresh(factory)
    assert a is not b, "the factory must build a new optimiser on each call"


def check_returns_result_type(factory, registry=None) -> None:
    """solve() returns a `PrerelocationResult` with a dict `stats` and tuple `alternatives`."""
    optimizer = _fresh(factory)
    for case in _main_cases(optimizer, registry, pairs=MAIN_PAIRS[:1] + MAIN_PAIRS[-1:]):
        result = _solve(optimizer, case)
        assert isinstance(result, PrerelocationResult), (
            f"solve() returned {type(result).__name__} on {case.label}, not a PrerelocationResult"
        )
        assert isinstance(result.stats, dict), f"stats must be a dict on {case.label}"
        assert isinstance(result.alternatives, tuple), f"alternatives must be a tuple on {case.label}"


def check_successes_are_verified(factory, registry=None) -> None:
    """Every success (and alternative) is valid: both pushes collision-free by the planner's
    exact check, o_pre inside the room and clear of the other objects, the cost equal to
    L(P1) + L(P2) recomputed by the primitive, departure face != start face."""
    optimizer = _fresh(factory)
    for case in _main_cases(optimizer, registry) + _crowded_cases(optimizer, registry):
        _assert_valid(case, _solve(optimizer, case))


def check_avoids_fixed_obstacles(factory, registry=None) -> None:
    """With a fixed pillar between the object and its goal, some face pair gets a
    prerelocation, and every success keeps o_pre and both pushes clear of the pillar."""
    optimizer = _fresh(factory)
    found = False
    for case in _cases(scenes.pillar_room(), optimizer, registry=registry):
        result = _solve(optimizer, case)
        _assert_valid(case, result)
        found = found or bool(result.success)
    assert found, "no prerelocation found for any face pair of the pillar room"


def check_finds_a_prerelocation(factory, registry=None) -> None:
    """In the 2 x 4 m room that needs one, some (start face, goal face) pair gets a
    prerelocation."""
    optimizer = _fresh(factory)
    reasons = set()
    for case in _main_cases(optimizer, registry):
        result = _solve(optimizer, case)
        if result.success:
            return
        reasons.add(result.reason)
    raise AssertionError(
        "no prerelocation found for any face pair of the prerelocation room; reasons: " + "; ".join(sorted(reasons))
    )


def check_failures_have_reasons(factory, registry=None) -> None:
    """Every failure carries a non-empty reason (on face pairs with no prerelocation)."""
    optimizer = _fresh(factory)
    for case in _main_cases(optimizer, registry, pairs=MAIN_PAIRS[-1:]) + _boxed_cases(optimizer, registry)[:1]:
        result = _solve(optimizer, case)
        if not result.success:
            assert isinstance(result.reason, str) and result.reason.strip(), (
                f"a failure without a reason on {case.label}"
            )


def check_respects_deadline(factory, registry=None, grace: float = OPTIMIZER_GRACE) -> None:
    """With a tiny (and with an already past) deadline, solve() returns within the
    deadline plus `grace` seconds, with a valid result or a failure with a reason.
    One untimed call first, so that imports and warm-up are not counted."""
    warm = _fresh(factory)
    _solve(warm, _main_cases(warm, registry, pairs=MAIN_PAIRS[:1])[0])
    for offset in (0.02, -1.0):
        optimizer = _fresh(factory)
        case = _main_cases(optimizer, registry, pairs=MAIN_PAIRS[:1])[0]
        t0 = time.monotonic()
        deadline = t0 + offset
        try:
            result = optimizer.solve(case.ctx, case.state, case.problem, deadline)
        except Exception as exc:
            raise AssertionError(
                f"solve() raised with a deadline {offset:+} s away: {type(exc).__name__}: {exc}"
            ) from exc
        late = time.monotonic() - max(deadline, t0)
        assert late <= grace, (
            f"solve() returned {late:.2f} s after its deadline ({offset:+} s away); the grace is {grace} s"
        )
        _assert_valid(case, result)


def _same(a: Any, b: Any, where: str) -> None:
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    fields = ("success", "departure_face", "cost", "reason")
    for f in fields:
        assert getattr(a, f) == getattr(b, f), f"{where}: {f} differs: {getattr(a, f)!r} vs {getattr(b, f)!r}"
    for f in ("o_pre", "p1", "p2"):
        x, y = getattr(a, f), getattr(b, f)
        if x is None or y is None:
            assert x is None and y is None, f"{where}: {f} differs: {x!r} vs {y!r}"
        elif f == "o_pre":
            assert np.array_equal(x, y), f"{where}: o_pre differs: {x} vs {y}"
        else:
            assert x[0] == y[0] and np.array_equal(x[1], y[1]), f"{where}: {f} differs: {x} vs {y}"
    assert len(a.alternatives) == len(b.alternatives), f"{where}: the number of alternatives differs"
    for n, (x, y) in enumerate(zip(a.alternatives, b.alternatives, strict=True)):
        _same(x, y, f"{where}, alternative {n}")


def check_deterministic(factory, registry=None) -> None:
    """Two fresh optimisers on two fresh contexts with the same seed give equal results,
    and so does asking the same optimiser twice."""
    runs = []
    for _ in range(2):
        optimizer = _fresh(factory)
        cases = _main_cases(optimizer, registry, pairs=MAIN_PAIRS[:2])
        runs.append([(case, _solve(optimizer, case)) for case in cases])
    for (case, a), (_, b) in zip(runs[0], runs[1], strict=True):
        _same(a, b, f"two runs on {case.label}")
    optimizer = _fresh(factory)
    case = _main_cases(optimizer, registry, pairs=MAIN_PAIRS[:1])[0]
    _same(_solve(optimizer, case), _solve(optimizer, case), f"the same optimiser asked twice on {case.label}")


def check_one_instance_two_contexts(factory, registry=None) -> None:
    """One optimiser instance asked alternately in two planning runs (two contexts of
    different rooms) answers each as a fresh optimiser per run does: no state of one run
    leaks into the other (it belongs in `ctx.run_state`)."""
    shared = _fresh(factory)
    rooms = (scenes.prerelocation_room(), scenes.crowded_prerelocation_room())
    own = [_cases(task, _fresh(factory), pairs=MAIN_PAIRS[:2], registry=registry) for task in rooms]
    expected = [[_solve(case.ctx.prerelocation, case) for case in cases] for cases in own]
    mixed = [_cases(task, shared, pairs=MAIN_PAIRS[:2], registry=registry) for task in rooms]
    for i in range(len(MAIN_PAIRS[:2])):
        for r, cases in enumerate(mixed):
            _same(expected[r][i], _solve(shared, cases[i]), f"one instance in two runs, on {cases[i].label}")


def _degenerate(factory, task, pairs, registry=None) -> None:
    optimizer = _fresh(factory)
    for case in _cases(task, optimizer, pairs=pairs, registry=registry):
        _assert_valid(case, _solve(optimizer, case))


def check_object_at_goal(factory, registry=None) -> None:
    """The object already at its goal (start and goal on different faces): a clear
    failure or a valid result, never an exception."""
    _degenerate(factory, scenes.at_goal_room(), AT_GOAL_PAIRS, registry)


def check_boxed_in(factory, registry=None) -> None:
    """No free space around the object (walls and objects 2 cm away): a clear failure or
    a valid result, never an exception."""
    _degenerate(factory, scenes.boxed_in_room(), BOXED_PAIRS, registry)


def check_coincident_poses(factory, registry=None) -> None:
    """Start and goal pushing poses coincide (the object at its goal, same face): a clear
    failure or a valid result, never an exception."""
    _degenerate(factory, scenes.at_goal_room(), COINCIDENT_PAIRS, registry)


OPTIMIZER_CHECKS: tuple[tuple[str, Callable[..., None]], ...] = (
    ("is-an-optimizer", check_is_an_optimizer),
    ("returns-result-type", check_returns_result_type),
    ("successes-are-verified", check_successes_are_verified),
    ("finds-a-prerelocation", check_finds_a_prerelocation),
    ("avoids-fixed-obstacles", check_avoids_fixed_obstacles),
    ("failures-have-reasons", check_failures_have_reasons),
    ("respects-deadline", check_respects_deadline),
    ("deterministic", check_deterministic),
    ("one-instance-two-contexts", check_one_instance_two_contexts),
    ("object-at-goal", check_object_at_goal),
    ("boxed-in", check_boxed_in),
    ("coincident-poses", check_coincident_poses),
)
