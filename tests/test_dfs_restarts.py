"""The DFS sequencer's restarts with learned priorities (`dfs.restart_backtracks`).

A toy rearrangement replaces the geometry (the sequencer only sees candidates, their
realisation and the deadline): object S can be placed only while object A is not at its
goal, A is the cheapest move at the root, and n free objects can go in any order.  Plain
chronological DFS places A first and then permutes the free objects under it, finding S
stranded at the bottom of every branch; with restarts S is stranded once, is tried first
after the restart, and the plan follows without further backtracking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from relotamp_sequencers import dfs as dfs_module
from relotamp_sequencers.dfs import DepthFirstSequencer

from relotamp.planner.search import Step

A, S = 0, 1  # placing A strands S


@dataclass(frozen=True)
class _Cand:
    obj: int
    start_face: int = 0
    goal_face: int = 0
    cost: float = 0.0
    route: object | None = True
    prerelocation: None = None


@dataclass(frozen=True)
class _State:
    arranged: tuple[bool, ...]

    @property
    def unarranged(self) -> list[int]:
        return [i for i, a in enumerate(self.arranged) if not a]


class _Stats:
    dfs_nodes = backtracks = restarts = 0


class _Ctx:
    def __init__(self, n_objects: int, node_cap: int):
        self.names = [f"o{i}" for i in range(n_objects)]
        self.start_state = _State(tuple(False for _ in self.names))
        self.stats = _Stats()
        self.node_cap = node_cap

    def expired(self) -> bool:  # stands in for the time budget
        return self.stats.dfs_nodes >= self.node_cap


def _candidates(ctx, state, graph, with_prerelocation=True, objects=None):
    out = []
    for j in state.unarranged:
        if objects is not None and j not in objects:
            continue
        if j == S and state.arranged[A]:
            continue  # S has no route once A is at its goal
        out.append(_Cand(j, cost=1.0 if j == A else 2.0 + j))
    return sorted(out, key=lambda c: c.cost)


def _realize(ctx, state, cand):
    placed = list(state.arranged)
    placed[cand.obj] = True
    return Step([cand.obj], _State(tuple(placed))), ""


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setattr(dfs_module, "candidates", _candidates)
    monkeypatch.setattr(dfs_module, "realize", _realize)
    monkeypatch.setattr(dfs_module, "PTGraph", lambda ctx, state: None)


def _run(restart_backtracks, n_objects=8, node_cap=5000):
    ctx = _Ctx(n_objects, node_cap)
    outcome = DepthFirstSequencer(restart_backtracks=restart_backtracks).run(ctx)
    return outcome, ctx.stats


def test_plain_dfs_permutes_below_the_choice_that_strands_an_object(toy):
    outcome, stats = _run(None)
    # under A, every order of the six free objects ends with S stranded (1965 nodes,
    # 1957 backtracks)
    assert stats.dfs_nodes >= math.factorial(6)
    assert outcome.success  # eventually, once the root's next candidate is S
    assert outcome.actions[0] == S
    assert stats.restarts == 0


def test_restarts_place_the_stranded_object_first(toy):
    outcome, stats = _run(4)
    assert outcome.success
    assert outcome.actions[0] == S  # tried first after the restart
    assert sorted(outcome.actions) == list(range(8))
    assert stats.restarts == 1
    assert stats.dfs_nodes < 30


def test_restarts_keep_the_search_complete(toy, monkeypatch):
    # an unsolvable toy (S has no route at all): every restart grows the allowance, the
    # last one exhausts the tree and reports the dead end
    def no_s_ever(ctx, state, graph, with_prerelocation=True, objects=None):
        return [c for c in _candidates(ctx, state, graph, with_prerelocation, objects) if c.obj != S]

    monkeypatch.setattr(dfs_module, "candidates", no_s_ever)
    outcome, stats = _run(1, n_objects=4)
    assert not outcome.success
    assert "every candidate sequence ends in a dead end" in outcome.reason
    assert stats.restarts >= 2


def test_a_search_without_dead_ends_is_unchanged(toy, monkeypatch):
    # without S's constraint there is no dead end: the same plan and nodes as plain DFS
    def free(ctx, state, graph, with_prerelocation=True, objects=None):
        return sorted(
            (_Cand(j, cost=1.0 + j) for j in state.unarranged if objects is None or j in objects),
            key=lambda c: c.cost,
        )

    monkeypatch.setattr(dfs_module, "candidates", free)
    plain, plain_stats = _run(None)
    restarted, restarted_stats = _run(4)
    assert plain.actions == restarted.actions == list(range(8))
    assert plain_stats.dfs_nodes == restarted_stats.dfs_nodes == 8
    assert restarted_stats.restarts == 0


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "4"])
def test_restart_backtracks_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="restart_backtracks must be a positive integer"):
        DepthFirstSequencer(restart_backtracks=bad)
