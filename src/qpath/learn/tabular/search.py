"""The tabular learners' gate to the dynamics and their search on the learned model.

The learned model (:class:`Belief`) starts as the world's ``model_next`` / ``model_cost`` (its
optimistic assumption); an entry is overwritten by what the move did when it is first tried
(``tried[s, a]``). The searches (:func:`model_astar`, :func:`model_values`) use the successful
and the untried moves, not the hits: hits are not shortcuts, so the optimum needs none, and by
the optimistic condition (:mod:`qpath.learn.tabular`) the model's costs are lower bounds of the
true optimum. A hit may also be known without being tried, inferred from another one
(:func:`observe`): its outcome is written, ``tried`` stays false.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np
from numba.extending import overload

from ...errors import InputError
from ...grid import MOVED
from ..model import (
    H_SCALE,
    heap_remove,
    heap_set,
    keyed_heap_remove,
    keyed_heap_set,
    sift_down,
    sift_up,
)

__all__: list[str] = []


class TabularDynamics(NamedTuple):
    """The true dynamics as the kernels get them, and the ``queried`` table :func:`gate` marks."""

    next_state: np.ndarray
    cost: np.ndarray
    outcome: np.ndarray
    queried: np.ndarray


class Belief(NamedTuple):
    """The learned model: ``tried[s, a]``, ``next_state[s, a]``, ``cost[s, a]``, ``outcome[s, a]``
    (the outcome code once tried or inferred, else ``-1``)."""

    tried: np.ndarray
    next_state: np.ndarray
    cost: np.ndarray
    outcome: np.ndarray


class Search(NamedTuple):
    """Scratch of :func:`model_astar`, kept between calls (reset through ``touched``): ``g``,
    the parent state and action of each state, the indexed heap (``heap``, ``pos``: place in the
    heap or ``-1``, the keys ``key1`` = ``g + h`` and ``key2`` = ``-g``), the ``touched`` states
    and ``meta`` (slot 1: how many were touched)."""

    g: np.ndarray
    parent: np.ndarray
    parent_action: np.ndarray
    heap: np.ndarray
    pos: np.ndarray
    key1: np.ndarray
    key2: np.ndarray
    meta: np.ndarray
    touched: np.ndarray

    @classmethod
    def new(cls, states: int) -> Search:
        return cls(
            np.full(states, np.inf), np.full(states, -1, dtype=np.int64),
            np.full(states, -1, dtype=np.int64), np.zeros(states, dtype=np.int64),
            np.full(states, -1, dtype=np.int64), np.zeros(states), np.zeros(states),
            np.zeros(2, dtype=np.int64), np.zeros(states, dtype=np.int64),
        )  # fmt: skip


class DenseIndex(NamedTuple):
    """The index of a world whose states are all made up front (a :class:`TabularWorld`):
    a state is its own slot."""

    states: int


def slot_of(index, state):
    """The slot of ``state`` in the learner's tables, made on first touch; ``-1`` when the
    index is full. Numba-only (overloaded per index type)."""
    raise NotImplementedError


def base_heuristic(index, slot):
    """The index's (consistent) heuristic of the state in ``slot``, as it is now. Numba-only
    (overloaded per index type that supports :func:`tree_astar`)."""
    raise NotImplementedError


def start_search(start, terminal, degree, belief, h, rest, search, plan_state, plan_action,
                 index):  # fmt: skip
    """The model's plan from ``start``, as :mod:`.dyna`'s ``plan_from_start`` asks for it:
    ``(cost, moves, touched)``. Dense worlds: a fresh :func:`model_astar` (Adaptive A*); an
    index with a :class:`Tree` (space-time worlds): :func:`tree_astar`, which goes on with the
    last search. Numba-only (overloaded per index type)."""
    raise NotImplementedError


def observe(index, slot, action, outcome):
    """What the learner infers from the move it has just tried for the first time (written into
    the index's model): nothing on dense worlds; on space-time worlds, a bump into the static
    map holds at every tick (:mod:`.spacetime`). Numba-only (overloaded per index type)."""
    raise NotImplementedError


def take(dynamics, index, slot, action):
    """The gate for the state in ``slot``: ``(next state, cost, outcome)``, the next state a
    state number (not a slot). Numba-only (overloaded per dynamics type)."""
    raise NotImplementedError


def _is(typ: object, cls: type) -> bool:
    return getattr(typ, "instance_class", None) is cls


@overload(slot_of, inline="always")
def _slot_of_dense(index, state):
    if _is(index, DenseIndex):
        return lambda index, state: state
    return None


@overload(observe, inline="always")
def _observe_dense(index, slot, action, outcome):
    if _is(index, DenseIndex):
        return lambda index, slot, action, outcome: None
    return None


@nb.njit(cache=True, inline="always")
def gate(dynamics, state, action):
    """Take ``action`` in ``state``: ``(next_state, cost, outcome)``; records the query.

    This is the only place where the tabular kernels read the true dynamics.
    """
    dynamics.queried[state, action] = True
    return (
        dynamics.next_state[state, action],
        dynamics.cost[state, action],
        dynamics.outcome[state, action],
    )


@overload(take, inline="always")
def _take_dense(dynamics, index, slot, action):
    if _is(dynamics, TabularDynamics):
        return lambda dynamics, index, slot, action: gate(dynamics, slot, action)
    return None


@nb.njit(cache=True, inline="always")
def trace(parent, parent_action, source, found, plan_state, plan_action):
    """Write the path of ``parent`` pointers from ``source`` to ``found`` into ``plan_state[0 ..
    moves]`` and ``plan_action[0 .. moves - 1]``; returns ``moves``."""
    moves = 0
    s = found
    while s != source:
        moves += 1
        s = parent[s]
    s = found
    plan_state[moves] = found
    for i in range(moves - 1, -1, -1):
        plan_action[i] = parent_action[s]
        s = parent[s]
        plan_state[i] = s
    return moves


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def model_astar(source, terminal, degree, belief, h, rest, search, plan_state, plan_action,
                adapt, index):  # fmt: skip
    """A* from ``source`` to the nearest terminal state on the learned model (``belief``),
    with the heuristic ``h`` (admissible for the true world; reopening states, so it need not
    be consistent on the model). Returns ``(cost, moves)`` and writes the path into
    ``plan_state[0 .. moves]`` / ``plan_action[0 .. moves - 1]``; ``(inf, -1)`` if no terminal
    can be reached in the model.

    ``rest[s]`` (``inf`` but where it is known) is the model's exact cost to go from ``s``: such
    a state ends the search like a terminal, at ``g + rest`` (the path then ends there; the
    caller knows the rest of the way). The search stops once the best end found costs no more
    than the smallest key left.

    With ``adapt`` (Adaptive A*, Koenig and Likhachev 2005) the search also raises ``h[s]`` to
    ``cost - g[s]`` for every state it expanded: a lower bound of the model's cost to go from
    ``s``, valid for every later model as long as the model's values only grow (they do, see
    :mod:`.dyna`), if ``h`` was a lower bound of the model's values.

    Its cost is at most the true optimum from ``source``: the true optimal path's prefix up to
    its first untried move lies in the model, and that move leads (in the model) where it does
    or to a terminal, at no more cost; every state of that model path has ``g + h`` at most the
    optimum, so A* pops a terminal no later (the usual A* argument, with reopening).

    States are the ``index``'s slots (:func:`slot_of`): the model's targets are looked up (or
    made, on first touch) as the search reaches them, so a search costs what it touches. A
    full index ends the search with ``(inf, -2)``.
    """
    g = search.g
    heap = search.heap
    pos = search.pos
    key1 = search.key1
    key2 = search.key2
    touched = search.touched
    parent = search.parent
    parent_action = search.parent_action
    count = search.meta[1]
    for i in range(count):  # reset what the last search touched
        s = touched[i]
        g[s] = np.inf
        pos[s] = -1
    next_state = belief.next_state
    cost = belief.cost
    outcome = belief.outcome
    g[source] = 0.0
    parent[source] = -1
    touched[0] = source
    count = 1
    heap[0] = source
    pos[source] = 0
    key1[source] = h[source]
    key2[source] = 0.0
    size = 1
    found = -1
    best = np.inf
    while size > 0:
        u = heap[0]
        if best <= key1[u]:
            break
        pos[u] = -1
        size -= 1
        if size > 0:  # the last entry to the root, sifted down
            last = heap[size]
            i = sift_down(heap, pos, key1, key2, size, 0, key1[last], key2[last])
            heap[i] = last
            pos[last] = i
        gu = g[u]
        end = 0.0 if terminal[u] else rest[u]
        if gu + end < best:
            best = gu + end
            found = u
        if terminal[u]:
            continue
        for a in range(degree[u]):
            if outcome[u, a] > MOVED:  # a hit (tried or inferred)
                continue
            t = slot_of(index, next_state[u, a])
            if t < 0:  # the index is full
                search.meta[1] = count
                return np.inf, -2
            cand = gu + cost[u, a]
            if cand < g[t]:
                if g[t] == np.inf:
                    touched[count] = t
                    count += 1
                g[t] = cand
                parent[t] = u
                parent_action[t] = a
                k1 = cand + h[t]
                key1[t] = k1
                key2[t] = -cand
                i = pos[t]
                if i < 0:  # (re)inserted at the end; a key only decreases: sift up
                    i = size
                    size += 1
                i = sift_up(heap, pos, key1, key2, i, k1, -cand)
                heap[i] = t
                pos[t] = i
    search.meta[1] = count
    if found < 0:
        return np.inf, -1
    total = best
    if adapt:
        for i in range(count):
            s = touched[i]
            if pos[s] < 0:  # expanded (every touched state was queued; the queued have pos >= 0)
                better = (total - g[s]) * H_SCALE
                if better > h[s]:
                    h[s] = better
    return total, trace(parent, parent_action, source, found, plan_state, plan_action)


class Tree(NamedTuple):
    """Scratch of :func:`tree_astar`, kept between its calls: the last search's tree. Per slot:
    ``g``, the ``parent`` state and ``parent_action``, the index's heuristic ``h``, the
    open list (``heap``, ``pos``: place in it or ``-1``; its keys ``key1`` = ``g + h``, ``key2``
    = ``-g`` held by place, :func:`~qpath.learn.model.keyed_heap_set`), the repair's queue
    (``work``, ``work_pos``, ``work_size``), its ``mark`` and its ``affected`` list; what the
    expansions saw: ``child[s, a]`` (the slot move ``a`` of ``s`` led to, ``-1`` before ``s``
    was expanded) and ``preds[s, :pred_count[s]]`` (the expanded states with a move to ``s``,
    as ``slot * 16 + action``); then ``ends`` (the expanded terminal states), ``lost`` (the
    states whose tree move the model lost since the last search, :func:`lose`) and ``meta``
    (the ``T_*`` slots). A slot's row is made when the search first sees the slot, so the
    arrays start uninitialised (no memory page is touched before it is used)."""

    g: np.ndarray
    h: np.ndarray
    parent: np.ndarray
    parent_action: np.ndarray
    heap: np.ndarray
    pos: np.ndarray
    key1: np.ndarray
    key2: np.ndarray
    work: np.ndarray
    work_pos: np.ndarray
    work_size: np.ndarray
    mark: np.ndarray
    affected: np.ndarray
    child: np.ndarray
    preds: np.ndarray
    pred_count: np.ndarray
    ends: np.ndarray
    lost: np.ndarray
    meta: np.ndarray

    @classmethod
    def new(cls, slots: int, actions: int, room: int = 0) -> Tree:
        """Scratch for ``slots`` states of at most ``actions`` actions (at most 16), with room
        for ``room`` predecessors a state (default: twice the actions)."""
        if not (0 < actions <= 16 and slots < 1 << 27):
            raise InputError(
                f"the search's tree holds fewer than 2**27 states of 1 to 16 actions; asked for "
                f"{slots:,} of {actions}"
            )
        room = room or 2 * actions

        def ints(size: int = slots) -> np.ndarray:
            return np.empty(size, dtype=np.int64)

        return cls(
            np.empty(slots), np.empty(slots), ints(), ints(), ints(), ints(), np.empty(slots),
            np.empty(slots), ints(), ints(), np.zeros(1, dtype=np.int64), ints(), ints(),
            np.empty((slots, actions), dtype=np.int32),
            np.empty((slots, room), dtype=np.int32), np.empty(slots, dtype=np.int32),
            ints(), ints(), np.zeros(T_META, dtype=np.int64),
        )  # fmt: skip


#: Slots of :class:`Tree`'s ``meta``: the open list's size (first: the heap helpers' size
#: slot), how many ``ends``, how many ``lost``, how many rows are made (slots ``0 .. SEEN -
#: 1``), the repair's stamp, whether the tree holds a search, and the states the last call
#: expanded or repaired.
T_OPEN, T_ENDS, T_LOST, T_SEEN, T_STAMP, T_READY, T_TOUCHED = range(7)
T_META = 7


@nb.njit(cache=True, inline="always")
def _see(tree, index, slot):
    """Make the rows of the slots up to ``slot`` (the index makes slots in order)."""
    meta = tree.meta
    for s in range(meta[T_SEEN], slot + 1):
        tree.g[s] = np.inf
        tree.h[s] = base_heuristic(index, s)
        tree.parent[s] = -1
        tree.parent_action[s] = -1
        tree.pos[s] = -1
        tree.work_pos[s] = -1
        tree.mark[s] = 0
        tree.pred_count[s] = 0
        for a in range(tree.child.shape[1]):
            tree.child[s, a] = -1
    if slot >= meta[T_SEEN]:
        meta[T_SEEN] = slot + 1


@nb.njit(cache=True, inline="always")
def _in_model(belief, s, a):
    """Whether move ``a`` of ``s`` is in the searches' graph (untried, or tried and moved; not a
    hit, tried or inferred)."""
    return belief.outcome[s, a] <= MOVED


@nb.njit(cache=True, inline="always")
def lose(tree, s, a):
    """Tell the tree that the model has lost move ``a`` of ``s`` (a hit learned or inferred): if
    the move is a tree edge, its child is listed for the next :func:`tree_astar`'s repair. Every
    move that leaves the model must be told (each leaves it once, so ``lost`` never holds a
    state twice: a state has one tree parent)."""
    meta = tree.meta
    if meta[T_READY] == 0 or s >= meta[T_SEEN]:
        return
    v = tree.child[s, a]
    if v >= 0 and tree.parent[v] == s and tree.parent_action[v] == a:
        tree.lost[meta[T_LOST]] = v
        meta[T_LOST] += 1


@nb.njit(cache=True, inline="always")
def _leaf(child, s):
    """Whether ``s`` was never expanded (it has no children)."""
    a = 0
    while a < child.shape[1] and child[s, a] < 0:
        a += 1
    return a == child.shape[1]


@nb.njit(cache=True, inline="always")
def _best_offer(belief, tree, s):
    """The best value an expanded predecessor (with a value) offers ``s``; sets its parent."""
    g = tree.g
    cost = belief.cost
    best = np.inf
    for k in range(tree.pred_count[s]):
        p = tree.preds[s, k] >> 4
        a = tree.preds[s, k] & 15
        if _in_model(belief, p, a) and g[p] + cost[p, a] < best:
            best = g[p] + cost[p, a]
            tree.parent[s] = p
            tree.parent_action[s] = a
    return best


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def _repair(terminal, degree, belief, tree):
    """Mend the tree after the model lost moves (hits, learned or inferred, each told through
    :func:`lose`; nothing else changed: a successful move is what the model assumed). Returns
    how many states it looked at.

    The states whose value may rise are the subtrees below the lost tree moves. Walked in order of
    ``g`` (a parent before its children; costs are positive), each keeps its value when an
    expanded predecessor outside the affected set offers the same ``g`` (it is re-hung there,
    its subtree untouched); else it joins the affected set. Each affected state is then taken
    off the tree and, if an expanded predecessor with a value leads to it, put on the open
    list at the best of those. Then, as after any A* step: the expanded states hold their
    exact model values, and every state with an expanded predecessor is open at no more than
    that one offers, so A* may go on (:func:`tree_astar`). The open leaves below an affected
    state are left as they are, with a value that may now be too low: :func:`tree_astar`
    checks each state it pops against its parent, and a leaf that fails goes back on the
    open list at its best offer (a key too low only makes it come out early)."""
    g = tree.g
    parent = tree.parent
    parent_action = tree.parent_action
    mark = tree.mark
    preds = tree.preds
    pred_count = tree.pred_count
    child = tree.child
    meta = tree.meta
    cost = belief.cost
    stamp = meta[T_STAMP] + 1
    meta[T_STAMP] = stamp
    work_size = tree.work_size
    work_size[0] = 0
    for i in range(meta[T_LOST]):
        v = tree.lost[i]
        heap_set(tree.work, tree.work_pos, g, g, work_size, v, g[v], g[v])
    meta[T_LOST] = 0
    looked = 0
    count = 0
    while work_size[0] > 0:
        s = tree.work[0]
        heap_remove(tree.work, tree.work_pos, g, g, work_size, s)
        looked += 1
        gs = g[s]
        kept = False
        for k in range(pred_count[s]):
            p = preds[s, k] >> 4
            a = preds[s, k] & 15
            if mark[p] != stamp and _in_model(belief, p, a) and g[p] + cost[p, a] == gs:
                parent[s] = p
                parent_action[s] = a
                kept = True
                break
        if kept:
            continue
        mark[s] = stamp
        tree.affected[count] = s
        count += 1
        for a in range(degree[s]):
            x = child[s, a]
            if x >= 0 and parent[x] == s and parent_action[x] == a:
                if tree.pos[x] >= 0 and _leaf(child, x):
                    continue  # an open leaf: checked when it is popped (tree_astar)
                heap_set(tree.work, tree.work_pos, g, g, work_size, x, g[x], g[x])
    for i in range(count):  # off the tree
        s = tree.affected[i]
        keyed_heap_remove(tree.heap, tree.pos, tree.key1, tree.key2, meta, s)
        g[s] = np.inf
        parent[s] = -1
        parent_action[s] = -1
    for i in range(count):  # back on the open list from the best predecessor with a value
        s = tree.affected[i]
        best = _best_offer(belief, tree, s)
        if best < np.inf:
            g[s] = best
            keyed_heap_set(tree.heap, tree.pos, tree.key1, tree.key2, meta, s, best + tree.h[s],
                     -best)  # fmt: skip
    return looked


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def tree_astar(start, terminal, degree, belief, tree, plan_state, plan_action, index):
    """A* from ``start`` to the nearest terminal state on the learned model, as
    :func:`model_astar` (same result: ``(cost, moves)``, the path in ``plan_state`` /
    ``plan_action``; ``(inf, -1)`` if no terminal is reached, ``(inf, -2)`` if the index is
    full), but going on with the last call's search instead of starting afresh: Lifelong
    Planning A*'s idea (Koenig, Likhachev and Furcy 2004) for a model that only loses moves.

    Between two calls the model may only lose moves (a hit leaves the model, a success is
    what the model assumed), each told through :func:`lose`: the tree is mended
    (:func:`_repair`), then A* goes on from its open list until the best terminal found costs
    no more than the smallest key left. The heuristic is the index's
    (:func:`base_heuristic`, consistent on the model; not sharpened by the searches, it may
    rise between two calls as the world learns, the open list re-keyed), so an expanded state
    keeps its exact value for every later model unless it lies below a lost move (a value
    does not depend on the heuristic).

    The usual A* argument gives the optimum: on a cheapest path to a terminal, the first state
    that is not expanded has an expanded predecessor on the path (or is the start), so it is
    open at its exact value, and its key is at most the path's cost; the search stops only
    when no key left is below the best terminal found. A state with more expanded
    predecessors than its row of ``preds`` holds (a space-time state has at most 14) makes
    the next call search afresh. A full index ends the call with the tree as after an A*
    step (the state being expanded back on the open list): the next call, on the grown index
    (:func:`~.spacetime.grow`), goes on. ``tree.meta[T_TOUCHED]``: the states this call
    expanded or repaired."""
    g = tree.g
    h = tree.h
    heap = tree.heap
    pos = tree.pos
    key1 = tree.key1
    key2 = tree.key2
    parent = tree.parent
    parent_action = tree.parent_action
    child = tree.child
    preds = tree.preds
    pred_count = tree.pred_count
    meta = tree.meta
    next_state = belief.next_state
    cost = belief.cost
    touched = 0
    if meta[T_READY] == 0:
        for s in range(meta[T_SEEN]):  # (a tree given up on: every row made again)
            tree.g[s] = np.inf
            tree.pos[s] = -1
            tree.parent[s] = -1
            tree.pred_count[s] = 0
            for a in range(child.shape[1]):
                child[s, a] = -1
        meta[T_OPEN] = 0
        meta[T_ENDS] = 0
        meta[T_LOST] = 0
        _see(tree, index, start)
        g[start] = 0.0
        parent[start] = -1
        keyed_heap_set(heap, pos, key1, key2, meta, start, h[start], 0.0)
        meta[T_READY] = 1
    else:
        touched += _repair(terminal, degree, belief, tree)
    best = np.inf
    found = -1
    ends = 0  # the expanded terminals still on the tree, the best of them found
    for i in range(meta[T_ENDS]):
        e = tree.ends[i]
        if pos[e] < 0 and g[e] < np.inf:
            tree.ends[ends] = e
            ends += 1
            if g[e] < best:
                best = g[e]
                found = e
    room = preds.shape[1]
    while meta[T_OPEN] > 0:
        u = heap[0]
        if best <= key1[0]:
            break
        keyed_heap_remove(heap, pos, key1, key2, meta, u)
        touched += 1
        gu = g[u]
        p = parent[u]
        pa = parent_action[u]
        if u != start and not (p >= 0 and _in_model(belief, p, pa) and g[p] + cost[p, pa] == gu):
            # a leaf left below a lost move (_repair): back at its best offer, if any
            gu = _best_offer(belief, tree, u)
            g[u] = gu
            if gu < np.inf:
                keyed_heap_set(heap, pos, key1, key2, meta, u, gu + h[u], -gu)
            else:
                parent[u] = -1
            continue
        if terminal[u]:
            listed = False
            for i in range(ends):
                listed = listed or tree.ends[i] == u
            if not listed:
                tree.ends[ends] = u
                ends += 1
            if gu < best:
                best = gu
                found = u
            continue
        for a in range(degree[u]):
            if not _in_model(belief, u, a):
                continue
            t = child[u, a]
            if t < 0:  # u's first expansion (a move in the model leads where it was assumed
                # to, so a child once found stays): t's slot, and u listed as its predecessor
                t = slot_of(index, next_state[u, a])
                if t < 0:  # the index is full: u goes back on the open list (what it
                    # offered so far stands), for the call after the index has grown
                    keyed_heap_set(heap, pos, key1, key2, meta, u, gu + h[u], -gu)
                    meta[T_ENDS] = ends
                    meta[T_TOUCHED] = touched
                    return np.inf, -2
                if t >= meta[T_SEEN]:
                    _see(tree, index, t)
                child[u, a] = t
                if pred_count[t] == room:
                    meta[T_READY] = 0  # (more than the row holds: search afresh next time)
                else:
                    preds[t, pred_count[t]] = u * 16 + a
                    pred_count[t] += 1
            cand = gu + cost[u, a]
            if cand < g[t]:  # (a closed state too: reopened, should float rounding ask)
                g[t] = cand
                parent[t] = u
                parent_action[t] = a
                keyed_heap_set(heap, pos, key1, key2, meta, t, cand + h[t], -cand)
    meta[T_ENDS] = ends
    meta[T_TOUCHED] = touched
    if found < 0:
        return np.inf, -1
    return best, trace(parent, parent_action, start, found, plan_state, plan_action)


@overload(start_search)
def _start_search_dense(start, terminal, degree, belief, h, rest, search, plan_state,
                        plan_action, index):  # fmt: skip
    if not _is(index, DenseIndex):
        return None

    def impl(start, terminal, degree, belief, h, rest, search, plan_state, plan_action, index):
        value, moves = model_astar(start, terminal, degree, belief, h, rest, search, plan_state,
                                   plan_action, True, index)  # fmt: skip
        return value, moves, search.meta[1]

    return impl


@nb.njit(cache=True)
def model_values(terminal, degree, belief):
    """The cost to go to the nearest terminal state from every state in the learned model
    (``inf`` where none is reached): Dijkstra backwards from the terminals over the reversed
    model graph (built here by a counting sort)."""
    n = terminal.shape[0]
    next_state = belief.next_state
    cost = belief.cost
    hit = belief.outcome > MOVED
    indeg = np.zeros(n + 1, dtype=np.int64)
    for s in range(n):
        for a in range(degree[s]):
            if not hit[s, a]:
                indeg[next_state[s, a] + 1] += 1
    for t in range(n):
        indeg[t + 1] += indeg[t]
    fill = indeg[:n].copy()
    pred = np.empty(indeg[n], dtype=np.int64)
    pred_cost = np.empty(indeg[n])
    for s in range(n):
        for a in range(degree[s]):
            if hit[s, a]:
                continue
            t = next_state[s, a]
            pred[fill[t]] = s
            pred_cost[fill[t]] = cost[s, a]
            fill[t] += 1
    value = np.full(n, np.inf)
    heap = np.empty(n, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)
    key = np.empty(n)
    tie = np.zeros(n)
    size = 0
    for t in range(n):
        if terminal[t]:
            value[t] = 0.0
            key[t] = 0.0
            heap[size] = t
            pos[t] = size
            size += 1
    while size > 0:
        u = heap[0]
        pos[u] = -2  # settled
        size -= 1
        if size > 0:
            last = heap[size]
            i = sift_down(heap, pos, key, tie, size, 0, key[last], tie[last])
            heap[i] = last
            pos[last] = i
        vu = value[u]
        for k in range(indeg[u], indeg[u + 1]):
            w = pred[k]
            cand = vu + pred_cost[k]
            if pos[w] != -2 and cand < value[w]:
                value[w] = cand
                key[w] = cand
                i = pos[w]
                if i < 0:
                    i = size
                    size += 1
                i = sift_up(heap, pos, key, tie, i, cand, 0.0)
                heap[i] = w
                pos[w] = i
    return value
