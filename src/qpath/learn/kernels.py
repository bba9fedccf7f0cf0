"""Numba kernels shared by the learners: the learned model, an indexed heap, Q-learning episodes.

The learned model
-----------------
Every learner keeps what it has seen: ``model_next[s, a]`` (``-1`` = never tried) and
``model_out[s, a]`` (the outcome code), and ``cell_known[node]`` (``UNKNOWN`` / ``FREE`` /
``BLOCKED``): a cell the robot stood in is free; an orthogonal bump (or, without corner cutting, a
diagonal bump past two known-free cells; with corner cutting any diagonal bump) proves the target
cell blocked, so every other move into it is known to fail too. :func:`model_target` is the
*optimistic* model built from that: a tried move goes where it went, an untried move lands where
it would in free space (the free-space assumption), unless it leaves the map (the map size is
known) or enters / cuts past a cell known to be blocked. Distances in this model are lower
bounds of the true ones, which is what the stop certificates rest on.

Q-learning (``q`` and ``q-replay``)
-----------------------------------
Reward: ``-hit_penalty`` for a bump, ``gamma ** (c - 1)`` for the move that reaches the goal,
``0`` otherwise; a move of cost ``c`` is discounted by ``gamma ** c`` (semi-Markov: a diagonal
takes sqrt 2 time units). Then ``Q*(s, a) = gamma ** (c_a + d(s') - 1)`` and the best return from
``s`` is ``gamma ** (d(s) - 1)``: maximising the return is minimising the path cost exactly, in
both metrics; under ``steps`` every ``c`` is 1 and this is the paper's scheme (goal reward 1,
discount ``gamma``). Update (eq. 2): ``Q <- (1 - alpha) Q + alpha (r + gamma**c max Q(s'))``;
the goal is terminal (value 0).

Demonstrations (:mod:`.demo`) are transitions the learner is told: :func:`replay_transitions`
replays them backwards with the same update, before the first episode and after every episode.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..grid import HIT_OBSTACLE, MOVED
from .explore import BOLTZMANN, EPSILON, bits_to_unit, rng_uniform, splitmix
from .world import DELTA_COL, DELTA_ROW, env_step

UNKNOWN, FREE, BLOCKED = 0, 1, 2
#: Kernel status codes (``PAUSED``: the call's step allowance ran out inside an episode, which
#: the next call goes on with).
RUNNING, CONVERGED, OUT_OF_STEPS, UNREACHABLE, PAUSED = 0, 1, 2, 3, 4
#: Stop certificates of the Q learners (``CERT_NONE``: run to the limits, for benchmarks).
CERT_NONE, CERT_Q_BOUND, CERT_MODEL = 0, 1, 2
SQRT2 = math.sqrt(2.0)
#: Relative tolerance of the certificates (values are sums / products of ~1e3 floats).
CERT_TOL = 1e-9
#: Heuristic shrink factor: keeps the float heuristic strictly consistent.
H_SCALE = 1.0 - 1e-12
#: A replay of the demonstrations stops when no value moved by more than this.
REPLAY_TOL = 1e-15
#: An episode's return stops accumulating once its discount falls below this: the discount would
#: otherwise stick at the smallest subnormal float (0.9 times it rounds back to it), and every
#: step of a long episode would pay for subnormal arithmetic (about 3x slower kernels).
DISCOUNT_FLOOR = 1e-300
#: Cached Boltzmann weights ``exp(z)`` are kept for ``|z| < WEIGHT_EXPONENT`` (below: 0; above:
#: the row is rebuilt), and a row whose weights sum to at most ``WEIGHT_LOW`` is rebuilt.
WEIGHT_EXPONENT = 600.0
WEIGHT_LOW = 1e-250


# --- geometry and the learned model -------------------------------------------------------------
@nb.njit(cache=True)
def free_target(s, a, width, height):
    """Where move ``a`` from ``s`` lands in free space, ``-1`` if it leaves the map."""
    row = s // width
    col = s - row * width
    r2 = row + DELTA_ROW[a]
    c2 = col + DELTA_COL[a]
    if r2 < 0 or r2 >= height or c2 < 0 or c2 >= width:
        return -1
    return r2 * width + c2


@nb.njit(cache=True)
def model_target(s, a, width, height, model_next, model_out, cell_known, corner_cutting):
    """Where the learner believes move ``a`` from ``s`` leads (optimistic), ``-1`` = a hit."""
    t = free_target(s, a, width, height)
    known = model_next[s, a]
    if known >= 0:
        if model_out[s, a] == MOVED and known == t:
            return t
        return -1
    if t < 0 or cell_known[t] == BLOCKED:
        return -1
    if not corner_cutting and DELTA_ROW[a] != 0 and DELTA_COL[a] != 0:
        row = s // width
        col = s - row * width
        if cell_known[row * width + col + DELTA_COL[a]] == BLOCKED:
            return -1
        if cell_known[(row + DELTA_ROW[a]) * width + col] == BLOCKED:
            return -1
    return t


@nb.njit(cache=True)
def inferred_block(s, a, s2, out, width, height, cell_known, corner_cutting):
    """The cell that observing ``(s, a) -> (s2, out)`` newly proves blocked, or ``-1``."""
    if out != HIT_OBSTACLE:
        return -1
    t = free_target(s, a, width, height)
    if t < 0 or cell_known[t] != UNKNOWN:
        return -1
    if DELTA_ROW[a] == 0 or DELTA_COL[a] == 0 or corner_cutting:
        return t
    row = s // width
    col = s - row * width
    if (
        cell_known[row * width + col + DELTA_COL[a]] == FREE
        and cell_known[(row + DELTA_ROW[a]) * width + col] == FREE
    ):
        return t
    return -1


@nb.njit(cache=True)
def observe(s, a, s2, out, width, height, model_next, model_out, cell_known, corner_cutting):
    """Record the transition ``(s, a) -> (s2, out)`` in the model; return the newly blocked cell."""
    blocked = inferred_block(s, a, s2, out, width, height, cell_known, corner_cutting)
    model_next[s, a] = s2
    model_out[s, a] = out
    cell_known[s] = FREE
    if 0 <= s2 < cell_known.shape[0]:
        cell_known[s2] = FREE
    diagonal = DELTA_ROW[a] != 0 and DELTA_COL[a] != 0
    if out == MOVED and not corner_cutting and diagonal and s2 == free_target(s, a, width, height):
        # a legal diagonal without corner cutting passes two free cells
        cell_known[s + DELTA_COL[a]] = FREE
        cell_known[s + DELTA_ROW[a] * width] = FREE
    if blocked >= 0:
        cell_known[blocked] = BLOCKED
    return blocked


@nb.njit(cache=True)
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


# --- an indexed binary min-heap with lexicographic (k1, k2) keys ----------------------------------
# heap[i] = node; pos[node] = index in heap or -1; key1/key2 per node; size in meta[0].
# Both operations are leaves (they call no function taking arrays): numba's reference counting
# around nested array-passing calls would otherwise dominate their cost.
@nb.njit(cache=True)
def heap_set(heap, pos, key1, key2, meta, node, k1, k2):
    """Insert ``node`` with key ``(k1, k2)``, or change its key if it is in the heap."""
    key1[node] = k1
    key2[node] = k2
    i = pos[node]
    if i < 0:
        i = meta[0]
        meta[0] = i + 1
    size = meta[0]
    # sift up
    while i > 0:
        parent = (i - 1) >> 1
        other = heap[parent]
        if k1 < key1[other] or (k1 == key1[other] and k2 < key2[other]):
            heap[i] = other
            pos[other] = i
            i = parent
        else:
            break
    # sift down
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
    heap[i] = node
    pos[node] = i


@nb.njit(cache=True)
def heap_remove(heap, pos, key1, key2, meta, node):
    """Remove ``node`` from the heap (no-op if absent)."""
    i = pos[node]
    if i < 0:
        return
    last = meta[0] - 1
    meta[0] = last
    pos[node] = -1
    if i == last:
        return
    moved = heap[last]
    k1 = key1[moved]
    k2 = key2[moved]
    size = last
    while i > 0:
        parent = (i - 1) >> 1
        other = heap[parent]
        if k1 < key1[other] or (k1 == key1[other] and k2 < key2[other]):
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
        if key1[c] < k1 or (key1[c] == k1 and key2[c] < k2):
            heap[i] = c
            pos[c] = i
            i = child
        else:
            break
    heap[i] = moved
    pos[moved] = i


# --- paths over the learned model ---------------------------------------------------------------
@nb.njit(cache=True)
def first_argmax(q, s):
    best = 0
    for a in range(1, 8):
        if q[s, a] > q[s, best]:
            best = a
    return best


@nb.njit(cache=True)
def observed_greedy_cost(q, start, goal, model_next, model_out, move_cost, disc, seen, stamp):
    """Follow the first best move of ``q`` from ``start`` over *observed* transitions only.

    Returns ``(cost, discount_before_last_move, last_move)``; ``cost`` is ``inf`` if the path
    meets an untried move, a bump or a repeat before the goal. ``seen`` (int64, one per node) and
    ``stamp`` (int64[1]) are scratch: a node is marked by the current stamp, no reset needed.
    """
    stamp[0] += 1
    mark = stamp[0]
    s = start
    cost = 0.0
    discount = 1.0
    last = -1
    while s != goal:
        if seen[s] == mark:
            return np.inf, discount, -1
        seen[s] = mark
        a = first_argmax(q, s)
        nxt = model_next[s, a]
        if nxt < 0 or model_out[s, a] != MOVED:
            return np.inf, discount, -1
        cost += move_cost[a]
        if nxt == goal:
            last = a
            break
        discount *= disc[a]
        s = nxt
    return cost, discount, last


@nb.njit(cache=True)
def model_lower_bound(
    start, goal, width, height, move_cost, model_next, model_out, cell_known, corner_cutting, octile
):
    """A* cost from ``start`` to ``goal`` in the optimistic learned model (a lower bound of the
    true optimal cost; ``inf`` proves the goal unreachable)."""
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
            t = model_target(u, a, width, height, model_next, model_out, cell_known, corner_cutting)
            if t < 0 or closed[t]:
                continue
            cand = g[u] + move_cost[a]
            if cand < g[t]:
                g[t] = cand
                heap_set(
                    heap, pos, key1, key2, meta, t, cand + distance(t, goal, width, octile), -cand
                )
    return np.inf


@nb.njit(cache=True)
def _schedule_step(sched):
    value = sched[0] * sched[1]
    sched[0] = value if value > sched[2] else sched[2]


@nb.njit(cache=True)
def _max_q(q, s):
    best = q[s, 0]
    for a in range(1, 8):
        if q[s, a] > best:
            best = q[s, a]
    return best


@nb.njit(cache=True)
def _boltzmann_weight(value, ref, inv):
    """The cached Boltzmann weight ``exp((value - ref) / T)`` (``inv = 1 / T``): 0 below
    ``exp(-WEIGHT_EXPONENT)``, ``-1`` above ``exp(WEIGHT_EXPONENT)`` (rebuild the row)."""
    z = (value - ref) * inv
    if z >= WEIGHT_EXPONENT:
        return -1.0
    return math.exp(z) if z > -WEIGHT_EXPONENT else 0.0


@nb.njit(cache=True)
def _unit(x):
    """Advance the scalar generator state ``x``: ``(new_state, uniform float in [0, 1))``."""
    x, bits = splitmix(x)
    return x, bits_to_unit(bits)


@nb.njit(cache=True)
def replay_transitions(
    q, wstamp, transitions, bounds, goal, disc, goal_reward, alpha, passes, boost
):
    """Replay each block ``bounds[d] .. bounds[d + 1]`` of known legal ``(state, move,
    next_state)`` rows backwards with the Q update (eq. 2), for up to ``passes`` passes or until
    no value moves by more than :data:`REPLAY_TOL`, each target times ``boost`` (1 but for the
    heuristic init's tie-break before the first episode, see :mod:`.demo`); invalidates the
    cached Boltzmann weights of every state it updates (``wstamp``). Returns the passes made."""
    keep = 1.0 - alpha
    done = 0
    for _ in range(passes):
        done += 1
        change = 0.0
        for d in range(bounds.shape[0] - 1):
            for i in range(bounds[d + 1] - 1, bounds[d] - 1, -1):
                s = transitions[i, 0]
                a = transitions[i, 1]
                s2 = transitions[i, 2]
                if s2 == goal:
                    target = goal_reward[a]
                else:
                    best = q[s2, 0]
                    for b in range(1, 8):
                        if q[s2, b] > best:
                            best = q[s2, b]
                    target = disc[a] * best
                old = q[s, a]
                new = keep * old + alpha * target * boost
                if new != old:
                    q[s, a] = new
                    wstamp[s] = -1
                    if abs(new - old) > change:
                        change = abs(new - old)
        if change <= REPLAY_TOL:
            break
    return done


@nb.njit(cache=True)
def q_chunk(
    next_node,
    outcome,
    queried,
    width,
    height,
    start,
    goal,
    move_cost,
    disc,
    goal_reward,
    q,
    model_next,
    model_out,
    cell_known,
    rng,
    weights,
    wstamp,
    seen,
    stamp,
    traj_state,
    traj_action,
    demo_trans,
    demo_bounds,
    demo_passes,
    alpha,
    hit_penalty,
    explore_kind,
    sched,
    replay,
    cert_kind,
    corner_cutting,
    octile,
    max_episode_steps,
    step_budget,
    episode_budget,
    out_return,
    out_length,
    out_hits,
):
    """Run up to ``episode_budget`` Q-learning episodes (or ``step_budget`` env steps).

    Each episode starts at ``start`` and ends at the goal or after ``max_episode_steps``. After
    each episode the stop certificate is checked. Returns ``(episodes, env_steps, status)``.
    With ``demo_passes > 0`` the demonstrated transitions ``demo_trans`` (blocks ``demo_bounds``)
    are replayed after each episode (:func:`replay_transitions`).

    The per-step code is written out in this one function on purpose: numba emits atomic
    reference-count updates around nested calls that pass arrays, which would cost more than the
    step itself. Only :func:`env_step` (the gate to the dynamics) is called per step.
    """
    steps = 0
    episodes = 0
    status = RUNNING
    x = rng[0]
    keep = 1.0 - alpha
    track_cells = cert_kind == CERT_MODEL
    while episodes < episode_budget:
        if steps >= step_budget:
            status = OUT_OF_STEPS
            break
        s = start
        ret = 0.0
        discount = 1.0
        hits = 0
        length = 0
        param = sched[0]
        inv = 1.0 / param if param > 0.0 else 0.0
        use_cache = explore_kind == BOLTZMANN and param > 0.0
        if use_cache and param != sched[3]:  # a new temperature: every cached weight is stale
            wstamp[wstamp.shape[0] - 1] += 1
            sched[3] = param
        version = wstamp[wstamp.shape[0] - 1]
        while length < max_episode_steps and steps < step_budget:
            # --- choose the move -----------------------------------------------------------
            best = q[s, 0]
            for b in range(1, 8):
                if q[s, b] > best:
                    best = q[s, b]
            a = -1
            if explore_kind == EPSILON and param > 0.0:
                x, u = _unit(x)
                if u < param:
                    x, u = _unit(x)
                    a = min(int(u * 8.0), 7)
            elif use_cache:
                # eq. 4, stably: the weights exp((Q(s, b) - ref) / T) are cached per state
                # (columns 0-7; ref, the max of Q(s) when the row was built, in column 8), an
                # update recomputes one weight (see below), the sum is taken fresh; a row is
                # rebuilt on a new temperature or when its weights drift out of range
                total = 0.0
                if wstamp[s] == version:
                    for b in range(8):
                        total += weights[s, b]
                if not total > WEIGHT_LOW:
                    total = 0.0
                    for b in range(8):
                        w = _boltzmann_weight(q[s, b], best, inv)
                        weights[s, b] = w
                        total += w
                    weights[s, 8] = best
                    wstamp[s] = version
                x, u = _unit(x)
                u *= total
                for b in range(8):
                    w = weights[s, b]
                    if w > 0.0:
                        a = b
                        if u < w:
                            break
                        u -= w
            if a < 0:  # greedy, ties broken at random
                ties = 0
                for b in range(8):
                    if q[s, b] == best:
                        ties += 1
                pick = 0
                if ties > 1:
                    x, u = _unit(x)
                    pick = min(int(u * ties), ties - 1)
                for b in range(8):
                    if q[s, b] == best:
                        if pick == 0:
                            a = b
                            break
                        pick -= 1
            # --- act ---------------------------------------------------------------------------
            s2, out = env_step(next_node, outcome, queried, s, a)
            length += 1
            steps += 1
            # --- remember what was seen (the learned model) ----------------------------------
            model_next[s, a] = s2
            model_out[s, a] = out
            if track_cells:
                diagonal = DELTA_ROW[a] != 0 and DELTA_COL[a] != 0
                t = free_target(s, a, width, height)
                if out == HIT_OBSTACLE and t >= 0 and cell_known[t] == UNKNOWN:
                    if not diagonal or corner_cutting:
                        cell_known[t] = BLOCKED
                    else:
                        o1 = s + DELTA_COL[a]
                        o2 = s + DELTA_ROW[a] * width
                        if cell_known[o1] == FREE and cell_known[o2] == FREE:
                            cell_known[t] = BLOCKED
                elif out == MOVED and diagonal and not corner_cutting and s2 == t:
                    cell_known[s + DELTA_COL[a]] = FREE
                    cell_known[s + DELTA_ROW[a] * width] = FREE
                cell_known[s] = FREE
                if 0 <= s2 < cell_known.shape[0]:
                    cell_known[s2] = FREE
            # --- Q update (eq. 2) ------------------------------------------------------------
            reward = 0.0
            if out != MOVED:
                hits += 1
                reward = -hit_penalty
            if s2 == goal:
                reward += goal_reward[a]
                target = reward
            else:
                nxt = q[s2, 0]
                for b in range(1, 8):
                    if q[s2, b] > nxt:
                        nxt = q[s2, b]
                target = reward + disc[a] * nxt
            old = q[s, a]
            new_value = keep * old + alpha * target
            q[s, a] = new_value
            if use_cache and wstamp[s] == version and new_value != old:
                w = _boltzmann_weight(new_value, weights[s, 8], inv)
                if w >= 0.0:
                    weights[s, a] = w
                else:
                    wstamp[s] = -1  # far above the row's reference: rebuild on the next visit
            ret += discount * reward
            discount *= disc[a]
            if discount < DISCOUNT_FLOOR:
                discount = 0.0
            if replay:
                slot = (length - 1) % traj_state.shape[0]
                traj_state[slot] = s
                traj_action[slot] = a
            s = s2
            if s == goal:
                break
        if replay:
            # backward replay of the episode just finished (Lin 1992), over observed transitions
            # (the last ``len(traj_state)`` steps of a longer episode)
            cap = traj_state.shape[0]
            for k in range(length - 1, max(length - cap, 0) - 1, -1):
                rs = traj_state[k % cap]
                ra = traj_action[k % cap]
                s2 = model_next[rs, ra]
                reward = 0.0 if model_out[rs, ra] == MOVED else -hit_penalty
                if s2 == goal:
                    target = reward + goal_reward[ra]
                else:
                    nxt = q[s2, 0]
                    for b in range(1, 8):
                        if q[s2, b] > nxt:
                            nxt = q[s2, b]
                    target = reward + disc[ra] * nxt
                old = q[rs, ra]
                new_value = keep * old + alpha * target
                q[rs, ra] = new_value
                if use_cache and wstamp[rs] == version and new_value != old:
                    w = _boltzmann_weight(new_value, weights[rs, 8], inv)
                    if w >= 0.0:
                        weights[rs, ra] = w
                    else:
                        wstamp[rs] = -1
        if demo_passes > 0:  # the demonstrations stay in memory: replay them after each episode
            replay_transitions(
                q, wstamp, demo_trans, demo_bounds, goal, disc, goal_reward, alpha, demo_passes, 1.0
            )
        out_return[episodes] = ret
        out_length[episodes] = length
        out_hits[episodes] = hits
        episodes += 1
        _schedule_step(sched)
        if cert_kind == CERT_NONE:
            continue
        cost, disc_last, last = observed_greedy_cost(
            q, start, goal, model_next, model_out, move_cost, disc, seen, stamp
        )
        if cost < np.inf:
            if cert_kind == CERT_Q_BOUND:
                value = disc_last * goal_reward[last]
                bound = _max_q(q, start)
                if bound - value <= CERT_TOL * abs(bound):
                    status = CONVERGED
                    break
            else:
                lower = model_lower_bound(
                    start, goal, width, height, move_cost, model_next, model_out, cell_known,
                    corner_cutting, octile,
                )  # fmt: skip
                if cost <= lower + CERT_TOL * max(1.0, lower):
                    status = CONVERGED
                    break
    rng[0] = x
    return episodes, steps, status


@nb.njit(cache=True)
def random_init(q, rng, scale):
    """Fill ``q`` with uniform values in ``[0, scale)`` from the seeded generator."""
    n = q.shape[0]
    for s in range(n):
        for a in range(8):
            q[s, a] = rng_uniform(rng) * scale
