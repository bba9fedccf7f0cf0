"""The referee against brute force, against itself (Dijkstra vs A*) and against Moving AI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qpath import Grid, NoPathError, astar_path, cost_to_goal, path_cost, shortest_path
from qpath.bench import matches_scen, sample_indices
from qpath.grid import HIT_OBSTACLE, HIT_WALL
from qpath.maps import load_scenarios

from .conftest import LARGE_MAPS, SMALL_MAPS, movingai_file

# An independent statement of the move rules, written from the README's move rules, for brute force.
DELTAS = [(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)]


def legal(blocked: np.ndarray, a, b, corner_cutting: bool) -> bool:
    h, w = blocked.shape
    (r0, c0), (r1, c1) = a, b
    if max(abs(r1 - r0), abs(c1 - c0)) != 1:
        return False
    if not (0 <= r1 < h and 0 <= c1 < w) or blocked[r1, c1] or blocked[r0, c0]:
        return False
    if r0 != r1 and c0 != c1 and not corner_cutting:
        return not (blocked[r0, c1] or blocked[r1, c0])
    return True


def brute_force_costs(blocked, goal, metric, corner_cutting) -> np.ndarray:
    """Bellman-Ford relaxation to a fixed point: cost from every cell to the goal."""
    h, w = blocked.shape
    dist = np.full((h, w), math.inf)
    dist[goal] = 0.0
    changed = True
    while changed:
        changed = False
        for r in range(h):
            for c in range(w):
                for dr, dc in DELTAS:
                    n = (r + dr, c + dc)
                    if legal(blocked, (r, c), n, corner_cutting):
                        step = math.sqrt(2) if (dr and dc and metric == "octile") else 1.0
                        if dist[n] + step < dist[r, c] - 1e-12:
                            dist[r, c] = dist[n] + step
                            changed = True
    return dist


small_maps = st.integers(1, 7).flatmap(
    lambda h: st.integers(1, 7).flatmap(
        lambda w: st.tuples(
            arrays(bool, (h, w), elements=st.booleans()),
            st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)),
            st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)),
        )
    )
)


@pytest.mark.parametrize("metric", ["octile", "steps"])
@pytest.mark.parametrize(
    "corner_cutting", [False, True], ids=["no-corner-cutting", "corner-cutting"]
)
@settings(max_examples=60, deadline=None)
@given(case=small_maps)
def test_referee_matches_brute_force_and_returns_legal_paths(case, metric, corner_cutting):
    blocked, start, goal = case
    blocked = blocked.copy()
    blocked[start] = blocked[goal] = False
    grid = Grid(blocked, start=start, goal=goal)
    expected = brute_force_costs(blocked, goal, metric, corner_cutting)
    field = cost_to_goal(grid, metric=metric, corner_cutting=corner_cutting)
    free = ~blocked
    np.testing.assert_allclose(field[free], expected[free], rtol=1e-12)
    if not math.isfinite(expected[start]):
        for solver in (shortest_path, astar_path):
            with pytest.raises(NoPathError, match="no path from"):
                solver(grid, metric=metric, corner_cutting=corner_cutting)
        return
    for solver in (shortest_path, astar_path):
        result = solver(grid, metric=metric, corner_cutting=corner_cutting)
        assert result.path[0] == start and result.path[-1] == goal
        assert all(
            legal(blocked, a, b, corner_cutting)
            for a, b in zip(result.path, result.path[1:], strict=False)
        )
        assert result.nodes == [r * grid.width + c for r, c in result.path]
        assert result.cost == pytest.approx(expected[start], rel=1e-12, abs=1e-12)
        assert path_cost(result.path, metric=metric) == pytest.approx(result.cost, abs=1e-9)


def test_corner_rule_forbids_diagonal_past_an_obstacle():
    grid = Grid.from_rows(["S#", ".G"])
    assert shortest_path(grid).nodes == [0, 2, 3]
    assert shortest_path(grid, corner_cutting=True).nodes == [0, 3]


def test_referee_on_paper_examples(tmp_path):
    from qpath.maps import read_map

    from .conftest import EXAMPLES

    g8 = read_map(EXAMPLES / "paper-8x8.txt")
    assert (g8.node(g8.start), g8.node(g8.goal), int(g8.blocked.sum())) == (50, 6, 0)
    assert shortest_path(g8, metric="steps").cost == 6.0
    assert shortest_path(g8).cost == pytest.approx(4 * math.sqrt(2) + 2)
    g10 = read_map(EXAMPLES / "paper-10x10.txt")
    assert (g10.node(g10.start), g10.node(g10.goal), int(g10.blocked.sum())) == (30, 39, 4)
    octile = shortest_path(g10)
    assert octile.nodes[-4:] == [36, 37, 38, 39]
    assert octile.cost == pytest.approx(7 + 3 * math.sqrt(2))
    assert shortest_path(g10, metric="steps").cost == 10.0
    # the paper's remark: 36 -> 37 -> 28 -> 39 is as short as 36 -> 37 -> 38 -> 39 in steps
    assert path_cost([(3, 6), (3, 7), (2, 8), (3, 9)], metric="steps") == 3.0


def _check_scenarios(name: str, sample: int | None) -> None:
    grid, scenarios = load_scenarios(movingai_file(f"{name}.map.scen"))
    scenarios = [scenarios[i] for i in sample_indices(len(scenarios), sample)]
    field_cache: dict = {}
    mismatches = []
    for sc in scenarios:
        if sc.goal not in field_cache:
            field_cache.clear()
            field_cache[sc.goal] = cost_to_goal(grid, sc.goal)
        by_field = field_cache[sc.goal][sc.start]
        cost = shortest_path(grid, sc.start, sc.goal).cost
        assert cost == pytest.approx(by_field, abs=1e-9)
        if not matches_scen(cost, sc.optimal):
            mismatches.append((sc.index, sc.optimal, cost))
    assert not mismatches, mismatches[:5]


@pytest.mark.parametrize("name", SMALL_MAPS)
def test_referee_matches_every_scenario_of_small_movingai_maps(name):
    _check_scenarios(name, sample=None)


@pytest.mark.parametrize("name", LARGE_MAPS)
def test_referee_matches_sampled_scenarios_of_large_movingai_maps(name):
    _check_scenarios(name, sample=25)


@pytest.mark.parametrize("name", LARGE_MAPS)
def test_astar_agrees_with_dijkstra_on_large_maps(name):
    grid, scenarios = load_scenarios(movingai_file(f"{name}.map.scen"))
    for sc in (scenarios[i] for i in sample_indices(len(scenarios), 5)):
        a = astar_path(grid, sc.start, sc.goal)
        d = shortest_path(grid, sc.start, sc.goal)
        assert a.cost == pytest.approx(d.cost, abs=1e-9)


@settings(max_examples=150, deadline=None)
@given(
    blocked=st.integers(1, 9).flatmap(
        lambda h: st.integers(1, 9).flatmap(lambda w: arrays(bool, (h, w), elements=st.booleans()))
    ),
    corner_cutting=st.booleans(),
)
def test_grid_transitions_agree_with_single_moves(blocked, corner_cutting):
    """The vectorised dynamics table equals Grid.move on every free cell and move; a move from
    a blocked cell is a hit that stays put."""
    grid = Grid(blocked)
    table = grid.transitions(corner_cutting=corner_cutting)
    assert table.next_node.shape == (grid.cells, 8) and table.outcome.shape == (grid.cells, 8)
    for node in range(grid.cells):
        cell = grid.cell(node)
        for move in range(8):
            got = (table.next_node[node, move], table.outcome[node, move])
            if blocked[cell]:
                assert got[0] == node and got[1] in (HIT_WALL, HIT_OBSTACLE)
            else:
                there, outcome = grid.move(cell, move, corner_cutting=corner_cutting)
                assert got == (grid.node(there), outcome)
