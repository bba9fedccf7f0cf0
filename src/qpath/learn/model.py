"""The learners' model of the map, in one place: what a move is believed to do, and its upkeep.

Every learner keeps what it has seen and ``cell_known[node]`` (:data:`UNKNOWN` / :data:`FREE` /
:data:`BLOCKED`). Two rules, written once here, carry the stop proofs of every learner:

* **Observe** (:func:`observe_cells`). A cell the robot stood in is free; an orthogonal bump (or,
  without corner cutting, a diagonal bump past two known-free cells; with corner cutting any
  diagonal bump) proves the target cell blocked, so every other move into it is known to fail
  too; a legal diagonal without corner cutting passes two free cells.
* **Optimism** (:func:`untried_fails`). A tried move goes where it went; an untried move lands
  where it would in free space (the map size is known), unless it leaves the map or enters /
  cuts past a cell known to be blocked. Distances in this model are lower bounds of the true
  ones, which is what the stop certificates rest on.

The Q learners keep the moves as ``model_next[s, a]`` (``-1`` = never tried) and
``model_out[s, a]`` (the outcome code), see :class:`QModel`; ``dyna`` keeps only whether a move
went where free space says (:mod:`.dyna`). Both ask the same two rules.

Also here: the obstacle-free :func:`distance` (the A* heuristic), an indexed binary min-heap with
lexicographic keys (:func:`sift_up`, :func:`sift_down`, :func:`heap_set`, :func:`heap_remove`),
the row maximum of a Q-table, and the A* lower bound :func:`model_lower_bound`.

The helpers are ``inline="always"`` (numba inlines them in its own IR). The rules take cell
values, not arrays: measured in the step loops, an inline helper that takes only scalars costs
nothing, while one that takes arrays can cost 10-30% (numba's reference counting around the
arrays it binds), so the kernels read the cells and pass the values.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from ..grid import HIT_OBSTACLE, MOVED
from .world import DELTA_COL, DELTA_ROW

__all__: list[str] = []

#: What ``cell_known`` says of a cell.
UNKNOWN, FREE, BLOCKED = 0, 1, 2
#: Kernel status codes (``PAUSED``: the call's step allowance ran out inside an episode, which
#: the next call goes on with).
RUNNING, CONVERGED, OUT_OF_STEPS, UNREACHABLE, PAUSED = 0, 1, 2, 3, 4
SQRT2 = math.sqrt(2.0)
#: Relative tolerance of the certificates (values are sums / products of ~1e3 floats).
CERT_TOL = 1e-9
#: Heuristic shrink factor: keeps the float heuristic strictly consistent.
H_SCALE = 1.0 - 1e-12


class QModel(NamedTuple):
    """The Q learners' model: ``next_node[s, a]`` (``-1`` never tried), ``outcome[s, a]`` and
    ``cell_known[node]``."""

    next_node: np.ndarray
    outcome: np.ndarray
    cell_known: np.ndarray

    @classmethod
    def empty(cls, cells: int) -> QModel:
        return cls(
            np.full((cells, 8), -1, dtype=np.int64),
            np.full((cells, 8), -1, dtype=np.int8),
            np.zeros(cells, dtype=np.int8),
        )


# --- geometry ------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def free_target(s, a, width, height):
    """Where move ``a`` from ``s`` lands in free space, ``-1`` if it leaves the map."""
    row = s // width
    col = s - row * width
    r2 = row + DELTA_ROW[a]
    c2 = col + DELTA_COL[a]
    if r2 < 0 or r2 >= height or c2 < 0 or c2 >= width:
        return -1
    return r2 * width + c2


@nb.njit(cache=True, inline="always")
def distance(u, v, width, octile):
    """Obstacle-free distance between nodes ``u`` and ``v`` (octile or Chebyshev), shrunk by
    :data:`H_SCALE` so that it is a strictly consistent heuristic in floating point."""
    ur = u // width
    vr = v // width
    dr = abs(ur - vr)
    dc = abs((u - ur * width) - (v - vr * width))
    lo = min(dr, dc)
    hi = max(dr, dc)
    if octile:
        return ((hi - lo) + SQRT2 * lo) * H_SCALE
    return hi * H_SCALE


# --- the two rules -------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def untried_fails(a, target_known, side1_known, side2_known, corner_cutting):
    """The optimistic rule for an *untried* move ``a`` into a cell inside the map: whether it is
    known to fail. ``target_known`` is the ``cell_known`` value of the target, ``side1_known`` /
    ``side2_known`` those of the two cells a diagonal passes (``s + dc`` and ``s + dr * width``;
    for an orthogonal move any cell, unused). It fails if the target, or without corner cutting
    a corner cell, is known blocked; otherwise it is assumed to land where it would in free
    space. (Scalars only: an inline helper that takes arrays costs numba reference counting.)"""
    if target_known == BLOCKED:
        return True
    if not corner_cutting and DELTA_ROW[a] != 0 and DELTA_COL[a] != 0:
        return side1_known == BLOCKED or side2_known == BLOCKED
    return False


@nb.njit(cache=True, inline="always")
def observe_cells(s, a, s2, out, width, height, cell_known, corner_cutting):
    """The observe rule: update ``cell_known`` after the transition ``(s, a) -> (s2, out)``. A
    cell the robot stood in is free; a bump proves its target blocked if it was orthogonal, or
    diagonal with corner cutting, or diagonal past two cells known free (else it may have hit a
    corner cell instead); a legal diagonal without corner cutting passes two free cells."""
    t = free_target(s, a, width, height)
    diagonal = DELTA_ROW[a] != 0 and DELTA_COL[a] != 0
    if out == HIT_OBSTACLE and t >= 0 and cell_known[t] == UNKNOWN:
        if (
            not diagonal
            or corner_cutting
            or (
                cell_known[s + DELTA_COL[a]] == FREE
                and cell_known[s + DELTA_ROW[a] * width] == FREE
            )
        ):
            cell_known[t] = BLOCKED
    elif out == MOVED and diagonal and not corner_cutting and s2 == t:
        cell_known[s + DELTA_COL[a]] = FREE
        cell_known[s + DELTA_ROW[a] * width] = FREE
    cell_known[s] = FREE
    if 0 <= s2 < cell_known.shape[0]:
        cell_known[s2] = FREE


@nb.njit(cache=True, inline="always")
def model_target(s, a, width, height, model, corner_cutting):
    """Where the learner believes move ``a`` from ``s`` leads in the :class:`QModel`
    (optimistic), ``-1`` = a hit."""
    t = free_target(s, a, width, height)
    known = model.next_node[s, a]
    if known >= 0:
        if model.outcome[s, a] == MOVED and known == t:
            return t
        return -1
    if t < 0:
        return -1
    cell_known = model.cell_known
    side1 = cell_known[s + DELTA_COL[a]]
    side2 = cell_known[s + DELTA_ROW[a] * width]
    if untried_fails(a, cell_known[t], side1, side2, corner_cutting):
        return -1
    return t


@nb.njit(cache=True, inline="always")
def observe(s, a, s2, out, width, height, model, corner_cutting):
    """Record the transition ``(s, a) -> (s2, out)`` in the :class:`QModel`."""
    model.next_node[s, a] = s2
    model.outcome[s, a] = out
    observe_cells(s, a, s2, out, width, height, model.cell_known, corner_cutting)


# --- Q-table rows --------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def row_max(q, s):
    """``max_a q[s, a]``."""
    best = q[s, 0]
    for a in range(1, 8):
        if q[s, a] > best:
            best = q[s, a]
    return best


@nb.njit(cache=True, inline="always")
def first_argmax(q, s):
    """The first ``a`` with ``q[s, a] == max q[s]``."""
    best = 0
    for a in range(1, 8):
        if q[s, a] > q[s, best]:
            best = a
    return best


# --- an indexed binary min-heap with lexicographic (key1, key2) keys -----------------------------
# heap[i] = node; pos[node] = index in heap (negative: not in it); key1 / key2 per node. The
# sifts move the entries on the way and return the index where the caller places the entry.
@nb.njit(cache=True, inline="always")
def sift_up(heap, pos, key1, key2, i, k1, k2):
    """Move the parents of slot ``i`` with a larger key than ``(k1, k2)`` down; return the slot
    where an entry with that key belongs."""
    while i > 0:
        parent = (i - 1) >> 1
        other = heap[parent]
        if k1 < key1[other] or (k1 == key1[other] and k2 < key2[other]):
            heap[i] = other
            pos[other] = i
            i = parent
        else:
            break
    return i


@nb.njit(cache=True, inline="always")
def sift_down(heap, pos, key1, key2, size, i, k1, k2):
    """Move the smaller children of slot ``i`` (in a heap of ``size``) with a smaller key than
    ``(k1, k2)`` up; return the slot where an entry with that key belongs."""
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        c = heap[child]
        if child + 1 < size:
            d = heap[child + 1]
            if key1[d] < key1[c] or (key1[d] == key1[c] and key2[d] < key2[c]):
                child += 1
                c = d
        if key1[c] < k1 or (key1[c] == k1 and key2[c] < k2):
            heap[i] = c
            pos[c] = i
            i = child
        else:
            break
    return i


@nb.njit(cache=True, inline="always")
def _unlist(pos, meta, node):
    """Take ``node`` out of a heap's count (size in ``meta[0]``): ``(its place, the last
    place)``, its place ``-1`` when there is nothing to move (absent, or in the last place)."""
    i = pos[node]
    if i < 0:
        return -1, -1
    last = meta[0] - 1
    meta[0] = last
    pos[node] = -1
    return (-1 if i == last else i), last


@nb.njit(cache=True)
def heap_set(heap, pos, key1, key2, meta, node, k1, k2):
    """Insert ``node`` with key ``(k1, k2)``, or change its key if it is in the heap (size in
    ``meta[0]``)."""
    key1[node] = k1
    key2[node] = k2
    i = pos[node]
    if i < 0:
        i = meta[0]
        meta[0] = i + 1
    i = sift_up(heap, pos, key1, key2, i, k1, k2)
    i = sift_down(heap, pos, key1, key2, meta[0], i, k1, k2)
    heap[i] = node
    pos[node] = i


@nb.njit(cache=True)
def heap_remove(heap, pos, key1, key2, meta, node):
    """Remove ``node`` from the heap (no-op if absent)."""
    i, last = _unlist(pos, meta, node)
    if i < 0:
        return
    moved = heap[last]
    k1 = key1[moved]
    k2 = key2[moved]
    i = sift_up(heap, pos, key1, key2, i, k1, k2)
    i = sift_down(heap, pos, key1, key2, last, i, k1, k2)
    heap[i] = moved
    pos[moved] = i


# --- the same heap with the keys held by place in the heap ---------------------------------------
# heap[i] = node, its key (key1[i], key2[i]); pos[node] = i (negative: not in it). A sift reads
# the keys next to each other in the heap instead of one key a node: on a large open list whose
# nodes lie far apart in memory, a place of the heap costs one cache miss fewer.
@nb.njit(cache=True, inline="always")
def _place(heap, pos, key1, key2, i, node, k1, k2):
    heap[i] = node
    key1[i] = k1
    key2[i] = k2
    pos[node] = i


@nb.njit(cache=True, inline="always")
def _keyed_sift(heap, pos, key1, key2, size, i, k1, k2):
    """Where an entry of key ``(k1, k2)`` belongs, from place ``i`` of a heap of ``size`` with
    that place free: the entries on the way are moved (up the heap, then down)."""
    while i > 0:
        parent = (i - 1) >> 1
        if not (k1 < key1[parent] or (k1 == key1[parent] and k2 < key2[parent])):
            break
        _place(heap, pos, key1, key2, i, heap[parent], key1[parent], key2[parent])
        i = parent
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and (key1[child + 1] < key1[child] or (
                key1[child + 1] == key1[child] and key2[child + 1] < key2[child])):  # fmt: skip
            child += 1
        if not (key1[child] < k1 or (key1[child] == k1 and key2[child] < k2)):
            break
        _place(heap, pos, key1, key2, i, heap[child], key1[child], key2[child])
        i = child
    return i


@nb.njit(cache=True)
def keyed_heap_set(heap, pos, key1, key2, meta, node, k1, k2):
    """Insert ``node`` with key ``(k1, k2)``, or change its key if it is in the heap (size in
    ``meta[0]``); the keys are held by place (``key1[0]``: the smallest)."""
    i = pos[node]
    if i < 0:
        i = meta[0]
        meta[0] = i + 1
    i = _keyed_sift(heap, pos, key1, key2, meta[0], i, k1, k2)
    _place(heap, pos, key1, key2, i, node, k1, k2)


@nb.njit(cache=True)
def keyed_heap_remove(heap, pos, key1, key2, meta, node):
    """Remove ``node`` from the heap of :func:`keyed_heap_set` (no-op if absent)."""
    i, last = _unlist(pos, meta, node)
    if i < 0:
        return
    moved, k1, k2 = heap[last], key1[last], key2[last]
    i = _keyed_sift(heap, pos, key1, key2, last, i, k1, k2)
    _place(heap, pos, key1, key2, i, moved, k1, k2)


# --- the lower bound -----------------------------------------------------------------------------
@nb.njit(cache=True)
def model_lower_bound(start, goal, width, height, move_cost, model, corner_cutting, octile):
    """A* cost from ``start`` to ``goal`` in the optimistic :class:`QModel` (a lower bound of
    the true optimal cost; ``inf`` proves the goal unreachable)."""
    n = width * height
    g = np.full(n, np.inf)
    closed = np.zeros(n, dtype=np.bool_)
    heap = np.empty(n, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)
    key1 = np.empty(n)
    key2 = np.empty(n)
    meta = np.zeros(1, dtype=np.int64)
    g[start] = 0.0
    heap_set(heap, pos, key1, key2, meta, start, distance(start, goal, width, octile), 0.0)
    while meta[0] > 0:
        u = heap[0]
        heap_remove(heap, pos, key1, key2, meta, u)
        if u == goal:
            return g[u]
        closed[u] = True
        for a in range(8):
            t = model_target(u, a, width, height, model, corner_cutting)
            if t < 0 or closed[t]:
                continue
            cand = g[u] + move_cost[a]
            if cand < g[t]:
                g[t] = cand
                heap_set(
                    heap, pos, key1, key2, meta, t, cand + distance(t, goal, width, octile), -cand
                )
    return np.inf
