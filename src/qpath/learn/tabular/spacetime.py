"""A space-time world whose states are made on first touch: :class:`SpaceTimeWorld`.

The dense :class:`~.world.TabularWorld` of a grid over ``horizon`` ticks holds ``cells *
(horizon + 1)`` states x 9 actions (a 512x512 map over 700 ticks: ~180 M states, ~100 GB).
This world is described by compact arrays instead: the grid's moves (``cells x 9``, the 8 moves
and the wait) and the forbidden ``(cell, tick)`` and ``(cell, cell, tick)`` keys (sorted, for a
binary search). Its states are numbered as the dense world's (``tick * cells + node``, the
crashed sink ``cells * (horizon + 1)``) and its dynamics and optimistic model are the same:

* true: a legal move (or wait) into a cell not forbidden at the next tick, and not the reverse
  of a forbidden move (a swap), goes to ``(cell', tick + 1)``; anything else is a hit into the
  sink (illegal moves keep their static outcome code, collisions are :data:`COLLISION`);
* assumed: every move goes to its geometric neighbour at the next tick (off the map: the same
  cell) at its true cost; the heuristic ``cell_heuristic[node]`` is the Chebyshev ticks to the
  goal plus a heuristic of the cost beyond a tick (consistent on that model for the costs
  ``step_cost - 1``, zero at the goal; e.g. ``eps`` times octile).

The learner knows the grid's rules (its size, the moves, no corner cutting), as every grid
learner does (:mod:`qpath.learn.model`), and that a bump into the static map (a static
outcome code, not :data:`COLLISION`) does not depend on the tick: it applies what the bump
proves at every tick (:func:`~.search.observe`). The move itself fails at every tick, and so
does, once the observe rule of :func:`~qpath.learn.model.observe_cells` proves the target
cell blocked, every move into that cell or past its corner. The searches then never plan
through that cell again, at any tick, where the world made of (cell, tick) states alone
would need a bump at each tick to learn it. The learner's heuristic follows the static map
it learned: the Chebyshev ticks in ``cell_heuristic`` are replaced by the fewest ticks over
the moves not known to fail (:class:`StaticTicks`, :func:`_raise_ticks`).

The ``dyna`` kernel (:mod:`.dyna`, the same as on dense worlds) runs on an open-addressing
hash index (:class:`SpaceTimeIndex`): the learner's tables hold one row a state the searches
or the robot touched, made from the assumption when first touched; the true dynamics are
computed by the gate (:func:`~.search.take`) from the compact arrays, which the learner's
tables never hold, and each query is recorded. The index also holds the tree of the searches
from the start (:func:`~.search.tree_astar`, mended after each hit rather than searched
again). :func:`~.train.train_tabular` runs it on such a
world, growing the index (:func:`grow`, what was learned kept) when it fills up.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numba as nb
import numpy as np
from numba.extending import overload

from ...errors import InputError
from ...grid import HIT_OBSTACLE, MOVED, distance_field
from ..model import (
    BLOCKED,
    H_SCALE,
    free_target,
    keyed_heap_set,
    observe_cells,
    untried_fails,
)
from ..world import DELTA_COL, DELTA_ROW
from .search import (
    T_SEEN,
    T_TOUCHED,
    Tree,
    _is,
    base_heuristic,
    lose,
    observe,
    slot_of,
    start_search,
    take,
    tree_astar,
)
from .world import TabularWorld

__all__ = ["COLLISION", "SpaceTimeWorld"]

#: The outcome code of a collision with a moving obstacle (a shared cell or a swap): a hit like
#: the static map's (:data:`~qpath.grid.HIT_WALL`, :data:`~qpath.grid.HIT_OBSTACLE`), told apart
#: from them because it holds at its tick only.
COLLISION = 3

#: The fewest slots the index starts with (doubled while it fills up, keeping what was learned:
#: :func:`grow`). Small: on the small maps a run touches a few thousand states, and its set-up
#: (allocating and zeroing the tables) costs more than the learning at 65 536 slots.
FIRST_CAPACITY = 1 << 12
#: Bytes a slot of the index costs with the learner's tables and the search's tree (for the
#: error on a too-small memory budget).
BYTES_PER_SLOT = 576


@dataclass(frozen=True, eq=False)
class SpaceTimeWorld:
    """A grid over ticks ``0 .. horizon`` with forbidden cells and moves per tick (see the
    module). ``geometric[node, a]``: the geometric neighbour of each of the 9 actions (off the
    map: ``node``); ``legal[node, a]`` and ``static_outcome[node, a]``: whether the move is
    legal on the static map and its outcome code; ``step_cost[a]`` (> 0); ``cell_heuristic``
    (by node, Chebyshev ticks plus a consistent heuristic of the cost beyond a tick, see the
    module); ``forbidden_cells`` (sorted keys ``node * key_ticks + t``) and ``forbidden_moves``
    (sorted keys ``(a * cells + b) * key_ticks + t``: something moves from ``a`` to ``b``
    between ``t`` and ``t + 1``);
    ``width``: the grid's (nodes ``row * width + col``; actions 0-7 are the moves of
    :data:`~qpath.grid.MOVE_DELTAS`, 8 the wait)."""

    start: int
    goal: int
    horizon: int
    geometric: np.ndarray
    legal: np.ndarray
    static_outcome: np.ndarray
    step_cost: np.ndarray
    cell_heuristic: np.ndarray
    forbidden_cells: np.ndarray
    forbidden_moves: np.ndarray
    key_ticks: int
    width: int
    kind: str = "space-time"

    @property
    def cells(self) -> int:
        return int(self.geometric.shape[0])

    @property
    def states(self) -> int:
        """The states of the equivalent dense world (the sink included)."""
        return self.cells * (self.horizon + 1) + 1

    @property
    def actions(self) -> int:
        return int(self.geometric.shape[1])

    @cached_property
    def occupied(self) -> np.ndarray:
        """``forbidden_cells`` as a bit set (key ``k``: bit ``k & 7`` of byte ``k >> 3``), made
        once a world: the gate's test of a cell is one read instead of a binary search."""
        bits = np.zeros((self.cells * self.key_ticks + 7) >> 3, dtype=np.uint8)
        _fill_bits(bits, self.forbidden_cells)
        return bits

    def check(self) -> None:
        """Raise :class:`~qpath.errors.InputError` naming a field of the wrong shape or type."""
        cells = self.cells
        shapes = {"geometric": np.int64, "legal": np.bool_, "static_outcome": np.int8}
        for name, dtype in shapes.items():
            value = getattr(self, name)
            if value.shape != (cells, self.actions) or value.dtype != dtype:
                raise InputError(f"world.{name} must be a {np.dtype(dtype)} array (cells, A)")
        if self.step_cost.shape != (self.actions,) or not (self.step_cost > 0).all():
            raise InputError("world.step_cost must be positive, one per action")
        if self.cell_heuristic.shape != (cells,) or self.cell_heuristic.dtype != np.float64:
            raise InputError("world.cell_heuristic must be a float64 array by node")
        if not (0 <= self.start < cells and 0 <= self.goal < cells and self.horizon >= 0):
            raise InputError("world.start, world.goal must be nodes and world.horizon >= 0")
        if self.actions != 9 or self.width < 1 or cells % self.width:
            raise InputError("world.width must divide the cells, and a node has 9 actions")
        if self.key_ticks < self.horizon + 1:
            raise InputError("world.key_ticks must be at least horizon + 1")
        keys = self.forbidden_cells
        if keys.size and not (keys[0] >= 0 and keys[-1] < cells * self.key_ticks):
            raise InputError("world.forbidden_cells must be sorted keys node * key_ticks + tick")
        self._check_heuristic()

    def _check_heuristic(self) -> None:
        """``cell_heuristic`` must be the Chebyshev ticks to the goal plus a heuristic ``r`` of
        the cost beyond a tick, zero at the goal and consistent (``r[u] <= step_cost[a] - 1 +
        r[v]`` for every move ``a`` from ``u`` to ``v``): the learner raises it by whole ticks
        as it learns the static map (:class:`StaticTicks`), which keeps only such a heuristic
        consistent, and its stop rule a proof."""
        rest = self.cell_heuristic - _chebyshev(self.width, self.cells, self.goal)
        tol = 1e-9 * max(1.0, float(np.abs(self.cell_heuristic).max()))
        node, action = _inconsistent(rest, self.geometric, self.step_cost, tol)
        if abs(self.cell_heuristic[self.goal]) > tol or node >= 0:
            where = f"node {node}, action {action}" if node >= 0 else f"goal {self.goal}"
            raise InputError(
                "world.cell_heuristic must be the Chebyshev ticks to the goal plus a consistent "
                f"heuristic of the cost beyond a tick, zero at the goal ({where} breaks it)"
            )


@nb.njit(cache=True)
def _inconsistent(rest, geometric, step_cost, tol):
    """The first ``(node, move)`` with ``rest[node] > step_cost[move] - 1 + rest[target] +
    tol``, or ``(-1, -1)``."""
    for u in range(geometric.shape[0]):
        for a in range(8):
            if rest[u] > step_cost[a] - 1.0 + rest[geometric[u, a]] + tol:
                return u, a
    return -1, -1


def _chebyshev(width: int, cells: int, goal: int) -> np.ndarray:
    """The Chebyshev distance of each node to ``goal`` (int64, by node)."""
    shape, cell = (cells // width, width), divmod(goal, width)
    return distance_field(shape, cell, "steps").ravel().astype(np.int64)


class StaticTicks(NamedTuple):
    """What the learner's heuristic knows of the static map: ``ticks[node]``, the fewest ticks
    to the goal over the moves not known to fail at every tick (the cells it has not learned
    blocked taken as free; ``cells`` where none is left), kept exact as moves are learned to
    fail (:func:`_raise_ticks`); with that update's scratch by node: the nodes whose move just
    failed (``pending``), a queue (``fifo``), sort keys (``order``), the update's stamps
    (``mark``: raised, ``queued``), the nodes ``raised`` and their ``old`` ticks; ``meta``:
    how many are pending, the last stamp."""

    ticks: np.ndarray
    pending: np.ndarray
    fifo: np.ndarray
    order: np.ndarray
    mark: np.ndarray
    queued: np.ndarray
    raised: np.ndarray
    old: np.ndarray
    meta: np.ndarray

    @classmethod
    def new(cls, width: int, cells: int, goal: int) -> StaticTicks:
        """Nothing learned yet: the Chebyshev distance to ``goal``."""
        ticks = _chebyshev(width, cells, goal)

        def ints() -> np.ndarray:
            return np.zeros(cells, dtype=np.int64)

        return cls(ticks, ints(), ints(), ints(), ints(), ints(), ints(), ints(),
                   np.zeros(2, dtype=np.int64))  # fmt: skip


class SpaceTimeIndex(NamedTuple):
    """The learner's side of a :class:`SpaceTimeWorld`: the open-addressing hash (``keys``:
    state or ``-1``, ``slots``), ``ids[slot]`` (the state of a slot), ``meta`` (slots used,
    the hash's bit count), the learner's rows to make on first touch (``terminal``,
    ``degree``, ``h`` and the belief), the assumption they are made from (geometry only), the
    searches' :class:`~.search.Tree` (:func:`~.search.tree_astar`), and what the learner
    knows of the static map: ``known[node]`` (:data:`~qpath.learn.model.UNKNOWN` / ``FREE`` /
    ``BLOCKED``), ``static_hit[node, a]`` (the move fails at every tick), the slots of each
    node (``node_head[node]``, then ``node_next[slot]``; ``-1`` ends), the ticks to the goal on
    that map (``static``) and the heuristic by node it gives (``cell_h``, the world's
    ``cell_heuristic`` raised by as many ticks)."""

    keys: np.ndarray
    slots: np.ndarray
    ids: np.ndarray
    meta: np.ndarray
    terminal: np.ndarray
    degree: np.ndarray
    h: np.ndarray
    tried: np.ndarray
    next_state: np.ndarray
    cost: np.ndarray
    outcome: np.ndarray
    geometric: np.ndarray
    step_cost: np.ndarray
    cell_h: np.ndarray
    goal: int
    cells: int
    horizon: int
    tree: Tree
    known: np.ndarray
    static_hit: np.ndarray
    node_head: np.ndarray
    node_next: np.ndarray
    width: int
    static: StaticTicks


class SpaceTimeDynamics(NamedTuple):
    """The true dynamics of a :class:`SpaceTimeWorld` as its gate computes them (``occupied``:
    the forbidden cells as a bit set, :attr:`SpaceTimeWorld.occupied`), and ``queried[slot,
    a]``, what the gate answered."""

    geometric: np.ndarray
    legal: np.ndarray
    static_outcome: np.ndarray
    step_cost: np.ndarray
    occupied: np.ndarray
    forbidden_moves: np.ndarray
    key_ticks: int
    cells: int
    horizon: int
    ids: np.ndarray
    queried: np.ndarray


@nb.njit(cache=True, inline="always")
def _home(state, bits):
    """The first place of ``state`` in the hash of ``2 ** bits`` places (linear probing from
    there): the 8 states ``8 * b .. 8 * b + 7`` (a run of a row's cells at one tick) have
    their homes in one block of 8 places (a cache line), the block picked by Fibonacci hashing
    of ``b``. The moves of a state lead to three such runs, so making or finding its children
    reads about three lines of the hash instead of nine."""
    x = np.uint64(state >> 3) * np.uint64(0x9E3779B97F4A7C15)
    return (np.int64(x >> np.uint64(67 - bits)) << 3) | (state & 7)


@overload(slot_of, inline="always")
def _slot_of_space_time(index, state):
    if not _is(index, SpaceTimeIndex):
        return None

    def impl(index, state):
        keys = index.keys
        mask = keys.shape[0] - 1
        k = _home(state, index.meta[1])
        while keys[k] != -1:
            if keys[k] == state:
                return index.slots[k]
            k = (k + 1) & mask
        slot = index.meta[0]
        if slot == index.ids.shape[0]:
            return -1
        index.meta[0] = slot + 1
        keys[k] = state
        index.slots[k] = slot
        index.ids[slot] = state
        cells = index.cells
        tick = state // cells
        node = state - tick * cells
        sink = cells * (index.horizon + 1)
        live = state != sink and tick < index.horizon
        goal = state != sink and node == index.goal
        index.terminal[slot] = goal
        index.degree[slot] = index.geometric.shape[1] if live else 0
        index.h[slot] = 0.0 if goal or state == sink else index.cell_h[node] * H_SCALE
        if state != sink:
            index.node_next[slot] = index.node_head[node]
            index.node_head[node] = slot
        for a in range(index.geometric.shape[1]):
            blocked = live and index.static_hit[node, a]  # (known to fail at every tick)
            index.tried[slot, a] = False
            index.outcome[slot, a] = HIT_OBSTACLE if blocked else -1
            index.cost[slot, a] = index.step_cost[a]
            index.next_state[slot, a] = (
                (tick + 1) * cells + index.geometric[node, a] if live and not blocked else sink
            )
        return slot

    return impl


@overload(base_heuristic, inline="always")
def _base_heuristic_space_time(index, slot):
    if not _is(index, SpaceTimeIndex):
        return None

    def impl(index, slot):
        state = index.ids[slot]
        cells = index.cells
        node = state % cells
        if state == cells * (index.horizon + 1) or node == index.goal:
            return 0.0
        return index.cell_h[node] * H_SCALE

    return impl


@overload(start_search)
def _start_search_space_time(start, terminal, degree, belief, h, rest, search, plan_state,
                             plan_action, index):  # fmt: skip
    if not _is(index, SpaceTimeIndex):
        return None

    def impl(start, terminal, degree, belief, h, rest, search, plan_state, plan_action, index):
        tree = index.tree
        value, moves = tree_astar(start, terminal, degree, belief, tree, plan_state,
                                  plan_action, index)  # fmt: skip
        return value, moves, tree.meta[T_TOUCHED]

    return impl


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def _fails_everywhere(index, node, a):
    """Write that move ``a`` of ``node`` fails at every tick: into the rows made (those who have
    not tried it; the tree told) and, through ``static_hit``, the rows made later."""
    if index.static_hit[node, a]:
        return
    index.static_hit[node, a] = True
    st = index.static  # node's ticks to the goal may rise (:func:`_raise_ticks`, whose stamp
    stamp = st.meta[1] + 1  # marks it queued, once)
    if st.queued[node] != stamp:
        st.queued[node] = stamp
        st.pending[st.meta[0]] = node
        st.meta[0] += 1
    sink = index.cells * (index.horizon + 1)
    s = index.node_head[node]
    while s >= 0:
        if index.outcome[s, a] < 0 and index.degree[s] > 0:
            index.outcome[s, a] = HIT_OBSTACLE
            index.next_state[s, a] = sink
            lose(index.tree, s, a)
        s = index.node_next[s]


@overload(observe)
def _observe_space_time(index, slot, action, outcome):
    if not _is(index, SpaceTimeIndex):
        return None

    def impl(index, slot, action, outcome):
        if outcome != MOVED:
            lose(index.tree, slot, action)
        if action >= 8:  # the wait proves nothing of the map
            return
        width = index.width
        height = index.cells // width
        known = index.known
        node = index.ids[slot] % index.cells
        target = free_target(node, action, width, height)
        was = known[target] if target >= 0 else BLOCKED
        observe_cells(node, action, target if outcome == MOVED else -1, outcome, width, height,
                      known, False)  # fmt: skip
        if outcome in (MOVED, COLLISION):
            return
        _fails_everywhere(index, node, action)
        if was == BLOCKED or known[target] != BLOCKED:
            _raise_ticks(index)
            return
        # the target is proved blocked: every move into it or past its corner fails
        row, col = target // width, target % width
        for r in range(max(row - 1, 0), min(row + 2, height)):
            for c in range(max(col - 1, 0), min(col + 2, width)):
                n = r * width + c
                if n == target:
                    continue
                for a in range(8):
                    t = free_target(n, a, width, height)
                    if t < 0:
                        continue
                    side1, side2 = known[n + DELTA_COL[a]], known[n + DELTA_ROW[a] * width]
                    if untried_fails(a, known[t], side1, side2, False):
                        _fails_everywhere(index, n, a)
        _raise_ticks(index)

    return impl


@nb.njit(cache=True, inline="always")
def _supported(index, u, stamp):
    """Whether a move of ``u`` not known to fail leads to a node one tick nearer the goal
    that is not raised in this update."""
    st = index.static
    for a in range(8):
        v = index.geometric[u, a]
        if (not index.static_hit[u, a] and v != u and st.mark[v] != stamp
                and st.ticks[v] == st.ticks[u] - 1):  # fmt: skip
            return True
    return False


@nb.njit(cache=True, inline="always")
def _next_in_order(ticks, cells, fifo, head, tail, order, i, n):
    """The next node in order of ticks, from the queue ``fifo[head:tail]`` (whose ticks never
    fall) merged with the sorted keys ``order[i:n]`` (``ticks * cells + node``): ``(node,
    head, i, key)``, ``key`` the node's sort key if it came from ``order``, else ``-1``."""
    if head < tail and (i == n or ticks[fifo[head]] * cells <= order[i]):
        return fifo[head], head + 1, i, -1
    return order[i] % cells, head, i + 1, order[i]


@nb.njit(cache=True, inline="always")
def _heapsort(keys, n):
    """Sort ``keys[:n]`` in place (heapsort: no memory allocated, as ``_nrt=False`` asks)."""
    for start in range(n // 2 - 1, -1, -1):  # a max-heap: every parent sifted down
        _sift(keys, start, n)
    for end in range(n - 1, 0, -1):  # the largest left to the end
        keys[0], keys[end] = keys[end], keys[0]
        _sift(keys, 0, end)


@nb.njit(cache=True, inline="always")
def _sift(keys, i, n):
    """Sift ``keys[i]`` down the max-heap ``keys[:n]``."""
    item = keys[i]
    while True:
        child = 2 * i + 1
        if child >= n:
            break
        if child + 1 < n and keys[child + 1] > keys[child]:
            child += 1
        if keys[child] <= item:
            break
        keys[i] = keys[child]
        i = child
    keys[i] = item


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def _raise_ticks(index):
    """Bring ``index.static.ticks`` up to date after moves were learned to fail at every tick
    (their nodes queued by :func:`_fails_everywhere`), and raise the heuristic of the nodes
    whose ticks rose by as many ticks, in every row made (the tree's open list re-keyed).

    Ticks only rise (moves only leave the static map). The update is a decremental BFS: in
    order of their old ticks, a queued node that has lost every move one tick nearer the goal
    (to a node that kept its ticks) is raised and queues the nodes that such a move of theirs
    reaches it from; the raised ones then get their new ticks, a BFS among them from the
    nodes that kept theirs. Both walk in order of ticks without a heap: a sorted list of the
    nodes to start from, merged with a queue whose ticks never fall. The heuristic ``cell_h +
    (ticks - Chebyshev ticks)`` stays consistent on the model (a move's tick lowers ``ticks``
    by at most one, and ``cell_h`` minus the Chebyshev ticks is consistent on the cost beyond
    a tick) and admissible for the world (the static map has at least these failing moves)."""
    st = index.static
    ticks = st.ticks
    mark = st.mark
    fifo = st.fifo
    order = st.order
    meta = st.meta
    pending = meta[0]
    if pending == 0:
        return
    meta[0] = 0
    geometric = index.geometric
    hit = index.static_hit
    cells = index.cells
    unreached = cells  # (more than any number of ticks)
    stamp = meta[1] + 1
    meta[1] = stamp
    for i in range(pending):  # by old ticks
        order[i] = ticks[st.pending[i]] * cells + st.pending[i]
    _heapsort(order, pending)
    # in order of old ticks: the sorted pending nodes merged with the queue (each node queued
    # is one tick further than the node that queued it, so the queue's ticks never fall)
    count = 0
    i = head = tail = 0
    while i < pending or head < tail:
        u, head, i, _ = _next_in_order(ticks, cells, fifo, head, tail, order, i, pending)
        if mark[u] == stamp or u == index.goal or ticks[u] >= unreached:
            continue
        if _supported(index, u, stamp):
            continue
        mark[u] = stamp
        st.raised[count] = u
        st.old[count] = ticks[u]
        count += 1
        for b in range(8):  # w reaches u by the opposite move, (b + 4) % 8
            w = geometric[u, b]
            if (w != u and not hit[w, (b + 4) & 7] and mark[w] != stamp
                    and ticks[w] == ticks[u] + 1 and st.queued[w] != stamp):  # fmt: skip
                st.queued[w] = stamp
                fifo[tail] = w
                tail += 1
    for i in range(count):
        ticks[st.raised[i]] = unreached
    seeds = 0
    for i in range(count):  # the raised, from the nodes that kept their ticks
        u = st.raised[i]
        for a in range(8):
            v = geometric[u, a]
            if not hit[u, a] and v != u and mark[v] != stamp and ticks[v] + 1 < ticks[u]:
                ticks[u] = ticks[v] + 1
        if ticks[u] < unreached:
            order[seeds] = ticks[u] * cells + u
            seeds += 1
    _heapsort(order, seeds)
    # then among them in order of ticks (a BFS: the sorted seeds merged with the queue; a seed
    # whose ticks fell since is passed over)
    i = head = tail = 0
    while i < seeds or head < tail:
        u, head, i, key = _next_in_order(ticks, cells, fifo, head, tail, order, i, seeds)
        if key >= 0 and ticks[u] * cells + u != key:
            continue
        for b in range(8):
            w = geometric[u, b]
            if w != u and mark[w] == stamp and not hit[w, (b + 4) & 7] and ticks[u] + 1 < ticks[w]:
                ticks[w] = ticks[u] + 1
                fifo[tail] = w
                tail += 1
    tree = index.tree
    seen = tree.meta[T_SEEN]
    for i in range(count):
        u = st.raised[i]
        index.cell_h[u] += ticks[u] - st.old[i]
        h = index.cell_h[u] * H_SCALE
        s = index.node_head[u]
        while s >= 0:  # (u is not the goal: no row of it is terminal)
            index.h[s] = max(index.h[s], h)
            if s < seen:
                tree.h[s] = h
                if tree.pos[s] >= 0:
                    keyed_heap_set(tree.heap, tree.pos, tree.key1, tree.key2, tree.meta, s,
                             tree.g[s] + h, -tree.g[s])  # fmt: skip
            s = index.node_next[s]


@nb.njit(cache=True, inline="always")
def _contains(keys, key):
    i = np.searchsorted(keys, key)
    return i < keys.shape[0] and keys[i] == key


@nb.njit(cache=True, inline="always")
def _has(bits, key):
    return (bits[key >> 3] >> (key & 7)) & 1 == 1


@nb.njit(cache=True)
def _fill_bits(bits, keys):
    for key in keys:
        bits[key >> 3] |= np.uint8(1 << (key & 7))


@overload(take, inline="always")
def _take_space_time(dynamics, index, slot, action):
    if not _is(dynamics, SpaceTimeDynamics):
        return None

    def impl(dynamics, index, slot, action):
        dynamics.queried[slot, action] = True
        state = dynamics.ids[slot]
        cells = dynamics.cells
        tick = state // cells
        node = state - tick * cells
        sink = cells * (dynamics.horizon + 1)
        c = dynamics.step_cost[action]
        if not dynamics.legal[node, action]:
            return sink, c, dynamics.static_outcome[node, action]
        target = dynamics.geometric[node, action]
        ticks = dynamics.key_ticks
        if _has(dynamics.occupied, target * ticks + tick + 1):
            return sink, c, np.int8(COLLISION)
        # a swap: something moves from target to node, so it is at target now
        if (
            target != node
            and _has(dynamics.occupied, target * ticks + tick)
            and _contains(dynamics.forbidden_moves, (target * cells + node) * ticks + tick)
        ):
            return sink, c, np.int8(COLLISION)
        return (tick + 1) * cells + target, c, np.int8(MOVED)

    return impl


#: The fields of a :class:`SpaceTimeIndex` by node, which a grown index shares with the one it
#: grows from (:func:`grow`).
BY_NODE = ("cell_h", "known", "static_hit", "node_head", "static")


def first_capacity(world: SpaceTimeWorld) -> int:
    """The slots an index of ``world`` starts with: the power of two at least the map's cells
    (at least :data:`FIRST_CAPACITY`, at most the world's states). A run touches 0.1 to 0.9
    states a cell on the benchmark's maps, so it seldom grows (a growth copies every row
    made). The rows of the slots it never touches are never written, but the hash and the
    search's scratch are, for every slot (a few ms at 2**18 slots: a short run on a large map
    pays them)."""
    return min(world.states, max(FIRST_CAPACITY, 1 << (world.cells - 1).bit_length()))


def tables(
    world: SpaceTimeWorld, capacity: int, shared: SpaceTimeIndex | None = None
) -> tuple[SpaceTimeIndex, SpaceTimeDynamics]:
    """Empty tables of ``capacity`` slots for ``world``; with ``shared``, the fields by node
    (what the learner knows of the static map, :data:`BY_NODE`) are that index's, not new."""
    bits = max(4, int(capacity - 1).bit_length() + 1)  # the hash at most half full
    a = world.actions
    by_node: dict[str, Any]
    if shared is None:
        by_node = {
            "cell_h": world.cell_heuristic.copy(),
            "known": np.zeros(world.cells, dtype=np.int8),
            "static_hit": np.zeros((world.cells, a), dtype=np.bool_),
            "node_head": np.full(world.cells, -1, dtype=np.int64),
            "static": StaticTicks.new(int(world.width), world.cells, int(world.goal)),
        }
    else:
        by_node = {name: getattr(shared, name) for name in BY_NODE}
    index = SpaceTimeIndex(
        keys=np.full(1 << bits, -1, dtype=np.int64),
        slots=np.zeros(1 << bits, dtype=np.int64),
        ids=np.zeros(capacity, dtype=np.int64),
        meta=np.array([0, bits], dtype=np.int64),
        terminal=np.zeros(capacity, dtype=np.bool_),
        degree=np.zeros(capacity, dtype=np.int64),
        h=np.zeros(capacity),
        tried=np.zeros((capacity, a), dtype=np.bool_),
        next_state=np.zeros((capacity, a), dtype=np.int64),
        cost=np.zeros((capacity, a)),
        outcome=np.zeros((capacity, a), dtype=np.int8),
        geometric=world.geometric,
        step_cost=world.step_cost,
        goal=int(world.goal),
        cells=world.cells,
        horizon=int(world.horizon),
        tree=Tree.new(capacity, a),
        node_next=np.empty(capacity, dtype=np.int64),
        width=int(world.width),
        **by_node,
    )
    dynamics = SpaceTimeDynamics(
        world.geometric, world.legal, world.static_outcome, world.step_cost,
        world.occupied, world.forbidden_moves, int(world.key_ticks), world.cells,
        int(world.horizon), index.ids, np.zeros((capacity, a), dtype=np.bool_),
    )  # fmt: skip
    return index, dynamics


def grow(
    world: SpaceTimeWorld, index: SpaceTimeIndex, dynamics: SpaceTimeDynamics, capacity: int
) -> tuple[SpaceTimeIndex, SpaceTimeDynamics]:
    """Larger tables holding what ``index`` and ``dynamics`` hold: every slot keeps its number,
    its rows (the learned model, the gate's marks, the search tree's) and its place in its
    node's list, and the static knowledge (by node) is shared; the next search from the start
    goes on with the tree (:func:`~.search.tree_astar`)."""
    used = int(index.meta[0])
    if capacity < used:
        raise ValueError("an index grows to at least the slots it uses")
    bigger, gate = tables(world, capacity, index)
    _rehash(index.ids, used, bigger)
    rows = ("terminal", "degree", "h", "tried", "next_state", "cost", "outcome", "node_next")
    for name in rows:
        getattr(bigger, name)[:used] = getattr(index, name)[:used]
    gate.queried[:used] = dynamics.queried[:used]
    for name in Tree._fields:
        old, new = getattr(index.tree, name), getattr(bigger.tree, name)
        if name in ("meta", "work_size"):
            new[:] = old
        else:  # by slot
            new[:used] = old[:used]
    return bigger, gate


@nb.njit(cache=True)
def _rehash(ids, used, index):
    """Put the states ``ids[:used]`` into ``index``'s (empty) hash at slots ``0 .. used - 1``."""
    keys = index.keys
    mask = keys.shape[0] - 1
    for slot in range(used):
        state = ids[slot]
        k = _home(state, index.meta[1])
        while keys[k] != -1:
            k = (k + 1) & mask
        keys[k] = state
        index.slots[k] = slot
        index.ids[slot] = state
    index.meta[0] = used


@nb.njit(cache=True)
def make_slot(index, state):
    return slot_of(index, state)


@nb.njit(cache=True)
def _query_all(index, dynamics, states, next_state, cost, outcome, model_next, degree, terminal,
               h):  # fmt: skip
    for x in range(states):
        slot = slot_of(index, x)
        degree[x] = index.degree[slot]
        terminal[x] = index.terminal[slot]
        h[x] = index.h[slot]
        for a in range(index.degree[slot]):
            model_next[x, a] = index.next_state[slot, a]
            next_state[x, a], cost[x, a], outcome[x, a] = take(dynamics, index, slot, a)


def materialise(world: SpaceTimeWorld) -> TabularWorld:
    """The dense :class:`~.world.TabularWorld` of a (small) ``world``: every state made through
    the index and every action taken through the gate; for the tests that the two agree."""
    world.check()
    n, a = world.states, world.actions
    index, dynamics = tables(world, n)
    next_state = np.full((n, a), n - 1, dtype=np.int64)
    outcome = np.full((n, a), COLLISION, dtype=np.int8)
    model_next = np.full((n, a), n - 1, dtype=np.int64)
    cost = np.tile(world.step_cost, (n, 1))
    degree = np.zeros(n, dtype=np.int64)
    terminal = np.zeros(n, dtype=bool)
    h = np.zeros(n)
    _query_all(index, dynamics, n, next_state, cost, outcome, model_next, degree, terminal, h)
    return TabularWorld(
        start=int(world.start), terminal=terminal, degree=degree, model_next=model_next,
        model_cost=cost.copy(), next_state=next_state, cost=cost, outcome=outcome,
        heuristic=h, kind=world.kind,
    )  # fmt: skip
