"""Gymnasium environment ``qpath/RobotNav-v0``: the paper's robot with its egocentric state.

``import qpath`` registers it by entry point; with no arguments it is the paper's 8x8 example,
``map=`` takes a map file, ASCII rows or a :class:`~qpath.grid.Grid`.

>>> import gymnasium, qpath
>>> env = gymnasium.make("qpath/RobotNav-v0", map=Grid.empty(5, 5, start=(4, 0), goal=(0, 4)))
>>> state, info = env.reset(seed=0)
>>> info["heading"], info["bearing"], state
(0, 0, 0)
>>> state, reward, terminated, truncated, info = env.step(3)  # AHEAD_RIGHT: turn to NE, move
>>> info["cell"], info["heading"], terminated
((3, 1), 1, False)
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from ..errors import CellError, InputError
from ..grid import HIT_OBSTACLE, HIT_WALL, MOVE_DELTAS, MOVED, Cell, Grid
from ..maps import MapSource, env_grid
from .actions import N_ACTIONS, N_HEADINGS, Action, apply_action, bearing4
from .variants import RELATIVE_DIRECTIONS, Variant, bearing8, get_variant

__all__ = ["ROBOT_ENV_ID", "RobotNav", "observe", "register"]

#: The id under which :class:`RobotNav` is registered with Gymnasium.
ROBOT_ENV_ID = "qpath/RobotNav-v0"


def register() -> None:
    """Register ``qpath/RobotNav-v0`` with Gymnasium; calling it again does nothing.

    ``import qpath`` already registers it by entry point, without importing this module; this
    is the same registration (:mod:`qpath._envs`).
    """
    from .._envs import register_envs as register_all

    register_all()


def _octile(cell: Cell, goal: Cell) -> float:
    dr, dc = abs(cell[0] - goal[0]), abs(cell[1] - goal[1])
    return (max(dr, dc) - min(dr, dc)) + math.sqrt(2.0) * min(dr, dc)


def readings(
    grid: Grid,
    cell: Cell,
    heading: int,
    goal: Cell,
    last_outcome: int = MOVED,
    *,
    corner_cutting: bool = False,
) -> dict[str, int]:
    """Every sensor reading of the robot (all features of :mod:`qpath.robot.variants`)."""
    vx, vy = goal[1] - cell[1], cell[0] - goal[0]
    ux, uy = int(MOVE_DELTAS[heading][1]), -int(MOVE_DELTAS[heading][0])
    ahead, right = vx * ux + vy * uy, vx * uy - vy * ux
    values = {
        "heading": int(heading),
        "bearing": bearing4(cell, goal, heading),
        "hit_wall": int(last_outcome == HIT_WALL),
        "hit_obstacle": int(last_outcome == HIT_OBSTACLE),
        "bearing8": bearing8(ahead, right),
    }
    for k, name in enumerate(RELATIVE_DIRECTIONS):
        _, outcome = grid.move(cell, (heading + k) % N_HEADINGS, corner_cutting=corner_cutting)
        values[f"blocked_{name}"] = int(outcome != MOVED)
    return values


def observe(
    variant: Variant | str,
    grid: Grid,
    cell: Cell,
    heading: int,
    goal: Cell,
    last_outcome: int = MOVED,
    *,
    corner_cutting: bool = False,
) -> int:
    """The state number of the robot's readings in ``variant``."""
    values = readings(grid, cell, heading, goal, last_outcome, corner_cutting=corner_cutting)
    return _encode(get_variant(variant), values)


def _encode(variant: Variant, values: dict[str, int]) -> int:
    """The state number of ``values`` (all readings) in ``variant``."""
    return variant.encode(**{name: values[name] for name in variant.feature_names})


class RobotNav(gymnasium.Env):
    """The paper's robot: an egocentric state of a few sensor readings and 6 actions.

    ## Description
    The map is a :class:`~qpath.grid.Grid` with a start and a goal. The robot has a cell and a
    heading (one of the 8 moves, N..NW). It does not observe its cell: only its heading, the goal's
    bearing relative to the heading and whether its last action hit the wall or an obstacle (the
    paper's 8 x 4 x 2 x 2 = 128 states), or the readings of another state variant. The same table
    therefore works on every map, including maps it has never seen.

    ## Action Space
    ``Discrete(6)``, :class:`~qpath.robot.actions.Action` (the one table shared by the C code
    and the web page): 0 AHEAD, 1 BACK, 2 AHEAD_LEFT, 3 AHEAD_RIGHT, 4 BACK_LEFT, 5 BACK_RIGHT.
    A turning action first turns 45 degrees in place (left = counter-clockwise), then moves one
    cell along (ahead) or against (back) the new heading. On a wall or obstacle hit the robot
    keeps its cell and the new heading.

    ## Observation Space
    ``Discrete(variant.n_states)``: the state number of :mod:`qpath.robot.variants`; for
    ``paper`` ``((heading * 4 + bearing) * 2 + hit_wall) * 2 + hit_obstacle``.

    ## Starting State
    The grid's start cell, heading ``0`` (north). ``reset(options={"heading": h})`` sets the
    heading (``"random"``: drawn with the env's ``np_random``) and ``options={"start": cell}`` the
    start cell (``"random"``: a free cell other than the goal).

    ## Rewards
    As in the paper: the reward goes up when the robot moves without a collision and the nearer
    it gets to the goal, it is negative for a wall or an obstacle hit, and reaching the goal adds
    a goal reward. A move from distance ``d0`` to ``d1`` (octile distance to the goal, ignoring
    obstacles) of length ``c`` (1 or sqrt 2) is rewarded ``progress * (d0 - d1) + step * c``,
    plus ``goal`` on reaching it; a hit gets ``wall`` or ``obstacle``. Defaults: ``goal=5``,
    ``progress=1``, ``step=-0.2``, ``wall=-1``, ``obstacle=-1``
    (:class:`qpath.robot.train.TrainConfig`).

    ## Episode End
    - Termination: the robot reaches the goal.
    - Truncation: after ``max_episode_steps`` steps (default ``20 * (rows + cols)``, the limit
      of ``qpath robot eval``).

    ## Information
    ``reset`` and ``step`` return ``{"cell", "heading", "bearing", "hit_wall", "hit_obstacle"}``,
    ``step`` also ``"length"`` (cells travelled by this action: 0, 1 or sqrt 2).

    ## Arguments
    - ``map``: the map, which must have a start and a goal: a map file path (``str`` or path,
      read with :func:`qpath.maps.read_map`), a list of ASCII row strings or a
      :class:`~qpath.grid.Grid`. Default: the paper's 8x8 example (start (6, 2), goal (0, 6)).
    - ``grid``: the map as a :class:`~qpath.grid.Grid` (the older keyword; not with ``map``).
    - ``variant``: the state variant, ``"paper"`` (default) or ``"sensors"``.
    - ``corner_cutting``: allow a diagonal move past a blocked orthogonal neighbour.
    - ``rewards``: a dict overriding some of the defaults above.
    - ``max_episode_steps``: see Episode End.
    - ``render_mode``: ``None`` or ``"ansi"`` (the map with the robot as an arrow, or ``R`` on a
      diagonal heading).

    ```python
    import gymnasium, qpath
    env = gymnasium.make("qpath/RobotNav-v0")  # the paper's 8x8 example
    env = gymnasium.make("qpath/RobotNav-v0", map="examples/paper-10x10.txt", variant="sensors")
    ```

    ## Version History
    - v0: initial version (``map=`` and the default 8x8 map were added without changing the
      dynamics).
    """

    # gymnasium.Env declares metadata an instance attribute, hence no ClassVar
    metadata: dict[str, Any] = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
        map: MapSource | None = None,
        *,
        grid: Grid | None = None,
        variant: str | Variant = "paper",
        corner_cutting: bool = False,
        rewards: dict[str, float] | None = None,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        from .train import TrainConfig

        grid = env_grid(map, grid)
        if grid.start is None or grid.goal is None:
            raise InputError("the map needs a start (S) and a goal (G)")
        if grid.start == grid.goal:
            raise InputError(f"start and goal are the same cell {grid.start}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unknown render_mode {render_mode!r}; choose 'ansi' or None")
        defaults = TrainConfig()
        self.rewards = {
            "goal": defaults.reward_goal,
            "wall": defaults.reward_wall,
            "obstacle": defaults.reward_obstacle,
            "progress": defaults.reward_progress,
            "step": defaults.reward_step,
        }
        for key, value in (rewards or {}).items():
            if key not in self.rewards:
                raise InputError(f"unknown reward {key!r}; known: {', '.join(self.rewards)}")
            self.rewards[key] = float(value)
        self.grid = grid
        self._goal: Cell = grid.goal
        self.variant = get_variant(variant)
        self.corner_cutting = bool(corner_cutting)
        if max_episode_steps is None:
            max_episode_steps = 20 * (grid.height + grid.width)
        if int(max_episode_steps) < 1:
            raise InputError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(self.variant.n_states)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.cell: Cell | None = None
        self.heading = 0
        self.last_outcome = MOVED
        self.elapsed_steps = 0
        self._done = False

    def _observe(self) -> tuple[int, dict[str, Any]]:
        """The state number and the info dict of the robot now (one reading of the sensors)."""
        assert self.cell is not None  # reset() has placed the robot
        values = readings(
            self.grid, self.cell, self.heading, self._goal, self.last_outcome,
            corner_cutting=self.corner_cutting,
        )  # fmt: skip
        info = {
            "cell": self.cell,
            "heading": self.heading,
            "bearing": values["bearing"],
            "hit_wall": bool(values["hit_wall"]),
            "hit_obstacle": bool(values["hit_obstacle"]),
        }
        return _encode(self.variant, values), info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        start = options.get("start")
        if start is None:
            cell = self.grid.start
        elif isinstance(start, str) and start.strip().lower() == "random":
            free = np.flatnonzero(~self.grid.blocked.ravel())
            free = free[free != self.grid.node(self._goal)]
            cell = self.grid.cell(int(free[self.np_random.integers(free.size)]))
        else:
            cell = self.grid.parse_cell(start, what="start")
            if cell == self._goal:
                raise CellError(f"start {cell} is the goal")
        heading = options.get("heading", 0)
        if isinstance(heading, str) and heading.strip().lower() == "random":
            heading = int(self.np_random.integers(N_HEADINGS))
        if isinstance(heading, bool) or not isinstance(heading, (int, np.integer)):
            raise InputError(f"heading must be an integer 0..7 or 'random', got {heading!r}")
        if not 0 <= int(heading) < N_HEADINGS:
            raise InputError(f"heading must be in 0..7 (N..NW), got {heading}")
        self.cell = cell
        self.heading = int(heading)
        self.last_outcome = MOVED
        self.elapsed_steps = 0
        self._done = False
        return self._observe()

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        if self.cell is None or self._done:
            raise ResetNeeded("call reset() before step() (and again after an episode ends)")
        if isinstance(action, np.ndarray) and action.shape == ():
            action = action.item()
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
            raise InputError(f"an action is an integer 0..5, got {action!r}")
        if not 0 <= int(action) < N_ACTIONS:
            raise InputError(
                f"an action is 0..5 ({', '.join(a.name for a in Action)}), got {action}"
            )
        goal = self._goal
        heading, direction = apply_action(self.heading, int(action))
        cell, outcome = self.grid.move(self.cell, direction, corner_cutting=self.corner_cutting)
        length = 0.0
        if outcome == MOVED:
            length = math.sqrt(2.0) if direction % 2 else 1.0
        terminated = cell == goal
        if outcome == HIT_WALL:
            reward = self.rewards["wall"]
        elif outcome == HIT_OBSTACLE:
            reward = self.rewards["obstacle"]
        else:
            reward = self.rewards["progress"] * (_octile(self.cell, goal) - _octile(cell, goal))
            reward += self.rewards["step"] * length
            if terminated:
                reward += self.rewards["goal"]
        self.cell, self.heading, self.last_outcome = cell, heading, outcome
        self.elapsed_steps += 1
        truncated = not terminated and self.elapsed_steps >= self.max_episode_steps
        self._done = terminated or truncated
        state, info = self._observe()
        info["length"] = length
        return state, float(reward), bool(terminated), bool(truncated), info

    def render(self) -> str | None:
        if self.render_mode is None:
            gymnasium.logger.warn('render() needs render_mode="ansi"')
            return None
        return _render_text(self.grid, self.cell, self.heading)


def _render_text(grid: Grid, robot: Cell | None, heading: int) -> str:
    chars = np.where(grid.blocked, "#", ".").astype("<U1")
    for cell, mark in ((grid.start, "S"), (grid.goal, "G")):
        if cell is not None:
            chars[cell] = mark
    if robot is not None:
        chars[robot] = "^>v<"[heading // 2] if heading % 2 == 0 else "R"
    return "\n".join("".join(row) for row in chars) + "\n"
