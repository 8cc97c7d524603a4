"""Conformance checks of a `Sequencer` (the contract of `relotamp/interfaces/sequencer.py`).

Each check plans in a small room with the other components of the `BASE_METHOD` preset
(Dubins pushes, Hybrid A* transits, straight-line clearing, sampled-best prerelocation)
and the sequencer under test; every plan built from a successful outcome must pass the
independent verifier.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from typing import Any

from relotamp.interfaces import Sequencer
from relotamp.testing import scenes
from relotamp.testing.verify import plan_from_outcome

#: seconds a sequencer may overrun its context's deadline
SEQUENCER_GRACE = 1.0
#: the planning budget in the checks that are not about time
RUN_BUDGET = 20.0


def _fresh(factory: Callable[[], Any]) -> Sequencer:
    sequencer = factory()
    assert isinstance(sequencer, Sequencer), f"the factory must build a Sequencer, got {type(sequencer).__name__}"
    return sequencer


def _run(factory, task, budget: float = RUN_BUDGET, seed: int | None = None, registry=None):
    """(context, outcome, seconds) of one run of a fresh sequencer."""
    from relotamp.interfaces.sequencer import SearchOutcome

    sequencer = _fresh(factory)
    ctx = scenes.context(task, budget=budget, seed=seed, keep_preset_optimizer=True, registry=registry)
    t0 = time.monotonic()
    try:
        outcome = sequencer.run(ctx)
    except Exception as exc:  # the contract: never raise for a task that has no solution
        raise AssertionError(f"run() raised on {task.name}: {type(exc).__name__}: {exc}") from exc
    elapsed = time.monotonic() - t0
    assert isinstance(outcome, SearchOutcome), (
        f"run() returned {type(outcome).__name__} on {task.name}, not a SearchOutcome"
    )
    return ctx, outcome, elapsed


def _assert_outcome_valid(task, ctx, outcome) -> None:
    """A success must give a verified plan; a failure must say why."""
    from relotamp.plan.model import Action
    from relotamp.plan.verifier import verify_plan

    assert isinstance(outcome.success, bool), f"success must be a bool on {task.name}, got {outcome.success!r}"
    if outcome.success:
        assert isinstance(outcome.actions, list) and all(isinstance(a, Action) for a in outcome.actions), (
            f"a success must carry a list of plan Actions on {task.name}"
        )
        report = verify_plan(task, plan_from_outcome(ctx, outcome))
        assert report.ok, f"the plan of {task.name} is rejected by the verifier:\n{report.format()}"
        return
    _assert_failure_explained(task, outcome)


def _assert_failure_explained(task, outcome) -> None:
    reason = outcome.reason
    assert isinstance(reason, str) and reason.strip(), f"a failure without a reason on {task.name}"
    names = [o.name for o in task.objects]
    named = any(re.search(rf"(?<![\w-]){re.escape(n)}(?![\w-])", reason) for n in names)
    assert named or re.search(r"budget|time", reason, re.I), (
        f"the failure reason on {task.name} names neither an unarranged object ({', '.join(names)}) "
        f"nor the exhausted budget: {reason!r}"
    )
    assert isinstance(outcome.unarranged, list) and set(outcome.unarranged) <= set(names), (
        f"unarranged must list object names of {task.name}, got {outcome.unarranged!r}"
    )


def check_is_a_sequencer(factory, registry=None) -> None:
    """The factory builds a `Sequencer` (and builds a new one each call)."""
    a, b = _fresh(factory), _fresh(factory)
    assert a is not b, "the factory must build a new sequencer on each call"


def check_returns_search_outcome(factory, registry=None) -> None:
    """run() returns a `SearchOutcome` whose `success` is a bool and `actions` a list."""
    task = scenes.direct_push_room()
    _, outcome, _ = _run(factory, task, registry=registry)
    assert isinstance(outcome.success, bool) and isinstance(outcome.actions, list)


def check_solves_direct_push(factory, registry=None) -> None:
    """One object, one straight push to its goal: solved, and the plan is verified."""
    task = scenes.direct_push_room()
    ctx, outcome, _ = _run(factory, task, registry=registry)
    assert outcome.success, f"no plan for {task.name}: {outcome.reason}"
    _assert_outcome_valid(task, ctx, outcome)


def check_plans_are_verified(factory, registry=None) -> None:
    """Every success in rooms that need a prerelocation or an obstacle relocation gives a
    plan the independent verifier accepts; every failure says why."""
    for task in (scenes.prerelocation_room(), scenes.blocked_push_room()):
        ctx, outcome, _ = _run(factory, task, registry=registry)
        _assert_outcome_valid(task, ctx, outcome)


def check_failures_have_reasons(factory, registry=None) -> None:
    """An unsolvable task (A boxed in) fails with a reason naming an unarranged object or
    the budget, and `unarranged` lists object names."""
    task = scenes.boxed_in_room()
    _, outcome, _ = _run(factory, task, registry=registry)
    assert not outcome.success, f"{task.name} has no solution, yet run() reported success"
    _assert_failure_explained(task, outcome)


def check_respects_deadline(factory, registry=None, grace: float = SEQUENCER_GRACE) -> None:
    """With a tiny budget, run() returns within the deadline plus `grace` seconds, with a
    verified plan or a failure that says why.  One untimed run first (imports, warm-up)."""
    _run(factory, scenes.direct_push_room(), registry=registry)
    for task in (scenes.blocked_push_room(), scenes.prerelocation_room()):
        budget = 0.05
        ctx, outcome, elapsed = _run(factory, task, budget=budget, registry=registry)
        assert elapsed <= budget + grace, (
            f"run() took {elapsed:.2f} s on {task.name} with a {budget} s budget; the grace is {grace} s"
        )
        _assert_outcome_valid(task, ctx, outcome)


def check_deterministic(factory, registry=None) -> None:
    """Two fresh sequencers on fresh contexts with the same seed give the same outcome."""
    for task in (scenes.blocked_push_room(),):
        for seed in (7,):
            _, a, _ = _run(factory, task, seed=seed, registry=registry)
            _, b, _ = _run(factory, task, seed=seed, registry=registry)
            assert (a.success, a.reason, a.unarranged) == (b.success, b.reason, b.unarranged), (
                f"two runs on {task.name} (seed {seed}) differ: {a.reason!r} vs {b.reason!r}"
            )
            assert a.actions == b.actions, f"two runs on {task.name} (seed {seed}) give different actions"


def check_one_instance_many_runs(factory, registry=None) -> None:
    """One sequencer instance plans a room, another room, then the first again: both plans
    of the first room equal a fresh sequencer's (no state of a run kept on the instance)."""
    first, other = scenes.blocked_push_room(), scenes.prerelocation_room()
    _, fresh, _ = _run(factory, first, seed=7, registry=registry)
    shared = _fresh(factory)
    outcomes = []
    for task in (first, other, first):
        ctx = scenes.context(task, budget=RUN_BUDGET, seed=7, keep_preset_optimizer=True, registry=registry)
        outcomes.append(shared.run(ctx))
    for n, out in ((1, outcomes[0]), (3, outcomes[2])):
        assert (out.success, out.reason, out.actions) == (fresh.success, fresh.reason, fresh.actions), (
            f"run {n} of one instance on {first.name} differs from a fresh sequencer's: {out.reason!r}"
        )


def check_all_at_goal(factory, registry=None) -> None:
    """Every object already at its goal: a success with a verified (pushless) plan, or a
    failure that says why; never an exception."""
    task = scenes.at_goal_room()
    ctx, outcome, _ = _run(factory, task, registry=registry)
    _assert_outcome_valid(task, ctx, outcome)


def check_boxed_in(factory, registry=None) -> None:
    """An object with no free space around it: a failure with a reason (or a verified
    plan), never an exception."""
    task = scenes.boxed_in_room()
    ctx, outcome, _ = _run(factory, task, registry=registry)
    _assert_outcome_valid(task, ctx, outcome)


def check_coincident_poses(factory, registry=None) -> None:
    """The robot starts exactly at the object's pushing pose (a zero-length transit):
    a verified plan or a failure that says why, never an exception."""
    task = scenes.robot_at_pushing_pose_room()
    ctx, outcome, _ = _run(factory, task, registry=registry)
    _assert_outcome_valid(task, ctx, outcome)


def check_respects_fixed_geometry(factory, registry=None) -> None:
    """In a room with a pillar across the direct push and in an L-shaped room, the
    sequencer plans (both are easy) and the verifier accepts the plan: no push or transit
    crosses the pillar or leaves the L."""
    for task in (scenes.pillar_room(), scenes.l_shaped_room()):
        ctx, outcome, _ = _run(factory, task, registry=registry)
        assert outcome.success, f"no plan for {task.name}: {outcome.reason}"
        _assert_outcome_valid(task, ctx, outcome)


SEQUENCER_CHECKS: tuple[tuple[str, Callable[..., None]], ...] = (
    ("is-a-sequencer", check_is_a_sequencer),
    ("returns-search-outcome", check_returns_search_outcome),
    ("solves-direct-push", check_solves_direct_push),
    ("plans-are-verified", check_plans_are_verified),
    ("failures-have-reasons", check_failures_have_reasons),
    ("respects-deadline", check_respects_deadline),
    ("deterministic", check_deterministic),
    ("one-instance-many-runs", check_one_instance_many_runs),
    ("all-at-goal", check_all_at_goal),
    ("boxed-in", check_boxed_in),
    ("coincident-poses", check_coincident_poses),
    ("respects-fixed-geometry", check_respects_fixed_geometry),
)
