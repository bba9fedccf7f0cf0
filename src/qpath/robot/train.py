"""Training the compact robot table over many generated maps (a curriculum), in numba kernels.

One Q-table of ``n_states x 6`` (the state variant's states, the paper's 6 actions) is learned by
one-step Q-learning, ``Q(s, a) += alpha * (r + gamma * max Q(s', .) - Q(s, a))`` with
``alpha = max(alpha_min, 1 / visits(s, a))``, over a curriculum of random maps of growing size and
obstacle density (:data:`DEFAULT_CURRICULUM`: 8x8 empty up to 32x32, about 200 000 episodes, a few
seconds). Each episode draws a goal and a start in the same connected part of one map and a random
initial heading; exploration is epsilon-greedy, epsilon falling linearly over each stage. The
learner sees only state numbers, actions, rewards and the end of an episode (:func:`_learn`); the
environment kernels (:mod:`qpath.robot.kernels`) read the map and compute the sensor state.

The paper's state is so aliased that bootstrapping from the (aliased) next state hurts: its table
learns the expected immediate reward (``gamma = 0``); the ``sensors`` variant uses
``gamma = 0.6`` (:func:`default_config`; both measured, see ``BENCHMARKS.md``).

After learning, the float table is quantised (:mod:`qpath.robot.table`) and the robot's run-time
policy is *calibrated*: the kernels run each candidate (greedy, epsilon 0.1-0.3, Boltzmann at
temperatures 4-48 table units) with the integer policy on 200 validation maps (20x20 at 10%, a
seed stream of their own, never the evaluation maps); among the candidates whose success rate is
within ``calibrate_tolerance`` (2 points) of the best, the one with the shortest mean path wins.

>>> result = train_table("paper", seed=1, curriculum=QUICK_CURRICULUM)
>>> result.table.variant.name, result.table.values.shape, len(result.table.to_bytes())
('paper', (128, 6), 792)
"""

# The numba kernels draw with the legacy np.random API (seeded inside the kernel): numba
# compiles it, not np.random.Generator methods.
# ruff: noqa: NPY002
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba as nb
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import InputError
from ..grid import MOVED, Grid
from . import kernels
from .evaluate import evaluate, map_seed, summarise
from .policy import RuntimeMode, RuntimePolicy
from .table import RobotTable, quantise
from .variants import Variant, get_variant

__all__ = [
    "DEFAULT_CURRICULUM",
    "QUICK_CURRICULUM",
    "Stage",
    "TrainConfig",
    "TrainResult",
    "default_config",
    "train_table",
]


@dataclass(frozen=True)
class Stage:
    """One curriculum stage: ``maps`` random maps of ``size`` at ``density``, ``episodes`` runs."""

    size: int
    density: float
    maps: int
    episodes: int

    def to_json(self) -> dict:
        return {
            "size": self.size,
            "density": self.density,
            "maps": self.maps,
            "episodes": self.episodes,
        }


#: The default curriculum: small empty maps first, then larger and denser ones.
DEFAULT_CURRICULUM: tuple[Stage, ...] = (
    Stage(8, 0.0, 20, 4_000),
    Stage(10, 0.05, 40, 8_000),
    Stage(12, 0.1, 60, 12_000),
    Stage(16, 0.1, 80, 16_000),
    Stage(16, 0.2, 80, 16_000),
    Stage(20, 0.1, 100, 24_000),
    Stage(20, 0.15, 100, 24_000),
    Stage(24, 0.2, 100, 24_000),
    Stage(32, 0.1, 60, 16_000),
)

#: A small curriculum for tests (a second or two).
QUICK_CURRICULUM: tuple[Stage, ...] = (
    Stage(8, 0.0, 10, 1_000),
    Stage(12, 0.1, 20, 3_000),
    Stage(20, 0.1, 30, 4_000),
)


@dataclass(frozen=True)
class TrainConfig:
    """Learning and reward settings (defaults: the ones the benchmarks use)."""

    gamma: float = 0.9
    alpha_min: float = 0.02
    epsilon_start: float = 0.3
    epsilon_end: float = 0.05
    reward_goal: float = 5.0
    reward_wall: float = -1.0
    reward_obstacle: float = -1.0
    reward_progress: float = 1.0
    reward_step: float = -0.2
    temperature: float = 0.0  # > 0: Boltzmann behaviour and expected-SARSA target
    episode_steps: int = 8  # x (rows + cols)
    corner_cutting: bool = False
    value_bytes: int = 1
    calibrate_maps: int = 200
    calibrate_size: int = 20
    calibrate_density: float = 0.1
    calibrate_tolerance: float = 0.02

    def rewards(self) -> np.ndarray:
        return np.array(
            [
                self.reward_goal,
                self.reward_wall,
                self.reward_obstacle,
                self.reward_progress,
                self.reward_step,
            ]
        )

    def to_json(self) -> dict:
        return dict(self.__dict__)


@dataclass
class TrainResult:
    """What :func:`train_table` returns: the quantised table, the float Q-table and records."""

    table: RobotTable
    q_values: np.ndarray
    stages: list[dict] = field(default_factory=list)
    calibration: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def _stage_maps(
    stage: Stage, seed: int, stage_index: int, corner_cutting: bool
) -> tuple[list[Grid], np.ndarray, np.ndarray]:
    from ..maps import random_map

    grids = [
        random_map(
            stage.size,
            stage.size,
            density=stage.density,
            seed=map_seed("train", seed, stage_index, i),
        )
        for i in range(stage.maps)
    ]
    blocked = np.stack([g.blocked for g in grids]).astype(np.bool_)
    labels = np.stack([component_labels(g, corner_cutting) for g in grids])
    return grids, blocked, labels


def component_labels(grid: Grid, corner_cutting: bool = False) -> np.ndarray:
    """Connected part of every cell (``-1`` for blocked cells), flat, from the legal moves."""
    trans = grid.transitions(corner_cutting=corner_cutting)
    legal = trans.outcome == MOVED
    rows = np.nonzero(legal)[0]
    graph = csr_matrix(
        (np.ones(rows.size), (rows, trans.next_node[legal])), shape=(grid.cells,) * 2
    )
    _, labels = connected_components(graph, directed=False)
    labels = labels.astype(np.int64)
    labels[grid.blocked.ravel()] = -1
    return labels


@nb.njit(cache=True)
def _soft(q_row, temperature, out):
    top = np.max(q_row)
    total = 0.0
    for a in range(q_row.size):
        out[a] = math.exp((q_row[a] - top) / temperature)
        total += out[a]
    for a in range(q_row.size):
        out[a] /= total


@nb.njit(cache=True)
def _learn(q, visits, state, action, reward, next_state, terminal, gamma, alpha_min, temperature):
    """The learner: one update from a transition (nothing else).

    ``temperature <= 0``: Q-learning (max over the next state); else expected SARSA under the
    Boltzmann policy of that temperature.
    """
    visits[state, action] += 1
    alpha = max(alpha_min, 1.0 / visits[state, action])
    target = reward
    if not terminal:
        if temperature <= 0:
            target += gamma * np.max(q[next_state])
        else:
            probs = np.empty(q.shape[1])
            _soft(q[next_state], temperature, probs)
            target += gamma * np.sum(probs * q[next_state])
    q[state, action] += alpha * (target - q[state, action])


@nb.njit(cache=True)
def _choose(q_row, epsilon, temperature):
    if temperature > 0:
        probs = np.empty(q_row.size)
        _soft(q_row, temperature, probs)
        u = np.random.random()
        acc = 0.0
        for a in range(q_row.size):
            acc += probs[a]
            if u < acc:
                return a
        return q_row.size - 1
    if np.random.random() < epsilon:
        return np.random.randint(q_row.size)
    return kernels.policy_greedy(q_row)


@nb.njit(cache=True)
def _train_stage(
    blocked_stack, labels, q, visits, codes, sizes, rewards, gamma, alpha_min, episodes,
    max_steps, eps_start, eps_end, seed, corner, temperature,
):  # fmt: skip
    np.random.seed(seed)
    n_maps, height, width = blocked_stack.shape
    cells = height * width
    successes = 0
    total_steps = 0
    for episode in range(episodes):
        epsilon = eps_start + (eps_end - eps_start) * episode / max(1, episodes - 1)
        m = np.random.randint(n_maps)
        blocked = blocked_stack[m]
        # environment: a goal and a start in the same connected part, a random heading
        goal = -1
        start = -1
        for _ in range(200):
            g = np.random.randint(cells)
            s = np.random.randint(cells)
            if g != s and labels[m, g] >= 0 and labels[m, g] == labels[m, s]:
                goal = g
                start = s
                break
        if goal < 0:
            continue
        goal_row, goal_col = goal // width, goal % width
        row, col = start // width, start % width
        heading = np.random.randint(8)
        last = MOVED
        state = kernels.env_observe(
            blocked, row, col, heading, goal_row, goal_col, last, codes, sizes, corner
        )
        for _ in range(max_steps):
            action = _choose(q[state], epsilon, temperature)
            d_before = kernels.octile(row, col, goal_row, goal_col)
            row, col, heading, last, direction = kernels.env_action(
                blocked, row, col, heading, action, corner
            )
            cost = 0.0
            if last == MOVED:
                cost = math.sqrt(2.0) if direction % 2 == 1 else 1.0
            at_goal = row == goal_row and col == goal_col
            d_after = kernels.octile(row, col, goal_row, goal_col)
            reward = kernels.env_reward(last, d_before, d_after, cost, at_goal, rewards)
            next_state = kernels.env_observe(
                blocked, row, col, heading, goal_row, goal_col, last, codes, sizes, corner
            )
            total_steps += 1
            # learner: only (state, action, reward, next_state, terminal)
            _learn(
                q, visits, state, action, reward, next_state, at_goal, gamma, alpha_min, temperature
            )
            state = next_state
            if at_goal:
                successes += 1
                break
    return successes, total_steps


def _candidates() -> list[tuple[RuntimeMode, float]]:
    out: list[tuple[RuntimeMode, float]] = [("greedy", 0.0)]
    out += [("epsilon", e) for e in (0.1, 0.2, 0.3)]
    out += [("boltzmann", t) for t in (4.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0)]
    return out


#: Per-variant settings that differ from :class:`TrainConfig`'s defaults.
#: The paper's state is so aliased that bootstrapping from the next (aliased) state hurts: its
#: table learns the expected immediate reward (gamma 0). With forward sensors, looking ahead pays.
_VARIANT_SETTINGS: dict[str, dict] = {"paper": {"gamma": 0.0}, "sensors": {"gamma": 0.6}}


def default_config(variant: str | Variant) -> TrainConfig:
    """The settings :func:`train_table` uses for ``variant`` when none are given."""
    return TrainConfig(**_VARIANT_SETTINGS.get(get_variant(variant).name, {}))


def train_table(
    variant: str | Variant = "paper",
    *,
    seed: int = 0,
    curriculum: tuple[Stage, ...] | list[Stage] = DEFAULT_CURRICULUM,
    config: TrainConfig | None = None,
    calibrate: bool = True,
) -> TrainResult:
    """Learn a robot table for ``variant`` over ``curriculum``; quantise and calibrate it."""
    variant = get_variant(variant)
    config = default_config(variant) if config is None else config
    if not curriculum:
        raise InputError("the curriculum is empty")
    if config.value_bytes not in (1, 2):
        raise InputError(f"value_bytes must be 1 (int8) or 2 (int16), got {config.value_bytes}")
    began = time.perf_counter()
    q = np.zeros((variant.n_states, 6))
    visits = np.zeros((variant.n_states, 6), dtype=np.int64)
    rewards = config.rewards()
    records = []
    for index, stage in enumerate(curriculum):
        _, blocked, labels = _stage_maps(stage, seed, index, config.corner_cutting)
        max_steps = config.episode_steps * 2 * stage.size
        successes, steps = _train_stage(
            blocked, labels, q, visits, variant.codes, variant.sizes, rewards, config.gamma,
            config.alpha_min, stage.episodes, max_steps, config.epsilon_start,
            config.epsilon_end, map_seed("learn", seed, index) & 0x7FFFFFFF,
            config.corner_cutting, config.temperature,
        )  # fmt: skip
        records.append({**stage.to_json(), "successes": int(successes), "steps": int(steps)})
    values, scale = quantise(q, config.value_bytes)
    best = RuntimePolicy("boltzmann", 8.0)
    calibration: list[dict] = []
    if calibrate:
        best, calibration = _calibrate(values, variant, seed, config)
    table = RobotTable(variant=variant, values=values, scale=scale, policy=best, seed=0xACE1)
    return TrainResult(
        table=table,
        q_values=q,
        stages=records,
        calibration=calibration,
        seconds=time.perf_counter() - began,
    )


def _calibrate(
    values: np.ndarray, variant: Variant, seed: int, config: TrainConfig
) -> tuple[RuntimePolicy, list[dict]]:
    from ..maps import random_map
    from ..plan import shortest_path

    size, density = config.calibrate_size, config.calibrate_density
    grids = [
        random_map(size, size, density=density, seed=map_seed("calibrate", seed, i))
        for i in range(config.calibrate_maps)
    ]
    optimal = [shortest_path(g, corner_cutting=config.corner_cutting).cost for g in grids]
    rows = []
    for mode, param in _candidates():
        policy = RuntimePolicy(mode, param)
        records = evaluate(
            values, variant, policy, grids, seed=map_seed("calibrate-prng", seed),
            corner_cutting=config.corner_cutting, optimal=optimal,
        )  # fmt: skip
        rows.append({"mode": mode, "value": param, "policy": policy, **summarise(records)})
    top = max(r["success_rate"] for r in rows)
    near = [r for r in rows if r["success_rate"] >= top - config.calibrate_tolerance]
    best = min(near, key=lambda r: (r["mean_length_ratio"], -r["success_rate"]))
    for r in rows:
        r["chosen"] = r is best
    chosen = best["policy"]
    for r in rows:
        del r["policy"]
    return chosen, rows
