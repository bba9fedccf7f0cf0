"""The best learner reaches the referee's optimal cost on Moving AI benchmark scenarios."""

from __future__ import annotations

import math

import pytest

from qpath.bench import sample_indices
from qpath.learn import DEFAULT_LEARNER, train
from qpath.plan import shortest_path

from .conftest import SMALL_MAPS, movingai_file

SAMPLE = 10


@pytest.mark.parametrize("map_name", SMALL_MAPS)
def test_best_learner_reaches_optimal_cost_on_movingai_scenarios(map_name):
    from qpath.maps import load_scenarios

    grid, scenarios = load_scenarios(movingai_file(f"{map_name}.map.scen"))
    sample = [scenarios[i] for i in sample_indices(len(scenarios), SAMPLE)]  # short to long
    failures = []
    for scenario in sample:
        result = train(grid, learner=DEFAULT_LEARNER, start=scenario.start, goal=scenario.goal)
        referee = shortest_path(grid, scenario.start, scenario.goal).cost
        ok = (
            result.converged
            and math.isclose(result.cost, referee, abs_tol=1e-9)
            and math.isclose(result.cost, scenario.optimal, abs_tol=1e-4)
        )
        if not ok:
            failures.append((scenario.index, result.stop_reason, result.cost, referee))
    assert failures == []
