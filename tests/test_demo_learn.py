"""Learners given demonstrations: still optimal, still honest, and the shaping is the theory's.

Every learner, given an optimal, a poor (about 1.5x) or a misleading demonstration (into a dead
end and out again), reaches the referee's optimal cost, and its stop rule still only stops on a
proven-optimal path; a demonstration's transitions are the only thing about the map a learner
learns besides its own queries.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from qpath.errors import NoPathError
from qpath.grid import HIT_OBSTACLE, MOVED, Grid
from qpath.learn import LEARNERS, World, train, train_world
from qpath.learn.demo import (
    demo_advice,
    demo_from_cells,
    demo_potential,
    demo_via,
    example_demos,
    shortcut_cost,
)
from qpath.maps import random_map
from qpath.plan import shortest_path

from .conftest import SMALL_MAPS, is_legal, movingai_file, paper_8x8, paper_10x10

PAPER_MAPS = {"paper-8x8": paper_8x8, "paper-10x10": paper_10x10}
#: Every learner with its defaults, and the paper's learner with the paper's settings.
CONFIGS = {
    "q": {"learner": "q"},
    "q-paper": {"learner": "q", "init": "random", "alpha": 0.99, "gamma": 0.9},
    "q-replay": {"learner": "q-replay"},
    "q-replay-zero": {"learner": "q-replay", "init": "zero"},
    "dyna": {"learner": "dyna"},
}
KINDS = ("optimal", "poor", "misleading")
#: Scenarios sampled per Moving AI map.
SAMPLE = 6


def _check(result, grid, optimal, corner_cutting=False):
    assert result.converged, result.stop_reason
    assert result.reached_goal
    assert math.isclose(result.cost, optimal, abs_tol=1e-9), (result.cost, optimal)
    assert is_legal(grid, result.path, corner_cutting)


def test_example_demonstrations_are_optimal_poor_and_misleading():
    grid = paper_10x10()
    optimal = shortest_path(grid).cost
    demos = example_demos(grid)
    assert math.isclose(demos["optimal"].cost(), optimal)
    assert 1.4 * optimal <= shortcut_cost(demos["poor"]) <= 1.6 * optimal
    assert shortcut_cost(demos["misleading"]) > shortcut_cost(demos["poor"])
    # the misleading one turns in a dead end (here a map corner: at most 3 legal moves)
    inner = demos["misleading"].cells[1:-1]
    assert any(len(grid.neighbors(cell)) <= 3 for cell in inner)


POCKET_ROWS = [
    "S.........",
    "..........",
    ".#######..",
    ".#.....#..",
    ".#.....#..",
    ".####.##..",
    "..........",
    ".........G",
]  # a closed room whose only door is (5,5)


def test_learners_recover_from_a_demonstration_through_a_dead_end_pocket():
    """The demonstration enters a walled pocket, turns at its end and comes back out."""
    grid = Grid.from_rows(POCKET_ROWS)
    demo = demo_via(grid, [(3, 2)])  # through the door to the room's far corner, and back
    nodes = demo.nodes
    assert len(set(nodes)) < len(nodes)  # it walks back out the way it came
    optimal = shortest_path(grid).cost
    assert demo.cost() > 1.5 * optimal
    assert optimal < shortcut_cost(demo) < demo.cost()  # the excursion through the door is cut
    for options in CONFIGS.values():
        for seed in range(3):
            _check(train(grid, seed=seed, demos=[demo], **options), grid, optimal)


@pytest.mark.parametrize("metric", ["octile", "steps"])
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("map_name", PAPER_MAPS)
@pytest.mark.parametrize("config", CONFIGS)
def test_learner_with_a_demonstration_reaches_optimal_on_paper_maps(config, map_name, kind, metric):
    grid = PAPER_MAPS[map_name]()
    optimal = shortest_path(grid, metric=metric).cost
    demo = example_demos(grid, metric=metric)[kind]
    for seed in range(5):
        result = train(grid, metric=metric, seed=seed, demos=[demo], **CONFIGS[config])
        _check(result, grid, optimal)


@pytest.mark.parametrize("map_name", SMALL_MAPS)
def test_learners_with_demonstrations_reach_optimal_on_movingai_scenarios(map_name):
    from qpath.maps import load_scenarios

    grid, scenarios = load_scenarios(movingai_file(f"{map_name}.map.scen"))
    step = max(1, len(scenarios) // SAMPLE)
    failures = []
    for scenario in scenarios[step // 2 :: step][:SAMPLE]:  # spread over the buckets
        g = grid.replace(start=scenario.start, goal=scenario.goal)
        optimal = shortest_path(g).cost
        demos = example_demos(g)
        for kind in KINDS:
            for config, options in CONFIGS.items():
                result = train(g, seed=scenario.index, demos=[demos[kind]], **options)
                ok = result.converged and math.isclose(result.cost, optimal, abs_tol=1e-9)
                if not ok:
                    failures.append((scenario.index, kind, config, result.stop_reason))
    assert failures == []


def test_several_demonstrations_at_once_are_used_together():
    grid = paper_10x10()
    demos = example_demos(grid)
    optimal = shortest_path(grid).cost
    for options in CONFIGS.values():
        shown = [demos["misleading"], demos["poor"], demos["optimal"]]
        result = train(grid, demos=shown, **options)
        _check(result, grid, optimal)
    result = train(grid, learner="q", init="random", demos=list(demos.values()))
    assert result.stats["demo_transitions"] == sum(d.steps for d in demos.values())


def test_demonstrations_respect_and_use_the_corner_rule():
    blocked = np.zeros((3, 3), dtype=bool)
    blocked[1, 0] = True
    grid = Grid(blocked, start=(2, 0), goal=(0, 2))
    demo = demo_from_cells(["2,0", "1,1", "0,2"], grid, corner_cutting=True)
    optimal = shortest_path(grid, corner_cutting=True).cost
    for options in CONFIGS.values():
        result = train(grid, corner_cutting=True, demos=[demo], **options)
        _check(result, grid, optimal, corner_cutting=True)


def test_an_optimal_demonstration_on_an_open_map_is_certified_without_any_episode():
    """The free-space lower bound equals the demonstration's cost: proven before acting."""
    grid = paper_8x8()
    demo = example_demos(grid)["optimal"]
    for options in (CONFIGS["q"], CONFIGS["q-paper"], CONFIGS["q-replay-zero"]):
        result = train(grid, demos=[demo], **options)
        assert (result.converged, result.episodes, result.env_steps) == (True, 0, 0)
        assert result.nodes == list(demo.nodes)
        assert not result.queried.any()  # told, never tried


def test_an_optimal_demonstration_saves_the_papers_learner_episodes():
    grid = paper_10x10()
    demo = example_demos(grid)["optimal"]
    without = [train(grid, seed=s, **CONFIGS["q-paper"]).episodes for s in range(9)]
    with_demo = [train(grid, seed=s, demos=[demo], **CONFIGS["q-paper"]).episodes for s in range(9)]
    assert np.median(with_demo) < np.median(without)


def test_an_optimal_demonstration_saves_dyna_env_steps():
    """dyna starts with the demonstrated moves known and never explores past their cost."""
    maps = [paper_8x8(), paper_10x10()]
    maps += [random_map(40, 40, density=0.25, seed=seed) for seed in range(6)]
    without, shown = [], []
    for grid in maps:
        best = shortest_path(grid)
        demo = demo_from_cells(best.path, grid)
        plain = train(grid, learner="dyna")
        told = train(grid, learner="dyna", demos=[demo])
        _check(told, grid, best.cost)
        assert told.stats["demo_model_seeded"] and told.stats["demo_transitions"] == demo.steps
        without.append(plain.env_steps)
        shown.append(told.env_steps)
    assert all(b <= a for a, b in zip(without, shown, strict=True)), (without, shown)
    assert sum(shown) < 0.9 * sum(without), (without, shown)


@pytest.mark.parametrize("config", CONFIGS)
def test_stop_rule_with_misleading_demonstrations_never_stops_on_a_non_optimal_path(config):
    """Random small maps, short budgets, misleading demonstrations: converged => optimal."""
    rng = np.random.default_rng(23)
    checked = 0
    for trial in range(10):
        blocked = rng.random((7, 7)) < 0.3
        blocked[6, 0] = blocked[0, 6] = False
        grid = Grid(blocked, start=(6, 0), goal=(0, 6))
        metric = ("octile", "steps")[trial % 2]
        try:
            optimal = shortest_path(grid, metric=metric).cost
        except NoPathError:
            continue
        demos = example_demos(grid, metric=metric)
        for seed in range(3):
            for kind in ("poor", "misleading"):
                result = train(
                    grid,
                    metric=metric,
                    seed=seed,
                    max_episodes=1 + seed * 5,
                    demos=[demos[kind]],
                    **CONFIGS[config],
                )
                if result.converged:
                    checked += 1
                    assert math.isclose(result.cost, optimal, abs_tol=1e-9), (trial, seed, kind)
                    assert is_legal(grid, result.path)
    assert checked > 0


# --- honesty -------------------------------------------------------------------------------
def _demonstrated(world: World, demos) -> np.ndarray:
    told = np.zeros((world.cells, 8), dtype=bool)
    for demo in demos:
        rows = demo.transitions()
        told[rows[:, 0], rows[:, 1]] = True
    return told


@pytest.mark.parametrize("kind", ["optimal", "misleading"])
@pytest.mark.parametrize("config", CONFIGS)
def test_with_a_demonstration_learners_see_only_what_they_tried_or_were_shown(config, kind):
    """Every dynamics entry neither queried nor demonstrated is replaced by garbage (moves into
    self-loop obstacle hits): the same run must give the identical result."""
    grid = paper_10x10()
    world = World.from_grid(grid)
    demos = [example_demos(grid)[kind]]
    for seed, budget in ((3, None), (4, 2)):
        honest = train_world(world, seed=seed, max_episodes=budget, demos=demos, **CONFIGS[config])
        known = honest.queried | _demonstrated(world, demos)
        assert not known.all()
        nodes = np.arange(world.cells)[:, None].repeat(8, axis=1)
        fake = world._replace(
            next_node=np.where(known, world.next_node, nodes).astype(np.int64),
            outcome=np.where(known, world.outcome, HIT_OBSTACLE).astype(np.int8),
        )
        rerun = train_world(fake, seed=seed, max_episodes=budget, demos=demos, **CONFIGS[config])
        assert np.array_equal(honest.q_table, rerun.q_table)
        assert np.array_equal(honest.queried, rerun.queried)
        assert np.array_equal(honest.episode_returns, rerun.episode_returns)
        assert (honest.episodes, honest.env_steps, honest.stop_reason) == (
            rerun.episodes,
            rerun.env_steps,
            rerun.stop_reason,
        )
        if honest.converged:
            assert honest.nodes == rerun.nodes


def test_demonstrated_transitions_are_not_counted_as_env_queries():
    grid = paper_10x10()
    demo = example_demos(grid)["optimal"]
    result = train(grid, learner="q", init="random", demos=[demo], max_episodes=1)
    assert result.env_steps == int(result.episode_lengths.sum())
    assert result.stats["demo_transitions"] == demo.steps


def test_every_learner_is_covered_by_the_demo_tests():
    assert {options["learner"] for options in CONFIGS.values()} == set(LEARNERS)


# --- the shaping ---------------------------------------------------------------------------
def test_shaping_by_reward_equals_initialising_q_with_the_potential():
    """Wiewiora (2003), in qpath's semi-Markov form: learning from r + gamma**c Phi(s') - Phi(s)
    from Q0 and learning from r from Q0 + Phi(s) give tables that differ by exactly Phi(s), for
    the same experience; so the greedy choices (and Boltzmann's) are the same."""
    grid = paper_10x10()
    world = World.from_grid(grid)
    demo = example_demos(grid)["poor"]
    gamma, alpha = 0.9, 0.7
    phi = demo_potential(world, [demo], gamma, 0.5)
    cost = world.move_cost
    rng = np.random.default_rng(0)
    q0 = rng.random((world.cells, 8)) * 0.01
    shaped, initialised = q0.copy(), q0 + phi[:, None]
    free = np.flatnonzero(~grid.blocked.ravel())
    for _ in range(5000):
        s = int(rng.choice(free))
        if s == world.goal:
            continue
        a = int(rng.integers(8))
        s2, out = int(world.next_node[s, a]), world.outcome[s, a]
        reward = -1.0 if out != MOVED else 0.0
        reward += gamma ** (cost[a] - 1) if s2 == world.goal else 0.0
        disc = gamma ** cost[a]
        for q, bonus in ((shaped, disc * phi[s2] - phi[s]), (initialised, 0.0)):
            future = 0.0 if s2 == world.goal else disc * q[s2].max()
            q[s, a] = (1 - alpha) * q[s, a] + alpha * (reward + bonus + future)
    assert np.allclose(initialised, shaped + phi[:, None], atol=1e-12)
    assert phi[world.goal] == 0.0


def test_potential_is_at_least_the_demonstrated_value_and_rises_towards_the_goal():
    grid = paper_10x10()
    world = World.from_grid(grid)
    demo = example_demos(grid)["optimal"]
    phi = demo_potential(world, [demo], 0.9, 1.0)
    remaining = np.cumsum([world.move_cost[m] for m in demo.moves][::-1])[::-1]
    for node, left in zip(demo.nodes[:-1], remaining, strict=True):
        assert phi[node] >= 0.9 ** (left - 1) * (1 - 1e-12)  # D(s_k) <= L_k
    along = [phi[n] for n in demo.nodes[:-1]]
    assert along[-1] == max(along) > along[0]
    far = grid.node((9, 0))  # far from the demonstration
    assert phi[far] < min(along)


def test_advice_marks_only_the_moves_not_shown_at_shown_states():
    grid = paper_8x8()
    demo = demo_via(grid)
    advice = demo_advice(grid.cells, demo.transitions(), 0.05)
    for node, move in zip(demo.nodes[:-1], demo.moves, strict=True):
        assert advice[node, move] == 0.0
        assert (np.delete(advice[node], move) == -0.05).all()
    assert (advice[demo.nodes[-1]] == 0).all() and (advice[0] == 0).all()


def test_shaping_weight_zero_is_seeding_only_and_still_optimal():
    grid = paper_10x10()
    demo = example_demos(grid)["misleading"]
    result = train(grid, learner="q", init="random", demos=[demo], demo_shaping=0.0)
    assert result.settings["demo_shaping"] == 0.0
    _check(result, grid, shortest_path(grid).cost)
