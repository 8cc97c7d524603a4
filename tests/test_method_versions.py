"""Every version of the optimised methods stays registered under its id, as the current
components with the options that undo later changes (docs/methods.md, "Versions of the
methods"); the versions from before a rewrite of the Drake kernel say that they are not
bit-exact."""

from __future__ import annotations

import pytest

from relotamp.component_options import option_errors
from relotamp.plugin_manager import default_registry

REGISTRY = default_registry()

#: id -> (the DFS's options beyond the presets' common ones, the optimiser's options)
VERSIONS = {
    "relopush-bo-v1": ({}, {"max_seed_violation": 1.0}),
    "relopush-bo-v2": ({"forward_check": True, "carry_witnesses": False}, {}),
    "relopush-bo-v3": ({"forward_check": True, "backjump": True, "backjump_past_learned": False}, {}),
    "relopush-bo-v4": ({"forward_check": True, "backjump": True}, {}),
    "relopush-bo-v5": ({"forward_check": True, "backjump": True, "prerelocation_screens": True}, {}),
    "relopush-boss-v1": ({}, {"virtual_seeds": False, "straight_tolerance": 0.0, "max_seed_violation": 1.0}),
    "relopush-boss-v2": ({"forward_check": True, "carry_witnesses": False}, {"virtual_seeds": False}),
    "relopush-boss-v3": ({"forward_check": True, "carry_witnesses": False}, {}),
    "relopush-boss-v4": ({"forward_check": True, "backjump": True, "backjump_past_learned": False}, {}),
    "relopush-boss-v5": ({"forward_check": True, "backjump": True}, {}),
    "relopush-boss-v6": ({"forward_check": True, "backjump": True, "prerelocation_screens": True}, {}),
    "relopush-boss-v7": (
        {"forward_check": True, "backjump": True, "prerelocation_screens": True},
        {"virtual_seeds": ["s-cs-virtual", "s-cs-clipped-virtual"], "max_seed_violation": 0.5},
    ),
    "relopush-boss-v8": (
        {"forward_check": True, "backjump": True, "prerelocation_screens": True},
        {"virtual_seeds": ["s-cs-virtual", "s-cs-clipped-virtual"], "max_seed_violation": 0.5},
    ),
    "relopush-boss-v9": (
        {"forward_check": True, "backjump": True, "prerelocation_screens": True},
        {
            "virtual_seeds": ["s-cs-virtual", "s-cs-clipped-virtual"],
            "max_seed_violation": 0.5,
            "straight_spacing": 0.4,
            "sampled_fallback": True,
        },
    ),
}
#: id -> the transit planner's options, where they are not the presets' common ones
REFINED = {"max_expansions": 4000, "refine_clearance": 0.02}
TRANSIT = {"relopush-boss-v8": REFINED, "relopush-boss-v9": REFINED}
#: before a rewrite of the prerelocation program's evaluation: the same algorithm, other rounding
NOT_BIT_EXACT = {"relopush-bo-v1", "relopush-bo-v2", "relopush-boss-v1", "relopush-boss-v2"}


@pytest.mark.parametrize("method_id", sorted(VERSIONS))
def test_every_version_is_registered_with_the_options_that_make_it(method_id):
    preset = REGISTRY.create("method", method_id)
    assert preset.id == method_id and preset.sequencer == "dfs"
    dfs, optimizer = VERSIONS[method_id]
    assert preset.options.get("dfs", {}) == dfs
    assert preset.options.get(preset.optimizer, {}) == optimizer
    assert preset.options["hybrid-astar"] == TRANSIT.get(method_id, {"max_expansions": 4000})
    for name in (preset.sequencer, preset.optimizer, preset.transit_planner):
        kind = {preset.sequencer: "sequencer", preset.optimizer: "optimizer"}.get(name, "transit_planner")
        entry = REGISTRY.get(kind, name)
        assert option_errors(entry.factory, preset.options.get(name, {})) == []
        entry.create(**preset.options.get(name, {}))  # the constructor accepts them too
    assert ("not bit-exact" in REGISTRY.get("method", method_id).description) == (method_id in NOT_BIT_EXACT)


def test_the_latest_versions_are_the_presets_under_their_names():
    for name, latest in (("relopush-bo", "relopush-bo-v5"), ("relopush-boss", "relopush-boss-v9")):
        assert REGISTRY.create("method", name) == REGISTRY.create("method", latest)
    ids = {n for n in REGISTRY.names("method") if n.startswith("relopush-bo")}
    assert ids >= set(VERSIONS)


@pytest.mark.parametrize("method_id", sorted(NOT_BIT_EXACT | {"relopush-boss-v3"}))
def test_an_older_version_plans_again(method_id):
    from conftest import DATA

    from relotamp.plan.verifier import verify_plan
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    if "drake-boss" not in REGISTRY.names("optimizer"):
        pytest.skip("the Drake optimisers are not installed")
    task = load_task(DATA / "rooms" / "needs_prerelocation.yaml")
    result = plan_task(task, registry=REGISTRY, method=method_id, budget=30, seed=0)
    assert result.success, result.message
    assert result.plan.meta.method == method_id  # the id the plan records plans it again
    assert verify_plan(task, result.plan).ok


def test_boss_v8_is_v7_with_the_transits_refined():
    """v8 changes only the transit planner's `refine_clearance`: the search, and so the
    pushes, are v7's; only transits differ, and the verifier accepts both plans."""
    from conftest import DATA

    from relotamp.plan.verifier import verify_plan
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    v7, v8 = REGISTRY.create("method", "relopush-boss-v7"), REGISTRY.create("method", "relopush-boss-v8")
    assert v8.options == {**v7.options, "hybrid-astar": {**v7.options["hybrid-astar"], "refine_clearance": 0.02}}
    assert [getattr(v8, k) for k in ("sequencer", "optimizer", "transit_planner", "clearing", "primitive")] == [
        getattr(v7, k) for k in ("sequencer", "optimizer", "transit_planner", "clearing", "primitive")
    ]
    if "drake-boss" not in REGISTRY.names("optimizer"):
        pytest.skip("the Drake optimisers are not installed")
    task = load_task(DATA / "rooms" / "needs_prerelocation.yaml")
    plans = [
        plan_task(task, registry=REGISTRY, method=m, budget=30, seed=0)
        for m in ("relopush-boss-v7", "relopush-boss-v8")
    ]
    assert all(r.success for r in plans), [r.message for r in plans]
    pushes = [[a for a in r.plan.actions if a.kind != "transit"] for r in plans]
    assert pushes[0] == pushes[1]
    assert plans[1].plan.metrics.search.transits_refined >= 1  # this room's transits pass a block closely
    assert all(verify_plan(task, r.plan).ok for r in plans)
