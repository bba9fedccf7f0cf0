"""Run solvers on Moving AI scenarios, check every path against the referee, and summarise.

A *solver* is ``referee`` (the exact planner, :func:`qpath.plan.shortest_path`) or a learner
name of :data:`qpath.learn.LEARNERS`. :func:`run_bench` runs every chosen solver on the (sampled)
scenarios of one or more ``.scen`` files and returns one *row* per ``(scenario, solver)`` and a
*summary* per map and solver (:func:`summarize`).

Rows (:data:`ROW_FIELDS`)
    ``scen`` (the ``.scen`` path as given), ``map`` (map file name without ``.map``), ``index``
    (0-based scenario number in the file), ``bucket``, ``start`` / ``goal`` (``[row, col]``),
    ``scen_optimal`` (the file's optimal length), ``referee_cost`` and ``referee_moves`` (the
    referee's optimal path), ``solver``, ``seed`` (the run's seed), ``solver_seed`` (the
    learner's seed for this scenario, :func:`scenario_seed`), ``cost`` (the solver's path cost,
    ``None`` after an error), ``path_moves``, ``reached_goal``, ``optimal``, ``episodes``,
    ``env_steps``, ``stop_reason`` (the learner's; ``exact`` for the referee, ``error`` after
    an exception), ``reason`` (``None`` for an optimal row, else why not: ``time_limit``,
    ``max_episodes``, ``max_env_steps``, ``unreachable``, ``not_reached``, ``suboptimal``,
    ``invalid_path``, ``scen_mismatch``, ``worker_died`` or ``error: Type: message``),
    ``time_limit``, and the wall-clock figures ``seconds`` (the solver's call),
    ``referee_seconds`` and ``referee_warm_seconds`` (see *Timing*).

    ``optimal`` is true when the solver's path goes from start to goal by legal moves (checked
    here, move by move), its cost equals the referee's (``1e-9`` relative) and matches the
    ``.scen`` length within the file's printed precision (:func:`matches_scen`). For a learner
    whose greedy path does not reach the goal, ``cost`` / ``path_moves`` describe that partial
    path.

Failures
    A failing scenario is a row, never a crash of the run. A learner gets ``time_limit`` seconds
    (its own limit, :func:`qpath.learn.train`); one that does not return is interrupted by an
    alarm half as long again (at least 5 s more) and its row says ``time_limit``. An exception
    is a row ``error: ...``. A worker process that dies (a crash in compiled code, say) takes
    its in-flight tasks with it: they are run again, then alone in a fresh worker, and a task
    that still kills its worker is a row ``worker_died``. Pool workers end themselves when the
    run's process is gone (killed), and ignore Ctrl-C, which the run handles.

Sampling
    ``sample=N`` takes ``N`` evenly spaced scenarios of each file: indices
    ``(2k + 1) * n // (2N)`` for ``k = 0 .. N-1`` (the middle of ``N`` equal slices, so every
    bucket range is covered); all scenarios when ``N >= n``. It is deterministic and independent
    of ``seed``.

Seeds
    The learner's seed of a scenario is ``scenario_seed(seed, index)``, derived from the run's
    seed and the scenario index only (``numpy.random.SeedSequence``), so results do not depend
    on the number of workers, the backend, the order of execution or a resume.

Timing
    Every row is measured in the worker that runs it, on its own fresh copy of the grid (no
    cached move tables), after a warm-up of the solver in that process (numba compilation is
    never timed): first the referee's query (``referee_seconds``: building the move graph and
    one Dijkstra, what a single query on a freshly loaded map costs), the same query again on
    the same grid (``referee_warm_seconds``: Dijkstra only), then the solver on another fresh
    copy (``seconds``: the whole ``train`` call, building its world included). The summary's
    ``referee_seconds`` is the median of the rows' cold referee queries on that map, and
    ``time_ratio`` is the solver's median ``seconds`` divided by it (``time_ratio_warm`` the same
    against the warm query). The referee and the solver of a row run side by side, in the same
    process, in the same run.

Nothing lost
    With ``out`` (``.csv`` or ``.jsonl``) every row is appended and flushed as soon as it arrives
    (only this process writes; workers return rows) and the file is fsync'ed at the end. A run
    started again with the same ``out`` reads it, skips the rows already there (key:
    :func:`row_key`, i.e. ``.scen`` file name, map, index, solver, seed), drops a last line cut
    off by a kill, and runs the rest; its rows and summary equal an uninterrupted run's, apart
    from the wall-clock fields (:data:`TIMING_FIELDS`, :data:`SUMMARY_TIMING_FIELDS`). Rows in the
    file that are not part of the run are left alone and ignored. The file's line order is the
    order of completion; returned rows are in task order (file, scenario, solver).

Backends
    ``local`` (default): ``workers`` processes of a ``concurrent.futures.ProcessPoolExecutor``
    (``spawn`` context; ``workers=1`` runs in this process). ``ray``: the same chunks as Ray
    tasks (``pip install 'qpath[ray]'``), on the cluster at ``ray_address`` or on a local Ray
    instance started for the run with ``workers`` CPUs. Tasks are grouped in chunks of one map;
    the map travels with the chunk (Ray: once, through the object store), so workers need no
    access to the files.

>>> matches_scen(9.41421, 9.414213562373096), matches_scen(9.0, 9.414213562373096)
(True, False)
>>> sample_indices(100, 4)
[12, 37, 62, 87]
"""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, NoPathError, QpathError
from ..grid import MOVE_DELTAS, MOVED, Cell, Grid
from ..maps import Scenario, load_scenarios, resolve_scen_map
from ..plan import path_cost, shortest_path

__all__ = [
    "BACKENDS",
    "DEFAULT_TIME_LIMIT",
    "REFEREE",
    "ROW_FIELDS",
    "SUMMARY_TIMING_FIELDS",
    "TIMING_FIELDS",
    "BenchResult",
    "MapTasks",
    "Task",
    "available_solvers",
    "default_solver",
    "default_workers",
    "deterministic",
    "make_tasks",
    "matches_scen",
    "read_rows",
    "row_key",
    "run_bench",
    "run_chunk",
    "run_task",
    "sample_indices",
    "scenario_seed",
    "summarize",
]

#: The exact planner as a solver.
REFEREE = "referee"
BACKENDS = ("local", "ray")
#: Seconds a learner may train on one scenario before the row says ``time_limit``.
DEFAULT_TIME_LIMIT = 60.0

#: The fields of a row, in CSV column order.
ROW_FIELDS: tuple[str, ...] = (
    "scen",
    "map",
    "index",
    "bucket",
    "start",
    "goal",
    "scen_optimal",
    "referee_cost",
    "referee_moves",
    "solver",
    "seed",
    "solver_seed",
    "cost",
    "path_moves",
    "reached_goal",
    "optimal",
    "episodes",
    "env_steps",
    "stop_reason",
    "reason",
    "time_limit",
    "seconds",
    "referee_seconds",
    "referee_warm_seconds",
)
#: Row fields that are wall-clock measurements (everything else is deterministic).
TIMING_FIELDS: tuple[str, ...] = ("seconds", "referee_seconds", "referee_warm_seconds")
#: Summary fields that are wall-clock measurements.
SUMMARY_TIMING_FIELDS: tuple[str, ...] = (
    "seconds_median",
    "seconds_p95",
    "referee_seconds",
    "referee_warm_seconds",
    "time_ratio",
    "time_ratio_warm",
)

_INT_FIELDS = frozenset(
    {"index", "bucket", "referee_moves", "seed", "solver_seed", "path_moves", "episodes"}
    | {"env_steps"}
)
_FLOAT_FIELDS = frozenset(
    {"scen_optimal", "referee_cost", "cost", "time_limit", *TIMING_FIELDS},
)
_BOOL_FIELDS = frozenset({"reached_goal", "optimal"})
_CELL_FIELDS = frozenset({"start", "goal"})
_OPTIONAL_FIELDS = frozenset({"referee_cost", "cost", "time_limit", "reason"})
_LEARNER_STOPS_AS_REASON = frozenset({"time_limit", "max_episodes", "max_env_steps", "unreachable"})


def matches_scen(cost: float, optimal: float) -> bool:
    """Equal within the .scen files' printed precision (1e-3 relative, or 0.006 absolute)."""
    return abs(cost - optimal) <= max(1e-3 * abs(optimal), 0.006)


def sample_indices(count: int, sample: int | None) -> list[int]:
    """Indices of ``sample`` evenly spaced items out of ``count`` (all of them if ``None``)."""
    if sample is None or sample >= count:
        return list(range(count))
    return [(2 * k + 1) * count // (2 * sample) for k in range(sample)]


def scenario_seed(seed: int, index: int) -> int:
    """The learner's seed for scenario ``index`` of a run seeded ``seed`` (a 32-bit integer)."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def available_solvers() -> tuple[str, ...]:
    """``referee`` and the learner names of :data:`qpath.learn.LEARNERS`."""
    from ..learn import LEARNERS

    return (REFEREE, *LEARNERS)


def default_solver() -> str:
    """The default learner (:data:`qpath.learn.DEFAULT_LEARNER`)."""
    from ..learn import DEFAULT_LEARNER

    return DEFAULT_LEARNER


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def row_key(row: dict) -> tuple:
    """The resume key of a row: ``(.scen file name, map, index, solver, seed)``."""
    return (Path(row["scen"]).name, row["map"], int(row["index"]), row["solver"], int(row["seed"]))


def deterministic(row: dict) -> dict:
    """A row or summary entry without its wall-clock fields (what must be identical)."""
    drop = set(TIMING_FIELDS) | set(SUMMARY_TIMING_FIELDS)
    return {k: v for k, v in row.items() if k not in drop}


# --- tasks ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Task:
    """One solver on one scenario: everything a worker needs besides the map itself."""

    scen: str
    map: str
    index: int
    bucket: int
    start: Cell
    goal: Cell
    scen_optimal: float
    solver: str
    seed: int
    solver_seed: int
    time_limit: float | None

    def key(self) -> tuple:
        return (Path(self.scen).name, self.map, self.index, self.solver, self.seed)


@dataclass(frozen=True)
class MapTasks:
    """The tasks of one ``.scen`` file and the blocked cells of its map."""

    map: str
    blocked: np.ndarray
    tasks: list[Task]


def make_tasks(
    scen_paths: Sequence[str | os.PathLike],
    solvers: Sequence[str],
    *,
    sample: int | None = None,
    seed: int = 0,
    time_limit: float | None = DEFAULT_TIME_LIMIT,
) -> list[MapTasks]:
    """Load every ``.scen`` and its map; list the tasks (scenario by scenario, solver by solver).

    A map named by several ``.scen`` files is kept once per file.
    """
    out = []
    for scen in scen_paths:
        path = Path(scen)
        if not path.is_file():
            raise InputError(f"{scen}: no such scenario file")
        grid, scenarios = load_scenarios(path)
        map_name = resolve_scen_map(path, scenarios[0].map_name).name.removesuffix(".map")
        chosen = [scenarios[i] for i in sample_indices(len(scenarios), sample)]
        tasks = [
            _task(str(scen), map_name, sc, solver, seed, time_limit)
            for sc in chosen
            for solver in solvers
        ]
        out.append(MapTasks(map_name, grid.blocked, tasks))
    return out


def _task(
    scen: str, map_name: str, sc: Scenario, solver: str, seed: int, time_limit: float | None
) -> Task:
    return Task(
        scen=scen,
        map=map_name,
        index=sc.index,
        bucket=sc.bucket,
        start=sc.start,
        goal=sc.goal,
        scen_optimal=sc.optimal,
        solver=solver,
        seed=seed,
        solver_seed=scenario_seed(seed, sc.index),
        time_limit=time_limit if solver != REFEREE else None,
    )


# --- running one task (in a worker) -------------------------------------------------------------
_WARM: set[str] = set()
_DELTA_MOVE = {(int(dr), int(dc)): m for m, (dr, dc) in enumerate(MOVE_DELTAS)}


class _HardTimeLimit(BaseException):
    """Raised by the alarm when a solver overruns its time limit (not an ``Exception``, so a
    solver's own ``except Exception`` cannot swallow it)."""


def run_chunk(blocked: np.ndarray, tasks: Sequence[Task]) -> list[dict]:
    """Run ``tasks`` (all on the map ``blocked``) one after the other; one row each."""
    grid = Grid(blocked)
    return [run_task(grid, task) for task in tasks]


def run_task(grid: Grid, task: Task) -> dict:
    """Run the referee and then ``task.solver`` on one scenario: one row, never an exception."""
    try:
        return _run_task(grid, task)
    except Exception as exc:  # a failing scenario is a row, not a crash
        return _failed_row(task, _error_text(exc))


def _run_task(grid: Grid, task: Task) -> dict:
    _warm_up(task.solver)
    row = _base_row(task)
    ref_grid = grid.replace(start=task.start, goal=task.goal)
    t0 = time.perf_counter()
    try:
        ref = shortest_path(ref_grid, metric="octile", corner_cutting=False)
    except NoPathError:
        ref = None
    t1 = time.perf_counter()
    with contextlib.suppress(NoPathError):
        shortest_path(ref_grid, metric="octile", corner_cutting=False)
    t2 = time.perf_counter()
    row["referee_seconds"] = t1 - t0
    row["referee_warm_seconds"] = t2 - t1
    if ref is not None:
        row["referee_cost"] = float(ref.cost)
        row["referee_moves"] = len(ref.nodes) - 1
    if task.solver == REFEREE:
        row["seconds"] = row["referee_seconds"]
        row["stop_reason"] = "exact"
        if ref is None:
            return _finish(row, reason="scen_mismatch")
        row["cost"], row["path_moves"], row["reached_goal"] = (
            float(ref.cost),
            len(ref.nodes) - 1,
            True,
        )
        return _finish(row, valid=_check_path(grid, task, ref.path, float(ref.cost)))
    solver_grid = grid.replace(start=task.start, goal=task.goal)
    t0 = time.perf_counter()
    try:
        with _alarm(_hard_limit(task.time_limit)):
            result = _train(solver_grid, task)
    except _HardTimeLimit:
        row.update(seconds=time.perf_counter() - t0, stop_reason="time_limit")
        return _finish(row, reason="time_limit")
    except Exception as exc:  # a failing scenario is a row, not a crash
        row.update(seconds=time.perf_counter() - t0, stop_reason="error")
        return _finish(row, reason=_error_text(exc))
    row["seconds"] = time.perf_counter() - t0
    path = [(int(r), int(c)) for r, c in result.path]
    row.update(
        episodes=int(result.episodes),
        env_steps=int(result.env_steps),
        stop_reason=str(result.stop_reason),
        cost=float(result.cost),
        path_moves=max(0, len(path) - 1),
        reached_goal=bool(result.reached_goal) and bool(path) and path[-1] == tuple(task.goal),
    )
    return _finish(row, valid=_check_path(grid, task, path, float(result.cost)))


def _train(grid: Grid, task: Task):
    from ..learn import train

    return train(
        grid,
        learner=task.solver,
        metric="octile",
        corner_cutting=False,
        seed=task.solver_seed,
        time_limit=task.time_limit,
    )


def _warm_up(solver: str) -> None:
    """Compile / load the solver's kernels once per process, outside every timing."""
    if solver in _WARM:
        return
    tiny = Grid.empty(5, 5, start=(0, 0), goal=(4, 3))
    shortest_path(tiny)
    if solver != REFEREE:
        from ..learn import train

        train(tiny, learner=solver, seed=0)
    _WARM.add(solver)


def _base_row(task: Task) -> dict:
    return {
        "scen": task.scen,
        "map": task.map,
        "index": task.index,
        "bucket": task.bucket,
        "start": [int(task.start[0]), int(task.start[1])],
        "goal": [int(task.goal[0]), int(task.goal[1])],
        "scen_optimal": float(task.scen_optimal),
        "referee_cost": None,
        "referee_moves": 0,
        "solver": task.solver,
        "seed": task.seed,
        "solver_seed": task.solver_seed,
        "cost": None,
        "path_moves": 0,
        "reached_goal": False,
        "optimal": False,
        "episodes": 0,
        "env_steps": 0,
        "stop_reason": "error",
        "reason": None,
        "time_limit": task.time_limit,
        "seconds": 0.0,
        "referee_seconds": 0.0,
        "referee_warm_seconds": 0.0,
    }


def _check_path(grid: Grid, task: Task, path: list[Cell], cost: float) -> bool:
    """``path`` runs from start to goal by legal moves of the real map and costs ``cost``."""
    if not path or tuple(path[0]) != tuple(task.start) or tuple(path[-1]) != tuple(task.goal):
        return False
    for here, there in itertools.pairwise(path):
        move = _DELTA_MOVE.get((int(there[0]) - int(here[0]), int(there[1]) - int(here[1])))
        if move is None:
            return False
        landed, outcome = grid.move((int(here[0]), int(here[1])), move)
        if outcome != MOVED or landed != (int(there[0]), int(there[1])):
            return False
    return abs(path_cost([tuple(c) for c in path]) - cost) <= 1e-9 * max(1.0, cost)


def _finish(row: dict, *, valid: bool = False, reason: str | None = None) -> dict:
    """Set ``optimal`` and ``reason``; non-finite numbers become ``None`` (JSON-safe rows)."""
    for name in _FLOAT_FIELDS:
        value = row[name]
        if value is not None and not math.isfinite(value):
            row[name] = None
    if reason is None:
        reason = _reason(row, valid)
    row["optimal"] = reason is None
    row["reason"] = reason
    return row


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def _reason(row: dict, valid: bool) -> str | None:
    """Why a finished row is not optimal (``None`` if it is)."""
    stop = row["stop_reason"]
    cost, ref = row["cost"], row["referee_cost"]
    if row["reached_goal"] and not valid:
        return "invalid_path"
    if not row["reached_goal"]:
        return stop if stop in _LEARNER_STOPS_AS_REASON else "not_reached"
    if ref is None:
        return "scen_mismatch"  # the referee finds no path where the .scen has one
    if cost is None or (cost < ref and not _close(cost, ref)):
        return "invalid_path"  # shorter than the exact optimum: not a legal path
    if not _close(cost, ref):
        return stop if stop in _LEARNER_STOPS_AS_REASON else "suboptimal"
    if not matches_scen(cost, row["scen_optimal"]):
        return "scen_mismatch"
    return None


def _error_text(exc: BaseException) -> str:
    text = " ".join(str(exc).split())[:200]
    return f"error: {type(exc).__name__}: {text}" if text else f"error: {type(exc).__name__}"


def _failed_row(task: Task, reason: str) -> dict:
    """The row of a task that produced no result of its own (its worker died, say)."""
    return _finish(_base_row(task), reason=reason)


def _hard_limit(time_limit: float | None) -> float | None:
    """The alarm behind a learner's own time limit: half as long again, at least 5 s more."""
    if time_limit is None:
        return None
    return time_limit + max(5.0, 0.5 * time_limit)


@contextlib.contextmanager
def _alarm(seconds: float | None) -> Iterator[None]:
    """Raise :class:`_HardTimeLimit` after ``seconds`` (POSIX main thread only, else no-op)."""
    usable = (
        seconds is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield
        return

    def _fire(signum, frame):
        raise _HardTimeLimit

    previous = signal.signal(signal.SIGALRM, _fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# --- backends ----------------------------------------------------------------------------------
_Chunk = tuple[np.ndarray, list[Task]]


def _chunks(maps: Iterable[MapTasks], pending: set, workers: int, size: int | None) -> list[_Chunk]:
    """Pending tasks grouped by map in chunks (default size: about 4 chunks per worker, <= 8)."""
    out: list[_Chunk] = []
    for m in maps:
        tasks = [t for t in m.tasks if t.key() in pending]
        if not tasks:
            continue
        n = size or max(1, min(8, len(tasks) // (4 * workers)))
        out.extend((m.blocked, tasks[i : i + n]) for i in range(0, len(tasks), n))
    return out


def _execute(
    chunks: list[_Chunk], backend: str, workers: int, ray_address: str | None
) -> Iterator[dict]:
    if backend == "ray":
        yield from _run_ray(chunks, workers, ray_address)
    elif workers == 1:
        for blocked, tasks in chunks:
            yield from run_chunk(blocked, tasks)
    else:
        yield from _run_local(chunks, workers)


def _watch_parent(parent: int) -> None:  # pragma: no cover - runs in worker processes
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _die_with_parent() -> bool:  # pragma: no cover - runs in worker processes
    """Linux: have the kernel SIGKILL this process when its parent dies (even mid-kernel)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return False


def _worker_init(parent: int) -> None:  # pragma: no cover - runs in worker processes
    """A pool worker ends itself when its parent is gone (e.g. killed with SIGKILL).

    On Linux the kernel kills it at once (``PR_SET_PDEATHSIG``), even inside a numba kernel that
    holds the GIL; elsewhere a watchdog thread notices within a second of the next GIL release.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's business
    _die_with_parent()
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _run_local(chunks: list[_Chunk], workers: int) -> Iterator[dict]:
    """A process pool; a task whose worker died is retried alone, then becomes a row."""
    broken: list[_Chunk] = []
    yield from _pool_round(chunks, workers, broken)
    if not broken:
        return
    singles = [(blocked, [task]) for blocked, tasks in broken for task in tasks]
    broken = []
    yield from _pool_round(singles, workers, broken)
    for chunk in broken:  # isolated: one task, one fresh worker
        again: list[_Chunk] = []
        yield from _pool_round([chunk], 1, again)
        for _, tasks in again:
            for task in tasks:
                yield _failed_row(task, "worker_died")


def _pool_round(chunks: list[_Chunk], workers: int, broken: list[_Chunk]) -> Iterator[dict]:
    import multiprocessing

    if not chunks:
        return
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(chunks)),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
    finished = False
    try:
        futures = {
            pool.submit(run_chunk, blocked, tasks): (blocked, tasks) for blocked, tasks in chunks
        }
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                error = future.exception()
                if error is None:
                    yield from future.result()
                elif isinstance(error, BrokenProcessPool):
                    broken.append(futures[future])
                else:
                    for task in futures[future][1]:
                        yield _failed_row(task, _error_text(error))
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # interrupted: do not wait for running tasks
            pool.shutdown(wait=False, cancel_futures=True)
            for process in list(getattr(pool, "_processes", {}).values()):
                with contextlib.suppress(Exception):
                    process.terminate()


def _import_ray():
    try:
        import ray
    except ImportError:
        raise InputError(
            "the ray backend needs Ray: pip install 'qpath[ray]' (or pip install 'ray>=2.9')"
        ) from None
    return ray


def _run_ray(chunks: list[_Chunk], workers: int, address: str | None) -> Iterator[dict]:
    """The chunks as Ray tasks; a local Ray instance with ``workers`` CPUs unless ``address``."""
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        import logging

        options: dict = {
            "include_dashboard": False,
            "log_to_driver": False,
            "logging_level": logging.ERROR,
        }
        if address:
            options["address"] = address
        else:
            options["num_cpus"] = workers
        try:
            ray.init(**options)
        except Exception as exc:
            raise QpathError(f"cannot start or reach Ray ({address or 'local'}): {exc}") from None
        started = True
    pending: dict = {}
    try:
        remote = ray.remote(num_cpus=1, max_retries=2)(run_chunk)
        maps: dict[int, object] = {}
        for blocked, tasks in chunks:
            ref = maps.get(id(blocked))
            if ref is None:
                ref = maps[id(blocked)] = ray.put(blocked)
            pending[remote.remote(ref, tasks)] = tasks
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                tasks = pending.pop(ref)
                try:
                    rows = ray.get(ref)
                except Exception as exc:
                    crashed = "WorkerCrashed" in type(exc).__name__
                    rows = [
                        _failed_row(t, "worker_died" if crashed else _error_text(exc))
                        for t in tasks
                    ]
                yield from rows
    finally:
        for ref in pending:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


# --- the output file ---------------------------------------------------------------------------
def _out_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".jsonl", ".ndjson"):
        return "jsonl"
    raise InputError(f"--out {path}: use a .csv or a .jsonl (JSON Lines) file")


def _csv_value(name: str, value: object) -> str:
    if value is None:
        return ""
    if name in _CELL_FIELDS:
        return f"{value[0]},{value[1]}"  # type: ignore[index]
    if name in _BOOL_FIELDS:
        return "true" if value else "false"
    if name in _FLOAT_FIELDS:
        return repr(float(value))  # type: ignore[arg-type]
    return str(value)


def _from_text(name: str, text: str) -> object:
    if text == "" and name in _OPTIONAL_FIELDS:
        return None
    if name in _CELL_FIELDS:
        row, col = text.split(",")
        return [int(row), int(col)]
    if name in _BOOL_FIELDS:
        if text not in ("true", "false"):
            raise ValueError(f"{name} {text!r} is not true or false")
        return text == "true"
    if name in _INT_FIELDS:
        return int(text)
    if name in _FLOAT_FIELDS:
        return float(text)
    return text


def _format_line(fmt: str, row: dict) -> str:
    if fmt == "jsonl":
        return json.dumps({name: row[name] for name in ROW_FIELDS}, allow_nan=False) + "\n"
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(
        [_csv_value(name, row[name]) for name in ROW_FIELDS]
    )
    return buffer.getvalue()


def _parse_rows(path: Path, fmt: str, text: str) -> list[dict]:
    """The complete rows of ``text`` (every line ends with a newline)."""
    rows = []
    lines = text.splitlines()
    if fmt == "csv":
        if not lines:
            return rows
        header = next(csv.reader([lines[0]]))
        if tuple(header) != ROW_FIELDS:
            raise InputError(
                f"{path}: its columns are not those of 'qpath bench' rows; choose another --out"
            )
        lines = lines[1:]
    for number, line in enumerate(lines, start=2 if fmt == "csv" else 1):
        if not line.strip():
            continue
        try:
            if fmt == "csv":
                values = next(csv.reader([line]))
                if len(values) != len(ROW_FIELDS):
                    raise ValueError(f"{len(values)} fields, expected {len(ROW_FIELDS)}")
                row = {n: _from_text(n, v) for n, v in zip(ROW_FIELDS, values, strict=True)}
            else:
                row = json.loads(line)
                if not isinstance(row, dict) or set(row) != set(ROW_FIELDS):
                    raise ValueError("not an object with the fields of a bench row")
                row = {name: row[name] for name in ROW_FIELDS}
        except (ValueError, TypeError) as exc:
            raise InputError(f"{path}:{number}: not a 'qpath bench' row ({exc})") from None
        rows.append(row)
    return rows


def read_rows(path: str | os.PathLike) -> list[dict]:
    """The rows of a ``qpath bench --out`` file (``.csv`` / ``.jsonl``), minus a cut last line."""
    path = Path(path)
    fmt = _out_format(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(f"{path}: cannot read: {error.strerror or error}") from None
    complete = text[: text.rfind("\n") + 1]
    return _parse_rows(path, fmt, complete)


class _RowWriter:
    """Appends rows to the output file, one flushed line each; fsync'ed when closed."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fmt = _out_format(path)
        self.existing: list[dict] = []
        try:
            data = path.read_bytes() if path.exists() else b""
            cut = data.rfind(b"\n") + 1
            if cut < len(data):  # a line cut off by a kill: drop it, it will be redone
                os.truncate(path, cut)
            self.existing = _parse_rows(path, self.fmt, data[:cut].decode("utf-8"))
            self.file = path.open("a", encoding="utf-8", newline="")
        except OSError as error:
            raise InputError(f"--out {path}: {error.strerror or error}") from None
        except UnicodeDecodeError:
            raise InputError(f"{path}: not a 'qpath bench' output file (not UTF-8)") from None
        if self.fmt == "csv" and cut == 0:
            buffer = io.StringIO()
            csv.writer(buffer, lineterminator="\n").writerow(ROW_FIELDS)
            self.file.write(buffer.getvalue())
            self.file.flush()

    def write(self, row: dict) -> None:
        self.file.write(_format_line(self.fmt, row))
        self.file.flush()

    def close(self) -> None:
        if self.file.closed:
            return
        self.file.flush()
        with contextlib.suppress(OSError):
            os.fsync(self.file.fileno())
        self.file.close()


# --- the run -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BenchResult:
    """Rows in task order, the summary, how many rows came from the output file, the settings."""

    rows: list[dict]
    summary: list[dict]
    resumed: int = 0
    settings: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """``{"settings", "resumed", "rows", "summary"}``: what ``qpath bench --json`` prints."""
        return {
            "settings": self.settings,
            "resumed": self.resumed,
            "rows": self.rows,
            "summary": self.summary,
        }


ProgressFn = Callable[[int, int, "dict | None"], None]


def _check_options(
    scen_paths, solvers, sample, seed, workers, backend, ray_address, time_limit, chunk_size
) -> tuple[list[str], int]:
    if isinstance(scen_paths, (str, os.PathLike)) or not scen_paths:
        raise InputError("give one or more .scen files")
    known = available_solvers()
    unknown = [s for s in solvers if s not in known]
    if unknown:
        raise InputError(f"unknown solver {unknown[0]!r}; choose from {', '.join(known)}")
    if not solvers:
        raise InputError("give at least one solver")
    for name, value in (("sample", sample), ("chunk_size", chunk_size)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise InputError(f"--{name.replace('_', '-')} must be a whole number, got {value!r}")
        if value is not None and value < 1:
            raise InputError(f"--{name.replace('_', '-')} must be at least 1, got {value}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"--seed must be a whole number >= 0, got {seed!r}")
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers!r}")
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    if ray_address and backend != "ray":
        raise InputError("--ray-address needs --backend ray")
    if time_limit is not None and not (
        isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0
    ):
        raise InputError(f"--time-limit must be a positive number of seconds, got {time_limit!r}")
    return list(dict.fromkeys(solvers)), workers


def run_bench(
    scen_paths: Sequence[str | os.PathLike],
    *,
    solvers: Sequence[str] | None = None,
    sample: int | None = None,
    seed: int = 0,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    time_limit: float | None = DEFAULT_TIME_LIMIT,
    out: str | os.PathLike | None = None,
    progress: ProgressFn | None = None,
    chunk_size: int | None = None,
) -> BenchResult:
    """Run ``solvers`` (default: the default learner) on the scenarios of ``scen_paths``.

    ``progress(done, total, row)`` is called once before the first task (``row=None``; ``done``
    counts the rows taken from ``out``) and after every new row. Bad options raise
    :class:`~qpath.errors.InputError`; a failing scenario is a row with its ``reason``.
    """
    solvers = [default_solver()] if solvers is None else list(solvers)
    solvers, workers = _check_options(
        scen_paths, solvers, sample, seed, workers, backend, ray_address, time_limit, chunk_size
    )
    if backend == "ray":
        _import_ray()
    out_path = None if out is None else Path(out)
    if out_path is not None:
        _out_format(out_path)
    maps = make_tasks(scen_paths, solvers, sample=sample, seed=seed, time_limit=time_limit)
    tasks = {t.key(): t for m in maps for t in m.tasks}
    order = list(tasks)
    wanted = set(order)
    writer = _RowWriter(out_path) if out_path is not None else None
    rows: dict[tuple, dict] = {}
    try:
        for row in writer.existing if writer else ():
            key = row_key(row)
            if key in wanted and key not in rows:
                _check_resumable(row, tasks[key], out_path)
                rows[key] = row
        resumed = len(rows)
        pending = wanted - set(rows)
        if progress is not None:
            progress(resumed, len(order), None)
        chunks = _chunks(maps, pending, workers, chunk_size)
        for row in _execute(chunks, backend, workers, ray_address):
            key = row_key(row)
            if key in rows:
                continue
            if writer is not None:
                writer.write(row)
            rows[key] = row
            if progress is not None:
                progress(len(rows), len(order), row)
    finally:
        if writer is not None:
            writer.close()
    ordered = [rows[key] for key in order]
    settings = {
        "scen": [str(p) for p in scen_paths],
        "solvers": solvers,
        "sample": sample,
        "seed": seed,
        "workers": workers,
        "backend": backend,
        "ray_address": ray_address,
        "time_limit": time_limit,
        "out": None if out_path is None else str(out_path),
    }
    return BenchResult(ordered, summarize(ordered), resumed, settings)


def _check_resumable(row: dict, task: Task, out_path: Path | None) -> None:
    """Refuse to resume from a row made with another time limit (it would mix two settings)."""
    if row["time_limit"] != task.time_limit:

        def limit(value: float | None) -> str:
            return "no time limit" if value is None else f"--time-limit {value:g}"

        raise InputError(
            f"{out_path}: its row for {row['map']} #{row['index']} {row['solver']} was made with "
            f"{limit(row['time_limit'])}, this run has {limit(task.time_limit)}: use the same "
            "time limit to resume, or another --out"
        )


# --- the summary ---------------------------------------------------------------------------------
def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _p95(values: list[float]) -> float | None:
    return float(np.percentile(values, 95)) if values else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def summarize(rows: Sequence[dict]) -> list[dict]:
    """One entry per map and solver (in order of appearance), then ``map='ALL'`` per solver.

    Fields: ``map``, ``solver``, ``scenarios``, ``optimal`` (count), ``optimal_rate``,
    ``reasons`` (count per reason of the rows that are not optimal), ``episodes_median`` /
    ``episodes_p95``, ``env_steps_median``, ``env_steps_per_path_step`` (median over rows of
    env steps / moves of the optimal path), and the timings ``seconds_median`` / ``seconds_p95``,
    ``referee_seconds`` / ``referee_warm_seconds`` (median of the rows' referee queries),
    ``time_ratio`` / ``time_ratio_warm`` (``seconds_median`` over those; ``None`` for ``ALL``,
    which mixes maps). Percentiles interpolate linearly (``numpy.percentile``).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["map"], row["solver"]), []).append(row)
    maps = list(dict.fromkeys(m for m, _ in groups))
    if len(maps) > 1:
        for row in rows:
            groups.setdefault(("ALL", row["solver"]), []).append(row)
    return [_summary_entry(m, s, g, per_map=m != "ALL") for (m, s), g in groups.items()]


def _summary_entry(map_name: str, solver: str, rows: list[dict], *, per_map: bool) -> dict:
    optimal = sum(bool(r["optimal"]) for r in rows)
    reasons: dict[str, int] = {}
    for r in rows:
        if not r["optimal"]:
            reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    per_step = [r["env_steps"] / r["referee_moves"] for r in rows if r["referee_moves"]]
    seconds = _median([r["seconds"] for r in rows])
    referee = _median([r["referee_seconds"] for r in rows]) if per_map else None
    referee_warm = _median([r["referee_warm_seconds"] for r in rows]) if per_map else None
    return {
        "map": map_name,
        "solver": solver,
        "scenarios": len(rows),
        "optimal": optimal,
        "optimal_rate": optimal / len(rows),
        "reasons": dict(sorted(reasons.items())),
        "episodes_median": _median([r["episodes"] for r in rows]),
        "episodes_p95": _p95([r["episodes"] for r in rows]),
        "env_steps_median": _median([r["env_steps"] for r in rows]),
        "env_steps_per_path_step": _median(per_step),
        "seconds_median": seconds,
        "seconds_p95": _p95([r["seconds"] for r in rows]),
        "referee_seconds": referee,
        "referee_warm_seconds": referee_warm,
        "time_ratio": _ratio(seconds, referee),
        "time_ratio_warm": _ratio(seconds, referee_warm),
    }
