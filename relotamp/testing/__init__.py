"""Conformance kit for plugin authors: the built-ins' contract tests, for any component.

In the style of scikit-learn's `check_estimator` / `parametrize_with_checks`.  A *factory*
is a callable with no arguments that builds a fresh component (a class, a
`functools.partial`, or `lambda: MyOptimizer(n_restarts=8)`).

    from relotamp.testing import check_optimizer, parametrize_optimizer_checks

    check_optimizer(MyOptimizer)               # raises AssertionError naming the failed checks

    @parametrize_optimizer_checks({"mine": MyOptimizer})
    def test_conformance(check):                # one test per check: test_conformance[mine-deterministic]
        check()

    check_registered("optimizer", "my-opt")     # the component as installed, from the registry

    check_controller(MyController)              # closed loop with the kinematic bicycle

Each optimiser and sequencer check builds its own small rooms in code (`relotamp.testing.scenes`, at most
4 x 5.2 m, 0.15 m squares) and plans with the other components of the `relopush-b`
preset from the installed registry.  pytest is imported only by the `parametrize_*`
helpers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import partial
from typing import Any

from relotamp.testing.controller_checks import CONTROLLER_CHECKS
from relotamp.testing.optimizer_checks import OPTIMIZER_CHECKS, OPTIMIZER_GRACE
from relotamp.testing.sequencer_checks import SEQUENCER_CHECKS, SEQUENCER_GRACE
from relotamp.testing.verify import plan_from_outcome, prerelocation_problems

Check = tuple[str, Callable[[], None]]

#: the kinds the kit has checks for -> their check table
CHECKED_KINDS = {"optimizer": OPTIMIZER_CHECKS, "sequencer": SEQUENCER_CHECKS, "controller": CONTROLLER_CHECKS}


def _bind(table, factory: Callable[[], Any], registry=None, skip=()) -> list[Check]:
    unknown = set(skip) - {name for name, _ in table}
    if unknown:
        raise ValueError(
            f"unknown check name(s) {', '.join(sorted(unknown))}; checks: {', '.join(n for n, _ in table)}"
        )
    if not callable(factory):
        raise TypeError(f"factory must be callable (a class or a function building the component), got {factory!r}")
    return [(name, partial(fn, factory, registry=registry)) for name, fn in table if name not in skip]


def optimizer_checks(factory: Callable[[], Any], *, registry=None, skip=()) -> list[Check]:
    """The optimiser checks as (check_name, callable) pairs; each callable takes no
    arguments and raises AssertionError when the optimiser breaks the contract.

    `registry` supplies the other components (default: the installed plugins); `skip`
    names checks to leave out."""
    return _bind(OPTIMIZER_CHECKS, factory, registry, skip)


def sequencer_checks(factory: Callable[[], Any], *, registry=None, skip=()) -> list[Check]:
    """The sequencer checks as (check_name, callable) pairs (see `optimizer_checks`)."""
    return _bind(SEQUENCER_CHECKS, factory, registry, skip)


def controller_checks(factory: Callable[[], Any], *, registry=None, skip=()) -> list[Check]:
    """The controller checks as (check_name, callable) pairs (see `optimizer_checks`); they
    drive a kinematic bicycle closed loop and need no other component."""
    return _bind(CONTROLLER_CHECKS, factory, registry, skip)


def _run_all(kind: str, checks: list[Check], label: str) -> None:
    failed = []
    for name, check in checks:
        try:
            check()
        except AssertionError as exc:
            failed.append(f"[{name}] {exc}")
    if failed:
        raise AssertionError(
            f"{label} fails {len(failed)} of {len(checks)} {kind} conformance check(s):\n" + "\n".join(failed)
        )


def _label(factory) -> str:
    target = factory.func if isinstance(factory, partial) else factory
    return getattr(target, "__qualname__", None) or repr(target)


def check_optimizer(factory: Callable[[], Any], *, registry=None, skip=()) -> None:
    """Run every optimiser check; raises one AssertionError naming each failed check."""
    _run_all("optimizer", optimizer_checks(factory, registry=registry, skip=skip), _label(factory))


def check_sequencer(factory: Callable[[], Any], *, registry=None, skip=()) -> None:
    """Run every sequencer check; raises one AssertionError naming each failed check."""
    _run_all("sequencer", sequencer_checks(factory, registry=registry, skip=skip), _label(factory))


def check_controller(factory: Callable[[], Any], *, registry=None, skip=()) -> None:
    """Run every controller check; raises one AssertionError naming each failed check."""
    _run_all("controller", controller_checks(factory, registry=registry, skip=skip), _label(factory))


def _parametrize(make, factories, argname: str, registry, skip, expected_failures):
    import pytest  # only here, so that the check_* functions work without pytest

    expected_failures = expected_failures or {}
    unknown = set(expected_failures) - set(factories)
    if unknown:
        raise ValueError(f"expected_failures names unknown factories: {', '.join(sorted(unknown))}")
    params = []
    for label, factory in factories.items():
        xfail = dict(expected_failures.get(label, {}))
        for name, check in make(factory, registry=registry, skip=skip):
            marks = [pytest.mark.xfail(reason=xfail.pop(name), strict=False)] if name in xfail else []
            params.append(pytest.param(check, id=f"{label}-{name}", marks=marks))
        if xfail:
            raise ValueError(f"expected_failures[{label!r}] names unknown checks: {', '.join(sorted(xfail))}")
    return pytest.mark.parametrize(argname, params)


def parametrize_optimizer_checks(
    factories: Mapping[str, Callable[[], Any]],
    *,
    argname: str = "check",
    registry=None,
    skip=(),
    expected_failures: Mapping[str, Mapping[str, str]] | None = None,
):
    """A `pytest.mark.parametrize` decorator with one test per (optimiser, check), with ids
    like `sampled-best-deterministic`; the test receives the check as `argname` and calls it.

    `factories` maps a label (used in the test ids) to a factory.  `expected_failures`
    maps a label to {check name: reason}; those tests are marked xfail (not strict)."""
    return _parametrize(optimizer_checks, factories, argname, registry, skip, expected_failures)


def parametrize_sequencer_checks(
    factories: Mapping[str, Callable[[], Any]],
    *,
    argname: str = "check",
    registry=None,
    skip=(),
    expected_failures: Mapping[str, Mapping[str, str]] | None = None,
):
    """`parametrize_optimizer_checks` for sequencers."""
    return _parametrize(sequencer_checks, factories, argname, registry, skip, expected_failures)


def parametrize_controller_checks(
    factories: Mapping[str, Callable[[], Any]],
    *,
    argname: str = "check",
    registry=None,
    skip=(),
    expected_failures: Mapping[str, Mapping[str, str]] | None = None,
):
    """`parametrize_optimizer_checks` for controllers."""
    return _parametrize(controller_checks, factories, argname, registry, skip, expected_failures)


def check_registered(kind: str, name: str, *, registry=None, skip=(), **options: Any) -> None:
    """Run the checks of `kind` ("optimizer", "sequencer" or "controller") on the registered component
    `name`, built with `options` as its constructor keyword arguments."""
    if kind not in CHECKED_KINDS:
        raise ValueError(f"no conformance checks for kind {kind!r}; checked kinds: {', '.join(CHECKED_KINDS)}")
    if registry is None:
        from relotamp.plugin_manager import default_registry

        registry = default_registry()
    entry = registry.get(kind, name)  # UnknownComponentError lists what is installed
    factory = partial(entry.create, **options)
    checks = _bind(CHECKED_KINDS[kind], factory, registry, skip)
    _run_all(kind, checks, f"{kind} '{name}' ({entry.distribution} {entry.version})")


__all__ = [
    "CHECKED_KINDS",
    "CONTROLLER_CHECKS",
    "OPTIMIZER_CHECKS",
    "OPTIMIZER_GRACE",
    "SEQUENCER_CHECKS",
    "SEQUENCER_GRACE",
    "check_controller",
    "check_optimizer",
    "check_registered",
    "check_sequencer",
    "controller_checks",
    "optimizer_checks",
    "parametrize_controller_checks",
    "parametrize_optimizer_checks",
    "parametrize_sequencer_checks",
    "plan_from_outcome",
    "prerelocation_problems",
    "sequencer_checks",
]
