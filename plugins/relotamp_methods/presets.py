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
    # negative straight ("virtual" seeds, docs/methods.md); it finds prerelocations v2 did not
    MethodPreset(
        name="relopush-boss",
        version=6,
        sequencer="dfs",
        optimizer="drake-boss",
        **OPTIMISED,
        description="ReloPush-BOSS: depth-first search, prerelocation optimised with Drake from the two BOSS seeds",
    ),
]


#: older versions that the current components reproduce exactly, kept registered under
#: their ids (`relotamp plan --method relopush-boss-v5`) so that a plan's or a ledger's
#: method id can be planned again.  relopush-boss v1-v3 and relopush-bo v1-v2 predate the
#: forward-check witnesses joining the candidate queue, which no option turns off.
OLDER_PRESETS = [
    MethodPreset(
        name=name,
        version=version,
        sequencer="dfs",
        optimizer=optimizer,
        **options,
        description=f"{label} as of version {version} ({what})",
    )
    for name, optimizer, label, versions in (
        ("relopush-bo", "drake-bo", "ReloPush-BO", (3, 4)),
        ("relopush-boss", "drake-boss", "ReloPush-BOSS", (4, 5)),
    )
    for version, options, what in (
        (versions[0], _optimised(backjump_past_learned=False), "backjumping stops at a culprit already learned"),
        (
            versions[1],
            _optimised(),
            f"no prerelocation screens: the same plans as v{versions[1] + 1}, more optimiser calls",
        ),
    )
]
