"""The Q kernel's exploration: its cached Boltzmann weights and the moves it samples.

The kernel caches ``exp((Q(s, b) - ref) / T)`` per state and updates one weight per Q update;
these tests check the cache against a fresh softmax and the sampled moves against eq. 4. They
capture the kernel's own arrays by wrapping :func:`qpath.learn.qlearning.q_chunk`.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from qpath.grid import MOVED
from qpath.learn import World, qlearning, train, train_world
from qpath.maps import random_map

PARAMS = list(inspect.signature(qlearning.q_chunk.py_func).parameters)


@pytest.fixture
def kernel_calls(monkeypatch):
    """Every call of the Q kernel during the test, as a dict of its arguments (the arrays are the
    kernel's own, so after training they hold its final state)."""
    calls = []
    real = qlearning.q_chunk

    def spy(*args):
        calls.append(dict(zip(PARAMS, args, strict=True)))
        return real(*args)

    monkeypatch.setattr(qlearning, "q_chunk", spy)
    return calls


@pytest.mark.parametrize("learner", ["q", "q-replay"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cached_boltzmann_weights_equal_a_fresh_softmax_after_training(kernel_calls, learner, seed):
    grid = random_map(16, 16, density=0.2, seed=seed)
    train(
        grid, learner=learner, init="random", exploration="boltzmann", seed=seed,
        max_env_steps=200_000, max_episode_steps=5_000,
    )  # fmt: skip
    args = kernel_calls[-1]
    q = args["q"]
    weights, wstamp, sched = (getattr(args["explorer"], n) for n in ("weights", "wstamp", "sched"))
    temperature = sched[3]
    valid = wstamp[:-1] == wstamp[-1]
    assert valid.sum() > 20, "too few cached rows to check"
    z = (q[valid] - weights[valid, 8][:, None]) / temperature
    expected = np.where(np.abs(z) < qlearning.WEIGHT_EXPONENT, np.exp(z), 0.0)
    np.testing.assert_allclose(weights[valid, :8], expected, rtol=1e-12, atol=0)
    # the reference is never far below the row's max, so its best weight is not tiny
    assert (weights[valid, :8].max(axis=1) > 1e-3).all()


def _fan_world(move_cost: np.ndarray) -> World:
    """Every move from the start (node 4 of a 3x3 map) reaches the goal (node 0) in one step."""
    next_node = np.repeat(np.arange(9)[:, None], 8, axis=1).astype(np.int64)
    outcome = np.full((9, 8), MOVED, dtype=np.int8)
    next_node[4, :] = 0
    return World((3, 3), 4, 0, move_cost, next_node, outcome)


@pytest.mark.parametrize("temperature", [0.02, 0.1])
def test_boltzmann_samples_moves_with_the_softmax_of_their_q_values(kernel_calls, temperature):
    """From the start every move reaches the goal, each with its own cost, so each episode's
    return names its move; after the values settle, the counts follow eq. 4."""
    cost = 1.0 + 0.1 * np.arange(8)
    world = _fan_world(cost)
    train_world(world, learner="q", init="random", max_episodes=1, seed=3)
    args = dict(kernel_calls[-1])
    gamma = 0.9
    goal_reward = gamma ** (cost - 1.0)
    episodes = 60_000
    log = qlearning.EpisodeLog(
        np.zeros(episodes), np.zeros(episodes, dtype=np.int64), np.zeros(episodes, dtype=np.int64)
    )
    args.update(
        rule=args["rule"]._replace(alpha=0.5, cert_kind=qlearning.CERT_NONE),
        step_budget=10 * episodes, episode_budget=episodes,
        explorer=args["explorer"]._replace(sched=np.array([temperature, 1.0, temperature, -1.0])),
        task=args["task"]._replace(goal_reward=goal_reward, disc=gamma**cost), log=log,
    )  # fmt: skip
    args["q"][4] = 2.0  # optimistic, so that every move is tried and its value settles
    args["explorer"].wstamp[:-1] = -1
    ran, steps, _ = qlearning.q_chunk(*(args[name] for name in PARAMS))
    assert ran == episodes and steps == episodes
    returns = log.returns[1000:]  # after the values have settled on goal_reward
    moves = np.argmin(np.abs(returns[:, None] - goal_reward[None, :]), axis=1)
    assert np.allclose(returns, goal_reward[moves])
    np.testing.assert_allclose(args["q"][4], goal_reward, rtol=1e-9)
    p = np.exp((goal_reward - goal_reward.max()) / temperature)
    p /= p.sum()
    counts = np.bincount(moves, minlength=8)
    n = len(moves)
    sigma = np.sqrt(n * p * (1 - p))
    assert (np.abs(counts - n * p) <= 5 * sigma + 1).all(), (counts, n * p)
    assert counts[-1] > 0 or n * p[-1] < 1  # the rarest move is sampled when it should be


def test_a_long_episode_has_the_return_of_its_first_steps():
    """0.9 ** 7000 is below the smallest float: an episode of 50,000 steps has the same return
    as its first 8,000 steps (the kernel floors the discount to 0 there instead of carrying a
    subnormal one)."""
    grid = random_map(32, 32, density=0.2, seed=0)
    blocked = grid.blocked.copy()
    blocked[-2:, -2:] = True
    blocked[-1, -1] = False  # the goal walled in: every episode runs to its step limit
    grid = grid.replace(blocked=blocked)
    runs = [
        train(grid, learner="q", init="zero", max_episodes=1, max_episode_steps=steps)
        for steps in (8_000, 50_000)
    ]
    assert [r.episode_lengths[0] for r in runs] == [8_000, 50_000]
    assert runs[0].episode_returns[0] < -1e-3  # the early bumps count
    assert runs[1].episode_returns[0] == runs[0].episode_returns[0]
