"""Evaluating a robot table on maps it has never seen, against the exact referee.

A run puts the robot on the map's start facing north (heading 0), seeds its PRNG, and lets the
integer run-time policy (:mod:`qpath.robot.policy`, bit for bit the C code) choose actions until
the robot reaches the goal or has taken ``20 x (rows + cols)`` actions (a failure). Reported:

* ``success_rate``: the fraction of runs that reach the goal;
* ``mean_length_ratio`` (and the median): over the successful runs, the octile length the robot
  travelled (a hit travels nothing) divided by the referee's optimal length
  (:func:`qpath.plan.shortest_path`, octile, same corner rule);
* ``collisions``: wall plus obstacle hits over all runs (also per map and split by kind).

Generated evaluation maps (:func:`eval_maps`) are :func:`qpath.maps.random_map` maps (start top
left, goal bottom right, a path guaranteed) from a seed stream of their own, never one that
training or calibration uses (:func:`map_seed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..grid import Grid
from . import kernels
from .policy import RuntimePolicy
from .variants import Variant

__all__ = ["STEP_FACTOR", "RunRecord", "eval_maps", "evaluate", "map_seed", "run_seed", "summarise"]

#: A run fails after ``STEP_FACTOR x (rows + cols)`` actions.
STEP_FACTOR = 20


def map_seed(stream: str, seed: int, *index: int) -> int:
    """A 63-bit seed of its own per ``stream`` (``train``, ``calibrate``, ``eval``...) and seed.

    Training, calibration and evaluation maps come from different streams, so evaluation maps
    are maps the table has never seen.
    """
    key = [int.from_bytes(stream.encode(), "little"), int(seed) & 0xFFFFFFFF, *map(int, index)]
    state = np.random.SeedSequence(key).generate_state(2, dtype=np.uint32)
    return int(state.view(np.uint64)[0] >> np.uint64(1))


def run_seed(seed: int, index: int) -> int:
    """A nonzero 16-bit PRNG seed for run ``index`` of an evaluation seeded ``seed``."""
    value = map_seed("prng", seed, index) & 0xFFFF
    return value or 0xACE1


def eval_maps(height: int, width: int, *, density: float, count: int, seed: int) -> list[Grid]:
    """``count`` unseen random maps (start top left, goal bottom right, always solvable)."""
    from ..maps import random_map

    if count < 1:
        raise InputError(f"--count must be at least 1, got {count}")
    return [
        random_map(height, width, density=density, seed=map_seed("eval", seed, i))
        for i in range(count)
    ]


@dataclass(frozen=True)
class RunRecord:
    """One run: reached the goal?, actions taken, length travelled, hits, referee optimum."""

    reached: bool
    steps: int
    length: float
    wall_hits: int
    obstacle_hits: int
    optimal: float


def evaluate(
    values: np.ndarray,
    variant: Variant,
    policy: RuntimePolicy,
    grids: list[Grid],
    *,
    seed: int = 0,
    corner_cutting: bool = False,
    step_factor: int = STEP_FACTOR,
    optimal: list[float] | None = None,
) -> list[RunRecord]:
    """Run the table on every grid (its start and goal); one :class:`RunRecord` per grid."""
    from ..plan import shortest_path

    if not grids:
        raise InputError("no maps to evaluate on")
    for grid in grids:
        if grid.start is None or grid.goal is None:
            raise InputError(f"map {grid!r} has no start (S) or no goal (G)")
    if optimal is None:
        optimal = [
            shortest_path(g, metric="octile", corner_cutting=corner_cutting).cost for g in grids
        ]
    table = np.ascontiguousarray(values, dtype=np.int64)
    records: list[RunRecord | None] = [None] * len(grids)
    by_shape: dict[tuple[int, int], list[int]] = {}
    for i, grid in enumerate(grids):
        by_shape.setdefault(grid.shape, []).append(i)
    for shape, indices in by_shape.items():
        blocked = np.stack([grids[i].blocked for i in indices]).astype(np.bool_)
        starts = np.array([grids[i].start for i in indices], dtype=np.int64)
        goals = np.array([grids[i].goal for i in indices], dtype=np.int64)
        headings = np.zeros(len(indices), dtype=np.int64)
        seeds = np.array([run_seed(seed, i) for i in indices], dtype=np.int64)
        limit = np.full(len(indices), step_factor * (shape[0] + shape[1]), dtype=np.int64)
        reached, steps, length, walls, obstacles = kernels.run_many(
            blocked, starts, goals, headings, table, variant.codes, variant.sizes,
            policy.mode_code, policy.param, policy.lut, seeds, limit, bool(corner_cutting),
        )  # fmt: skip
        for j, i in enumerate(indices):
            records[i] = RunRecord(
                bool(reached[j]), int(steps[j]), float(length[j]), int(walls[j]),
                int(obstacles[j]), float(optimal[i]),
            )  # fmt: skip
    return [r for r in records if r is not None]


def summarise(records: list[RunRecord]) -> dict:
    """The figures of an evaluation (see the module docstring)."""
    reached = [r for r in records if r.reached]
    ratios = np.array([r.length / r.optimal for r in reached if r.optimal > 0])
    walls = sum(r.wall_hits for r in records)
    obstacles = sum(r.obstacle_hits for r in records)
    n = len(records)
    return {
        "maps": n,
        "reached": len(reached),
        "success_rate": len(reached) / n if n else 0.0,
        "mean_length_ratio": float(ratios.mean()) if ratios.size else math.nan,
        "median_length_ratio": float(np.median(ratios)) if ratios.size else math.nan,
        "collisions": walls + obstacles,
        "collisions_per_map": (walls + obstacles) / n if n else 0.0,
        "wall_hits": walls,
        "obstacle_hits": obstacles,
        "mean_steps": float(np.mean([r.steps for r in records])) if n else 0.0,
    }
