"""Learning among modeled obstacles in space-time: the world's optimistic assumption holds, its
exact cost is the referee's, and the learner reaches the referee's arrival without collisions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpath.dynamic import world as dynamic_world
from qpath.dynamic.evaluate import collisions
from qpath.dynamic.generate import _obstacle, generate_scenario
from qpath.dynamic.referee import earliest_arrival
from qpath.dynamic.scenario import DynamicScenario, PathObstacle, Walker
from qpath.dynamic.world import learn_arrival, space_time_grid, space_time_world, tick_cost
from qpath.errors import InputError, NoPathError
from qpath.grid import HIT_OBSTACLE, HIT_WALL, Grid
from qpath.learn.model import H_SCALE
from qpath.learn.tabular import check_optimistic, exact_cost, spacetime, train_tabular
from qpath.learn.tabular.spacetime import materialise
from qpath.maps import random_map, read_map
from qpath.plan import same_cost

from .conftest import movingai_file


def random_scenario(
    seed: int, side: int, density: float, count: int, horizon: int
) -> DynamicScenario:
    """A random map of ``side x (side + 1)`` cells with ``count`` random modeled obstacles."""
    grid = random_map(side, side + 1, density=density, seed=seed, ensure_path=False)
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid.blocked)
    obstacles = tuple(_obstacle(grid, free, rng, 1.0, True, 0.3) for _ in range(count))
    return DynamicScenario(grid, obstacles, horizon)


#: hypothesis strategies for the arguments of :func:`random_scenario`.
SCENARIOS = {
    "seed": st.integers(0, 10_000),
    "side": st.integers(2, 6),
    "density": st.sampled_from([0.0, 0.2]),
    "count": st.integers(0, 5),
    "horizon": st.integers(3, 12),
}


@settings(max_examples=40, deadline=None)
@given(**SCENARIOS)
def test_space_time_world_is_optimistic_and_its_exact_cost_is_the_referees(
    seed, side, density, count, horizon
):
    scenario = random_scenario(seed, side, density, count, horizon)
    world = space_time_world(scenario, horizon)
    check_optimistic(world)
    eps = tick_cost(horizon)
    try:
        referee = earliest_arrival(scenario)
    except NoPathError:
        assert exact_cost(world) == float("inf")
        return
    assert same_cost(exact_cost(world), referee.arrival + eps * referee.cost)


@pytest.mark.parametrize(
    ("name", "count"), [("arena", 10), ("den201d", 20), ("lak104d", 50)], ids=str
)
@pytest.mark.parametrize("seed", [0, 1])
def test_learned_arrival_is_the_referees_with_zero_collisions(name, count, seed):
    grid = read_map(movingai_file(f"{name}.map"))
    scenario = generate_scenario(grid, obstacles=count, speed=1.0, seed=seed)
    referee = earliest_arrival(scenario)
    learned = learn_arrival(scenario, seed=seed)
    assert learned.result.converged and learned.result.reached_goal
    assert learned.arrival == referee.arrival
    assert same_cost(learned.cost, referee.cost)
    assert collisions(scenario, learned.path) == 0


@pytest.mark.parametrize("learner", ["q", "q-replay"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_q_learners_reach_the_referees_arrival_on_small_maps(learner, seed):
    grid = random_map(10, 12, density=0.15, seed=seed)
    scenario = generate_scenario(grid, obstacles=6, speed=1.0, seed=seed)
    referee = earliest_arrival(scenario)
    learned = learn_arrival(scenario, learner=learner, seed=seed)
    assert learned.result.converged
    assert (learned.arrival, collisions(scenario, learned.path)) == (referee.arrival, 0)
    assert same_cost(learned.cost, referee.cost)


def test_learner_proves_unreachable_after_deepening_to_the_horizon():
    stopper = PathObstacle(cells=((0, 3), (0, 4)), end="stop")
    scenario = DynamicScenario(Grid.from_rows(["S...G"]), (stopper,), horizon=20)
    with pytest.raises(NoPathError, match="learner proved"):
        learn_arrival(scenario)


def test_learning_refuses_non_modeled_obstacles():
    walker = Walker(cell=(0, 3), speed=0.5)
    scenario = DynamicScenario(Grid.from_rows(["S...G"]), (walker,))
    with pytest.raises(InputError, match="obstacle 0 \\(walker\\) is not modeled"):
        learn_arrival(scenario)


def test_collisions_counts_shared_cells_and_swaps():
    ob = PathObstacle(cells=((0, 2), (0, 1)), end="stop")
    scenario = DynamicScenario(Grid.from_rows(["S..G"]), (ob,))
    assert collisions(scenario, [(0, 0), (0, 1)]) == 1  # shared at tick 1
    swap = PathObstacle(cells=((0, 1), (0, 0)), end="stop", offset=0)
    scenario = DynamicScenario(Grid.from_rows(["S..G", "...."]), (swap,))
    assert collisions(scenario, [(0, 0), (0, 1)]) == 1  # a swap
    assert collisions(scenario, [(0, 0), (1, 1), (1, 2), (0, 3)]) == 0


@pytest.mark.parametrize("made", [False, True], ids=["dense", "made-on-first-touch"])
def test_space_time_world_tells_a_collision_from_a_static_bump(made):
    # an obstacle waits in (0, 2); (1, 1) is a static block
    ob = PathObstacle(cells=((0, 2),), end="stop")
    scenario = DynamicScenario(Grid.from_rows(["S..G", ".#.."]), (ob,), 6)
    world = space_time_world(scenario, 6)
    if made:
        world = materialise(space_time_grid(scenario, 6))
    east, south, north = 2, 4, 0  # the move order N, NE, E, SE, S, SW, W, NW
    at = scenario.grid.node((0, 1))  # tick 0
    assert world.outcome[at, east] == spacetime.COLLISION
    assert world.outcome[at, south] == HIT_OBSTACLE
    assert world.outcome[at, north] == HIT_WALL
    assert world.next_state[at, east] == world.next_state[at, south] == world.states - 1


@settings(max_examples=30, deadline=None)
@given(**SCENARIOS)
def test_space_time_grid_is_the_dense_world_made_on_first_touch(
    seed, side, density, count, horizon
):
    scenario = random_scenario(seed, side, density, count, horizon)
    dense = space_time_world(scenario, horizon)
    made = materialise(space_time_grid(scenario, horizon))
    np.testing.assert_array_equal(made.degree, dense.degree)
    np.testing.assert_array_equal(made.terminal, dense.terminal)
    live = dense.exists()
    for name in ("next_state", "cost", "outcome", "model_next", "model_cost"):
        np.testing.assert_array_equal(getattr(made, name)[live], getattr(dense, name)[live])
    expected_h = np.where(dense.terminal, 0.0, dense.heuristic * H_SCALE)
    np.testing.assert_allclose(made.heuristic, expected_h, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("name", "count"), [("arena", 20), ("den201d", 50)], ids=str)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dyna_on_the_made_on_first_touch_world_matches_the_dense_one(name, count, seed):
    grid = read_map(movingai_file(f"{name}.map"))
    scenario = generate_scenario(grid, obstacles=count, speed=1.0, seed=seed)
    referee = earliest_arrival(scenario)
    sparse = learn_arrival(scenario, seed=seed, dense=False)
    dense = learn_arrival(scenario, seed=seed, dense=True)
    assert sparse.result.converged and dense.result.converged
    assert sparse.arrival == dense.arrival == referee.arrival
    assert same_cost(sparse.cost, referee.cost) and same_cost(dense.cost, referee.cost)
    assert collisions(scenario, sparse.path) == 0
    assert sparse.result.stats["states"] < grid.cells * (sparse.horizon + 1)
    # every move the learner knows it learned through the gate
    assert sparse.result.stats["tried"] <= int(sparse.result.queried.sum())


def test_a_full_index_grows_keeping_what_was_learned_and_learning_ends_the_same(monkeypatch):
    grid = read_map(movingai_file("lak104d.map"))
    scenario = generate_scenario(grid, obstacles=50, speed=1.0, seed=0)
    roomy = learn_arrival(scenario, dense=False)
    monkeypatch.setattr(spacetime, "first_capacity", lambda world: 64)
    cramped = learn_arrival(scenario, dense=False)
    assert cramped.path == roomy.path and cramped.result.converged
    growths = cramped.result.stats["growths"]
    assert growths > 0 == roomy.result.stats["growths"]
    # nothing learned is lost: at most the episodes the index filled up in are added (learning
    # again from scratch after each growth took 24 episodes here, against 14)
    assert cramped.episodes <= roomy.episodes + growths
    assert len(cramped.result.episode_returns) == cramped.result.episodes  # every attempt's


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_bump_into_the_static_map_is_learned_at_every_tick(seed):
    grid = random_map(40, 40, density=0.25, seed=seed)
    world = space_time_grid(generate_scenario(grid, obstacles=20, seed=seed), 160)
    result = train_tabular(world, learner="dyna")
    slot, action = np.nonzero(result.queried)
    node = result.stats["ids"][slot] % world.cells
    static = ~world.legal[node, action]
    assert static.sum() > 50
    bumps = node[static] * world.actions + action[static]
    assert len(np.unique(bumps)) == len(bumps)  # no move bumped into the map at two ticks
    # an orthogonal bump proves its target blocked: no other move into it is tried afterwards
    orthogonal = static & (action % 2 == 0) & (action < 8)
    target = world.geometric[node, action]
    into = orthogonal & (target != node)
    assert len(np.unique(target[into])) == into.sum()
    assert result.converged and result.stats["inferred"] > 0


def test_q_learners_on_a_made_on_first_touch_world_say_how_big_dense_tables_would_be():
    scenario = generate_scenario(Grid.empty(6, 6), obstacles=2, seed=0)
    with pytest.raises(InputError, match=r"dense tables over the .* GB\); use 'dyna'"):
        train_tabular(space_time_grid(scenario, 10), learner="q")


def test_q_learners_refuse_a_dense_world_too_big_to_build_and_suggest_dyna(monkeypatch):
    scenario = generate_scenario(Grid.empty(6, 6), obstacles=2, seed=0)
    monkeypatch.setattr(dynamic_world, "DENSE_LIMIT_BYTES", 1000)
    with pytest.raises(InputError, match=r"'q-replay' needs the dense .* GB; use --learner dyna"):
        learn_arrival(scenario, learner="q-replay")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_made_on_first_touch_world_is_read_only_through_the_gate(seed):
    # forbid every (cell, tick) no queried move leads to: the learner cannot tell
    scenario = generate_scenario(read_map(movingai_file("den201d.map")), obstacles=20, seed=seed)
    world = space_time_grid(scenario, 60)
    first = train_tabular(world, learner="dyna")
    ids = first.stats["ids"]
    slot, action = np.nonzero(first.queried)
    state = ids[slot]
    cells = world.cells
    tick, node = np.divmod(state, cells)
    target = world.geometric[node, action]
    reached = set(((target * world.key_ticks) + tick + 1).tolist())
    every = (np.arange(cells)[:, None] * world.key_ticks + np.arange(world.key_ticks)).ravel()
    extra = np.array(sorted(set(every.tolist()) - reached), dtype=np.int64)
    garbled = dataclasses.replace(world, forbidden_cells=np.union1d(world.forbidden_cells, extra))
    second = train_tabular(garbled, learner="dyna")
    assert first.converged and second.converged
    np.testing.assert_array_equal(second.path, first.path)
    assert second.env_steps == first.env_steps
    np.testing.assert_array_equal(second.stats["ids"], ids)


def test_space_time_world_with_a_forbidden_key_outside_its_cells_and_ticks_is_refused():
    world = space_time_grid(random_scenario(0, 4, 0.0, 1, 6), 6)
    keys = np.append(world.forbidden_cells, world.cells * world.key_ticks)
    with pytest.raises(InputError, match=r"world\.forbidden_cells must be sorted keys"):
        train_tabular(dataclasses.replace(world, forbidden_cells=keys))
