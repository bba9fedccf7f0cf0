"""Learning among modeled obstacles: the space-time world as a
:class:`~qpath.learn.tabular.TabularWorld`, and :func:`learn_arrival` (``qpath dynamic solve``).

A state is ``(cell, tick)`` for ticks ``0 .. horizon`` (state number ``tick * cells + node``)
plus one *crashed* sink; the 9 actions are the 8 moves and the wait. The learner knows the
map's size, the start, the goal and the horizon, never the blocked cells nor the obstacles: it
learns from the transitions it tries.

* True dynamics: a legal move (or a wait) into a cell no obstacle holds at the next tick, and no
  swap with an obstacle, goes to ``(cell', tick + 1)``. A collision (shared cell or swap, outcome
  :data:`~qpath.learn.tabular.spacetime.COLLISION`) and a move into a static block or off the map
  (the static map's outcome codes, as on static maps) are hits: they go to the crashed sink (no
  actions, not terminal: the episode ends there), at the cost of the move, so a hit is never a
  shortcut.
* Cost: ``1 + eps * octile(move)`` per tick (a wait costs 1), ``eps`` a power of two about
  ``1 / (4 * sqrt(2) * (horizon + 1))`` and the diagonal's ``sqrt(2)`` a close dyadic fraction
  (:func:`step_costs`), so the cheapest path is the earliest arrival and,
  among those, the least octile cost (the referee's order: the octile part of any path stays
  below 1/4), and the costs of paths add up exactly in float64: two paths of the same moves in
  any order cost the same to the bit, which the learner's mended search needs to recognise an
  equally cheap way to a state.
* The optimistic assumption (kind ``"space-time"``): an untried move leads to the geometric
  neighbour at the next tick (off the map: the same cell) at its true cost, collision-free; the
  heuristic is the obstacle-free Chebyshev distance in ticks plus ``eps`` times the octile
  distance.
* States ``(goal, tick)`` are terminal; states at the horizon have no actions.

:func:`learn_arrival` deepens the horizon: it learns with ``horizon = max(8, 2 * chebyshev(start,
goal))`` and doubles it up to the scenario's while the learner proves no arrival (each proof is
the stop rule's), so the learned arrival is the optimum over the scenario's horizon.

>>> from qpath.grid import Grid
>>> from qpath.dynamic.scenario import DynamicScenario, PathObstacle
>>> crossing = PathObstacle(cells=((0, 1), (1, 1), (2, 1)), end="stop")
>>> scenario = DynamicScenario(Grid.from_rows(["#.#", "S.G", "#.#"]), (crossing,))
>>> learned = learn_arrival(scenario)
>>> learned.arrival, learned.path, learned.result.converged
(3, [(1, 0), (1, 0), (1, 1), (1, 2)], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NoPathError
from ..grid import HIT_OBSTACLE, MOVE_DELTAS, MOVED, Cell, Grid, move_costs
from ..learn.tabular import TabularResult, TabularWorld, train_tabular
from ..learn.tabular.spacetime import COLLISION, SpaceTimeWorld
from .referee import occupancy
from .scenario import DynamicScenario

__all__ = [
    "ACTIONS",
    "LearnedArrival",
    "learn_arrival",
    "space_time_grid",
    "space_time_world",
    "step_costs",
    "tick_cost",
]

#: The 8 moves and the wait (last).
ACTIONS = 9
_WAIT_DELTA = np.zeros((1, 2), dtype=np.int64)
_DELTAS = np.concatenate([MOVE_DELTAS, _WAIT_DELTA])
_OCTILE = np.append(move_costs("octile"), 0.0)


#: Bytes a state of the dense world costs with a learner's tables (its five ``S x 9`` arrays,
#: the learner's model, Q-table and query marks).
BYTES_PER_STATE = 550
#: The largest dense world :func:`learn_arrival` builds.
DENSE_LIMIT_BYTES = 4 * 10**9


def _octile_units(horizon: int) -> tuple[int, int, int]:
    """``(straight, diagonal, bits)``: a move's octile part in units of ``2 ** -bits``, the
    diagonal's ``round(sqrt(2) * straight)`` with ``straight`` a power of two as large as
    exactness allows (at most ``2 ** 30``): every path's cost within the horizon is a multiple of
    ``2 ** -bits`` below ``2 ** (53 - bits)``, exact in float64, and its octile part stays at
    most 1/4."""
    ticks_bits = (horizon + 1).bit_length()
    straight = 1 << max(4, min(30, 48 - 2 * ticks_bits))
    diagonal = round(math.sqrt(2.0) * straight)
    bits = math.ceil(math.log2(4 * diagonal * (horizon + 1)))
    return straight, diagonal, bits


def tick_cost(horizon: int) -> float:
    """``eps`` of the cost ``1 + eps * octile(move)`` in a world of that horizon: a power of two
    about ``1 / (4 * sqrt(2) * (horizon + 1))``, with ``sqrt(2)`` in the diagonal's cost a
    close dyadic fraction (:func:`step_costs`)."""
    straight, _, bits = _octile_units(horizon)
    return straight * 2.0**-bits


def step_costs(horizon: int) -> np.ndarray:
    """The cost of each of the 9 actions (the wait last) in a world of that horizon:
    ``1 + eps * octile(move)`` (``eps`` from :func:`tick_cost`), where a diagonal's ``sqrt(2)``
    is a dyadic fraction ``k / 2 ** m`` as close as exactness allows (within ``2 ** -31`` up to
    255 ticks, ``2 ** -23`` at 4 096), so that the costs of paths add up exactly and equal costs
    compare equal (the mended search relies on it). Two paths whose octile costs differ by
    less than ``d * 2 ** -(m + 1)`` (``d``: how many more diagonals one has) could be ordered
    the other way; the learned cost's check against the referee's (``same_cost``) would show it.

    >>> costs = step_costs(100)
    >>> float(costs[8]), bool(abs((costs[1] - 1) / (costs[0] - 1) - 2**0.5) < 1e-9)
    (1.0, True)
    """
    straight, diagonal, bits = _octile_units(horizon)
    units = np.where(_OCTILE > 1.0, diagonal, straight)
    units[8] = 0
    return 1.0 + units * 2.0**-bits


def space_time_world(scenario: DynamicScenario, horizon: int) -> TabularWorld:
    """The space-time world of ``scenario`` up to ``horizon`` ticks (see the module docstring);
    its obstacles must be modeled. Dense arrays of ``cells * (horizon + 1) + 1`` states x 9."""
    _check_modeled(scenario)
    grid = scenario.grid
    cells, width = grid.cells, grid.width
    ticks = horizon + 1
    states = cells * ticks + 1
    sink = states - 1
    geometric, legal, static_out = _moves(grid)
    # obstacles: occupied[t, node], and swaps: swap[t, node, action] (an obstacle makes the
    # opposite move between t and t + 1)
    obstacle_nodes = scenario.nodes(ticks)
    occupied = np.zeros((ticks, cells), dtype=bool)
    t_index = np.broadcast_to(np.arange(ticks)[:, None], obstacle_nodes.shape)
    occupied[t_index.ravel(), obstacle_nodes.ravel()] = True
    swap = np.zeros((ticks, cells, ACTIONS), dtype=bool)
    a, b = obstacle_nodes[:-1], obstacle_nodes[1:]
    moving = a != b
    if moving.any():
        t_move = t_index[:-1][moving]
        frm, to = a[moving], b[moving]  # obstacle frm -> to; the robot to -> frm is a swap
        dr, dc = frm // width - to // width, frm % width - to % width
        action = _action_of(dr, dc)
        swap[t_move, to, action] = True
    # the true dynamics of every (tick, cell, action); tick = horizon: no actions
    later = np.arange(1, ticks)
    nxt_cell = np.broadcast_to(geometric, (horizon, cells, ACTIONS))
    crash = ~legal[None] | occupied[later][:, geometric] | swap[:-1]
    next_state = np.where(crash, sink, later[:, None, None] * cells + nxt_cell)
    outcome = np.where(legal[None], np.where(crash, COLLISION, MOVED), static_out[None]).astype(
        np.int8
    )
    cost = np.broadcast_to(step_costs(horizon), (states, ACTIONS)).copy()
    model_next = np.full((states, ACTIONS), sink, dtype=np.int64)
    model_next[: horizon * cells] = (later[:, None, None] * cells + nxt_cell).reshape(-1, ACTIONS)
    true_next = np.full((states, ACTIONS), sink, dtype=np.int64)
    true_next[: horizon * cells] = next_state.reshape(-1, ACTIONS)
    true_outcome = np.full((states, ACTIONS), COLLISION, dtype=np.int8)
    true_outcome[: horizon * cells] = outcome.reshape(-1, ACTIONS)
    degree = np.full(states, ACTIONS, dtype=np.int64)
    degree[horizon * cells :] = 0
    goal = grid.node(scenario.goal)
    terminal = np.zeros(states, dtype=bool)
    terminal[goal:sink:cells] = True
    heuristic = np.zeros(states)
    heuristic[:sink] = np.tile(_cell_heuristic(scenario, horizon), ticks)
    return TabularWorld(
        start=grid.node(scenario.start),
        terminal=terminal,
        degree=degree,
        model_next=model_next,
        model_cost=cost,
        next_state=true_next,
        cost=cost.copy(),
        outcome=true_outcome,
        heuristic=heuristic,
        kind="space-time",
    )


def _moves(grid: Grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The geometric neighbour of every (cell, action) (off the map: the cell), whether the true
    move is legal on the static map, and its static outcome code."""
    nodes = np.arange(grid.cells)
    rows, cols = np.divmod(nodes, grid.width)
    r2 = rows[:, None] + _DELTAS[None, :, 0]
    c2 = cols[:, None] + _DELTAS[None, :, 1]
    inside = (r2 >= 0) & (r2 < grid.height) & (c2 >= 0) & (c2 < grid.width)
    geometric = np.where(inside, r2 * grid.width + c2, nodes[:, None])
    trans = grid.transitions()
    legal = np.concatenate([trans.outcome == MOVED, ~grid.blocked.reshape(-1, 1)], axis=1)
    on_block = np.where(grid.blocked.reshape(-1, 1), HIT_OBSTACLE, MOVED).astype(np.int8)
    return geometric, legal, np.concatenate([trans.outcome, on_block], axis=1)


def _cell_heuristic(scenario: DynamicScenario, horizon: int) -> np.ndarray:
    """By node: the obstacle-free Chebyshev ticks to the goal plus ``eps`` times the octile
    distance, its ``sqrt(2)`` that of :func:`step_costs` (exact: each path's cost is at least
    the heuristic's, to the bit)."""
    grid, (row, col) = scenario.grid, scenario.goal
    straight, diagonal, bits = _octile_units(horizon)
    rows, cols = np.divmod(np.arange(grid.cells, dtype=np.int64), grid.width)
    dr, dc = np.abs(rows - row), np.abs(cols - col)
    far, near = np.maximum(dr, dc), np.minimum(dr, dc)
    return far + ((far - near) * straight + near * diagonal) * 2.0**-bits


def space_time_grid(scenario: DynamicScenario, horizon: int) -> SpaceTimeWorld:
    """The same world as :func:`space_time_world` (states, costs, dynamics, assumption and
    heuristic), as a :class:`~qpath.learn.tabular.spacetime.SpaceTimeWorld`: compact arrays
    (the grid's moves, the obstacles' cells and moves as sorted keys) whose states ``dyna``
    makes on first touch, for maps whose dense world would not fit."""
    _check_modeled(scenario)
    grid = scenario.grid
    geometric, legal, static_out = _moves(grid)
    occ = occupancy(grid, scenario.nodes(horizon + 1))
    return SpaceTimeWorld(
        start=grid.node(scenario.start),
        goal=grid.node(scenario.goal),
        horizon=horizon,
        geometric=np.ascontiguousarray(geometric, dtype=np.int64),
        legal=np.ascontiguousarray(legal),
        static_outcome=np.ascontiguousarray(static_out, dtype=np.int8),
        step_cost=step_costs(horizon),
        cell_heuristic=_cell_heuristic(scenario, horizon),
        forbidden_cells=occ.cells,
        forbidden_moves=occ.moves,
        key_ticks=occ.ticks,
        width=grid.width,
    )


def _action_of(dr: np.ndarray, dc: np.ndarray) -> np.ndarray:
    """The action number of each move ``(dr, dc)`` (all of them moves to a neighbour)."""
    table = np.full((3, 3), -1, dtype=np.int64)
    for m, (r, c) in enumerate(_DELTAS.tolist()):
        table[r + 1, c + 1] = m
    return table[dr + 1, dc + 1]


def _check_modeled(scenario: DynamicScenario) -> None:
    for i, ob in enumerate(scenario.obstacles):
        if not ob.modeled:
            raise InputError(
                f"obstacle {i} ({ob.kind}) is not modeled: learning in space-time needs every "
                "obstacle modeled (use 'qpath dynamic eval' for non-modeled ones)"
            )


@dataclass(frozen=True)
class LearnedArrival:
    """What :func:`learn_arrival` learned: the path (a cell per tick), its octile cost, the
    horizon of the last world and the learner's result on it (``episodes`` and ``env_steps``
    summed over the deepening)."""

    path: list[Cell]
    cost: float
    horizon: int
    episodes: int
    env_steps: int
    train_seconds: float
    result: TabularResult

    @property
    def arrival(self) -> int:
        return len(self.path) - 1


def learn_arrival(
    scenario: DynamicScenario,
    *,
    learner: str = "dyna",
    seed: int = 0,
    dense: bool | None = None,
    **settings: object,
) -> LearnedArrival:
    """Learn the earliest arrival among the scenario's modeled obstacles (deepening the
    horizon, see the module docstring); :class:`NoPathError` when the learner proves none by
    the scenario's horizon. ``dense`` picks the world: the dense :func:`space_time_world`
    or the made-on-first-touch :func:`space_time_grid` (default: the latter for ``dyna``,
    the dense one for the Q learners, which need whole tables)."""
    _check_modeled(scenario)
    assert scenario.horizon is not None
    grid = scenario.grid
    distance = max(abs(a - b) for a, b in zip(scenario.start, scenario.goal, strict=True))
    horizon = min(max(8, 2 * distance), scenario.horizon)
    episodes = steps = 0
    seconds = 0.0
    while True:
        use_dense = learner != "dyna" if dense is None else dense
        if use_dense:
            _check_dense_fits(grid.cells * (horizon + 1) + 1, learner)
            world: TabularWorld | SpaceTimeWorld = space_time_world(scenario, horizon)
        else:
            world = space_time_grid(scenario, horizon)
        result = train_tabular(world, learner=learner, seed=seed, **settings)
        episodes += result.episodes
        steps += result.env_steps
        seconds += result.train_seconds
        if result.reached_goal or result.stop_reason != "unreachable":
            break
        if horizon >= scenario.horizon:
            raise NoPathError(
                f"the learner proved no collision-free path from {scenario.start} to "
                f"{scenario.goal} within the horizon of {scenario.horizon} ticks"
            )
        horizon = min(2 * horizon, scenario.horizon)
    path = [_cell(grid, int(s)) for s in result.path]
    cost = float(_OCTILE[result.actions].sum())  # the octile part of the learned cost
    return LearnedArrival(path, cost, horizon, episodes, steps, seconds, result)


def _check_dense_fits(states: int, learner: str) -> None:
    """Refuse a dense world above :data:`DENSE_LIMIT_BYTES`, naming its size."""
    size = states * BYTES_PER_STATE
    if size > DENSE_LIMIT_BYTES:
        hint = (
            "use --learner dyna, which makes states on first touch"
            if learner != "dyna"
            else "learn without dense=True"
        )
        raise InputError(
            f"learner {learner!r} needs the dense space-time world here: {states:,} states, "
            f"about {size / 1e9:.0f} GB; {hint}"
        )


def _cell(grid: Grid, state: int) -> Cell:
    return grid.cell(state % grid.cells)
