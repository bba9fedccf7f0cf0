"""The Gymnasium env GridNav: API compliance, dynamics, rewards, episode ends, rendering."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

from qpath.env import _COLOURS, ENV_ID, GridNav, register_envs
from qpath.errors import CellError, InputError, MapFormatError
from qpath.grid import HIT_OBSTACLE, HIT_WALL, MOVED, Grid, Move, move_costs
from qpath.maps import read_map

SQRT2 = math.sqrt(2.0)

#   col 0 1 2 3 4
ROWS = [
    "S....",  # row 0
    "..#..",  # row 1
    ".....",  # row 2
    "....G",  # row 3
]


def grid_from_rows(rows: list[str]) -> Grid:
    """A Grid from ASCII rows without going through the map reader."""
    chars = np.array([list(row) for row in rows])
    start = np.argwhere(chars == "S")
    goal = np.argwhere(chars == "G")
    return Grid(
        chars == "#",
        start=tuple(int(v) for v in start[0]) if len(start) else None,
        goal=tuple(int(v) for v in goal[0]) if len(goal) else None,
    )


@pytest.fixture
def grid() -> Grid:
    return grid_from_rows(ROWS)


def random_grid(seed: int, shape=(6, 7), density=0.3) -> Grid:
    rng = np.random.default_rng(seed)
    blocked = rng.random(shape) < density
    blocked[0, 0] = blocked[-1, -1] = False
    return Grid(blocked, start=(0, 0), goal=(shape[0] - 1, shape[1] - 1))


# --- API compliance ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "render_mode", [None, "ansi", "rgb_array"], ids=["no-render", "ansi", "rgb"]
)
@pytest.mark.parametrize("reward", ["paper", "cost"])
def test_env_passes_gymnasium_check_env_without_warnings(grid, reward, render_mode):
    env = gymnasium.make(ENV_ID, grid=grid, reward=reward, render_mode=render_mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("reward", ["paper", "cost"])
def test_directly_built_env_passes_check_env(grid, reward):
    check_env(GridNav(grid, reward=reward, render_mode="ansi"), skip_render_check=True)


def test_register_envs_is_idempotent_and_make_builds_gridnav(grid):
    register_envs()
    register_envs()
    assert gymnasium.spec(ENV_ID).entry_point == "qpath.env:GridNav"
    env = gymnasium.make(ENV_ID, grid=grid, metric="steps")
    assert isinstance(env.unwrapped, GridNav)
    assert env.unwrapped.metric == "steps"


def test_spaces_are_node_numbers_and_the_eight_moves(grid):
    env = GridNav(grid)
    assert env.observation_space == gymnasium.spaces.Discrete(20)
    assert env.action_space == gymnasium.spaces.Discrete(8)
    observation, info = env.reset()
    assert observation == 0 and isinstance(observation, int)
    assert info == {"cell": (0, 0)}


# --- dynamics ---------------------------------------------------------------------------------
HITS = [
    pytest.param((0, 0), Move.N, "hit_wall", 1.0, id="wall-straight"),
    pytest.param((0, 0), Move.NW, "hit_wall", SQRT2, id="wall-diagonal"),
    pytest.param((1, 1), Move.E, "hit_obstacle", 1.0, id="obstacle-straight"),
    pytest.param((2, 1), Move.NE, "hit_obstacle", SQRT2, id="obstacle-diagonal"),
    pytest.param((1, 1), Move.NE, "hit_obstacle", SQRT2, id="corner-cut"),
]


@pytest.mark.parametrize("reward", ["paper", "cost"])
@pytest.mark.parametrize(("start", "move", "flag", "attempted_cost"), HITS)
def test_hit_sets_its_flag_keeps_robot_still_and_costs_the_penalty(
    grid, reward, start, move, flag, attempted_cost
):
    env = GridNav(grid, reward=reward, gamma=0.9, hit_penalty=2.5)
    node, _ = env.reset(options={"start": start})
    observation, value, terminated, truncated, info = env.step(move)
    assert observation == node and info["cell"] == start
    assert value == -2.5
    assert info[flag] is True
    assert info["hit_wall" if flag == "hit_obstacle" else "hit_obstacle"] is False
    assert info["cost"] == 0.0
    assert info["discount"] == pytest.approx(0.9**attempted_cost)
    assert not terminated and not truncated


def test_corner_cut_is_a_move_when_corner_cutting_is_allowed(grid):
    env = GridNav(grid, corner_cutting=True)
    env.reset(options={"start": (1, 1)})
    observation, value, _, _, info = env.step(Move.NE)
    assert info["cell"] == (0, 2) and observation == 2
    assert not info["hit_obstacle"] and not info["hit_wall"]
    assert info["cost"] == pytest.approx(SQRT2) and value == 0.0


@pytest.mark.parametrize(
    ("metric", "move", "cost"),
    [
        pytest.param("octile", Move.E, 1.0, id="octile-straight"),
        pytest.param("octile", Move.SE, SQRT2, id="octile-diagonal"),
        pytest.param("steps", Move.SE, 1.0, id="steps-diagonal"),
    ],
)
def test_move_reports_metric_cost_and_semi_markov_discount(grid, metric, move, cost):
    env = GridNav(grid, metric=metric, gamma=0.8)
    env.reset()
    _, value, _, _, info = env.step(move)
    assert info["cost"] == pytest.approx(cost)
    assert info["discount"] == pytest.approx(0.8**cost)
    assert value == 0.0 and not info["hit_wall"] and not info["hit_obstacle"]


@pytest.mark.parametrize("corner_cutting", [False, True], ids=["no-corner-cut", "corner-cut"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_env_steps_equal_grid_transitions_for_every_cell_and_move(seed, corner_cutting):
    grid = random_grid(seed)
    env = GridNav(grid, corner_cutting=corner_cutting)
    expected = grid.transitions(corner_cutting=corner_cutting)
    costs = move_costs("octile")
    goal = grid.node(grid.goal)
    checked = 0
    for node in np.flatnonzero(~grid.blocked.ravel()):
        if node == goal:
            continue  # an episode never starts on the goal
        for move in range(8):
            env.reset(options={"start": int(node)})
            observation, _, terminated, _, info = env.step(move)
            outcome = expected.outcome[node, move]
            assert observation == expected.next_node[node, move]
            assert info["hit_wall"] == (outcome == HIT_WALL)
            assert info["hit_obstacle"] == (outcome == HIT_OBSTACLE)
            assert info["cost"] == (costs[move] if outcome == MOVED else 0.0)
            assert terminated == (observation == goal)
            checked += 1
    assert checked > 8 * 10


# --- rewards and episode ends -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("reward", "metric", "expected"),
    [
        pytest.param("paper", "octile", 1.0, id="paper"),
        pytest.param("cost", "octile", -SQRT2, id="cost-octile"),
        pytest.param("cost", "steps", -1.0, id="cost-steps"),
    ],
)
def test_reaching_goal_terminates_with_the_model_reward(grid, reward, metric, expected):
    env = GridNav(grid, reward=reward, metric=metric)
    env.reset(options={"start": (2, 3)})
    observation, value, terminated, truncated, info = env.step(Move.SE)
    assert observation == grid.node(grid.goal) and info["cell"] == grid.goal
    assert terminated and not truncated
    assert value == pytest.approx(expected)


@pytest.mark.parametrize(
    "path",
    [
        pytest.param([Move.S, Move.SE, Move.SE, Move.E, Move.E], id="ends-straight"),
        pytest.param([Move.S, Move.SE, Move.E, Move.E, Move.SE], id="ends-diagonal"),
    ],
)
def test_paper_return_discounted_at_move_ends_is_gamma_to_the_path_cost(grid, path):
    env = GridNav(grid, reward="paper", gamma=0.9)
    env.reset()
    discounted, factor, length = 0.0, 1.0, 0.0
    for move in path:
        _, value, terminated, _, info = env.step(move)
        factor *= info["discount"]  # the reward arrives when the move ends
        discounted += factor * value
        length += info["cost"]
    assert terminated
    assert length == pytest.approx(3 + 2 * SQRT2)
    assert discounted == pytest.approx(0.9 ** (3 + 2 * SQRT2))


def test_cost_return_is_minus_the_path_cost(grid):
    env = GridNav(grid, reward="cost")
    env.reset()
    path = [Move.S, Move.SE, Move.E, Move.E, Move.SE]
    returns = sum(env.step(move)[1] for move in path)
    assert env.cell == grid.goal
    assert returns == pytest.approx(-(3 + 2 * SQRT2))


def test_env_truncates_after_max_episode_steps(grid):
    env = GridNav(grid, max_episode_steps=3)
    env.reset()
    flags = [env.step(Move.N)[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    with pytest.raises(ResetNeeded):
        env.step(Move.N)
    env.reset()
    assert env.step(Move.N)[3] is False


def test_make_with_max_episode_steps_truncates_through_time_limit(grid):
    env = gymnasium.make(ENV_ID, grid=grid, max_episode_steps=2)
    env.reset(seed=0)
    assert env.step(Move.N)[3] is False
    assert env.step(Move.N)[3] is True


def test_goal_reached_on_the_last_allowed_step_is_terminated_not_truncated(grid):
    env = GridNav(grid, max_episode_steps=1)
    env.reset(options={"start": (3, 3)})
    _, _, terminated, truncated, _ = env.step(Move.E)
    assert terminated and not truncated


def test_step_before_reset_or_after_the_goal_needs_a_reset(grid):
    env = GridNav(grid)
    with pytest.raises(ResetNeeded):
        env.step(Move.E)
    env.reset(options={"start": (3, 3)})
    assert env.step(Move.E)[2]
    with pytest.raises(ResetNeeded):
        env.step(Move.W)


@pytest.mark.parametrize("action", [8, -1, 1.5, True, "N"], ids=["8", "-1", "float", "bool", "str"])
def test_invalid_action_is_an_input_error(grid, action):
    env = GridNav(grid)
    env.reset()
    with pytest.raises(InputError, match="action"):
        env.step(action)


def test_numpy_integer_actions_are_accepted(grid):
    env = GridNav(grid)
    env.reset()
    assert env.step(np.int64(Move.E))[0] == 1
    assert env.step(np.array(Move.S))[0] == 6


# --- starting state and seeding ---------------------------------------------------------------
@pytest.mark.parametrize(
    "start",
    [(2, 1), 11, "11", "2,1", [2, 1]],
    ids=["cell", "node", "node-text", "cell-text", "list"],
)
def test_reset_options_start_accepts_cells_and_nodes(grid, start):
    observation, info = GridNav(grid).reset(options={"start": start})
    assert observation == 11 and info == {"cell": (2, 1)}


@pytest.mark.parametrize(
    ("start", "match"),
    [
        pytest.param((1, 2), "blocked", id="blocked"),
        pytest.param((3, 4), "goal", id="goal"),
        pytest.param((9, 9), "outside", id="outside"),
    ],
)
def test_reset_refuses_a_bad_start(grid, start, match):
    with pytest.raises(CellError, match=match):
        GridNav(grid).reset(options={"start": start})


def _random_starts(env: GridNav, seed: int, count: int = 12) -> list[int]:
    starts = [env.reset(seed=seed, options={"start": "random"})[0]]
    starts += [env.reset(options={"start": "random"})[0] for _ in range(count - 1)]
    return starts


def test_random_starts_are_deterministic_under_a_seed_and_never_blocked_or_goal():
    grid = random_grid(7, shape=(10, 10))
    env = GridNav(grid)
    first, again, other = _random_starts(env, 5), _random_starts(env, 5), _random_starts(env, 6)
    assert first == again
    assert first != other
    goal = grid.node(grid.goal)
    for node in first + other:
        assert not grid.blocked.ravel()[node] and node != goal


def test_seeded_episodes_are_identical(grid):
    def episode(seed):
        env = gymnasium.make(ENV_ID, grid=grid, max_episode_steps=30)
        env.action_space.seed(seed)
        trace = [env.reset(seed=seed, options={"start": "random"})]
        while True:
            step = env.step(env.action_space.sample())
            trace.append(step)
            if step[2] or step[3]:
                return trace

    assert episode(3) == episode(3)


# --- arguments --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        pytest.param({"reward": "sparse"}, "reward model", id="reward"),
        pytest.param({"metric": "manhattan"}, "metric", id="metric"),
        pytest.param({"gamma": 0.0}, "gamma", id="gamma-zero"),
        pytest.param({"gamma": 1.5}, "gamma", id="gamma-large"),
        pytest.param({"hit_penalty": -1.0}, "hit_penalty", id="negative-penalty"),
        pytest.param({"reward": "cost", "hit_penalty": 0.0}, "hit_penalty > 0", id="free-bumps"),
        pytest.param({"max_episode_steps": 0}, "max_episode_steps", id="zero-steps"),
        pytest.param({"render_mode": "human"}, "render_mode", id="render-mode"),
    ],
)
def test_bad_arguments_are_input_errors(grid, kwargs, match):
    with pytest.raises(InputError, match=match):
        GridNav(grid, **kwargs)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        pytest.param({"start": None}, "no start", id="no-start"),
        pytest.param({"goal": None}, "no goal", id="no-goal"),
        pytest.param({"start": (3, 4)}, "same cell", id="start-is-goal"),
    ],
)
def test_grid_without_start_or_goal_is_an_input_error(grid, change, match):
    with pytest.raises(InputError, match=match):
        GridNav(grid.replace(**change))


# --- rendering --------------------------------------------------------------------------------
def test_ansi_render_shows_map_and_robot(grid):
    env = GridNav(grid, render_mode="ansi")
    env.reset()
    assert env.render() == "R....\n..#..\n.....\n....G\n"
    env.step(Move.SE)
    assert env.render() == "S....\n.R#..\n.....\n....G\n"


@pytest.mark.parametrize(
    ("shape", "pixels"),
    [pytest.param((4, 5), 24, id="small"), pytest.param((512, 512), 1, id="512x512")],
)
def test_rgb_array_render_is_uint8_image_with_pixels_per_cell(shape, pixels):
    blocked = np.zeros(shape, dtype=bool)
    blocked[1, 2] = True
    grid = Grid(blocked, start=(0, 0), goal=(shape[0] - 1, shape[1] - 1))
    env = GridNav(grid, render_mode="rgb_array")
    env.reset()
    image = env.render()
    assert image.dtype == np.uint8
    assert image.shape == (shape[0] * pixels, shape[1] * pixels, 3)
    centre = pixels // 2
    assert tuple(image[centre, centre]) == _COLOURS["robot"]
    assert tuple(image[pixels + centre, 2 * pixels + centre]) == _COLOURS["blocked"]


def test_render_without_render_mode_warns_and_returns_none(grid):
    env = GridNav(grid)
    env.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


# --- the map argument (FrozenLake's habit) and registration ------------------------------------
PAPER_ROOT = Path(__file__).resolve().parents[1] / "examples"


def test_make_without_arguments_is_the_papers_8x8_example():
    import qpath  # noqa: F401  (registers the envs)

    env = gymnasium.make(ENV_ID)
    assert env.unwrapped.grid == read_map(PAPER_ROOT / "paper-8x8.txt")
    assert env.reset(seed=0) == (50, {"cell": (6, 2)})
    assert env.unwrapped.grid.goal == (0, 6) and not env.unwrapped.grid.blocked.any()
    check_env(GridNav(), skip_render_check=True)


@pytest.mark.parametrize("form", ["str-path", "path", "rows", "tuple-rows", "grid", "grid-keyword"])
def test_map_argument_takes_a_file_path_rows_or_a_grid(tmp_path, grid, form):
    path = tmp_path / "m.txt"
    path.write_text("\n".join(ROWS) + "\n")
    kwargs = {
        "str-path": {"map": str(path)},
        "path": {"map": path},
        "rows": {"map": list(ROWS)},
        "tuple-rows": {"map": tuple(ROWS)},
        "grid": {"map": grid},
        "grid-keyword": {"grid": grid},
    }[form]
    assert GridNav(**kwargs).grid == grid
    assert gymnasium.make(ENV_ID, **kwargs).unwrapped.grid == grid


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        pytest.param({"map": 42}, InputError, "map must be a map file path", id="number"),
        pytest.param({"map": ["S.", 3]}, InputError, "list of row strings", id="bad-row"),
        pytest.param({"map": "no/such/map.txt"}, MapFormatError, "no such file", id="missing"),
        pytest.param({"map": ["S.x", "..G"]}, MapFormatError, "unknown character", id="bad-char"),
        pytest.param({"grid": ["S.G"]}, InputError, "grid must be a qpath.grid.Grid", id="grid"),
        pytest.param({"map": ["S.G"], "grid": Grid.empty(1, 3)}, InputError, "not both", id="both"),
    ],
)
def test_a_bad_map_argument_is_a_clear_error(kwargs, error, match):
    with pytest.raises(error, match=match):
        GridNav(**kwargs)


def test_import_qpath_loads_no_robot_web_or_matplotlib_module():
    code = (
        "import qpath, sys; "
        "print(sorted(m for m in sys.modules "
        "if m.startswith(('qpath.robot', 'qpath.web', 'qpath.env', 'matplotlib'))))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_import_qpath_registers_both_envs_by_entry_point_and_make_works():
    code = (
        "import gymnasium, qpath\n"
        "print(gymnasium.spec('qpath/GridNav-v0').entry_point)\n"
        "print(gymnasium.spec('qpath/RobotNav-v0').entry_point)\n"
        "print(type(gymnasium.make('qpath/GridNav-v0').unwrapped).__name__)\n"
        "print(type(gymnasium.make('qpath/RobotNav-v0').unwrapped).__name__)\n"
        "import importlib, warnings\n"
        "warnings.simplefilter('error')\n"
        "importlib.reload(qpath)  # registering again neither warns nor fails\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == [
        "qpath.env:GridNav",
        "qpath.robot.env:RobotNav",
        "GridNav",
        "RobotNav",
    ]


def test_top_level_api_is_lazy_and_complete():
    import qpath
    from qpath.learn.result import TrainingResult
    from qpath.learn.train import train
    from qpath.maps import read_map as maps_read_map
    from qpath.plan import shortest_path

    assert qpath.train is train and qpath.TrainingResult is TrainingResult
    assert qpath.read_map is maps_read_map and qpath.shortest_path is shortest_path
    assert qpath.Grid is Grid and qpath.GridNav is GridNav
    assert set(qpath.__all__) <= set(dir(qpath))
    for name in qpath.__all__:
        assert getattr(qpath, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = qpath.nothing
