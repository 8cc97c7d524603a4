"""The depth-first sequencer's search order: the forward check and backjumping, on abstract
toy problems (where the node counts are known) and on a hand-made room."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA

from relotamp.plan.verifier import verify_plan
from relotamp.planner.candidates import Candidate
from relotamp.planner.conflicts import has_candidate, sealing_placement
from relotamp.planner.context import Stats
from relotamp.planner.planner import build_context, plan_task
from relotamp.task.loader import load_task


class _Queue(list):
    """A sequencer's candidate list with the objects the forward check finds placeable."""

    def __init__(self, items, placeable):
        super().__init__(items)
        self.placeable = set(placeable)
        self.asked: list[set[int] | None] = []
        self.carried: list[bool] = []
        self.stops: list[list[int] | None] = []

    def objects_with_candidates(self, witnesses=None, solve_only=None, carry=True, stop_at_loss=None):
        self.asked.append(None if solve_only is None else set(solve_only))
        self.carried.append(carry)
        self.stops.append(None if stop_at_loss is None else list(stop_at_loss))
        lost = [o for o in stop_at_loss or () if o not in self.placeable]
        if lost:  # as the real check: stopped at the first loss, the objects after it unknown
            return {o: None for o in self.placeable if o < lost[0]}
        return dict.fromkeys(self.placeable)


def _toy_dfs(monkeypatch, n, cands, forward_check=False, backjump=False, blames=None, **options):
    """Run the DFS on n abstract objects: `cands(done)` gives the candidate list of the state
    where the objects in `done` are at their goals; realising a candidate places its object.
    `blames(stranded, placed, known)`: the placed object the conflict analysis names (or
    None), given the placements in order and the culprits already learned for `stranded`."""
    import relotamp_sequencers.dfs as dfs

    from relotamp.interfaces.state import WorldState
    from relotamp.planner.realisation import Step

    def state(done):
        return WorldState(np.zeros((n, 3)), np.zeros(3), tuple(i in done for i in range(n)))

    def done_in(st):
        return {i for i in range(n) if st.arranged[i]}

    def realize(ctx, st, cand):
        return Step([f"place {cand.obj}"], state(done_in(st) | {cand.obj})), ""

    def sealing(ctx, st, stranded, placed, known=frozenset()):
        assert set(placed) == done_in(st) - set(np.nonzero(ctx.start_state.arranged)[0])
        culprit = None if blames is None else blames(stranded, list(placed), known)
        assert culprit is None or (culprit in placed and culprit not in known)
        return culprit

    class Ctx:
        names = [f"o{i}" for i in range(n)]
        start_state = state(set())
        stats = Stats()  # the planner's: counts, and the phase clock the forward check uses

        def expired(self):
            return False

    monkeypatch.setattr(dfs, "candidates", lambda ctx, st, graph: cands(done_in(st)))
    monkeypatch.setattr(dfs, "realize", realize)
    monkeypatch.setattr(dfs, "PTGraph", lambda ctx, st: None)
    monkeypatch.setattr(dfs, "sealing_placement", sealing)
    seq = dfs.DepthFirstSequencer(forward_check=forward_check, backjump=backjump, **options)
    ctx = Ctx()
    out = seq.run(ctx)
    return out, ctx.stats, out.trace


def _seals_off(done):
    """Three objects; once 0 is at its goal, 2 has no candidate (0 is the cheapest)."""
    if done == {0}:
        left = [1]
    elif done == {0, 1}:
        left = []
    else:
        left = [i for i in range(3) if i not in done]
    return _Queue([Candidate(i, 0, 0, 1.0 + i) for i in left], left)


def test_forward_check_defers_a_candidate_that_leaves_an_object_without_candidates(monkeypatch):
    plain, plain_stats, _ = _toy_dfs(monkeypatch, 3, _seals_off)
    checked, checked_stats, seq = _toy_dfs(monkeypatch, 3, _seals_off, forward_check=True)
    assert plain.success and checked.success
    # the paper's cost order dives into the subtree of 0 first and has to backtrack out of it
    assert plain.actions[0] == "place 1" and plain_stats.backtracks >= 1
    # the forward check puts 0 off at the root and takes the next candidate at once
    assert checked.actions == ["place 1", "place 2", "place 0"] and checked_stats.backtracks == 0
    assert seq["deferred"] == 2  # 0 at the root, then 0 again after 1 (it would seal off 2)


def test_forward_check_still_searches_the_deferred_candidates(monkeypatch):
    """Nothing is pruned: when the check is wrong (here it finds nothing for 1, which has a
    candidate), the deferred child is searched after the others and succeeds."""

    def cands(done):
        if done == {0}:
            return _Queue([Candidate(1, 0, 0, 1.0)], [])
        return _Queue([Candidate(0, 0, 0, 1.0)] if not done else [], [0, 1])

    out, _, seq = _toy_dfs(monkeypatch, 2, cands, forward_check=True)
    assert out.success and out.actions == ["place 0", "place 1"] and seq["deferred"] == 1


def test_a_deferred_child_has_its_check_finished_before_it_is_searched(monkeypatch):
    """The check of a child stops at the first protected object it finds lost; the child
    is deferred, and searched only after its check has been run to the end (so the objects
    it protects further down are the same as with one uninterrupted check)."""
    queues: dict[frozenset, _Queue] = {}

    def cands(done):
        queues[frozenset(done)] = _seals_off(done)
        return queues[frozenset(done)]

    out, _, seq = _toy_dfs(monkeypatch, 3, cands, forward_check=True)
    assert out.success and seq["deferred"] == 2
    # after 0 at the root, 2 is lost: the check stopped there, it was never searched
    assert queues[frozenset({0})].stops == [[1, 2]]
    # the children searched ran their check once, to the end (a check that found no loss)
    for done in ({1}, {1, 2}):
        q = queues[frozenset(done)]
        assert len(q.stops) == 1 and q.stops[0] is not None

    def never_placeable(done):
        q = _Queue([Candidate(i, 0, 0, 1.0 + i) for i in range(2) if i not in done], [] if done else [0, 1])
        queues[frozenset(done)] = q
        return q

    queues.clear()
    out, _, seq = _toy_dfs(monkeypatch, 2, never_placeable, forward_check=True)
    assert out.success and seq["deferred"] == 2
    # both children deferred; the first one searched had its check finished first
    assert queues[frozenset({0})].stops == [[1], None]


def test_carry_witnesses_off_keeps_the_witnesses_out_of_the_child_queues(monkeypatch):
    """carry_witnesses=False (relopush-boss-v1..v3, relopush-bo-v1..v2): the forward check
    below the root asks its queues not to take the parent's witnesses as candidates."""
    queues = []

    def cands(done):
        queues.append(_seals_off(done))
        return queues[-1]

    for carry in (True, False):
        queues.clear()
        out, _, _ = _toy_dfs(monkeypatch, 3, cands, forward_check=True, carry_witnesses=carry)
        assert out.success
        asked = [c for q in queues for c in q.carried]
        assert asked and set(asked) == {True} | {carry}  # the root's check has no witnesses to carry
        assert [c for q in queues[1:] for c in q.carried] and {c for q in queues[1:] for c in q.carried} == {carry}


def test_forward_check_without_recheck_asks_only_for_the_objects_it_protects(monkeypatch):
    """recheck_unplaceable=False: after a candidate, the check solves only for the objects that
    had a candidate before it; the search order is the same here (the deferral decision
    looks at no other object)."""
    queues = []

    def cands(done):
        queues.append(_seals_off(done))
        return queues[-1]

    full, _, full_trace = _toy_dfs(monkeypatch, 3, cands, forward_check=True)
    assert all(asked is None for q in queues for asked in q.asked)
    queues.clear()
    out, _, trace = _toy_dfs(monkeypatch, 3, cands, forward_check=True, recheck_unplaceable=False)
    assert out.actions == full.actions and trace == full_trace
    root, *children = [q for q in queues if q.asked]
    assert root.asked == [None]  # at the root every object is asked for
    assert children and all(asked is not None for q in children for asked in q.asked)
    # below the root, only objects that had a candidate at the parent are asked for
    assert {0, 1, 2} >= set().union(*(a for q in children for a in q.asked))


#: objects of the walled-in toy: the last one (W) is walled in by the fillers at the start
#: and sealed in by object 0, the cheapest
_N = 6
_W = _N - 1


def _walled_in(done):
    """W has a candidate only once fillers 1 and 2 are placed and while 0 is not; everything
    else always has one.  Cost order: 0 first, W last."""
    left = [i for i in range(_N) if i not in done and (i != _W or ({1, 2} <= done and 0 not in done))]
    return _Queue([Candidate(i, 0, 0, 1.0 + i) for i in left], left)


def _blames_zero(stranded, placed, known):
    return 0 if stranded == _W and 0 in placed and 0 not in known else None


def test_backjump_goes_straight_back_to_the_placement_that_sealed_an_object(monkeypatch):
    plain, plain_stats, _ = _toy_dfs(monkeypatch, _N, _walled_in, forward_check=True)
    jumped, jumped_stats, seq = _toy_dfs(
        monkeypatch, _N, _walled_in, forward_check=True, backjump=True, blames=_blames_zero
    )
    assert plain.success and jumped.success
    # W has no candidate at the root, so the forward check cannot protect it: chronological
    # backtracking retries every order of the fillers under 0 before it undoes 0
    assert plain_stats.backtracks >= 24  # at least the 4! orders of the four fillers
    # one dead end, one jump to the root, and "W before 0" keeps 0 back from then on
    assert jumped_stats.backjumps == 1 and set(seq["learned_orders"]) == {(_W, 0)}
    assert jumped.actions == [f"place {i}" for i in (1, 2, 3, 4, _W, 0)]
    assert jumped_stats.dfs_nodes <= _N + 5 < plain_stats.dfs_nodes


def test_backjump_still_searches_the_subtree_it_jumped_out_of(monkeypatch):
    """Nothing is pruned: when the analysis blames the wrong placement (0, though the only
    solution starts with 0), the jumped-over step is retried last and succeeds."""

    def cands(done):
        table = {
            frozenset(): [0, 1],
            frozenset({0}): [1, 2],
            frozenset({1}): [0],
            frozenset({0, 2}): [1],
        }
        left = table.get(frozenset(done), [])
        return _Queue([Candidate(i, 0, 0, 1.0 + i) for i in left], left)

    def blames(stranded, placed, known):
        return 0 if 0 in placed and 0 not in known else None

    out, stats, seq = _toy_dfs(monkeypatch, 3, cands, backjump=True, blames=blames)
    assert out.success and out.actions == ["place 0", "place 2", "place 1"]
    assert stats.backjumps >= 1 and (2, 0) in set(seq["learned_orders"])


def test_backjump_passes_over_a_culprit_already_learned_to_an_earlier_one(monkeypatch):
    """W (2) is sealed by 0 and by 3.  The first dead end blames 3, placed by its parent (no
    jump); the next blames 3 again, so the analysis looks further back, finds 0 and jumps to
    the root, where both 0 and 3 now wait for W."""
    table = {
        (): [0, 3, 1],
        (0,): [3, 1],
        (0, 1): [3],
        (1,): [2],
        (1, 2): [0, 3],
        (0, 1, 2): [3],
        (1, 2, 3): [0],
    }

    def cands(done):
        left = table.get(tuple(sorted(done)), [])
        return _Queue([Candidate(obj, 0, 0, 1.0 + rank) for rank, obj in enumerate(left)], left)

    def blames(stranded, placed, known):
        return next((p for p in reversed(placed) if p in (0, 3) and p not in known), None) if stranded == 2 else None

    out, stats, seq = _toy_dfs(monkeypatch, 4, cands, backjump=True, blames=blames)
    assert out.success and out.actions == ["place 1", "place 2", "place 0", "place 3"]
    assert set(seq["learned_orders"]) == {(2, 3), (2, 0)} and stats.backjumps == 1


def test_backjump_without_a_culprit_is_chronological_backtracking(monkeypatch):
    plain, plain_stats, _ = _toy_dfs(monkeypatch, _N, _walled_in, forward_check=True)
    blind, blind_stats, seq = _toy_dfs(monkeypatch, _N, _walled_in, forward_check=True, backjump=True)
    assert blind_stats.backjumps == 0 and set(seq["learned_orders"]) == set()
    assert blind.actions == plain.actions and blind_stats.backtracks == plain_stats.backtracks


def test_search_options_are_validated_and_on_in_the_optimised_presets():
    from relotamp_methods.presets import PRESETS
    from relotamp_sequencers.dfs import DepthFirstSequencer

    for option in ("forward_check", "backjump"):
        with pytest.raises(ValueError, match=option):
            DepthFirstSequencer(**{option: "yes"})
        presets = {p.name: p for p in PRESETS}
        for method, on in (("relopush-boss", True), ("relopush-bo", True), ("relopush-b", False)):
            assert presets[method].options.get("dfs", {}).get(option, False) is on


# --- conflict analysis on a hand-made room ---------------------------------------------------

ROOM = DATA / "rooms" / "greedy_dead_end.yaml"


@pytest.mark.parametrize("method", ["relopush-b", "relopush-boss"])
def test_conflict_analysis_names_the_object_parked_in_the_only_corridor(method):
    """In the 2 m room, A at its goal fills B's only corridor along the left wall: B has a
    route or prerelocation at the start, none with A placed, and A is the culprit."""
    ctx = build_context(load_task(ROOM), method=method, budget=30)
    a, b = ctx.names.index("A"), ctx.names.index("B")
    a_placed = ctx.start_state.with_object(a, ctx.goal_poses[a], arranged=True)
    assert has_candidate(ctx, ctx.start_state, b)
    assert not has_candidate(ctx, a_placed, b)
    assert sealing_placement(ctx, a_placed, b, [a]) == a
    assert sealing_placement(ctx, a_placed, b, []) is None  # an object never placed is no culprit
    assert sealing_placement(ctx, a_placed, b, [a], known=frozenset({a})) is None  # learned already


def test_backjumping_plans_the_room_with_a_verified_plan():
    task = load_task(ROOM)
    result = plan_task(task, method="relopush-b", budget=30, options={"dfs": {"backjump": True}})
    assert result.success, result.message
    assert verify_plan(task, result.plan).ok
    assert [a.object for a in result.plan.actions if a.kind != "transit"][-1] == "A"  # B first
