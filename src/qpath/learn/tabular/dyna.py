"""The tabular ``dyna`` kernel: act on the optimistic model's plan, learn, re-plan, prove.

An episode starts at the start with the plan of :func:`~.search.model_astar` from there (the
cheapest path in the learned model). The robot follows the plan; each move it makes is taken
through the gate and, the first time, written into the model. A move that does not do what the
plan assumed (another state, another cost) is a *surprise*: the robot re-plans from where it
is. The episode ends at a terminal state, at the step limit, or when the model has no path from
where the robot is (it got lost in a part of a one-way world; from the start this proves the
goal unreachable). After each episode the model's plan from the start is computed again: if it
uses only tried moves, its cost (a lower bound of the optimum) is the cost of a real path, which
is therefore optimal: the stop certificate. Every episode that does not certify tries at least
one untried move, so training ends.

The model's values only grow as the robot learns: a move that went where it was assumed to (or
from a terminal assumption to anywhere) costs no less than assumed, by the optimistic
condition, and a hit leaves the model (:func:`~.search.model_astar` plans over successful and
untried moves only; hits are not shortcuts, so the optimum needs none). Two speed-ups rest on
that: the searches sharpen the heuristic as they go (Adaptive A*, the caller clipping the
world's heuristic to the initial model's values first), and a re-plan after a surprise may end
on the rest of the old plan (:func:`replan`). The heuristic needs no clipping when it is
consistent on the initial model (checked by the caller in one vectorised pass; the space-time
worlds' is), so no search covers the whole world: each costs the states it touches, reached
through the index (:func:`~.search.slot_of`: the dense worlds' identity, or the hash of a
:class:`~.spacetime.SpaceTimeWorld`, whose states are made on first touch). On a space-time
world the plan from the start after an episode is not searched afresh: the last search's tree
is mended where the episode's hit removed a move and A* goes on from there
(:func:`~.search.tree_astar`); there every episode ends at its first hit (in the crashed
sink), and what the model lost with it (the hit, and at every tick what a bump into the
static map proves, :func:`~.search.observe`) is told to the tree.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ...grid import MOVED
from ..model import CONVERGED, OUT_OF_STEPS, PAUSED, RUNNING, UNREACHABLE
from .search import model_astar, observe, slot_of, start_search, take

__all__: list[str] = []

#: Slots of ``state`` (int64): an episode paused inside (1), the robot, its episode length and
#: hits, the plan's length and the robot's place on it, where the part of the plan a re-plan may
#: join starts (0: none), and the counters (surprises, plans, states the searches touched).
ACTIVE, ROBOT, LENGTH, HITS, PLAN_LEN, PLAN_POS, REPAIR = range(7)
N_SURPRISES, N_PLANS, N_TOUCHED = 7, 8, 9
STATE_SIZE = 10
#: :func:`dyna_chunk`'s status when the index of the states is full.
FULL = 5
#: Slots of ``walked`` (float64): the cost walked in the paused episode, the plan's cost.
WALKED, PLAN_COST = 0, 1


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def plan_from_start(start, terminal, degree, belief, h, rest, search, plan_state, plan_action,
                    state, walked, index):  # fmt: skip
    """The model's plan from the start (:func:`~.search.start_search`: a fresh Adaptive A* on
    dense worlds, the last search mended and continued on space-time ones), stored as the
    current plan. Returns 1 if it proves itself optimal (every move on it tried), 0 if not, -1
    if the model has no path at all, -2 if the index is full."""
    value, moves, touched = start_search(
        start, terminal, degree, belief, h, rest, search, plan_state, plan_action, index
    )
    state[N_PLANS] += 1
    state[N_TOUCHED] += touched
    state[PLAN_POS] = 0
    state[REPAIR] = 0
    if moves < 0:
        state[PLAN_LEN] = 0
        return moves
    state[PLAN_LEN] = moves
    walked[PLAN_COST] = value
    for i in range(moves):
        if not belief.tried[plan_state[i], plan_action[i]]:
            return 0
    return 1


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def replan(robot, terminal, degree, belief, h, rest, search, plan_state, plan_action,
           path_state, path_action, state, walked, index):  # fmt: skip
    """A new plan from ``robot`` (returns its number of moves, ``-1`` if the model has none,
    ``-2`` if the index is full).

    After a surprise, the rest of the old plan from ``state[REPAIR]`` on is still optimal from
    each of its states (a tail of an optimal path, its moves unchanged, and no value fell): the
    search may end on it at its exact cost to go (``rest``), and the new plan is the way there
    plus that tail. This keeps a re-plan after a bump local, like D* Lite's repairs."""
    length = state[PLAN_LEN]
    join = state[REPAIR]
    state[N_PLANS] += 1
    state[PLAN_POS] = 0
    state[REPAIR] = 0
    while True:
        if join > 0:
            total = 0.0
            rest[plan_state[length]] = 0.0
            for j in range(length - 1, join - 1, -1):
                total += belief.cost[plan_state[j], plan_action[j]]
                rest[plan_state[j]] = total
        value, moves = model_astar(
            robot, terminal, degree, belief, h, rest, search, path_state, path_action,
            True, index,
        )  # fmt: skip
        state[N_TOUCHED] += search.meta[1]
        end = path_state[moves] if moves >= 0 else -1
        tail = -1  # where the new plan joins the old one
        if join > 0:
            for j in range(join, length + 1):
                if tail < 0 and plan_state[j] == end and not terminal[end]:
                    tail = j
                rest[plan_state[j]] = np.inf
        if tail >= 0 and moves + length - tail >= plan_state.shape[0]:
            join = 0  # (a plan through a zero-cost cycle would not fit: plan afresh)
            continue
        break
    if moves < 0:
        state[PLAN_LEN] = 0
        return moves
    walked[PLAN_COST] = value
    if tail < 0:
        for i in range(moves):
            plan_state[i] = path_state[i]
            plan_action[i] = path_action[i]
        plan_state[moves] = path_state[moves]
        state[PLAN_LEN] = moves
        return moves
    if moves <= tail:  # the old tail moves to its new place, forwards or backwards
        for j in range(tail, length + 1):
            plan_state[j - tail + moves] = plan_state[j]
            if j < length:
                plan_action[j - tail + moves] = plan_action[j]
    else:
        for j in range(length, tail - 1, -1):
            plan_state[j - tail + moves] = plan_state[j]
            if j < length:
                plan_action[j - tail + moves] = plan_action[j]
    for i in range(moves):
        plan_state[i] = path_state[i]
        plan_action[i] = path_action[i]
    state[PLAN_LEN] = moves + length - tail
    return moves + length - tail


@nb.njit(cache=True)
def terminal_floor(terminal, degree, model_next, model_cost):
    """The least model cost of an action if every action of a non-terminal state is assumed to
    reach a terminal state (the graph assumption, :mod:`qpath.graphs.world`), else ``inf``.
    Then every way to a terminal costs at least that much (true costs are no less than the
    model's), so an untried action of the robot assumed at that cost is an optimal plan of
    the model: :func:`dyna_chunk` takes it without a search."""
    floor = np.inf
    for s in range(terminal.shape[0]):
        if terminal[s]:
            continue
        for a in range(degree[s]):
            if not terminal[model_next[s, a]]:
                return np.inf
            floor = min(floor, model_cost[s, a])
    return floor


@nb.njit(cache=True, inline="always")
def floor_move(s, degree, belief, floor):
    """The first untried move of ``s`` assumed at the ``floor`` (an optimal plan of the model
    under the terminal assumption), ``-1`` if it has none."""
    for a in range(degree[s]):
        if not belief.tried[s, a] and belief.cost[s, a] <= floor:
            return a
    return -1


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def seek(robot, terminal, degree, belief, floor, search, plan_state, plan_action, index):
    """Under the terminal assumption (:func:`terminal_floor`): a plan from ``robot`` over tried
    moves to the nearest state (in moves) with an untried move assumed at the ``floor``,
    ending with that move; ``-1`` if none can be reached. A breadth-first search in
    ``search``'s scratch (left for the next :func:`~.search.model_astar` to reset).

    An untried move where the robot stands is an optimal plan of the model (no way to a
    terminal costs less than the floor). One further away may not be the model's cheapest,
    but it must be tried before any proof (its assumed outcome is a terminal at the floor),
    and a walk of fewest moves to it costs fewest env steps; the proof is still the start's
    plan at the end of each episode. On road and power graphs this cuts dyna's searches by
    an order of magnitude."""
    g = search.g
    touched = search.touched
    parent = search.parent
    parent_action = search.parent_action
    for i in range(search.meta[1]):
        g[touched[i]] = np.inf
        search.pos[touched[i]] = -1
    g[robot] = 0.0
    touched[0] = robot
    count = 1
    head = 0
    found = -1
    move = -1
    while head < count:
        u = touched[head]
        head += 1
        if terminal[u]:
            continue
        move = floor_move(u, degree, belief, floor)
        if move >= 0:
            found = u
            break
        for a in range(degree[u]):
            if not belief.tried[u, a] or belief.outcome[u, a] != MOVED:
                continue
            t = slot_of(index, belief.next_state[u, a])
            if g[t] == np.inf:
                g[t] = g[u] + 1.0
                parent[t] = u
                parent_action[t] = a
                touched[count] = t
                count += 1
    search.meta[1] = count
    if found < 0:
        return -1
    moves = int(g[found]) + 1
    plan_state[moves] = slot_of(index, belief.next_state[found, move])
    plan_action[moves - 1] = move
    s = found
    for i in range(moves - 1, 0, -1):
        plan_action[i - 1] = parent_action[s]
        plan_state[i] = s
        s = parent[s]
    plan_state[0] = s
    return moves


@nb.njit(cache=True, _nrt=False)  # type: ignore[call-overload]  # (numba's own option)
def dyna_chunk(dynamics, start, terminal, degree, belief, h, rest, search, plan_state,
               plan_action, path_state, path_action, state, walked, max_episode_steps,
               step_budget, episode_budget, log, pause_steps, index, floor):  # fmt: skip
    """Run up to ``episode_budget`` episodes (or ``step_budget`` env steps); pause inside an
    episode after ``pause_steps`` steps (the state is kept in ``state`` / ``walked`` and the
    plan arrays; the next call goes on with it). The current plan must be the start's when a
    new episode begins (:func:`plan_from_start` before the first call). Returns
    ``(episodes, env_steps, status)``, status :data:`FULL` when the ``index`` (the slots of
    the states, :func:`~.search.slot_of`; ``start`` is a slot) ran out of room: the caller
    goes on with a larger one (the episode it filled up in is cut off). The searches sharpen
    ``h`` (see the module)."""
    tried = belief.tried
    b_next = belief.next_state
    b_cost = belief.cost
    b_out = belief.outcome
    steps = 0
    episodes = 0
    status = RUNNING
    while episodes < episode_budget:
        if state[ACTIVE] == 1:
            state[ACTIVE] = 0
            robot = state[ROBOT]
            length = state[LENGTH]
            hits = state[HITS]
            cost_walked = walked[WALKED]
        else:
            if steps >= step_budget:
                status = OUT_OF_STEPS
                break
            robot = start
            length = 0
            hits = 0
            cost_walked = 0.0
        while not terminal[robot] and length < max_episode_steps and steps < step_budget:
            if steps >= pause_steps:
                state[ACTIVE] = 1
                state[ROBOT] = robot
                state[LENGTH] = length
                state[HITS] = hits
                walked[WALKED] = cost_walked
                return episodes, steps, PAUSED
            pos = state[PLAN_POS]
            if pos >= state[PLAN_LEN] and floor < np.inf:  # the terminal assumption
                a = floor_move(robot, degree, belief, floor)
                if a >= 0:  # an untried move here: no search
                    plan_state[0] = robot
                    plan_state[1] = slot_of(index, b_next[robot, a])
                    plan_action[0] = a
                    moves = 1
                else:
                    moves = seek(robot, terminal, degree, belief, floor, search, plan_state,
                                 plan_action, index)  # fmt: skip
                    state[N_PLANS] += 1
                    state[N_TOUCHED] += search.meta[1]
                if moves > 0:
                    state[PLAN_LEN] = moves
                    state[PLAN_POS] = 0
                    state[REPAIR] = 0
                    pos = 0
            if pos >= state[PLAN_LEN]:  # no plan from here: plan
                moves = replan(robot, terminal, degree, belief, h, rest, search, plan_state,
                               plan_action, path_state, path_action, state, walked,
                               index)  # fmt: skip
                pos = 0
                if moves == -2:
                    return episodes, steps, FULL
                if moves < 0:
                    if robot == start:
                        status = UNREACHABLE
                    break  # (elsewhere the robot is lost: the episode is over)
            a = plan_action[pos]
            expect = plan_state[pos + 1]
            expect_cost = b_cost[robot, a]
            s2, c, out = take(dynamics, index, robot, a)
            if not tried[robot, a]:
                tried[robot, a] = True
                b_next[robot, a] = s2
                b_cost[robot, a] = c
                b_out[robot, a] = out
                observe(index, robot, a, out)
            steps += 1
            length += 1
            cost_walked += c
            if out != MOVED:
                hits += 1
            s2 = slot_of(index, s2)
            if s2 < 0:
                return episodes, steps, FULL
            if s2 == expect and c == expect_cost:
                state[PLAN_POS] = pos + 1
            else:  # a surprise: re-plan from where the robot is, joining the plan's rest
                state[REPAIR] = pos + 1
                state[PLAN_POS] = state[PLAN_LEN]
                state[N_SURPRISES] += 1
            robot = s2
        log.returns[episodes] = -cost_walked
        log.lengths[episodes] = length
        log.hits[episodes] = hits
        episodes += 1
        if status == UNREACHABLE:
            break
        proof = plan_from_start(start, terminal, degree, belief, h, rest, search, plan_state,
                                plan_action, state, walked, index)  # fmt: skip
        if proof == -2:
            return episodes, steps, FULL
        if proof < 0:
            status = UNREACHABLE
            break
        if proof == 1:
            status = CONVERGED
            break
        if steps >= step_budget:
            status = OUT_OF_STEPS
            break
    return episodes, steps, status
