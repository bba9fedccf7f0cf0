"""Numba kernels of the robot: the environment's dynamics and sensors, and the run-time policy.

These are the only per-step code paths of training and evaluation (no Python per env step). They
mirror, in arrays, the reference implementations that the tests compare them with:
:mod:`qpath.robot.actions` (action table, bearing), :mod:`qpath.robot.variants` (state numbers),
:class:`qpath.robot.env.RobotNav` (the Gymnasium env) and :mod:`qpath.robot.policy` (the integer
run-time policy, bit for bit the C code of :mod:`qpath.robot.export`).

The split honours the learner's honesty rule: the *environment* functions (``env_*``) read the
map; the *learner* (in :mod:`qpath.robot.train`) only sees the state numbers, actions, rewards
and hit flags they return.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..grid import HIT_OBSTACLE, HIT_WALL, MOVE_DELTAS, MOVED
from .actions import ACTION_DRIVE, ACTION_TURN

__all__: list[str] = []

_DR = np.ascontiguousarray(MOVE_DELTAS[:, 0])
_DC = np.ascontiguousarray(MOVE_DELTAS[:, 1])
_TURN = np.ascontiguousarray(ACTION_TURN)
_DRIVE = np.ascontiguousarray(ACTION_DRIVE)
_SQRT2 = math.sqrt(2.0)

#: Run-time modes (stored in the table file).
MODE_GREEDY, MODE_EPSILON, MODE_BOLTZMANN = 0, 1, 2

#: Reward parameters, in this order, in the ``rewards`` array of the kernels.
REWARD_GOAL, REWARD_WALL, REWARD_OBSTACLE, REWARD_PROGRESS, REWARD_STEP = range(5)


# --- environment: dynamics and sensors ----------------------------------------------------------
@nb.njit(cache=True, inline="always")
def env_move(blocked, row, col, direction, corner_cutting):
    """``(row, col, outcome)`` after trying move ``direction`` from ``(row, col)``."""
    height, width = blocked.shape
    dr, dc = _DR[direction], _DC[direction]
    r2, c2 = row + dr, col + dc
    if r2 < 0 or r2 >= height or c2 < 0 or c2 >= width:
        return row, col, HIT_WALL
    if blocked[r2, c2]:
        return row, col, HIT_OBSTACLE
    if dr != 0 and dc != 0 and not corner_cutting and (blocked[row, c2] or blocked[r2, col]):
        return row, col, HIT_OBSTACLE
    return r2, c2, MOVED


@nb.njit(cache=True, inline="always")
def env_action(blocked, row, col, heading, action, corner_cutting):
    """Apply robot action ``action``: ``(row, col, heading, outcome, direction)``."""
    new_heading = (heading + _TURN[action]) % 8
    direction = new_heading if _DRIVE[action] > 0 else (new_heading + 4) % 8
    r2, c2, outcome = env_move(blocked, row, col, direction, corner_cutting)
    return r2, c2, new_heading, outcome, direction


@nb.njit(cache=True, inline="always")
def env_frame(row, col, goal_row, goal_col, heading):
    """Goal vector in the robot frame: ``(ahead, right)``, integers (unnormalised)."""
    vx = goal_col - col
    vy = row - goal_row
    ux = _DC[heading]
    uy = -_DR[heading]
    return vx * ux + vy * uy, vx * uy - vy * ux


@nb.njit(cache=True, inline="always")
def env_bearing4(ahead, right):
    if ahead > 0 and abs(right) <= ahead:
        return 0
    if ahead < 0 and abs(right) <= -ahead:
        return 2
    if ahead == 0 and right == 0:
        return 0
    return 1 if right > 0 else 3


@nb.njit(cache=True, inline="always")
def env_bearing8(ahead, right):
    a = abs(ahead)
    b = abs(right)
    if (a + b) * (a + b) < 2 * a * a:
        return 0 if ahead > 0 else 4
    if (a + b) * (a + b) < 2 * b * b:
        return 2 if right > 0 else 6
    if ahead > 0:
        return 1 if right > 0 else 7
    if ahead < 0:
        return 3 if right > 0 else 5
    return 0


@nb.njit(cache=True)
def env_observe(blocked, row, col, heading, goal_row, goal_col, last_outcome, codes, sizes, corner):
    """State number of the robot's sensor readings (see :mod:`qpath.robot.variants`)."""
    ahead, right = env_frame(row, col, goal_row, goal_col, heading)
    state = 0
    for i in range(codes.size):
        code = codes[i]
        if code == 0:
            value = heading
        elif code == 1:
            value = env_bearing4(ahead, right)
        elif code == 2:
            value = 1 if last_outcome == HIT_WALL else 0
        elif code == 3:
            value = 1 if last_outcome == HIT_OBSTACLE else 0
        elif code == 4:
            value = env_bearing8(ahead, right)
        else:
            direction = (heading + code - 8) % 8
            _, _, outcome = env_move(blocked, row, col, direction, corner)
            value = 0 if outcome == MOVED else 1
        state = state * sizes[i] + value
    return state


@nb.njit(cache=True, inline="always")
def octile(row, col, goal_row, goal_col):
    dr = abs(row - goal_row)
    dc = abs(col - goal_col)
    lo = min(dr, dc)
    hi = max(dr, dc)
    return (hi - lo) + _SQRT2 * lo


@nb.njit(cache=True, inline="always")
def env_reward(outcome, d_before, d_after, cost, at_goal, rewards):
    """Reward of one action (the paper's: up for a collision-free move nearer the goal)."""
    if outcome == HIT_WALL:
        return rewards[REWARD_WALL]
    if outcome == HIT_OBSTACLE:
        return rewards[REWARD_OBSTACLE]
    value = rewards[REWARD_PROGRESS] * (d_before - d_after) + rewards[REWARD_STEP] * cost
    if at_goal:
        value += rewards[REWARD_GOAL]
    return value


# --- run-time policy: integer arithmetic, bit for bit the C code ---------------------------------
@nb.njit(cache=True, inline="always")
def rng_next(x):
    """One step of the 16-bit xorshift (7, 9, 8) generator: period 65535 over nonzero states."""
    x ^= (x << 7) & 0xFFFF
    x ^= x >> 9
    x ^= (x << 8) & 0xFFFF
    return x


@nb.njit(cache=True)
def policy_greedy(row):
    """The first action with ``row``'s highest value (at run time and in training alike)."""
    best = 0
    for a in range(1, row.size):
        if row[a] > row[best]:
            best = a
    return best


@nb.njit(cache=True)
def policy_decide(row, mode, param, lut, rng):
    """``(action, rng)``: the run-time decision for one table row (see qpath.robot.policy)."""
    n = row.size
    if mode == MODE_GREEDY:
        return policy_greedy(row), rng
    rng = rng_next(rng)
    if mode == MODE_EPSILON:
        if (rng >> 8) < param:
            return ((rng & 0xFF) * n) >> 8, rng
        return policy_greedy(row), rng
    best = row[policy_greedy(row)]
    total = 0
    for a in range(n):
        d = best - row[a]
        if d < lut.size:
            total += lut[d]
    threshold = (rng * total) >> 16
    acc = 0
    for a in range(n):
        d = best - row[a]
        if d < lut.size:
            acc += lut[d]
        if threshold < acc:
            return a, rng
    return n - 1, rng  # unreachable: threshold < total


@nb.njit(cache=True, inline="always")
def _trace_row(trace, i, row, col, heading, action):
    """Row ``i`` of a :func:`run_table` trace: ``row, col, heading, action``."""
    trace[i, 0] = row
    trace[i, 1] = col
    trace[i, 2] = heading
    trace[i, 3] = action


@nb.njit(cache=True)
def run_table(
    blocked, start_row, start_col, goal_row, goal_col, heading, table, codes, sizes,
    mode, param, lut, rng, max_steps, corner, trace,
):  # fmt: skip
    """Drive the robot with the integer run-time policy until the goal or ``max_steps``.

    Returns ``(reached, steps, length, wall_hits, obstacle_hits, rng)``; ``length`` is the octile
    length travelled. When ``trace`` has room (shape ``(max_steps + 1, 4)``) it receives
    ``row, col, heading, action`` per step (action -1 on the last row).
    """
    row, col = start_row, start_col
    last = MOVED
    length = 0.0
    walls = 0
    obstacles = 0
    record = trace.shape[0] > max_steps
    for step in range(max_steps):
        if row == goal_row and col == goal_col:
            if record:
                _trace_row(trace, step, row, col, heading, -1)
            return True, step, length, walls, obstacles, rng
        state = env_observe(
            blocked, row, col, heading, goal_row, goal_col, last, codes, sizes, corner
        )
        action, rng = policy_decide(table[state], mode, param, lut, rng)
        if record:
            _trace_row(trace, step, row, col, heading, action)
        row2, col2, heading, last, direction = env_action(
            blocked, row, col, heading, action, corner
        )
        if last == MOVED:
            length += _SQRT2 if direction % 2 == 1 else 1.0
        elif last == HIT_WALL:
            walls += 1
        else:
            obstacles += 1
        row, col = row2, col2
    reached = row == goal_row and col == goal_col
    if record:
        _trace_row(trace, max_steps, row, col, heading, -1)
    return reached, max_steps, length, walls, obstacles, rng


@nb.njit(cache=True)
def run_many(
    blocked_stack, starts, goals, headings, table, codes, sizes, mode, param, lut, seeds,
    max_steps, corner,
):  # fmt: skip
    """:func:`run_table` on a stack of same-size maps; per-run results as arrays."""
    n = blocked_stack.shape[0]
    reached = np.zeros(n, dtype=np.bool_)
    steps = np.zeros(n, dtype=np.int64)
    length = np.zeros(n)
    walls = np.zeros(n, dtype=np.int64)
    obstacles = np.zeros(n, dtype=np.int64)
    no_trace = np.zeros((0, 4), dtype=np.int64)
    for i in range(n):
        ok, k, ln, w, o, _ = run_table(
            blocked_stack[i], starts[i, 0], starts[i, 1], goals[i, 0], goals[i, 1], headings[i],
            table, codes, sizes, mode, param, lut, seeds[i], max_steps[i], corner, no_trace,
        )  # fmt: skip
        reached[i] = ok
        steps[i] = k
        length[i] = ln
        walls[i] = w
        obstacles[i] = o
    return reached, steps, length, walls, obstacles
