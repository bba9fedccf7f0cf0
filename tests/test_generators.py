"""Map generators: deterministic by seed, density kept, mazes perfect, rooms connected."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from scipy import ndimage

from qpath.errors import CellError, InputError
from qpath.grid import MOVED, Grid
from qpath.maps import MAP_KINDS, MAX_SIDE, generate, maze_map, parse_size, random_map, rooms_map


def reachable(grid: Grid, start, goal) -> bool:
    """Breadth-first search over the grid's own 8-connected moves (no corner cutting)."""
    moves = grid.transitions(corner_cutting=False)
    seen = {grid.node(start)}
    queue = deque(seen)
    while queue:
        node = queue.popleft()
        for nxt, outcome in zip(moves.next_node[node], moves.outcome[node], strict=True):
            if outcome == MOVED and int(nxt) not in seen:
                seen.add(int(nxt))
                queue.append(int(nxt))
    return grid.node(goal) in seen


def free_components(blocked: np.ndarray) -> int:
    return ndimage.label(~blocked)[1]


def four_neighbour_edges(blocked: np.ndarray) -> int:
    free = ~blocked
    return int((free[1:, :] & free[:-1, :]).sum() + (free[:, 1:] & free[:, :-1]).sum())


def assert_perfect(blocked: np.ndarray) -> None:
    """Free cells form a tree under 4-connectivity: connected, and edges = cells - 1."""
    assert free_components(blocked) == 1
    assert four_neighbour_edges(blocked) == int((~blocked).sum()) - 1


def corridor_one_view(blocked: np.ndarray, corridor: int) -> np.ndarray:
    """Collapse corridors ``corridor`` wide to 1 (keep each corridor's first line and the walls)."""
    keep = [
        np.flatnonzero(np.isin(np.arange(n) % (corridor + 1), (0, corridor))) for n in blocked.shape
    ]
    return blocked[np.ix_(*keep)]


# --- all kinds ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", MAP_KINDS)
def test_generators_are_deterministic_by_seed(kind):
    first = generate(kind, 23, 31, seed=7)
    assert generate(kind, 23, 31, seed=7) == first
    assert generate(kind, 23, 31, seed=8) != first


@pytest.mark.parametrize("kind", MAP_KINDS)
def test_generated_maps_have_free_start_and_goal_in_opposite_corners(kind):
    grid = generate(kind, 30, 40, seed=3)
    assert grid.shape == (30, 40)
    assert grid.start == (0, 0)
    assert grid.goal[0] >= 28 and grid.goal[1] >= 38
    assert reachable(grid, grid.start, grid.goal)


@pytest.mark.parametrize(
    ("kind", "size", "options", "words"),
    [
        ("cave", (10, 10), {}, "unknown map kind 'cave'"),
        ("random", (1, 10), {}, "height must be an integer in 2..4096"),
        ("random", (10, MAX_SIDE + 1), {}, "width must be an integer"),
        ("maze", (10.0, 10), {}, "height must be an integer"),
        ("rooms", (True, 10), {}, "height must be an integer"),
        ("random", (10, 10), {"density": 1.0}, "density must be in [0, 1)"),
        ("random", (10, 10), {"density": -0.1}, "density must be in [0, 1)"),
        ("random", (10, 10), {"density": float("nan")}, "density must be in [0, 1)"),
        ("random", (10, 10), {"density": "lots"}, "density must be in [0, 1)"),
        ("maze", (10, 10), {"density": 0.2}, "density is for random maps"),
        ("maze", (10, 10), {"room": 3}, "unknown option 'room' for maze maps"),
        ("maze", (10, 10), {"corridor": 0}, "corridor must be an integer"),
        ("maze", (10, 10), {"corridor": 11}, "corridor must be an integer in 1..10"),
        ("maze", (2, 2), {}, "too small for a maze"),
        ("rooms", (10, 10), {"room": 0}, "room must be an integer"),
        ("rooms", (10, 10), {"door_width": 0}, "door_width must be an integer"),
        ("rooms", (10, 10), {"extra_doors": 1.5}, "extra_doors must be in [0, 1]"),
    ],
    ids=[
        "unknown-kind",
        "side-1",
        "side-over-limit",
        "float-side",
        "bool-side",
        "density-1",
        "density-negative",
        "density-nan",
        "density-text",
        "density-for-maze",
        "option-of-other-kind",
        "corridor-0",
        "corridor-too-wide",
        "maze-too-small",
        "room-0",
        "door-0",
        "extra-doors-over-1",
    ],
)
def test_generate_bad_arguments_are_input_errors(kind, size, options, words):
    with pytest.raises(InputError) as info:
        generate(kind, *size, seed=1, **options)
    assert words in str(info.value)


# --- random -------------------------------------------------------------------------------------
@pytest.mark.parametrize("density", [0.0, 0.1, 0.3, 0.6], ids=lambda d: f"density-{d}")
def test_random_map_density_is_roughly_respected(density):
    grid = random_map(100, 120, density=density, seed=5, ensure_path=False)
    assert abs(grid.blocked.mean() - density) < 0.02


@pytest.mark.parametrize("seed", range(6))
def test_random_map_with_ensure_path_has_a_path(seed):
    grid = random_map(18, 18, density=0.4, seed=seed)
    assert reachable(grid, grid.start, grid.goal)


def test_random_map_keeps_given_start_and_goal_free():
    grid = random_map(12, 12, density=0.3, seed=2, start="3,4", goal=100)
    assert grid.start == (3, 4) and grid.goal == (8, 4)
    assert not grid.blocked[3, 4] and not grid.blocked[8, 4]


def test_random_map_start_outside_is_a_cell_error():
    with pytest.raises(CellError):
        random_map(5, 5, start=(5, 0))


def test_random_map_too_dense_for_a_path_gives_up_with_an_input_error():
    with pytest.raises(InputError, match="lower the density"):
        random_map(40, 40, density=0.9, seed=0)


# --- maze ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("height", "width", "seed"),
    [(5, 5, 0), (21, 21, 1), (20, 33, 2), (2, 40, 3), (64, 3, 4)],
    ids=["5x5", "21x21", "even-rows", "one-corridor-row", "one-corridor-column"],
)
def test_maze_is_perfect(height, width, seed):
    grid = maze_map(height, width, seed=seed)
    assert_perfect(grid.blocked)
    free = np.argwhere(~grid.blocked)
    assert grid.start == (0, 0)
    assert grid.goal == (free[:, 0].max(), free[:, 1].max())


@pytest.mark.parametrize(
    ("corridor", "height", "width"), [(2, 26, 26), (3, 30, 21)], ids=["corridor-2", "corridor-3"]
)
def test_wide_corridor_maze_is_a_perfect_maze_scaled_up(corridor, height, width):
    grid = maze_map(height, width, corridor=corridor, seed=9)
    assert free_components(grid.blocked) == 1
    assert_perfect(corridor_one_view(grid.blocked, corridor))
    assert not grid.blocked[:corridor, :corridor].any()


# --- rooms --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("height", "width", "room", "door_width"),
    [(24, 24, 4, 1), (50, 37, 8, 2), (12, 12, 20, 1), (33, 64, 5, 9)],
    ids=["4x4-rooms", "uneven-wide-doors", "one-room", "door-wider-than-room"],
)
def test_rooms_map_connects_every_room(height, width, room, door_width):
    grid = rooms_map(height, width, room=room, door_width=door_width, seed=4)
    assert free_components(grid.blocked) == 1
    assert (grid.start, grid.goal) == ((0, 0), (height - 1, width - 1))


def test_rooms_map_without_extra_doors_has_one_door_fewer_than_rooms():
    grid = rooms_map(24, 24, room=4, extra_doors=0.0, seed=6)
    walls = np.arange(24) % 5 == 4
    door_cells = ~grid.blocked & (walls[:, None] | walls[None, :])
    assert int(door_cells.sum()) == 5 * 5 - 1


def test_rooms_map_extra_doors_add_loops():
    tree = rooms_map(40, 40, room=4, extra_doors=0.0, seed=6)
    loops = rooms_map(40, 40, room=4, extra_doors=1.0, seed=6)
    assert int((~loops.blocked).sum()) > int((~tree.blocked).sum())


# --- sizes ----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "size"),
    [
        ("8x10", (8, 10)),
        (" 8 X 10 ", (8, 10)),
        ("12", (12, 12)),
        ("2x4096", (2, 4096)),
        (7, (7, 7)),
    ],
    ids=["hxw", "spaces-upper-x", "square", "limits", "int"],
)
def test_parse_size_reads_hxw_or_one_number(text, size):
    assert parse_size(text) == size


@pytest.mark.parametrize(
    "text",
    ["", "8x", "x8", "axb", "8x10x2", "-3x4", "1x5", "5x1", "0", "4097", "9" * 5000, "８x8"],
    ids=[
        "empty",
        "no-width",
        "no-height",
        "letters",
        "three-sides",
        "negative",
        "height-1",
        "width-1",
        "zero",
        "over-limit",
        "huge",
        "fullwidth-digit",
    ],
)
def test_parse_size_bad_text_is_an_input_error(text):
    with pytest.raises(InputError, match="size"):
        parse_size(text)
