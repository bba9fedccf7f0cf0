"""Figures: the map with paths and Q-values, the reward curve, and atomic saving by suffix."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver

from qpath.errors import InputError
from qpath.grid import MOVE_DELTAS, Grid
from qpath.plots import plot_map, plot_rewards, save_figure

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MAGIC = {".png": PNG_MAGIC, ".svg": b"<?xml", ".pdf": b"%PDF"}


def random_grid(size: int, seed: int = 0) -> Grid:
    rng = np.random.default_rng(seed)
    blocked = rng.random((size, size)) < 0.25
    blocked[0, 0] = blocked[-1, -1] = False
    return Grid(blocked, start=(0, 0), goal=(size - 1, size - 1))


def q_table_for(grid: Grid, seed: int = 0) -> np.ndarray:
    """Random Q-values, all-zero rows on blocked cells and the goal (as a learner leaves them)."""
    q = np.random.default_rng(seed).random((grid.cells, 8))
    q[grid.blocked.ravel()] = 0.0
    q[grid.node(grid.goal)] = 0.0
    return q


def diagonal_path(size: int) -> list[tuple[int, int]]:
    return [(i, i) for i in range(size)]


def quivers(fig: Figure) -> list[Quiver]:
    return [c for ax in fig.axes for c in ax.collections if isinstance(c, Quiver)]


# --- plot_map ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("with_q", "values"),
    [
        pytest.param(False, "arrows", id="map-only"),
        pytest.param(True, "arrows", id="q-arrows"),
        pytest.param(True, "heat", id="q-heat"),
        pytest.param(True, None, id="q-no-values"),
    ],
)
@pytest.mark.parametrize("size", [8, 256], ids=["8x8", "256x256"])
def test_plot_map_saves_a_png(tmp_path, size, values, with_q):
    grid = random_grid(size)
    q = q_table_for(grid) if with_q else None
    fig = plot_map(
        grid, path=diagonal_path(size), optimal_path=diagonal_path(size), q_table=q, values=values
    )
    target = save_figure(fig, tmp_path / "map.png")
    assert target == tmp_path / "map.png"
    assert target.read_bytes().startswith(PNG_MAGIC)


def test_greedy_arrows_skip_blocked_cells_and_undecided_rows():
    grid = random_grid(8, seed=3)
    q = q_table_for(grid)
    q[grid.node((0, 0))] = 0.5  # all equal: no arrow
    fig = plot_map(grid, q_table=q)
    (quiver,) = quivers(fig)
    decided = ~grid.blocked.ravel() & (np.ptp(q, axis=1) > 0)
    assert decided.sum() == quiver.N
    nodes = np.flatnonzero(decided)
    rows, cols = np.divmod(nodes, grid.width)
    np.testing.assert_array_equal(quiver.X, cols)
    np.testing.assert_array_equal(quiver.Y, rows)
    # each arrow points along the greedy move: U = column step, V = row step (row 0 on top)
    deltas = MOVE_DELTAS[q[nodes].argmax(axis=1)]
    np.testing.assert_array_equal(np.sign(quiver.U), deltas[:, 1])
    np.testing.assert_array_equal(np.sign(quiver.V), deltas[:, 0])


def test_arrows_are_subsampled_on_large_maps():
    grid = random_grid(512)
    (quiver,) = quivers(plot_map(grid, q_table=q_table_for(grid)))
    assert 0 < quiver.N <= 48 * 48


def test_heat_map_has_a_colorbar_and_no_arrows():
    grid = random_grid(8)
    fig = plot_map(grid, q_table=q_table_for(grid), values="heat")
    assert quivers(fig) == []
    assert len(fig.axes) == 2  # the map and its colorbar


@pytest.mark.parametrize(
    ("size", "node_numbers", "expected"),
    [
        pytest.param(8, None, 64, id="auto-small"),
        pytest.param(20, None, 0, id="auto-large"),
        pytest.param(20, True, 400, id="forced-on"),
        pytest.param(8, False, 0, id="forced-off"),
    ],
)
def test_node_numbers_are_drawn_on_small_maps(size, node_numbers, expected):
    fig = plot_map(random_grid(size), node_numbers=node_numbers)
    numbers = [t for t in fig.axes[0].texts if t.get_text().isdigit()]
    assert len(numbers) == expected


@pytest.mark.parametrize(
    "path",
    [
        pytest.param([(0, 0), (1, 1), (2, 2)], id="cells"),
        pytest.param([0, 9, 18], id="nodes"),
        pytest.param(np.array([[0, 0], [1, 1], [2, 2]]), id="array"),
        pytest.param(SimpleNamespace(path=[(0, 0), (1, 1), (2, 2)]), id="path-result"),
    ],
)
def test_paths_are_given_as_cells_nodes_or_path_results(path):
    fig = plot_map(Grid.empty(8, 8, start=(0, 0), goal=(2, 2)), path=path)
    (line,) = [ln for ln in fig.axes[0].lines if ln.get_label() == "learned path"]
    np.testing.assert_array_equal(line.get_xdata(), [0, 1, 2])
    np.testing.assert_array_equal(line.get_ydata(), [0, 1, 2])


def test_learned_path_is_green_above_the_dashed_optimal_path():
    grid = Grid.empty(5, 5, start=(0, 0), goal=(4, 4))
    fig = plot_map(grid, path=diagonal_path(5), optimal_path=diagonal_path(5))
    lines = {ln.get_label(): ln for ln in fig.axes[0].lines}
    learned, optimal = lines["learned path"], lines["optimal path"]
    assert learned.get_zorder() > optimal.get_zorder()
    assert optimal.get_linestyle() == "--"
    red, green, blue = (int(learned.get_color()[i : i + 2], 16) for i in (1, 3, 5))
    assert green > red and green > blue


def test_plot_map_draws_into_given_axes():
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_map(Grid.empty(4, 4), ax=ax) is fig


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        pytest.param({"values": "contour"}, "values", id="values"),
        pytest.param({"q_table": np.zeros((10, 8))}, "shape", id="q-shape"),
        pytest.param({"path": [(0, 0), (9, 9)]}, "outside", id="path-cell"),
        pytest.param({"optimal_path": [0, 99]}, "outside", id="path-node"),
        pytest.param({"path": [0.5, 1.5]}, "sequence", id="path-floats"),
    ],
)
def test_plot_map_bad_arguments_are_input_errors(kwargs, match):
    with pytest.raises(InputError, match=match):
        plot_map(Grid.empty(4, 4), **kwargs)


# --- plot_rewards -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("episodes", "with_seconds", "panels", "averaged"),
    [
        pytest.param(50, False, 1, False, id="short-no-time"),
        pytest.param(50, True, 2, False, id="short-with-time"),
        pytest.param(2000, True, 2, True, id="long"),
        pytest.param(200_000, True, 2, True, id="very-long-banded"),
    ],
)
def test_reward_curve_has_episode_and_wall_time_panels(
    tmp_path, episodes, with_seconds, panels, averaged
):
    rng = np.random.default_rng(1)
    returns = rng.normal(size=episodes)
    seconds = np.cumsum(rng.random(episodes) * 1e-3) if with_seconds else None
    fig = plot_rewards(returns, seconds)
    assert len(fig.axes) == panels
    assert fig.axes[0].get_xlabel() == "episode"
    if with_seconds:
        assert fig.axes[1].get_xlabel() == "wall time (s)"
        assert fig.axes[1].get_xlim()[1] >= seconds[-1] * 0.99
    labels = [ln.get_label() for ln in fig.axes[0].lines]
    assert any(label.startswith("moving average") for label in labels) == averaged
    assert save_figure(fig, tmp_path / "rewards.png").read_bytes().startswith(PNG_MAGIC)


@pytest.mark.parametrize(
    ("returns", "seconds", "match"),
    [
        pytest.param([], None, "empty", id="empty"),
        pytest.param([1.0, 2.0], [0.1], "entries", id="length"),
        pytest.param([1.0, 2.0], [0.1, -0.1], "non-negative", id="negative"),
        pytest.param([1.0, 2.0], [0.1, np.nan], "finite", id="nan"),
        pytest.param([1.0, 2.0], [0.2, 0.1], "non-decreasing", id="decreasing"),
    ],
)
def test_reward_curve_bad_input_is_an_input_error(returns, seconds, match):
    with pytest.raises(InputError, match=match):
        plot_rewards(returns, seconds)


# --- save_figure ------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf", ".PNG"])
def test_save_figure_picks_the_format_from_the_suffix(tmp_path, suffix):
    target = save_figure(plot_map(Grid.empty(3, 3)), tmp_path / f"map{suffix}")
    assert target.read_bytes().startswith(MAGIC[suffix.lower()])


def test_save_figure_replaces_a_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "map.png"
    target.write_bytes(b"old")
    save_figure(plot_map(Grid.empty(3, 3)), target)
    assert target.read_bytes().startswith(PNG_MAGIC)
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]


@pytest.mark.parametrize("name", ["map.jpg", "map", "map.png.bak"])
def test_save_figure_unknown_suffix_is_an_input_error(tmp_path, name):
    with pytest.raises(InputError, match="suffix"):
        save_figure(plot_map(Grid.empty(3, 3)), tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_save_figure_into_a_missing_folder_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such folder"):
        save_figure(plot_map(Grid.empty(3, 3)), tmp_path / "missing" / "map.png")
