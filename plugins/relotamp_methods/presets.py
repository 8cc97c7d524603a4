"""The paper's methods as presets.  A preset only names components and their options; the
task file (`planner.options`) and the CLI can override any part."""

from __future__ import annotations

from relotamp.interfaces import MethodPreset

COMMON = {
    "primitive": "dubins",
    "transit_planner": "hybrid-astar",
    "clearing": "straight-line",
    # Inside a search most failed transits are to pushing poses the car cannot reach at all;
    # a tighter expansion budget lets the search move on (measured on the BOSS m=8 set).
    "options": {"hybrid-astar": {"max_expansions": 4000}},
}


#: the Drake-optimised methods add the DFS's forward check (docs/methods.md): their cheap
#: prerelocations otherwise fill goals early that seal off other objects' goals
#: (measured on boss-m10..m12); version 2 of both presets.  Version 3 of relopush-bo and 4
#: of relopush-boss add backjumping, and the forward check's witnesses become candidates
#: (an optimiser restarted among more obstacles may not find them again); in versions 4 and
#: 5 the conflict analysis passes over culprits already learned to find an earlier one.
#: Versions 5 and 6 screen prerelocation problems that cannot succeed (the goal pushing pose
#: blocked; failures remembered while nothing moves within their reach): same plans, fewer
#: optimiser calls.
def _optimised(**dfs_options) -> dict:
    """COMMON with the DFS's forward check and backjumping, plus `dfs_options`."""
    return {**COMMON, "options": {**COMMON["options"], "dfs": {"forward_check": True, "backjump": True, **dfs_options}}}


OPTIMISED = _optimised(prerelocation_screens=True)
#: the BOSS seeds relopush-boss-v7 optimises (docs/methods.md, "Seeds worth a descent")
BOSS_SEEDS = {"virtual_seeds": ["s-cs-virtual", "s-cs-clipped-virtual"], "max_seed_violation": 0.5}
#: relopush-boss-v8 refines the found plan's transits to 2 cm from the objects where it can
#: (docs/benchmarks.md, "Transit refinement"): transits that graze a block fail in physics
REFINED_TRANSITS = {**COMMON["options"]["hybrid-astar"], "refine_clearance": 0.02}
#: relopush-boss-v9 also samples the pushes' straights in the program (an object in the
#: middle of a straight was invisible to it) and, where no optimum or seed passes the exact
#: check, tries the sampler's poses (an object whose only prerelocations lie past a fixed
#: obstacle the seeds cut through): docs/methods.md, benchmarks.md "relopush-boss-v9"
BOSS_V9 = {**BOSS_SEEDS, "straight_spacing": 0.4, "sampled_fallback": True}

PRESETS = [
    MethodPreset(
        name="plrs-push",
        version=1,
        sequencer="plrs",
        optimizer=None,
        **COMMON,
        description="plRS-Push baseline: random object orders, direct pushes, blockers to buffer poses",
    ),
    MethodPreset(
        name="relopush",
        version=1,
        sequencer="greedy",
        optimizer="sampled-nearest",
        **COMMON,
        description="ReloPush: greedy by push cost, nearest sampled prerelocation, fail on the first dead end",
    ),
    MethodPreset(
        name="relopush-b",
        version=1,
        sequencer="dfs",
        optimizer="sampled-best",
        **COMMON,
        description="ReloPush-B: depth-first search with backtracking, lowest-cost sampled prerelocation",
    ),
    MethodPreset(
        name="relopush-bo",
        version=5,
        sequencer="dfs",
        optimizer="drake-bo",
        **OPTIMISED,
        description="ReloPush-BO: depth-first search, prerelocation optimised with Drake from the object's start pose",
    ),
    # version 3: drake-boss also seeds a departure face whose BOSS constructions need a
    # negative straight ("virtual" seeds, docs/methods.md); it finds prerelocations v2 did not.
    # Version 7 drops the sc-s virtual seed and skips seeds above 0.5 m of violation: they
    # cost an eighth of the optimiser's time for a verified optimum in at most 3 of 445
    # successful calls (docs/methods.md, "Seeds worth a descent").  Version 8 refines the
    # transits of the found plan to keep 2 cm from the objects where they can (the search
    # and the pushes are v7's).  Version 9: BOSS_V9
    MethodPreset(
        name="relopush-boss",
        version=9,
        sequencer="dfs",
        optimizer="drake-boss",
        **{
            **OPTIMISED,
            "options": {**OPTIMISED["options"], "drake-boss": BOSS_V9, "hybrid-astar": REFINED_TRANSITS},
        },
        description="ReloPush-BOSS: depth-first search, prerelocation optimised with Drake from the two BOSS seeds",
    ),
]


#: the Drake kernel's evaluation was rewritten between v1 and v2 (another summation order,
#: values to 1e-15) and after relopush-bo-v2 / relopush-boss-v2 (compiled with Numba, values
#: to about 1e-11), so versions from before are reproduced by options up to rounding: a
#: local solve that sits on the edge of converging may end elsewhere than it did when that
#: version was current (docs/methods.md, "Versions of the methods").
ROUNDING = (
    "; not bit-exact: the Drake kernel changed since (values agree to ~1e-11), so a solve on the edge"
    " of converging may end elsewhere than it did then"
)


def _older(
    name: str,
    version: int,
    what: str,
    dfs: dict | None,
    optimizer_options: dict | None = None,
    transit_options: dict | None = None,
) -> MethodPreset:
    """An older version of the optimised method `name` as the current components' options."""
    options = {**COMMON["options"], **({"hybrid-astar": transit_options} if transit_options else {})}
    if dfs is not None:
        options["dfs"] = dfs
    optimizer = "drake-boss" if name == "relopush-boss" else "drake-bo"
    if optimizer_options:
        options[optimizer] = optimizer_options
    label = "ReloPush-BOSS" if name == "relopush-boss" else "ReloPush-BO"
    return MethodPreset(
        name=name,
        version=version,
        sequencer="dfs",
        optimizer=optimizer,
        **{**COMMON, "options": options},
        description=f"{label} as of version {version} ({what})",
    )


#: without the forward check's witnesses joining the child's candidates (before
#: relopush-bo-v3 / relopush-boss-v4), backjumping and the screens
_FORWARD_CHECK_ONLY = {"forward_check": True, "carry_witnesses": False}

#: older versions, kept registered under their ids (`relotamp plan --method
#: relopush-boss-v5`) so that a plan's or a ledger's method id can be planned again.  Each is
#: the current components with the options that undo what later versions changed
#: (CHANGELOG.md, docs/methods.md "Versions"); the changes that claimed "same plans"
#: (lazy prerelocations, solve_below, the forward transit search) are not undone.
OLDER_PRESETS = [
    _older(
        "relopush-bo",
        1,
        "no forward check; seeds skipped above 1.0 m of violation" + ROUNDING,
        None,
        {"max_seed_violation": 1.0},
    ),
    _older("relopush-bo", 2, "the forward check, its witnesses not carried over" + ROUNDING, _FORWARD_CHECK_ONLY),
    _older(
        "relopush-bo",
        3,
        "backjumping stops at a culprit already learned",
        _optimised(backjump_past_learned=False)["options"]["dfs"],
    ),
    _older(
        "relopush-bo",
        4,
        "no prerelocation screens: the same plans as v5, more optimiser calls",
        _optimised()["options"]["dfs"],
    ),
    _older(
        "relopush-boss",
        1,
        "no forward check, no virtual seeds, a straight of -1e-16 m is no construction, seeds skipped"
        " above 1.0 m of violation" + ROUNDING,
        None,
        {"virtual_seeds": False, "straight_tolerance": 0.0, "max_seed_violation": 1.0},
    ),
    _older(
        "relopush-boss",
        2,
        "the forward check, its witnesses not carried over; no virtual seeds" + ROUNDING,
        _FORWARD_CHECK_ONLY,
        {"virtual_seeds": False},
    ),
    _older("relopush-boss", 3, "the forward check, its witnesses not carried over", _FORWARD_CHECK_ONLY),
    _older(
        "relopush-boss",
        4,
        "backjumping stops at a culprit already learned",
        _optimised(backjump_past_learned=False)["options"]["dfs"],
    ),
    _older(
        "relopush-boss",
        5,
        "no prerelocation screens: the same plans as v6, more optimiser calls",
        _optimised()["options"]["dfs"],
    ),
    _older(
        "relopush-boss",
        6,
        "every kind of virtual seed, seeds skipped above 0.7 m of violation",
        OPTIMISED["options"]["dfs"],
    ),
    _older(
        "relopush-boss",
        7,
        "the transits as the search planned them, no refinement: the same pushes as v8",
        OPTIMISED["options"]["dfs"],
        BOSS_SEEDS,
    ),
    _older(
        "relopush-boss",
        8,
        "the program samples a push's straight at its end only; no sampled fallback",
        OPTIMISED["options"]["dfs"],
        BOSS_SEEDS,
        REFINED_TRANSITS,
    ),
]
