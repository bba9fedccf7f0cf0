"""The ``dyna`` learner: Dyna-Q with prioritized sweeping, D* Lite style, on the learned model.

Values are undiscounted costs to the goal, ``V(s) = min_a c_a + V(s')`` over the optimistic
learned model of :mod:`.kernels` (an untried move lands where it would in free space). The
planning sweeps are D* Lite's (Koenig & Likhachev 2002): ``g`` / ``rhs`` per state and one heap
keyed ``[min(g, rhs) + h(robot, s) + km, min(g, rhs)]``, so a sweep only touches states that can
matter for the robot's *current* position, and a sweep after a bump only repairs what the newly
learned transition changes. A bump can only make values go up; such a state becomes
under-consistent (``g < rhs``): its ``g`` is set to ``inf`` and it is expanded again, so increases
are handled in one pass, never by counting up.

An episode starts at the start and ends at the goal (or the step limit). The robot acts greedily
on its current model (first best move in move order) and re-sweeps after each surprising
transition. After each episode the robot is back at the start and the stop certificate is
checked: the greedy path from the start uses only transitions the robot has actually made and
its cost equals ``V(start)``. Since the model is optimistic, ``V(start)`` is a lower bound of the
optimal cost, and a real path achieving it is optimal. ``V(start) = inf`` proves the goal
unreachable.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..grid import MOVED
from .kernels import (
    BLOCKED,
    CERT_TOL,
    CONVERGED,
    OUT_OF_STEPS,
    RUNNING,
    UNREACHABLE,
    distance,
    free_target,
    heap_remove,
    heap_set,
    inferred_block,
    model_target,
    observe,
)
from .world import DELTA_COL, DELTA_ROW, env_step


@nb.njit(cache=True)
def _update_vertex(u, robot, g, rhs, heap, pos, key1, key2, meta, km, width, octile):
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        heap_set(heap, pos, key1, key2, meta, u, m + distance(robot, u, width, octile) + km, m)
    elif pos[u] >= 0:
        heap_remove(heap, pos, key1, key2, meta, u)


@nb.njit(cache=True)
def _min_succ(u, width, height, move_cost, g, model_next, model_out, cell_known, corner_cutting):
    best = np.inf
    for a in range(8):
        t = model_target(u, a, width, height, model_next, model_out, cell_known, corner_cutting)
        if t >= 0:
            v = move_cost[a] + g[t]
            if v < best:
                best = v
    return best


@nb.njit(cache=True)
def compute_shortest_path(
    robot,
    exhaust,
    goal,
    width,
    height,
    move_cost,
    octile,
    corner_cutting,
    g,
    rhs,
    heap,
    pos,
    key1,
    key2,
    meta,
    fmeta,
    model_next,
    model_out,
    cell_known,
):
    """D* Lite's ComputeShortestPath for the robot at ``robot``; ``exhaust`` empties the heap
    (every state consistent: the full value field). Returns the number of expansions.

    Written out in one function on purpose (the model look-up, the successor minimum and the
    heap operations inline): numba's reference counting around nested calls that pass arrays
    would cost several times the expansion itself.
    """
    km = fmeta[0]
    size = meta[0]
    expansions = 0
    work = np.empty(16, dtype=np.int64)
    while size > 0:
        u = heap[0]
        k1 = key1[u]
        k2 = key2[u]
        if not exhaust:
            m = min(g[robot], rhs[robot])
            r1 = m + km
            if not (k1 < r1 or (k1 == r1 and k2 < m) or rhs[robot] > g[robot]):
                break
        nw = 0
        m = min(g[u], rhs[u])
        n1 = m + distance(robot, u, width, octile) + km
        if k1 < n1 or (k1 == n1 and k2 < m):
            work[0] = u  # a stale key: re-key below
            nw = 1
        else:
            expansions += 1
            over = g[u] > rhs[u]
            g_old = g[u]
            g[u] = rhs[u] if over else np.inf
            ur = u // width
            uc = u - ur * width
            for a in range(8):
                # the predecessor w whose move a lands on u, if the model says it does
                wr = ur - DELTA_ROW[a]
                wc = uc - DELTA_COL[a]
                if wr < 0 or wr >= height or wc < 0 or wc >= width:
                    continue
                w = wr * width + wc
                known = model_next[w, a]
                if known >= 0:
                    if model_out[w, a] != MOVED or known != u:
                        continue
                elif cell_known[u] == BLOCKED:
                    continue
                elif not corner_cutting and DELTA_ROW[a] != 0 and DELTA_COL[a] != 0:
                    if cell_known[w + DELTA_COL[a]] == BLOCKED:
                        continue
                    if cell_known[w + DELTA_ROW[a] * width] == BLOCKED:
                        continue
                if w != goal:
                    if over:
                        cand = move_cost[a] + g[u]
                        if cand < rhs[w]:
                            rhs[w] = cand
                    elif rhs[w] == move_cost[a] + g_old:
                        best = np.inf  # rhs(w) = min over w's modelled moves of c + g
                        for b in range(8):
                            t = free_target(w, b, width, height)
                            kb = model_next[w, b]
                            if kb >= 0:
                                ok = model_out[w, b] == MOVED and kb == t
                            else:
                                ok = t >= 0 and cell_known[t] != BLOCKED
                                if ok and not corner_cutting and DELTA_ROW[b] * DELTA_COL[b] != 0:
                                    ok = (
                                        cell_known[w + DELTA_COL[b]] != BLOCKED
                                        and cell_known[w + DELTA_ROW[b] * width] != BLOCKED
                                    )
                            if ok:
                                v = move_cost[b] + g[t]
                                if v < best:
                                    best = v
                        rhs[w] = best
                work[nw] = w
                nw += 1
            work[nw] = u
            nw += 1
        # UpdateVertex for every touched state, the heap operations written out
        for j in range(nw):
            v = work[j]
            if g[v] != rhs[v]:
                kk2 = min(g[v], rhs[v])
                kk1 = kk2 + distance(robot, v, width, octile) + km
                key1[v] = kk1
                key2[v] = kk2
                i = pos[v]
                if i < 0:
                    i = size
                    size += 1
                while i > 0:
                    parent = (i - 1) >> 1
                    other = heap[parent]
                    if kk1 < key1[other] or (kk1 == key1[other] and kk2 < key2[other]):
                        heap[i] = other
                        pos[other] = i
                        i = parent
                    else:
                        break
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
                    if key1[c] < kk1 or (key1[c] == kk1 and key2[c] < kk2):
                        heap[i] = c
                        pos[c] = i
                        i = child
                    else:
                        break
                heap[i] = v
                pos[v] = i
            elif pos[v] >= 0:
                i = pos[v]
                size -= 1
                pos[v] = -1
                if i == size:
                    continue
                moved = heap[size]
                kk1 = key1[moved]
                kk2 = key2[moved]
                while i > 0:
                    parent = (i - 1) >> 1
                    other = heap[parent]
                    if kk1 < key1[other] or (kk1 == key1[other] and kk2 < key2[other]):
                        heap[i] = other
                        pos[other] = i
                        i = parent
                    else:
                        break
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
                    if key1[c] < kk1 or (key1[c] == kk1 and key2[c] < kk2):
                        heap[i] = c
                        pos[c] = i
                        i = child
                    else:
                        break
                heap[i] = moved
                pos[moved] = i
    meta[0] = size
    return expansions


@nb.njit(cache=True)
def _best_move(s, width, height, move_cost, g, model_next, model_out, cell_known, corner_cutting):
    """First move (in move order) minimising ``c + V(next)``: ``(move, next)`` or ``(-1, -1)``.

    (:func:`~qpath.learn.kernels.model_target` written out: a leaf, see
    :func:`compute_shortest_path`.)
    """
    best = np.inf
    best_a = -1
    best_t = -1
    for a in range(8):
        t = free_target(s, a, width, height)
        known = model_next[s, a]
        if known >= 0:
            if model_out[s, a] != MOVED or known != t:
                t = -1
        elif t >= 0 and (
            cell_known[t] == BLOCKED
            or (
                not corner_cutting
                and DELTA_ROW[a] != 0
                and DELTA_COL[a] != 0
                and (
                    cell_known[s + DELTA_COL[a]] == BLOCKED
                    or cell_known[s + DELTA_ROW[a] * width] == BLOCKED
                )
            )
        ):
            t = -1
        if t >= 0:
            v = move_cost[a] + g[t]
            if v < best:
                best = v
                best_a = a
                best_t = t
    return best_a, best_t


@nb.njit(cache=True)
def certified(
    start, goal, width, height, move_cost, g, rhs, model_next, model_out, cell_known,
    corner_cutting, seen, stamp,
):  # fmt: skip
    """The stop certificate: the greedy path from ``start`` uses only observed moves, reaches the
    goal and its cost equals ``V(start)``."""
    value = rhs[start]
    if not value < np.inf:
        return False
    stamp[0] += 1
    mark = stamp[0]
    s = start
    total = 0.0
    while s != goal:
        if seen[s] == mark:
            return False
        seen[s] = mark
        a, t = _best_move(
            s, width, height, move_cost, g, model_next, model_out, cell_known, corner_cutting
        )
        if a < 0 or model_next[s, a] < 0:
            return False
        total += move_cost[a]
        s = t
    return abs(total - value) <= CERT_TOL * max(1.0, value)


@nb.njit(cache=True)
def dyna_init(
    start, goal, width, height, move_cost, octile, corner_cutting, g, rhs, heap, pos, key1, key2,
    meta, fmeta, model_next, model_out, cell_known,
):  # fmt: skip
    """Initialise D* Lite (values ``inf``, goal 0) and sweep for the robot at ``start``."""
    g[:] = np.inf
    rhs[:] = np.inf
    pos[:] = -1
    meta[0] = 0
    meta[1] = start
    fmeta[0] = 0.0
    rhs[goal] = 0.0
    heap_set(heap, pos, key1, key2, meta, goal, distance(start, goal, width, octile), 0.0)
    return compute_shortest_path(
        start, False, goal, width, height, move_cost, octile, corner_cutting, g, rhs, heap, pos,
        key1, key2, meta, fmeta, model_next, model_out, cell_known,
    )  # fmt: skip


@nb.njit(cache=True)
def dyna_chunk(
    next_node,
    outcome,
    queried,
    width,
    height,
    start,
    goal,
    move_cost,
    octile,
    corner_cutting,
    g,
    rhs,
    heap,
    pos,
    key1,
    key2,
    meta,
    fmeta,
    model_next,
    model_out,
    cell_known,
    cand_s,
    cand_a,
    cand_old,
    seen,
    stamp,
    max_episode_steps,
    step_budget,
    episode_budget,
    out_return,
    out_length,
    out_hits,
    counters,
):
    """Run up to ``episode_budget`` dyna episodes. Returns ``(episodes, env_steps, status)``.

    ``counters[0]`` accumulates sweep expansions, ``counters[1]`` surprising transitions.
    """
    steps = 0
    episodes = 0
    status = RUNNING
    while episodes < episode_budget:
        if steps >= step_budget:
            status = OUT_OF_STEPS
            break
        robot = start
        walked = 0.0
        hits = 0
        length = 0
        while robot != goal and length < max_episode_steps and steps < step_budget:
            a, t = _best_move(
                robot, width, height, move_cost, g, model_next, model_out, cell_known,
                corner_cutting,
            )  # fmt: skip
            if a < 0 or not g[t] < np.inf:
                status = UNREACHABLE
                break
            s2, out = env_step(next_node, outcome, queried, robot, a)
            length += 1
            steps += 1
            walked += move_cost[a]
            if out != MOVED:
                hits += 1
            if out == MOVED and s2 == t:
                if model_next[robot, a] < 0:
                    observe(
                        robot, a, s2, out, width, height, model_next, model_out, cell_known,
                        corner_cutting,
                    )  # fmt: skip
                robot = s2
                continue
            # a surprise: collect the moves whose modelled outcome may change, with their targets
            cand_s[0] = robot
            cand_a[0] = a
            cand_old[0] = t
            nc = 1
            x = inferred_block(robot, a, s2, out, width, height, cell_known, corner_cutting)
            if x >= 0:
                for b in range(8):  # every other move into the newly blocked cell
                    w = free_target(x, (b + 4) & 7, width, height)
                    if w < 0 or (w == robot and b == a):
                        continue
                    old = model_target(
                        w, b, width, height, model_next, model_out, cell_known, corner_cutting
                    )
                    if old >= 0:
                        cand_s[nc] = w
                        cand_a[nc] = b
                        cand_old[nc] = old
                        nc += 1
                if not corner_cutting:  # diagonal moves that pass the newly blocked cell
                    xr = x // width
                    xc = x - xr * width
                    for b in range(1, 8, 2):
                        for side in range(2):
                            ur = xr if side == 0 else xr - DELTA_ROW[b]
                            uc = xc - DELTA_COL[b] if side == 0 else xc
                            if ur < 0 or ur >= height or uc < 0 or uc >= width:
                                continue
                            u = ur * width + uc
                            old = model_target(
                                u, b, width, height, model_next, model_out, cell_known,
                                corner_cutting,
                            )  # fmt: skip
                            if old >= 0 and old != x:
                                cand_s[nc] = u
                                cand_a[nc] = b
                                cand_old[nc] = old
                                nc += 1
            observe(
                robot, a, s2, out, width, height, model_next, model_out, cell_known, corner_cutting
            )
            counters[1] += 1
            fmeta[0] += distance(meta[1], s2, width, octile)
            meta[1] = s2
            km = fmeta[0]
            for i in range(nc):
                u = cand_s[i]
                b = cand_a[i]
                old = cand_old[i]
                if (
                    model_target(
                        u, b, width, height, model_next, model_out, cell_known, corner_cutting
                    )
                    == old
                ):
                    continue
                if u != goal and rhs[u] == move_cost[b] + g[old]:
                    rhs[u] = _min_succ(
                        u, width, height, move_cost, g, model_next, model_out, cell_known,
                        corner_cutting,
                    )  # fmt: skip
                _update_vertex(u, s2, g, rhs, heap, pos, key1, key2, meta, km, width, octile)
            robot = s2
            counters[0] += compute_shortest_path(
                robot, False, goal, width, height, move_cost, octile, corner_cutting, g, rhs,
                heap, pos, key1, key2, meta, fmeta, model_next, model_out, cell_known,
            )  # fmt: skip
        out_return[episodes] = -walked
        out_length[episodes] = length
        out_hits[episodes] = hits
        episodes += 1
        if status == UNREACHABLE:
            break
        # back at the start: re-sweep for it and check the certificate
        fmeta[0] += distance(meta[1], start, width, octile)
        meta[1] = start
        counters[0] += compute_shortest_path(
            start, False, goal, width, height, move_cost, octile, corner_cutting, g, rhs, heap,
            pos, key1, key2, meta, fmeta, model_next, model_out, cell_known,
        )  # fmt: skip
        if not rhs[start] < np.inf:  # the optimistic model has no way out: proven unreachable
            status = UNREACHABLE
            break
        if certified(
            start, goal, width, height, move_cost, g, rhs, model_next, model_out, cell_known,
            corner_cutting, seen, stamp,
        ):  # fmt: skip
            # the full field may break a tie differently: certify again on it
            counters[0] += compute_shortest_path(
                start, True, goal, width, height, move_cost, octile, corner_cutting, g, rhs,
                heap, pos, key1, key2, meta, fmeta, model_next, model_out, cell_known,
            )  # fmt: skip
            if certified(
                start, goal, width, height, move_cost, g, rhs, model_next, model_out, cell_known,
                corner_cutting, seen, stamp,
            ):  # fmt: skip
                status = CONVERGED
                break
        if steps >= step_budget:
            status = OUT_OF_STEPS
            break
    return episodes, steps, status


@nb.njit(cache=True)
def dyna_q_table(width, height, move_cost, g, model_next, model_out, cell_known, corner_cutting):
    """``q[s, a] = -(c_a + V(s'))`` in the learned model; a known hit stays at ``s``."""
    n = width * height
    q = np.empty((n, 8))
    for s in range(n):
        for a in range(8):
            t = free_target(s, a, width, height)
            known = model_next[s, a]
            if known >= 0:
                if model_out[s, a] != MOVED or known != t:
                    t = -1
            elif t >= 0 and (
                cell_known[t] == BLOCKED
                or (
                    not corner_cutting
                    and DELTA_ROW[a] != 0
                    and DELTA_COL[a] != 0
                    and (
                        cell_known[s + DELTA_COL[a]] == BLOCKED
                        or cell_known[s + DELTA_ROW[a] * width] == BLOCKED
                    )
                )
            ):
                t = -1
            q[s, a] = -(move_cost[a] + (g[t] if t >= 0 else g[s]))
    return q
