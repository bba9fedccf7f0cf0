"""The mended search (:func:`qpath.learn.tabular.search.tree_astar`) on space-time worlds: after
every hit the robot learns, its plan costs what a fresh A* over the same model finds, and the
last one is the referee's."""

from __future__ import annotations

import dataclasses

import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_array
from scipy.sparse.csgraph import shortest_path

from qpath.dynamic.referee import earliest_arrival
from qpath.dynamic.world import space_time_grid, tick_cost
from qpath.errors import InputError, NoPathError
from qpath.grid import MOVED
from qpath.learn.model import H_SCALE
from qpath.learn.tabular import spacetime
from qpath.learn.tabular.search import (
    Belief,
    Search,
    Tree,
    model_astar,
    observe,
    take,
    tree_astar,
)
from qpath.plan import same_cost

from .test_dynamic_learn import SCENARIOS, random_scenario


@nb.njit
def _try(dynamics, index, belief, slot, action):
    """Take ``action`` through the gate and write it into the model as dyna does (with what it
    proves at every tick); returns
    ``(next slot, whether it moved)``."""
    s2, c, out = take(dynamics, index, slot, action)
    if not belief.tried[slot, action]:
        belief.tried[slot, action] = True
        belief.next_state[slot, action] = s2
        belief.cost[slot, action] = c
        belief.outcome[slot, action] = out
        observe(index, slot, action, out)
    return spacetime.slot_of(index, s2), out == MOVED


@nb.njit
def _fresh_astar(start, index, belief, search, plan_state, plan_action):
    return model_astar(start, index.terminal, index.degree, belief, index.h,
                       np.full(index.terminal.shape[0], np.inf), search, plan_state, plan_action,
                       False, index)  # fmt: skip


@nb.njit
def _tree_astar(start, index, belief, plan_state, plan_action):
    return tree_astar(start, index.terminal, index.degree, belief, index.tree, plan_state,
                      plan_action, index)  # fmt: skip


def _tables(world, room=0):
    index, dynamics = spacetime.tables(world, world.states)
    if room:  # a tree whose rows hold fewer predecessors than a state may have
        index = index._replace(tree=Tree.new(world.states, world.actions, room))
    belief = Belief(index.tried, index.next_state, index.cost, index.outcome)
    return index, dynamics, belief


@settings(max_examples=60, deadline=None)
@given(**SCENARIOS, every_move=st.booleans(), room=st.sampled_from([0, 0, 2]))
def test_mended_search_costs_what_a_fresh_astar_does_after_every_learned_hit(
    seed, side, density, count, horizon, every_move, room
):
    # every_move: the whole plan is tried each round (several hits at once), not only its
    # moves up to the first hit as dyna's robot does (from the free cells: what a bump proves
    # holds for a robot that stands there); room 2: rows too short for the
    # predecessors, so the tree is often given up on and searched afresh
    scenario = random_scenario(seed, side, density, count, horizon)
    world = space_time_grid(scenario, horizon)
    index, dynamics, belief = _tables(world, room)
    n = world.states
    start = spacetime.make_slot(index, world.start)
    search = Search.new(n)
    plan = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64))
    fresh = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64))
    for _ in range(n * world.actions):  # each round tries an untried move: it ends
        value, moves = _tree_astar(start, index, belief, *plan)
        expected, expected_moves = _fresh_astar(start, index, belief, search, *fresh)
        assert (moves < 0) == (expected_moves < 0)
        if moves < 0:
            break
        assert same_cost(value, expected)
        states, actions = plan[0][: moves + 1], plan[1][:moves]
        steps = belief.cost[states[:-1], actions]
        assert same_cost(value, steps.sum())  # the plan costs its value
        assert index.terminal[states[-1]]
        if belief.tried[states[:-1], actions].all():
            break  # proved: the plan runs over tried moves only
        for s, a in zip(states[:-1], actions, strict=True):
            if not world.legal[index.ids[s] % world.cells, 8]:
                continue  # (every_move: a blocked cell, where no robot stands)
            _, moved = _try(dynamics, index, belief, s, a)
            if not moved and not every_move:
                break
    # the predecessors the tree recorded are the model's (or known since: tried or inferred)
    tree = index.tree
    for t in range(int(tree.meta[3])):
        for code in tree.preds[t, : tree.pred_count[t]]:
            p, a = divmod(int(code), 16)
            assert belief.outcome[p, a] >= 0 or index.ids[t] == belief.next_state[p, a]
    try:
        referee = earliest_arrival(dataclasses.replace(scenario, horizon=horizon))
    except NoPathError:
        assert moves < 0
        return
    assert moves == referee.arrival
    assert same_cost(value, referee.arrival + tick_cost(horizon) * referee.cost)


@settings(max_examples=40, deadline=None)
@given(**SCENARIOS)
def test_mended_search_goes_on_where_it_stopped_when_the_index_grows(
    seed, side, density, count, horizon
):
    # the index starts with 4 slots: searches stop on a full index, which grows (keeping the
    # model and the tree) and the search goes on; each plan costs what a fresh A* finds
    scenario = random_scenario(seed, side, density, count, horizon)
    world = space_time_grid(scenario, horizon)
    n = world.states
    index, dynamics = spacetime.tables(world, min(4, n))
    start = spacetime.make_slot(index, world.start)
    plan = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64))
    fresh = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64))
    grown = 0
    for _ in range(n * world.actions):
        while True:  # the mended search, and a fresh one on the same model, each until done
            belief = Belief(index.tried, index.next_state, index.cost, index.outcome)
            value, moves = _tree_astar(start, index, belief, *plan)
            expected, expected_moves = _fresh_astar(start, index, belief, Search.new(n), *fresh)
            if moves != -2 and expected_moves != -2:
                break
            before = index.tree.meta.copy()
            index, dynamics = spacetime.grow(world, index, dynamics, min(n, 2 * len(index.ids)))
            np.testing.assert_array_equal(index.tree.meta, before)  # the same tree goes on
            grown += 1
        assert (moves < 0) == (expected_moves < 0)
        if moves < 0:
            break
        assert same_cost(value, expected)
        states, actions = plan[0][: moves + 1], plan[1][:moves]
        if belief.tried[states[:-1], actions].all():
            break
        for s, a in zip(states[:-1], actions, strict=True):
            s2, moved = _try(dynamics, index, belief, s, a)
            if not moved:
                break
            assert s2 >= 0  # (the plan's states have their slots)
    assert grown > 0 or n <= 4


def _learned_static_ticks(index):
    """The fewest ticks to the goal from each node over the moves not known to fail at every
    tick (``index.cells`` where none is left), from scratch."""
    cells = index.cells
    nodes = np.repeat(np.arange(cells), 8)
    targets = index.geometric[:, :8].ravel()
    live = ~index.static_hit[:, :8].ravel() & (targets != nodes)
    graph = csr_array((np.ones(live.sum()), (targets[live], nodes[live])), shape=(cells, cells))
    ticks = shortest_path(graph, indices=index.goal, unweighted=True)
    return np.where(np.isfinite(ticks), ticks, cells).astype(np.int64)


@settings(max_examples=60, deadline=None)
@given(**SCENARIOS, tries=st.integers(1, 60), data=st.randoms(use_true_random=False))
def test_the_heuristic_counts_the_ticks_on_the_static_map_learned_so_far(
    seed, side, density, count, horizon, tries, data
):
    # random moves tried from random free cells at random ticks: after each one, the ticks the
    # learner keeps are those of the static map it learned (from scratch), and every row made
    # has the heuristic cell_h + (those ticks - Chebyshev ticks), in the tree too
    scenario = random_scenario(seed, side, density, count, horizon)
    world = space_time_grid(scenario, horizon)
    index, dynamics, belief = _tables(world)
    chebyshev = spacetime.StaticTicks.new(world.width, world.cells, world.goal).ticks
    free = np.flatnonzero(world.legal[:, 8])
    n = world.states
    plan = (np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64))
    start = spacetime.make_slot(index, world.start)
    for _ in range(tries):
        node, tick, a = data.choice(free), data.randrange(horizon), data.randrange(8)
        slot = spacetime.make_slot(index, tick * world.cells + int(node))
        _try(dynamics, index, belief, slot, a)
        _tree_astar(start, index, belief, *plan)  # (rows made in the tree, some of them open)
        ticks = _learned_static_ticks(index)
        np.testing.assert_array_equal(index.static.ticks, ticks)
        lifted = world.cell_heuristic + (ticks - chebyshev)
        np.testing.assert_allclose(index.cell_h, lifted, rtol=0, atol=1e-9)
        made = np.arange(int(index.meta[0]))
        node_of = index.ids[made] % world.cells
        rows = (index.ids[made] < world.cells * (horizon + 1)) & (node_of != world.goal)
        expected = index.cell_h[node_of[rows]] * H_SCALE
        assert (index.h[made][rows] >= expected - 1e-9).all()
        seen = made[rows] < index.tree.meta[3]
        np.testing.assert_allclose(index.tree.h[made[rows][seen]], expected[seen], atol=1e-9)
        tree = index.tree
        open_ = made[: tree.meta[3]][tree.pos[: tree.meta[3]] >= 0]
        places = tree.pos[open_]  # (the open list's keys are held by place)
        np.testing.assert_allclose(tree.key1[places], tree.g[open_] + tree.h[open_], atol=1e-9)
        np.testing.assert_array_equal(tree.heap[places], open_)
    assert (index.static.ticks >= chebyshev).all()


@pytest.mark.parametrize(("slots", "actions"), [(1 << 27, 9), (10, 17)], ids=["slots", "actions"])
def test_tree_beyond_its_codes_is_refused_naming_the_size(slots, actions):
    with pytest.raises(InputError, match=f"asked for {slots:,} of {actions}"):
        Tree.new(slots, actions)


def test_a_heuristic_the_learner_could_not_raise_by_whole_ticks_is_refused_naming_the_move():
    # the learner raises cell_heuristic by whole ticks as it learns the static map: only the
    # Chebyshev ticks plus a consistent heuristic of the cost beyond a tick stays consistent
    world = space_time_grid(random_scenario(3, 5, 0.2, 2, 10), 10)
    world.check()
    dataclasses.replace(world, cell_heuristic=world.cell_heuristic.round()).check()  # (r = 0)
    doubled = dataclasses.replace(world, cell_heuristic=2 * world.cell_heuristic)
    with pytest.raises(InputError, match=r"Chebyshev .* \(node \d+, action \d breaks it\)"):
        doubled.check()
    lifted = dataclasses.replace(world, cell_heuristic=world.cell_heuristic + 1.0)
    with pytest.raises(InputError, match=r"zero at the goal \(goal \d+ breaks it\)"):
        lifted.check()


@given(st.lists(st.tuples(st.integers(0, 15), st.integers(0, 3), st.integers(-2, 2)),
                max_size=80))  # fmt: skip
@settings(max_examples=150, deadline=None)
def test_both_heaps_pop_in_key_order_under_any_inserts_key_changes_and_removals(ops):
    """``(node, key, op)``: op < 0 removes the node, else sets its key to ``(key, op)``; then
    every node left is popped. Both heaps (keys by node, keys by place) pop in key order."""
    from qpath.learn.model import heap_remove, heap_set, keyed_heap_remove, keyed_heap_set

    n = 16
    heaps = []
    for keyed in (False, True):
        heap, pos = np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64)
        key1, key2, meta = np.zeros(n), np.zeros(n), np.zeros(1, dtype=np.int64)
        heaps.append((keyed, heap, pos, key1, key2, meta))
    expected: dict[int, tuple[float, float]] = {}
    for node, k1, op in ops:
        for keyed, *arrays in heaps:
            if op < 0:
                (keyed_heap_remove if keyed else heap_remove)(*arrays, node)
            else:
                (keyed_heap_set if keyed else heap_set)(*arrays, node, float(k1), float(op))
        if op < 0:
            expected.pop(node, None)
        else:
            expected[node] = (float(k1), float(op))
    order = sorted(expected.values())
    for keyed, heap, pos, key1, key2, meta in heaps:
        popped = []
        while meta[0] > 0:
            node = int(heap[0])
            assert pos[node] == 0
            popped.append(expected[node])
            if keyed:
                assert (key1[0], key2[0]) == expected[node]
                keyed_heap_remove(heap, pos, key1, key2, meta, node)
            else:
                heap_remove(heap, pos, key1, key2, meta, node)
        assert popped == order
        assert (pos == -1).all()


@pytest.mark.parametrize("stride", [1, 8, 64, 1000])
def test_the_index_finds_every_state_it_made_however_the_states_are_spaced(stride):
    """The hash keeps runs of 8 states in one block (``_home``); states all in one offset of
    the blocks, or far apart, still get distinct slots, are found again, and a full index says
    so (``-1``) instead of probing for ever."""
    world = space_time_grid(random_scenario(3, 5, 0.2, 2, 10), 25_000)
    capacity = 300
    assert capacity * stride < world.states - 1  # (states of the world, not its sink)
    index, _ = spacetime.tables(world, capacity)
    states = [i * stride for i in range(capacity)]
    slots = [spacetime.make_slot(index, s) for s in states]
    assert slots == list(range(capacity))
    assert [spacetime.make_slot(index, s) for s in states[::-1]] == slots[::-1]
    np.testing.assert_array_equal(index.ids[:capacity], states)
    assert spacetime.make_slot(index, capacity * stride) == -1
