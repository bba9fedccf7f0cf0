"""Property tests: on random small maps the learners' converged paths are legal and optimal."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from qpath.errors import NoPathError
from qpath.grid import Grid
from qpath.learn import DEFAULT_LEARNER, train
from qpath.plan import shortest_path


@st.composite
def small_problems(draw):
    height = draw(st.integers(1, 8))
    width = draw(st.integers(2 if height == 1 else 1, 8))
    density = draw(st.floats(0.0, 0.6))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((height, width)) < density
    free = [(r, c) for r in range(height) for c in range(width) if not blocked[r, c]]
    assume(len(free) >= 2)
    start = draw(st.sampled_from(free))
    goal = draw(st.sampled_from([cell for cell in free if cell != start]))
    metric = draw(st.sampled_from(["octile", "steps"]))
    corner_cutting = draw(st.booleans())
    grid = Grid(blocked, start=start, goal=goal)
    try:
        optimal = shortest_path(grid, metric=metric, corner_cutting=corner_cutting).cost
    except NoPathError:
        optimal = math.inf
    return grid, metric, corner_cutting, optimal


def _legal(grid: Grid, path, corner_cutting: bool) -> bool:
    for here, there in itertools.pairwise(path):
        if there not in [cell for _, cell in grid.neighbors(here, corner_cutting=corner_cutting)]:
            return False
    return True


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_problems())
def test_best_learner_converges_to_a_legal_optimal_path(problem):
    grid, metric, corner_cutting, optimal = problem
    result = train(grid, learner=DEFAULT_LEARNER, metric=metric, corner_cutting=corner_cutting)
    if math.isinf(optimal):
        assert result.stop_reason == "unreachable" and not result.reached_goal
        return
    assert result.converged
    assert result.path[0] == grid.start and result.path[-1] == grid.goal
    assert _legal(grid, result.path, corner_cutting)
    assert math.isclose(result.cost, optimal, abs_tol=1e-9)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    small_problems(),
    st.sampled_from(
        [
            ("q", "heuristic"),
            ("q", "zero"),
            ("q", "random"),
            ("q-replay", "heuristic"),
            ("q-replay", "zero"),
            ("dyna", None),
        ]
    ),
    st.integers(0, 1000),
    st.integers(1, 60),
)
def test_converged_implies_optimal_for_every_learner(problem, config, seed, max_episodes):
    grid, metric, corner_cutting, optimal = problem
    learner, init = config
    result = train(
        grid,
        learner=learner,
        init=init,
        metric=metric,
        corner_cutting=corner_cutting,
        seed=seed,
        max_episodes=max_episodes,
        max_episode_steps=500,
    )
    if result.converged:
        assert math.isclose(result.cost, optimal, abs_tol=1e-9)
        assert _legal(grid, result.path, corner_cutting)
    if result.stop_reason == "unreachable":
        assert math.isinf(optimal)
