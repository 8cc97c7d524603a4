"""The conformance kit (relotamp.testing) on the built-in optimisers and sequencers, and
proof that it fails components that break the contract."""

from __future__ import annotations

import functools
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from relotamp.errors import UnknownComponentError
from relotamp.interfaces import PrerelocationOptimizer, PrerelocationResult, SearchOutcome, Sequencer
from relotamp.plugin_manager import default_registry
from relotamp.testing import (
    check_optimizer,
    check_registered,
    check_sequencer,
    optimizer_checks,
    parametrize_optimizer_checks,
    parametrize_sequencer_checks,
    sequencer_checks,
)

REGISTRY = default_registry()


def registered(kind: str, name: str):
    """The registry's factory of `name`; a factory that skips the test when `name` is not
    installed (the Drake optimisers are optional)."""
    if name in REGISTRY.names(kind):
        return REGISTRY.get(kind, name).create

    def missing():
        pytest.skip(f"{kind} '{name}' is not registered")

    return missing


OPTIMIZERS = {
    name: registered("optimizer", name) for name in ("sampled-nearest", "sampled-best", "drake-bo", "drake-boss")
}
SEQUENCERS = {name: registered("sequencer", name) for name in ("greedy", "dfs", "plrs")}
# the DFS as the optimised presets configure it
SEQUENCERS["dfs-checked"] = functools.partial(
    REGISTRY.get("sequencer", "dfs").create, forward_check=True, backjump=True
)


@parametrize_optimizer_checks(OPTIMIZERS)
def test_conformance(check):
    check()


@parametrize_sequencer_checks(SEQUENCERS)
def test_sequencer_conformance(check):
    check()


# --- the kit must be able to fail ---------------------------------------------------------


class BrokenOptimizer(PrerelocationOptimizer):
    """The built-in sampled-best optimiser with one contract violation (`mode`)."""

    calls = 0

    def __init__(self, mode: str):
        self.mode = mode
        self.inner = REGISTRY.create("optimizer", "sampled-best")

    def solve(self, ctx, state, problem, deadline):
        if self.mode == "slow":  # ignores the deadline
            time.sleep(1.0)
        if self.mode == "raises" and ctx.at_goal(problem.obj, state.poses[problem.obj]):
            raise ValueError("the object is already at its goal")
        result = self.inner.solve(ctx, state, problem, deadline)
        if self.mode == "no-reason" and not result.success:
            return PrerelocationResult(False)
        if self.mode == "stateful" and result.success:  # depends on the call history, not the seed
            BrokenOptimizer.calls += 1
            options = (result, *result.alternatives)
            return options[BrokenOptimizer.calls % len(options)]
        if self.mode == "memo-by-problem":  # run state on the instance, keyed without the run
            key = (problem.obj, problem.start_face, problem.goal_face)
            memo = self.__dict__.setdefault("memo", {})
            result = memo.setdefault(key, result)
        if self.mode == "bad-cost" and result.success:
            return PrerelocationResult(True, result.o_pre, result.departure_face, result.p1, result.p2, result.cost / 2)
        if self.mode == "wall":
            return self._unchecked(ctx, problem, np.array([0.02, state.poses[problem.obj][1], 0.0]))
        if self.mode == "overlap" and len(ctx.names) > 1:
            return self._unchecked(ctx, problem, state.poses[1])
        return result

    @staticmethod
    def _unchecked(ctx, problem, o_pre):
        """A prerelocation at `o_pre` with consistent pushes and cost, never swept."""
        j, k = problem.obj, problem.start_face
        b = next(b for b, g in ctx.goal_face_pairs(j) if b != k and g == problem.goal_face)
        at = ctx.pushing_poses(j, o_pre)
        p1 = ctx.primitive.shortest(problem.start_pose[None], at[k][None], ctx.rho_push)
        p2 = ctx.primitive.shortest(at[b][None], problem.goal_pose[None], ctx.rho_push)
        return PrerelocationResult(
            True,
            o_pre=np.asarray(o_pre, float),
            departure_face=b,
            p1=(int(p1.word[0]), p1.segments[0]),
            p2=(int(p2.word[0]), p2.segments[0]),
            cost=float(p1.length[0] + p2.length[0]),
        )


def broken(*rows):
    """(mode, check, message) rows as params with the id `mode-check`."""
    return [pytest.param(*row, id=f"{row[0]}-{row[1]}") for row in rows]


def run_check(checks, name: str):
    return dict(checks)[name]()


@pytest.mark.parametrize(
    "mode, check, message",
    broken(
        ("wall", "successes-are-verified", r"(?s)not inside the room.*P1 \(face \d\) is not collision-free: it leaves"),
        ("overlap", "successes-are-verified", r"(?s)crowded-prerelocation.*overlaps B"),
        ("bad-cost", "successes-are-verified", r"cost .* != L\(P1\) \+ L\(P2\)"),
        ("slow", "respects-deadline", r"returned [01]\.\d\d s after its deadline"),
        ("raises", "object-at-goal", r"solve\(\) raised on conformance-at-goal.*ValueError"),
        ("no-reason", "failures-have-reasons", r"a failure without a reason"),
        ("stateful", "deterministic", r"two runs on .* differs"),
        ("memo-by-problem", "one-instance-two-contexts", r"one instance in two runs, on .* differs"),
    ),
)
def test_a_broken_optimizer_fails_the_relevant_check(mode, check, message):
    with pytest.raises(AssertionError, match=message):
        run_check(optimizer_checks(lambda: BrokenOptimizer(mode)), check)


def test_check_optimizer_names_every_failed_check():
    with pytest.raises(AssertionError) as info:
        check_optimizer(lambda: BrokenOptimizer("wall"))
    text = str(info.value)
    assert "fails" in text and "[successes-are-verified]" in text
    assert "[deterministic]" not in text  # the checks it passes are not blamed


class BrokenSequencer(Sequencer):
    """The built-in greedy sequencer with one contract violation (`mode`)."""

    def __init__(self, mode: str):
        self.mode = mode
        self.inner = REGISTRY.create("sequencer", "greedy")

    def run(self, ctx):
        if self.mode == "raises" and ctx.task.name.endswith("boxed-in"):
            raise RuntimeError("nothing to push")
        if self.mode == "slow":  # ignores the deadline
            time.sleep(1.2)
        if self.mode == "visited":  # remembers the states of earlier runs on the instance
            seen = self.__dict__.setdefault("seen", set())
            if ctx.start_state.key() in seen:
                return SearchOutcome(False, reason="every candidate sequence ends in a dead end")
            seen.add(ctx.start_state.key())
        outcome = self.inner.run(ctx)
        if self.mode == "skips-transit" and outcome.success:
            outcome.actions = [a for a in outcome.actions if a.kind != "transit"]
        return outcome


@pytest.mark.parametrize(
    "mode, check, message",
    broken(
        ("skips-transit", "solves-direct-push", r"rejected by the verifier"),
        ("raises", "boxed-in", r"run\(\) raised on conformance-boxed-in: RuntimeError"),
        ("slow", "respects-deadline", r"run\(\) took 1\.\d\d s on .* with a 0\.05 s budget"),
        ("visited", "one-instance-many-runs", r"run 3 of one instance on .* differs from a fresh sequencer's"),
    ),
)
def test_a_broken_sequencer_fails_the_relevant_check(mode, check, message):
    with pytest.raises(AssertionError, match=message):
        run_check(sequencer_checks(lambda: BrokenSequencer(mode)), check)


def test_a_factory_of_the_wrong_kind_is_refused():
    with pytest.raises(AssertionError, match="must build a Sequencer, got AxisSampledPrerelocation"):
        check_sequencer(REGISTRY.get("optimizer", "sampled-best").create)


# --- the API around the checks -------------------------------------------------------------


def test_check_registered_runs_the_right_checks():
    check_registered("sequencer", "plrs", max_orders=4)
    with pytest.raises(UnknownComponentError, match="no optimizer named 'nope'; available: .*sampled-best"):
        check_registered("optimizer", "nope")
    with pytest.raises(ValueError, match="no conformance checks for kind 'clearing'"):
        check_registered("clearing", "straight-line")


def test_skip_and_unknown_check_names():
    names = [n for n, _ in optimizer_checks(lambda: None, skip=("deterministic",))]
    assert "deterministic" not in names and "successes-are-verified" in names
    with pytest.raises(ValueError, match="unknown check name.*no-such-check"):
        optimizer_checks(lambda: None, skip=("no-such-check",))


def test_check_functions_work_without_pytest():
    code = textwrap.dedent(
        """
        import sys
        sys.modules["pytest"] = None  # any `import pytest` now fails
        from relotamp.plugin_manager import default_registry
        from relotamp.testing import check_optimizer
        factory = default_registry().get("optimizer", "sampled-nearest").create
        check_optimizer(factory, skip=("respects-deadline", "deterministic", "successes-are-verified"))
        print("ok")
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr


def _sharing_registry(base):
    """`base` with every component factory returning one instance per (kind, name, options):
    a planner that builds its components from it reuses the same instances in every run."""
    import dataclasses

    from relotamp.registry import Registry

    made: dict = {}

    def caching(entry):
        def factory(**options):
            key = (entry.kind, entry.name, repr(sorted(options.items())))
            if key not in made:
                made[key] = entry.factory(**options)
            return made[key]

        return factory

    shared = Registry()
    for entry in base:
        shared.add(entry if entry.kind == "method" else dataclasses.replace(entry, factory=caching(entry)))
    return shared, made


@pytest.mark.parametrize("method", ["relopush-boss", "relopush-bo", "relopush-b", "relopush", "plrs-push"])
def test_one_instance_of_every_component_plans_a_task_again_as_fresh_ones_do(method):
    """Per-run state (issue 15): the same task planned twice with one instance of each
    component (sequencer, optimiser, transit planner, clearing, primitive), another task
    planned by the same instances in between, in three contexts: the same plans as fresh
    components give."""
    from conftest import DATA

    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    if method in ("relopush-boss", "relopush-bo") and "drake-boss" not in REGISTRY.names("optimizer"):
        pytest.skip("the Drake optimisers are not installed")
    first = load_task(DATA / "rooms" / "needs_prerelocation.yaml")
    other = load_task(DATA / "rooms" / "greedy_dead_end.yaml")
    shared, made = _sharing_registry(REGISTRY)

    def seen(result):
        return result.success, None if result.plan is None else result.plan.actions, result.outcome.unarranged

    fresh = seen(plan_task(first, registry=REGISTRY, method=method, budget=60, seed=3))
    runs = [plan_task(task, registry=shared, method=method, budget=60, seed=3) for task in (first, other, first)]
    assert len({id(instance) for instance in made.values()}) == len(made) >= 3  # one of each, reused
    assert seen(runs[0]) == fresh and seen(runs[2]) == fresh
    assert runs[0].context is not runs[2].context
