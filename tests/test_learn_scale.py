"""The best learner at scale: optimal on 512x512 Moving AI maps, in few episodes and few sweeps.

Counts, not timings: the episodes a run takes and the planning work it does (sweeps over the
learned model, expansions) are deterministic; seconds are measured by benchmarks/dyna_scale.py.
"""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

from qpath.bench import sample_indices
from qpath.grid import Grid
from qpath.learn import DEFAULT_LEARNER, greedy_path, train
from qpath.maps import load_scenarios, random_map
from qpath.plan import shortest_path

from .conftest import movingai_file

LARGE = ("random512-10-0", "maze512-1-0")
SCENARIOS = 3  # evenly spaced over each file's buckets, short to long


@pytest.fixture(scope="module", params=LARGE)
def large_runs(request):
    grid, scenarios = load_scenarios(movingai_file(f"{request.param}.map.scen"))
    runs = []
    for index in sample_indices(len(scenarios), SCENARIOS):
        scenario = scenarios[index]
        result = train(grid, learner=DEFAULT_LEARNER, start=scenario.start, goal=scenario.goal)
        referee = shortest_path(grid, scenario.start, scenario.goal)
        runs.append((scenario, result, referee))
    return grid, runs


def test_best_learner_is_optimal_on_512x512_scenarios(large_runs):
    grid, runs = large_runs
    for scenario, result, referee in runs:
        assert result.converged, scenario.index
        assert math.isclose(result.cost, referee.cost, abs_tol=1e-9), scenario.index
        assert math.isclose(result.cost, scenario.optimal, abs_tol=1e-3), scenario.index
        assert result.path[0] == scenario.start and result.path[-1] == scenario.goal
        # the table's first argmax from the start is that path, over the real map
        walk = greedy_path(result.q_table, grid, start=scenario.start, goal=scenario.goal)
        assert walk.nodes == result.nodes and walk.reached_goal
        # and every free cell has a best move (no row of -inf but for cells proven blocked)
        assert np.isfinite(result.q_table[~grid.blocked.ravel()].max(axis=1)).all()


def test_best_learner_needs_few_episodes_and_few_sweeps_at_scale(large_runs):
    grid, runs = large_runs
    episodes = [result.episodes for _, result, _ in runs]
    assert statistics.median(episodes) <= 10
    for scenario, result, _ in runs:
        # planning work: a handful of sweeps over the learned model, not one per bump
        assert result.stats["sweeps"] <= 8, scenario.index
        assert result.stats["expansions"] <= 4 * grid.cells, scenario.index
        assert result.stats["surprises"] > 100  # (it did learn the map by bumping into it)


def test_best_learner_heads_for_the_goal_when_exploring_does_not_fit_an_episode():
    grid = random_map(40, 40, density=0.25, seed=3)
    free = np.argwhere(~grid.blocked)
    start, goal = tuple(int(v) for v in free[0]), tuple(int(v) for v in free[-1])
    optimal = shortest_path(grid, start, goal).cost
    roomy = train(grid, start=start, goal=goal)
    tight = train(grid, start=start, goal=goal, max_episode_steps=300)
    assert roomy.converged and tight.converged
    assert math.isclose(roomy.cost, optimal, abs_tol=1e-9)
    assert math.isclose(tight.cost, optimal, abs_tol=1e-9)
    assert roomy.episodes == 1 < tight.episodes
    assert (tight.episode_lengths <= 300).all()


def test_best_learner_proves_an_enclosed_goal_unreachable_on_a_large_map():
    blocked = np.zeros((128, 128), dtype=bool)
    blocked[60:63, 60:63] = True
    blocked[61, 61] = False  # the goal, walled in
    result = train(Grid(blocked, start=(5, 5), goal=(61, 61)))
    assert result.stop_reason == "unreachable" and not result.reached_goal
    assert result.episodes == 1
