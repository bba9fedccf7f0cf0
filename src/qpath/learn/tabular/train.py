"""Training on a :class:`~.world.TabularWorld`: :func:`train_tabular` and :class:`TabularResult`.

The chunked loop (time limit, progress callback, per-episode timing) is the grid learners' own
(:mod:`qpath.learn.loop`); the kernels are those of this package.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ...errors import InputError
from ...grid import HIT_WALL, MOVED, Grid
from .. import model
from ..explore import EXPLORATION_CODE, Schedule, new_rng
from ..loop import (
    FIRST_PAUSE_STEPS,
    MAX_PAUSE_STEPS,
    MIN_PAUSE_STEPS,
    History,
    Progress,
    progress_with_snapshot,
    resize_chunk,
    run_loop,
)
from ..qlearning import CERT_MODEL, CERT_Q_BOUND, EpisodeLog
from ..result import ResultSummary
from ..settings import learner_spec, resolve_settings
from ..train import RANDOM_INIT_SCALE, REPLAY_CAPACITY
from . import dyna, qlearning, spacetime
from .search import Belief, DenseIndex, Search, TabularDynamics, model_values
from .spacetime import BYTES_PER_SLOT, SpaceTimeWorld
from .world import TabularWorld

__all__ = ["TABULAR_LEARNERS", "TabularResult", "train_tabular"]

#: The learners :func:`train_tabular` runs.
TABULAR_LEARNERS = ("q", "q-replay", "dyna")


@dataclass(frozen=True, eq=False)
class TabularResult(ResultSummary):
    """The outcome of :func:`train_tabular`.

    ``path`` (int64 states, start first) is the certified path when ``converged`` (the stop rule
    proved it optimal), else the learner's greedy path over the true dynamics (its first best
    action; it stops at a terminal, a repeated state or a hit); ``actions`` (int64, one fewer)
    are the actions taken along it. ``cost`` is the true cost of ``path`` if it reaches a
    terminal (``reached_goal``), else ``inf``. ``q_table`` is ``S x A`` (``-inf`` for actions
    that do not exist; ``dyna``: minus the model's cost to go through each action). Per
    episode: ``episode_returns`` (``dyna``: minus the cost walked), ``episode_lengths``,
    ``episode_hits``, ``episode_seconds`` (cumulative). ``queried`` marks every ``(state,
    action)`` the learner tried; ``stats`` holds the learner's counters.
    """

    learner: str
    settings: dict
    path: np.ndarray
    actions: np.ndarray
    cost: float
    reached_goal: bool
    converged: bool
    stop_reason: str
    episodes: int
    env_steps: int
    train_seconds: float
    episode_returns: np.ndarray
    episode_lengths: np.ndarray
    episode_hits: np.ndarray
    episode_seconds: np.ndarray
    _q_table: np.ndarray | Callable[[], np.ndarray] = field(repr=False)
    queried: np.ndarray = field(repr=False)
    stats: dict = field(default_factory=dict)

    @cached_property
    def q_table(self) -> np.ndarray:
        """The ``S x A`` table (``dyna``'s is made from the learned model on first use)."""
        return self._q_table() if callable(self._q_table) else self._q_table

    def _summary_path(self) -> tuple[str, Iterable[int]]:
        return "path", self.path


def train_tabular(
    world: TabularWorld | SpaceTimeWorld,
    learner: str = "dyna",
    seed: int = 0,
    progress: Any = None,
    **settings: Any,
) -> TabularResult:
    """Learn the cheapest path from ``world.start`` to a terminal state of ``world``.

    ``settings`` are those of :func:`~qpath.learn.settings.resolve_settings` (checked there; a
    bad one raises :class:`~qpath.learn.SettingError` naming it); ``progress(episodes,
    env_steps, seconds)`` is called between chunks. Training stops on a proof that the path is
    optimal (``stop_reason='converged'``), on a proof that no terminal is reachable
    (``'unreachable'``), or at a limit.

    >>> from qpath.grid import Grid
    >>> world = TabularWorld.from_grid(Grid.empty(8, 8, start=(6, 2), goal=(0, 6)))
    >>> r = train_tabular(world, learner="dyna")
    >>> r.converged, int(r.path[0]), int(r.path[-1]), round(r.cost, 3)
    (True, 50, 6, 7.657)
    """
    if not isinstance(world, (TabularWorld, SpaceTimeWorld)):
        raise InputError(f"world must be a TabularWorld, got {type(world).__name__}")
    world.check()
    spec = learner_spec(learner)
    if spec.name not in TABULAR_LEARNERS:
        raise InputError(
            f"learner {learner!r} does not run on tabular worlds yet; "
            f"choose one of {', '.join(TABULAR_LEARNERS)}"
        )
    if isinstance(world, SpaceTimeWorld):
        return _run_space_time(world, spec, seed, progress_with_snapshot(progress), settings)
    world = _for_kernels(world)
    callback = progress_with_snapshot(progress)
    resolved = dict(resolve_settings(spec.name, cells=world.states, seed=seed, **settings))
    resolved["kind"] = world.kind
    if world.terminal[world.start]:
        q = np.where(world.exists(), 0.0, -np.inf)
        return _finish(world, resolved, q, History(), 0, 0, 0.0, "converged",
                       np.zeros(q.shape, dtype=bool), {},
                       (np.array([world.start]), np.zeros(0, dtype=np.int64)))  # fmt: skip
    _make_ready(spec.kind)
    if spec.kind == "q":
        return _run_q(world, resolved, callback, replay=spec.replay)
    return _run_dyna(world, resolved, callback)


_READY: set[str] = set()


def _make_ready(kind: str) -> None:
    """Compile (or load from numba's cache) a learner's kernels once per process, untimed, so
    that ``train_seconds`` counts training only."""
    if kind in _READY:
        return
    _READY.add(kind)
    tiny = _for_kernels(TabularWorld.from_grid(Grid.empty(1, 3, start=(0, 0), goal=(0, 2))))
    if kind == "space-time":
        _run_space_time(_tiny_space_time(), learner_spec("dyna"), 0, None, {})
        return
    if kind == "q":
        for init in ("random", "zero"):  # both certificates, the random init's kernel
            settings = resolve_settings("q", cells=3, init=init, max_episodes=3)
            _run_q(tiny, dict(settings), None, replay=True)
    else:
        _run_dyna(tiny, dict(resolve_settings("dyna", cells=3)), None)


def _tiny_space_time() -> SpaceTimeWorld:
    """A 1 x 2 corridor over 2 ticks, to compile the space-time kernels."""
    geometric = np.array([[0] * 8 + [0], [1] * 8 + [1]], dtype=np.int64)
    geometric[0, 2], geometric[1, 6] = 1, 0  # E from 0, W from 1
    legal = np.zeros((2, 9), dtype=bool)
    legal[0, 2] = legal[1, 6] = legal[:, 8] = True
    return SpaceTimeWorld(
        start=0, goal=1, horizon=2, geometric=geometric, legal=legal,
        static_outcome=np.where(legal, MOVED, HIT_WALL).astype(np.int8), step_cost=np.ones(9),
        cell_heuristic=np.array([1.0, 0.0]), forbidden_cells=np.zeros(0, dtype=np.int64),
        forbidden_moves=np.zeros(0, dtype=np.int64), key_ticks=3, width=2,
    )  # fmt: skip


def _for_kernels(world: TabularWorld) -> TabularWorld:
    """``world`` with every array C-contiguous and writable (copied where not): the kernels are
    compiled for one memory layout, so a world built with read-only or strided arrays does not
    compile them again inside the timed training."""
    names = ("terminal", "degree", "model_next", "model_cost", "next_state", "cost", "outcome",
             "heuristic")  # fmt: skip
    return world.replace(
        **{n: np.require(getattr(world, n), requirements=["C", "W"]) for n in names}
    )


def _heuristic(world: TabularWorld) -> np.ndarray:
    """The world's heuristic as the searches use it: zero at terminals, shrunk by
    :data:`~qpath.learn.model.H_SCALE` so that float rounding keeps it admissible."""
    return np.where(world.terminal, 0.0, world.heuristic * model.H_SCALE)


def _belief(world: TabularWorld) -> Belief:
    return Belief(
        np.zeros(world.model_next.shape, dtype=np.bool_),
        world.model_next.copy(),
        world.model_cost.copy(),
        np.full(world.model_next.shape, -1, dtype=np.int8),
    )


def _dynamics(world: TabularWorld) -> TabularDynamics:
    return TabularDynamics(
        world.next_state, world.cost, world.outcome, np.zeros(world.model_next.shape, dtype=bool)
    )


def greedy_walk(world: TabularWorld, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first-best-action path of ``q`` from the start over the true dynamics (reporting, not
    learning): ``(states, actions)``; it stops at a terminal, a repeated state or a hit."""
    masked = np.where(world.exists(), q, -np.inf)
    best = np.argmax(masked, axis=1)
    s = int(world.start)
    path = [s]
    actions: list[int] = []
    seen = {s}
    while not world.terminal[s] and world.degree[s] > 0:
        a = int(best[s])
        if world.outcome[s, a] != MOVED:
            break
        s = int(world.next_state[s, a])
        if s in seen:
            break
        seen.add(s)
        path.append(s)
        actions.append(a)
    return np.array(path, dtype=np.int64), np.array(actions, dtype=np.int64)


def path_cost(world: TabularWorld, path: np.ndarray, actions: np.ndarray) -> float:
    """The true cost of the path ``path`` taken by ``actions``, ``inf`` unless it ends at a
    terminal state."""
    if not world.terminal[path[-1]]:
        return float("inf")
    return float(world.cost[path[:-1], actions].sum())


def _finish(world: TabularWorld, settings: dict, q: np.ndarray | Callable[[], np.ndarray],
            history: History,
            episodes: int, steps: int, seconds: float, reason: str, queried: np.ndarray,
            stats: dict, walk: tuple[np.ndarray, np.ndarray] | None = None,
            ) -> TabularResult:  # fmt: skip
    returns, lengths, hits, secs = history.arrays()
    if walk is None:
        q = q() if callable(q) else q
        path, actions = greedy_walk(world, q)
    else:
        path, actions = walk
    cost = path_cost(world, path, actions)
    return TabularResult(
        learner=settings["learner"],
        settings=settings,
        path=path,
        actions=actions,
        cost=cost,
        reached_goal=bool(world.terminal[path[-1]]),
        converged=reason == "converged",
        stop_reason=reason,
        episodes=episodes,
        env_steps=steps,
        train_seconds=seconds,
        episode_returns=returns,
        episode_lengths=lengths,
        episode_hits=hits,
        episode_seconds=secs,
        _q_table=q,
        queried=queried,
        stats=stats,
    )


def _run_q(
    world: TabularWorld, settings: dict, progress: Progress | None, *, replay: bool
) -> TabularResult:
    n = world.states
    gamma = float(settings["gamma"])
    penalty = float(settings["hit_penalty"])
    terminal = np.ascontiguousarray(world.terminal, dtype=np.bool_)
    h = _heuristic(world)
    rng = new_rng(settings["seed"])
    q = np.full(world.model_next.shape, -np.inf)
    q[world.exists()] = 0.0
    if settings["init"] == "random":
        qlearning.random_init(q, world.degree, rng, RANDOM_INIT_SCALE)
    elif settings["init"] == "heuristic":
        qlearning.heuristic_init(
            q, world.degree, terminal, world.model_next, world.model_cost, h, gamma, penalty
        )
    exploration = settings["exploration"]
    kind = EXPLORATION_CODE[exploration]
    schedule = settings.get("temperature" if exploration == "boltzmann" else exploration)
    sched = Schedule(**schedule).as_array() if isinstance(schedule, dict) else np.zeros(3)
    cert = CERT_Q_BOUND if settings["init"] == "heuristic" else CERT_MODEL
    belief = _belief(world)
    dynamics = _dynamics(world)
    search = Search.new(n)
    plan_state = np.zeros(n + 1, dtype=np.int64)
    plan_action = np.zeros(n, dtype=np.int64)
    seen = np.zeros(n, dtype=np.int64)
    stamp = np.zeros(1, dtype=np.int64)
    max_episode_steps = int(settings["max_episode_steps"])
    traj_len = min(max_episode_steps, REPLAY_CAPACITY) if replay else 1
    traj_state = np.zeros(traj_len, dtype=np.int64)
    traj_action = np.zeros(traj_len, dtype=np.int64)
    no_rest = np.full(n, np.inf)
    alpha = float(settings["alpha"])
    disc = np.ones(world.model_next.shape)  # gamma ** cost of each tried move
    weights = np.zeros(world.actions)

    def run_chunk(
        count: int, budget: int, returns: np.ndarray, lengths: np.ndarray, hits: np.ndarray
    ) -> tuple[int, int, int]:
        return qlearning.q_chunk(
            dynamics, int(world.start), terminal, world.degree, belief, disc, h, q, rng, sched,
            gamma, alpha, penalty, kind, replay, cert, max_episode_steps, seen, stamp, traj_state,
            traj_action, weights, no_rest, search, plan_state, plan_action, budget, count,
            EpisodeLog(returns, lengths, hits),
        )  # fmt: skip

    history, episodes, steps, seconds, reason = run_loop(settings, run_chunk, progress, q)
    stats = {"final_exploration_value": float(sched[0]), "tried": int(belief.tried.sum())}
    return _finish(world, settings, q, history, episodes, steps, seconds, reason,
                   dynamics.queried, stats)  # fmt: skip


def _run_dyna(world: TabularWorld, settings: dict, progress: Progress | None) -> TabularResult:
    t0 = time.perf_counter()
    terminal = np.ascontiguousarray(world.terminal, dtype=np.bool_)
    belief = _belief(world)
    h = _heuristic(world)
    if not _consistent(world, h):
        # clipped to the initial model's values, so that the searches may sharpen it
        h = np.minimum(h, model_values(terminal, world.degree, belief) * model.H_SCALE)
    dynamics = _dynamics(world)
    run = run_dyna(int(world.start), terminal, world.degree, belief, h, dynamics,
                   DenseIndex(world.states), settings, progress, t0,
                   dyna.terminal_floor(terminal, world.degree, world.model_next,
                                       world.model_cost))  # fmt: skip
    if run.status == dyna.FULL:  # (a dense index holds every state)
        raise AssertionError("dyna: a dense index cannot be full")

    def q() -> np.ndarray:  # a report of the learned model, made when first asked for
        values = model_values(terminal, world.degree, belief)
        with np.errstate(invalid="ignore"):
            return np.where(world.exists(), -(belief.cost + values[belief.next_state]), -np.inf)

    walk = None
    if run.reason == "converged":
        walk = run.plan
    stats = {**run.stats, "tried": int(belief.tried.sum())}
    return _finish(world, settings, q, run.history, run.episodes, run.steps, run.seconds,
                   run.reason, dynamics.queried, stats, walk)  # fmt: skip


def _consistent(world: TabularWorld, h: np.ndarray) -> bool:
    """Whether ``h`` is consistent on the world's optimistic model (``h[s] <= model_cost[s, a] +
    h[model_next[s, a]]`` for every action of a non-terminal state; ``h`` is zero at terminals):
    then it is a lower bound of the model's values, as :mod:`.dyna`'s Adaptive A* needs, and no
    whole-world Dijkstra is needed to clip it. One vectorised pass over the arrays."""
    if not h.any():  # (model costs are >= 0)
        return True
    live = world.exists() & ~world.terminal[:, None]
    slack = world.model_cost + h[world.model_next] - h[:, None]
    return bool((slack[live] >= 0).all())


@dataclass
class DynaRun:
    """What :func:`run_dyna` ends with: the chunked loop's outcome, the certified plan (states
    and actions, slots of the index) when converged, the counters and the status of the last
    chunk (:data:`.dyna.FULL` when the index ran out of room)."""

    history: History
    episodes: int
    steps: int
    seconds: float
    reason: str
    plan: tuple[np.ndarray, np.ndarray]
    stats: dict
    status: int


def run_dyna(start: int, terminal: np.ndarray, degree: np.ndarray, belief: Belief,
             h: np.ndarray, dynamics: Any, index: Any, settings: dict,
             progress: Progress | None, t0: float, floor: float = np.inf) -> DynaRun:  # fmt: skip
    """The ``dyna`` kernel's chunked loop on the learner's tables (``terminal``, ``degree``,
    ``belief``, ``h``: one row a slot of ``index``; ``start`` a slot), through ``dynamics``'s
    gate. ``t0`` is when the set-up began (it counts as training). ``floor`` (finite only under
    the terminal assumption, :func:`.dyna.terminal_floor`) lets the kernel skip searches."""
    n = terminal.shape[0]
    search = Search.new(n)
    plan_state = np.zeros(n + 1, dtype=np.int64)
    plan_action = np.zeros(n, dtype=np.int64)
    state = np.zeros(dyna.STATE_SIZE, dtype=np.int64)
    walked = np.zeros(2)
    rest = np.full(n, np.inf)
    path_state = np.zeros(n + 1, dtype=np.int64)
    path_action = np.zeros(n, dtype=np.int64)
    proof = dyna.plan_from_start(
        start, terminal, degree, belief, h, rest, search, plan_state, plan_action, state,
        walked, index,
    )  # fmt: skip
    init_seconds = time.perf_counter() - t0
    allowance = [FIRST_PAUSE_STEPS]
    max_episode_steps = int(settings["max_episode_steps"])
    last = [model.RUNNING if proof != -2 else dyna.FULL]

    def run_chunk(
        count: int, budget: int, returns: np.ndarray, lengths: np.ndarray, hits: np.ndarray
    ) -> tuple[int, int, int]:
        tc = time.perf_counter()
        result = dyna.dyna_chunk(
            dynamics, start, terminal, degree, belief, h, rest, search, plan_state,
            plan_action, path_state, path_action, state, walked, max_episode_steps, budget, count,
            EpisodeLog(returns, lengths, hits), allowance[0], index, floor,
        )  # fmt: skip
        last[0] = result[2]
        if result[2] == model.PAUSED:
            allowance[0] = resize_chunk(
                allowance[0], time.perf_counter() - tc, settings,
                low=MIN_PAUSE_STEPS, high=MAX_PAUSE_STEPS,
            )  # fmt: skip
        if result[2] == dyna.FULL:  # stop the loop; the caller grows the index
            return result[0], result[1], model.OUT_OF_STEPS
        return result

    if proof != 0:  # proved before any step (optimal: nothing to try; unreachable), or full
        history, episodes, steps, seconds = History(), 0, 0, 0.0
        reason = {1: "converged", -1: "unreachable", -2: "index full"}[proof]
    else:
        history, episodes, steps, seconds, reason = run_loop(settings, run_chunk, progress)
    if state[dyna.ACTIVE] == 1:  # stopped inside an episode: it counts, cut short
        state[dyna.ACTIVE] = 0
        history.add(
            np.array([-walked[dyna.WALKED]]), np.array([state[dyna.LENGTH]]),
            np.array([state[dyna.HITS]]), seconds, seconds,
        )  # fmt: skip
        episodes += 1
    history.seconds = [part + init_seconds for part in history.seconds]
    moves = int(state[dyna.PLAN_LEN])
    stats = {
        "surprises": int(state[dyna.N_SURPRISES]),
        "plans": int(state[dyna.N_PLANS]),
        "touched": int(state[dyna.N_TOUCHED]),
    }
    return DynaRun(history, episodes, steps, seconds + init_seconds, reason,
                   (plan_state[: moves + 1].copy(), plan_action[:moves].copy()), stats,
                   last[0])  # fmt: skip


def _run_space_time(world: SpaceTimeWorld, spec: Any, seed: int, progress: Progress | None,
                    settings: dict) -> TabularResult:  # fmt: skip
    """``dyna`` on a :class:`SpaceTimeWorld`. Its tables hold the touched states only, so the
    result's ``q_table`` and ``queried`` are by slot: row ``i`` is state ``stats['ids'][i]``;
    ``path`` holds state numbers (``tick * cells + node``). When the index fills up, it grows
    to twice its size keeping what was learned (:func:`.spacetime.grow`; ``stats['growths']``
    counts the growths) and learning goes on; the episode the index filled up in is cut off
    (its steps count, it does not)."""
    if spec.kind == "q":
        gigabytes = world.states * world.actions * 40 / 1e9
        raise InputError(
            f"learner {spec.name!r} needs dense tables over the {world.states:,} states of this "
            f"space-time world (~{gigabytes:.1f} GB); use 'dyna', which makes states on first touch"
        )
    resolved = dict(resolve_settings(spec.name, cells=world.cells, seed=seed, **settings))
    resolved["kind"] = world.kind
    _make_ready(spec.kind)
    _make_ready("space-time")
    capacity = spacetime.first_capacity(world)
    seconds = 0.0
    episodes = steps = growths = 0  # of the attempts cut off by a full index
    history = History()
    counters: dict[str, int] = {}  # the kernel's counters, summed over the attempts
    index: Any = None
    while True:  # grown (what was learned kept) while the index fills up
        t0 = time.perf_counter()
        if index is None:
            index, dynamics = spacetime.tables(world, capacity)
        else:
            index, dynamics = spacetime.grow(world, index, dynamics, capacity)
        start = spacetime.make_slot(index, int(world.start))
        belief = Belief(index.tried, index.next_state, index.cost, index.outcome)
        run = run_dyna(start, index.terminal, index.degree, belief, index.h, dynamics, index,
                       resolved, progress, t0)  # fmt: skip
        returns, lengths, hits, secs = run.history.arrays()
        history.returns.append(returns)
        history.lengths.append(lengths)
        history.hits.append(hits)
        history.seconds.append(secs + seconds)
        seconds += run.seconds
        counters = {name: counters.get(name, 0) + count for name, count in run.stats.items()}
        if run.status != dyna.FULL:
            break
        episodes, steps, growths = episodes + run.episodes, steps + run.steps, growths + 1
        if capacity >= world.states:
            raise AssertionError("dyna: an index of every state cannot be full")
        capacity = min(world.states, 2 * capacity)
    used = int(index.meta[0])
    ids = index.ids[:used].copy()
    converged = run.reason == "converged"
    if converged:
        path = ids[run.plan[0]]
        actions = run.plan[1]
        cost = float(index.cost[run.plan[0][:-1], actions].sum())
    else:
        path, actions, cost = np.array([world.start]), np.zeros(0, dtype=np.int64), np.inf
    returns, lengths, hits, secs = history.arrays()
    q = np.full((used, world.actions), -np.inf)  # minus each tried move's cost, as a report
    tried = index.tried[:used]
    q[tried] = -index.cost[:used][tried]
    inferred = int(((index.outcome[:used] > MOVED) & ~tried).sum())  # known without trying
    stats = {**counters, "tried": int(tried.sum()), "inferred": inferred, "states": used,
             "growths": growths,
             "bytes": used * BYTES_PER_SLOT, "ids": ids}  # fmt: skip
    return TabularResult(
        learner=str(resolved["learner"]), settings=resolved, path=path, actions=actions, cost=cost,
        reached_goal=converged, converged=converged, stop_reason=run.reason,
        episodes=episodes + run.episodes, env_steps=steps + run.steps, train_seconds=seconds,
        episode_returns=returns, episode_lengths=lengths, episode_hits=hits,
        episode_seconds=secs, _q_table=q, queried=dynamics.queried[:used].copy(), stats=stats,
    )  # fmt: skip
