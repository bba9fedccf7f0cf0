"""The robot's action table, bearing, state variants and the ``qpath/RobotNav-v0`` env."""

from __future__ import annotations

import itertools

import gymnasium
import numpy as np
import pytest

from qpath.errors import InputError
from qpath.grid import HIT_OBSTACLE, HIT_WALL, MOVE_DELTAS, MOVED, Grid
from qpath.maps import random_map
from qpath.robot import kernels
from qpath.robot.actions import (
    Action,
    Bearing,
    action_table,
    action_table_json,
    apply_action,
    bearing4,
)
from qpath.robot.env import ROBOT_ENV_ID, RobotNav, observe, readings, register
from qpath.robot.variants import VARIANTS, bearing8, get_variant


# --- the action table ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("action", "heading", "expected"),
    [
        (Action.AHEAD, 0, (0, 0)),
        (Action.BACK, 0, (0, 4)),
        (Action.AHEAD_LEFT, 0, (7, 7)),
        (Action.AHEAD_RIGHT, 0, (1, 1)),
        (Action.BACK_LEFT, 0, (7, 3)),
        (Action.BACK_RIGHT, 0, (1, 5)),
        (Action.AHEAD_RIGHT, 7, (0, 0)),
        (Action.BACK_LEFT, 2, (1, 5)),
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_each_action_turns_one_eighth_then_drives_along_or_against_the_new_heading(
    action, heading, expected
):
    assert apply_action(heading, action) == expected


def test_action_table_json_is_the_table_the_code_uses():
    data = action_table_json()
    assert [a["name"] for a in data["actions"]] == [a.name for a in Action]
    assert [h["name"] for h in data["headings"]] == ["N", "NE", "E", "SE", "S", "SW", "W", "NW"]
    assert [h["delta"] for h in data["headings"]] == MOVE_DELTAS.tolist()
    for row in action_table():
        for heading in range(8):
            new_heading, direction = apply_action(heading, row["code"])
            assert new_heading == (heading + row["turn"]) % 8
            assert direction == (heading + row["direction_offset"]) % 8


@pytest.mark.parametrize(
    ("cell", "goal", "heading", "expected"),
    [
        ((5, 5), (0, 5), 0, Bearing.FRONT),
        ((5, 5), (5, 9), 0, Bearing.RIGHT),
        ((5, 5), (9, 5), 0, Bearing.BEHIND),
        ((5, 5), (5, 0), 0, Bearing.LEFT),
        ((5, 5), (0, 5), 2, Bearing.LEFT),  # heading east, goal north
        ((5, 5), (0, 0), 0, Bearing.FRONT),  # exactly 45 degrees: front
        ((5, 5), (9, 9), 0, Bearing.BEHIND),  # exactly 135 degrees: behind
        ((5, 5), (4, 9), 1, Bearing.FRONT),  # heading NE, goal ENE
        ((5, 5), (9, 4), 1, Bearing.BEHIND),
    ],
)
def test_bearing_quadrants_relative_to_the_heading(cell, goal, heading, expected):
    assert bearing4(cell, goal, heading) == expected


def test_bearing_kernels_agree_with_python_everywhere_on_a_small_board():
    for (r, c), (gr, gc), h in itertools.product(
        itertools.product(range(5), repeat=2), [(2, 2), (0, 4), (4, 1)], range(8)
    ):
        ahead, right = kernels.env_frame(r, c, gr, gc, h)
        assert kernels.env_bearing4(ahead, right) == bearing4((r, c), (gr, gc), h)
        assert kernels.env_bearing8(ahead, right) == bearing8(ahead, right)


def test_bearing8_sectors_are_centred_on_the_headings():
    vectors = [(5, 0), (5, 5), (0, 5), (-5, 5), (-5, 0), (-5, -5), (0, -5), (5, -5), (5, 2), (5, 3)]
    assert [bearing8(a, r) for a, r in vectors] == [0, 1, 2, 3, 4, 5, 6, 7, 0, 1]


# --- variants ------------------------------------------------------------------------------------
def test_paper_variant_numbers_states_like_the_paper():
    paper = get_variant("paper")
    assert paper.n_states == 128 == 8 * 4 * 2 * 2
    assert (
        paper.encode(heading=3, bearing=2, hit_wall=1, hit_obstacle=0) == ((3 * 4 + 2) * 2 + 1) * 2
    )
    for state in range(paper.n_states):
        assert paper.encode(**paper.decode(state)) == state


def test_every_variant_table_fits_two_kilobytes_in_int8():
    for variant in VARIANTS.values():
        assert 24 + variant.n_states * 6 <= 2048, variant.name


def test_variant_errors_are_input_errors():
    with pytest.raises(InputError, match="unknown state variant"):
        get_variant("nope")
    with pytest.raises(InputError, match="missing hit_obstacle"):
        get_variant("paper").encode(heading=0, bearing=0, hit_wall=0)
    with pytest.raises(InputError, match=r"bearing must be in 0\.\.3"):
        get_variant("paper").encode(heading=0, bearing=4, hit_wall=0, hit_obstacle=0)


def test_sensor_readings_report_hits_of_the_moves_around_the_robot():
    grid = Grid.from_rows(["#..", ".S.", "..G"])
    values = readings(grid, (1, 1), 0, (2, 2))
    assert values["blocked_ahead"] == 0
    assert values["blocked_ahead_left"] == 1  # NW is the obstacle
    assert values["blocked_left"] == 0
    corner = readings(grid, (0, 2), 0, (2, 2))
    assert corner["blocked_ahead"] == corner["blocked_ahead_right"] == corner["blocked_right"] == 1


def test_observe_kernel_matches_the_python_readings_on_random_maps():
    for seed in range(3):
        grid = random_map(9, 11, density=0.25, seed=seed)
        rng = np.random.default_rng(seed)
        for variant in VARIANTS.values():
            for _ in range(200):
                cell = tuple(int(v) for v in rng.integers((0, 0), grid.shape))
                if grid.blocked[cell]:
                    continue
                heading = int(rng.integers(8))
                last = int(rng.choice([MOVED, HIT_WALL, HIT_OBSTACLE]))
                expected = observe(variant, grid, cell, heading, grid.goal, last)
                got = kernels.env_observe(
                    grid.blocked, cell[0], cell[1], heading, grid.goal[0], grid.goal[1], last,
                    variant.codes, variant.sizes, False,
                )  # fmt: skip
                assert got == expected


# --- the Gymnasium env ---------------------------------------------------------------------------
def test_register_is_idempotent_and_make_builds_the_env():
    register()
    register()
    env = gymnasium.make(ROBOT_ENV_ID, grid=Grid.empty(4, 4, start=(3, 0), goal=(0, 3)))
    state, info = env.reset(seed=0)
    assert env.observation_space.n == 128 and env.action_space.n == 6
    assert info["heading"] == 0 and info["cell"] == (3, 0)
    assert 0 <= state < 128


def test_env_moves_turns_and_reports_hits_with_the_paper_rewards():
    env = RobotNav(Grid.from_rows(["..G", ".#.", "S.."]))
    env.reset()
    _, reward, _, _, info = env.step(Action.BACK)  # heading N, back = south: off the map
    assert info["hit_wall"] and info["cell"] == (2, 0) and reward < 0
    _, reward, _, _, info = env.step(Action.AHEAD_RIGHT)  # turn to NE: (1, 1) is blocked
    assert info["hit_obstacle"] and info["heading"] == 1 and info["cell"] == (2, 0) and reward < 0
    state, reward, _, _, info = env.step(Action.AHEAD_LEFT)  # back to N, move to (1, 0)
    assert info["cell"] == (1, 0) and info["heading"] == 0 and reward > 0
    assert not info["hit_wall"] and not info["hit_obstacle"] and info["length"] == 1.0
    assert state == get_variant("paper").encode(
        heading=0, bearing=info["bearing"], hit_wall=0, hit_obstacle=0
    )
    env.step(Action.AHEAD)  # (0, 0)
    _, reward, terminated, _, info = env.step(Action.AHEAD_RIGHT)  # NE is off the map
    assert not terminated and info["hit_wall"]
    env.step(Action.AHEAD_RIGHT)  # heading E, move to (0, 1)
    _, reward, terminated, _, info = env.step(Action.AHEAD)
    assert terminated and info["cell"] == (0, 2) and reward > 5


def test_env_truncates_and_rejects_bad_actions():
    env = RobotNav(Grid.empty(3, 3, start=(2, 0), goal=(0, 2)), max_episode_steps=2)
    env.reset(options={"heading": 4})
    with pytest.raises(InputError):
        env.step(6)
    env.step(Action.AHEAD)  # heading S: wall
    *_, truncated, _ = env.step(Action.AHEAD)
    assert truncated


def test_env_rollout_is_the_numba_kernel_rollout():
    """The kernels the learner and the evaluation use are the env's dynamics, step for step."""
    from qpath.robot.policy import RuntimePolicy

    grid = random_map(12, 12, density=0.2, seed=4)
    variant = get_variant("paper")
    rng = np.random.default_rng(0)
    table = rng.integers(-100, 100, size=(128, 6))
    policy = RuntimePolicy("boltzmann", 20.0)
    trace = np.zeros((201, 4), dtype=np.int64)
    kernels.run_table(
        grid.blocked, *grid.start, *grid.goal, 0, table, variant.codes, variant.sizes,
        policy.mode_code, policy.param, policy.lut, 777, 200, False, trace,
    )  # fmt: skip
    env = RobotNav(grid)
    env.reset()
    for row, col, heading, action in trace:
        assert (env.cell, env.heading) == ((row, col), heading)
        if action < 0:
            break
        env.step(int(action))


# --- the map argument ---------------------------------------------------------------------------
def test_robotnav_without_arguments_is_the_papers_8x8_example():
    env = gymnasium.make(ROBOT_ENV_ID)
    grid = env.unwrapped.grid
    assert (grid.shape, grid.start, grid.goal, int(grid.blocked.sum())) == (
        (8, 8),
        (6, 2),
        (0, 6),
        0,
    )
    assert env.reset(seed=0)[1]["cell"] == (6, 2)


@pytest.mark.parametrize("form", ["str-path", "path", "rows", "grid", "grid-keyword"])
def test_robotnav_map_argument_takes_a_file_path_rows_or_a_grid(tmp_path, form):
    rows = ["..G", ".#.", "S.."]
    grid = Grid.from_rows(rows)
    path = tmp_path / "m.txt"
    path.write_text("\n".join(rows) + "\n")
    kwargs = {
        "str-path": {"map": str(path)},
        "path": {"map": path},
        "rows": {"map": rows},
        "grid": {"map": grid},
        "grid-keyword": {"grid": grid},
    }[form]
    assert RobotNav(**kwargs).grid == grid
    assert gymnasium.make(ROBOT_ENV_ID, **kwargs).unwrapped.grid == grid


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        pytest.param({"map": 3.5}, "map must be a map file path", id="number"),
        pytest.param({"map": "missing.map"}, "missing.map: no such file", id="missing-file"),
        pytest.param({"grid": "a.txt"}, "grid must be a qpath.grid.Grid", id="grid-keyword"),
    ],
)
def test_robotnav_bad_map_argument_is_a_clear_error(kwargs, match):
    with pytest.raises(InputError, match=match):
        RobotNav(**kwargs)
