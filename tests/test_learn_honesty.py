"""Learners see the map only through the transitions they try (the README's honesty rule).

Every (state, move) a training run queries is recorded; every entry of the dynamics that was
*not* queried is then replaced by garbage, and the same run (same seed) must give the identical
result. If a learner peeked at the map anywhere else, the garbage would change what it does.
"""

from __future__ import annotations

import numpy as np
import pytest

from qpath.grid import HIT_OBSTACLE, MOVED, Grid
from qpath.learn import LEARNERS, World, train_world

CASES = [
    ("q", {"init": "heuristic"}),
    ("q", {"init": "zero"}),
    ("q", {"init": "random", "exploration": "epsilon"}),
    ("q-replay", {"init": "heuristic"}),
    ("q-replay", {"init": "random"}),
    ("dyna", {}),
]
IDS = [f"{name}-{'-'.join(map(str, opts.values())) or 'default'}" for name, opts in CASES]


def _maps():
    rows = ["..........", "..........", "..#.......", "S.#......G", "..#.......", "..#......."]
    rows += [".........."] * 4
    paper = Grid(np.array([[c == "#" for c in r] for r in rows]), start=(3, 0), goal=(3, 9))
    rng = np.random.default_rng(5)
    blocked = rng.random((16, 16)) < 0.25
    blocked[0, 0] = blocked[15, 15] = False
    blocked[0, 1] = blocked[1, 0] = blocked[15, 14] = blocked[14, 15] = False
    return {"paper-10x10": paper, "random-16x16": Grid(blocked, start=(0, 0), goal=(15, 15))}


MAPS = _maps()


def _garbage_world(world: World, queried: np.ndarray, kind: str) -> World:
    nodes = np.arange(world.cells)[:, None].repeat(8, axis=1)
    if kind == "self-loop obstacle":
        fake_next, fake_out = nodes, np.full((world.cells, 8), HIT_OBSTACLE, dtype=np.int8)
    else:  # "teleport to goal": untried moves would lead straight to the goal
        fake_next = np.full((world.cells, 8), world.goal, dtype=np.int64)
        fake_out = np.full((world.cells, 8), MOVED, dtype=np.int8)
    next_node = np.where(queried, world.next_node, fake_next).astype(np.int64)
    outcome = np.where(queried, world.outcome, fake_out).astype(np.int8)
    return world._replace(next_node=next_node, outcome=outcome)


def _same(a, b, *, compare_path: bool) -> None:
    assert np.array_equal(a.q_table, b.q_table)
    assert np.array_equal(a.queried, b.queried)
    for name in ("episode_returns", "episode_lengths", "episode_hits"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.episodes, a.env_steps, a.stop_reason) == (b.episodes, b.env_steps, b.stop_reason)
    if compare_path:
        assert (a.nodes, a.cost, a.reached_goal) == (b.nodes, b.cost, b.reached_goal)


@pytest.mark.parametrize("garbage", ["self-loop obstacle", "teleport to goal"])
@pytest.mark.parametrize("metric", ["octile", "steps"])
@pytest.mark.parametrize("map_name", MAPS)
@pytest.mark.parametrize(("learner", "options"), CASES, ids=IDS)
def test_learner_result_is_unchanged_when_untried_transitions_are_garbage(
    learner, options, map_name, metric, garbage
):
    world = World.from_grid(MAPS[map_name], metric, False)
    for seed, budget in ((3, None), (4, 3)):  # a converged run and one stopped at a limit
        honest = train_world(world, learner=learner, seed=seed, max_episodes=budget, **options)
        assert honest.queried.any() and not honest.queried.all()
        if budget is None:
            assert honest.converged
        fake = _garbage_world(world, honest.queried, garbage)
        rerun = train_world(fake, learner=learner, seed=seed, max_episodes=budget, **options)
        # a converged greedy path runs over tried moves only, so it must be the same too
        _same(honest, rerun, compare_path=honest.converged)


def test_every_learner_is_covered_by_the_honesty_test():
    assert {name for name, _ in CASES} == set(LEARNERS)
