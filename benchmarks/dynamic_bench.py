"""Moving obstacles (issue 12): learning among modeled obstacles, the referee at 512x512, and the
controllers among non-modeled obstacles, side by side.

Modeled: on arena, den201d and lak104d with K = 10, 20, 50 obstacles (speeds drawn from 0.25-1)
``--modeled-count`` generated scenarios each (seeds 0, 1, ...), learned by ``dyna`` in space-time
(``qpath.dynamic.world.learn_arrival``) and solved by the referee (``earliest_arrival``, the
whole query: motions, occupancy, search). A row counts a scenario as learned when training
converged, the learned arrival and octile cost equal the referee's and the path has no
collision. ``dyna ms`` is the learner's own training time summed over the horizon deepening, on the
space-time world made on first touch (``space_time_grid``, the default); ``dyna / referee``
is the median (and ``(max)`` the largest) of the scenarios' ratios of it to one referee query
(both the median of three runs, side by side in the same run); ``world + dyna ms``
adds building the worlds; ``touched`` is the median number of states the learner made (the
last horizon's), beside the dense world's ``states``. The same scenarios learned on the dense
world (``space_time_world``, the only world before the made-on-first-touch one) are timed in
the same run (``dense s``, world building included). On a 512x512 map (random512-10-0) with
K = 200: the made-on-first-touch world only (the dense one would not fit: its size is printed).

Non-modeled: random walkers at speeds 0.25-0.5, sensor range R = 3, ``--eval-count`` scenarios
per map (arena, den201d, lak104d; K = 20) for each seed set of ``--eval-seeds`` (scenario seeds
``S .. S + count - 1``; the controller's constants were chosen on 0, 1000 is a second check),
the learned controller and the replan baseline on the same scenarios; then the median decision
time on random512-10-0 with K = 200 (first seed set).
Numba compile time is excluded (a warm-up first).

    python benchmarks/dynamic_bench.py
    python benchmarks/dynamic_bench.py --modeled-count 5 --eval-count 50 --large-count 3
"""

from __future__ import annotations

import argparse
import datetime
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from dyna_scale import machine  # (this folder is on the path when a script of it runs)

from qpath.dynamic.evaluate import EvalReport, collisions, evaluate
from qpath.dynamic.generate import generate_scenario
from qpath.dynamic.referee import earliest_arrival
from qpath.dynamic.world import learn_arrival, space_time_grid
from qpath.grid import Grid
from qpath.maps import read_map
from qpath.plan import same_cost

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"
SMALL = ("arena", "den201d", "lak104d")
LARGE = "random512-10-0"


def warm_up() -> None:
    """Compile (or load) every kernel once, outside all timings."""
    grid = Grid.empty(8, 8)
    scenario = generate_scenario(grid, obstacles=2, seed=0)
    learn_arrival(scenario)
    evaluate(grid, obstacles=2, count=1, controller="learned")
    evaluate(grid, obstacles=2, count=1, controller="replan")


def timed_referee(scenario, repeat: int = 3):
    """The referee's path and the median seconds of ``repeat`` whole queries."""
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        path = earliest_arrival(scenario)
        times.append(time.perf_counter() - began)
    return path, statistics.median(times)


def timed_learning(scenario, seed: int, repeat: int = 3):
    """``learn_arrival``'s result, and the median of ``repeat`` runs (the same seeded run, the
    same result) of its training seconds and of its whole call (worlds built included)."""
    train, whole = [], []
    for _ in range(repeat):
        began = time.perf_counter()
        result = learn_arrival(scenario, seed=seed)
        whole.append(time.perf_counter() - began)
        train.append(result.train_seconds)
    return result, statistics.median(train), statistics.median(whole)


def learned_hits(scenario, learned) -> tuple[int, int]:
    """How many of the moves the learner tried (its last horizon) were hits into a static block
    or off the map, and how many into an obstacle (a shared cell or a swap): the referee's
    view of what the learner learned, for the report."""
    world = space_time_grid(scenario, learned.horizon)
    result = learned.result
    slot, action = np.nonzero(np.isfinite(result.q_table))  # (the tried moves)
    tick, node = np.divmod(result.stats["ids"][slot], world.cells)
    live = tick < world.horizon
    tick, node, action = tick[live], node[live], action[live]
    static = ~world.legal[node, action]
    target = world.geometric[node, action]
    ticks = world.key_ticks
    into = np.isin(target * ticks + tick + 1, world.forbidden_cells)
    swap = np.isin((target * world.cells + node) * ticks + tick, world.forbidden_moves)
    return int(static.sum()), int((~static & (into | (swap & (target != node)))).sum())


def learned_row(name: str, grid: Grid, k: int, count: int, dense: bool,
                detail: list[str] | None = None) -> str:  # fmt: skip
    """One row: ``count`` scenarios with ``k`` obstacles on ``grid``, learned by ``dyna`` on the
    made-on-first-touch world (and, with ``dense``, on the dense world too); with ``detail``, a
    line a scenario is added to it."""
    learned = hits = 0
    referee_s, dyna_s, world_s, dense_s, ratios, states, touched = [], [], [], [], [], [], []
    for seed in range(count):
        scenario = generate_scenario(grid, obstacles=k, speed=1.0, seed=seed)
        path, seconds = timed_referee(scenario)
        result, train, whole = timed_learning(scenario, seed)
        world_s.append(whole)
        bumps = collisions(scenario, result.path)
        hits += bumps
        learned += (
            result.result.converged
            and result.arrival == path.arrival
            and same_cost(result.cost, path.cost)
            and bumps == 0
        )
        referee_s.append(seconds)
        dyna_s.append(train)
        ratios.append(train / seconds)
        states.append(grid.cells * (result.horizon + 1) + 1)
        touched.append(result.result.stats["states"])
        if detail is not None:
            static, obstacle = learned_hits(scenario, result)
            stats = result.result.stats
            detail.append(
                f"| {seed} | {result.arrival} | {path.arrival} | {seconds * 1e3:.2f} | "
                f"{train * 1e3:.1f} | {train / seconds:.0f}x | {result.episodes:,} | "
                f"{stats['growths']} | {stats['states']:,} | "
                f"{stats['touched'] / stats['plans']:,.0f} | {static:,} | {obstacle:,} | "
                f"{stats['inferred']:,} |"
            )
        if dense:
            began = time.perf_counter()
            old = learn_arrival(scenario, seed=seed, dense=True)
            dense_s.append(time.perf_counter() - began)
            assert old.arrival == result.arrival and same_cost(old.cost, result.cost)
    dense_cell = f"{statistics.median(dense_s):.3f}" if dense else "-"
    speedup = f"{statistics.median(dense_s) / statistics.median(world_s):.0f}x" if dense else "-"
    row = (
        f"| {name} | {k} | {count} | {learned / count:.0%} | {hits} | "
        f"{statistics.median(referee_s) * 1e3:.2f} | {statistics.median(dyna_s) * 1e3:.2f} | "
        f"{statistics.median(world_s) * 1e3:.2f} | {statistics.median(ratios):.0f}x | "
        f"{max(ratios):.0f}x | "
        f"{dense_cell} | {speedup} | {statistics.median(touched):,.0f} | "
        f"{statistics.median(states):,.0f} |"
    )
    print(row, file=sys.stderr)
    return row


def modeled_rows(count: int) -> list[str]:
    rows = []
    for name in SMALL:
        grid = read_map(MOVINGAI / f"{name}.map")
        for k in (10, 20, 50):
            rows.append(learned_row(name, grid, k, count, dense=True))
    return rows


def large_row(count: int, detail: list[str]) -> str:
    grid = read_map(MOVINGAI / f"{LARGE}.map")
    return learned_row(LARGE, grid, 200, count, dense=False, detail=detail)


def controller_row(name: str, k: int, seed: int, report: EvalReport) -> str:
    s = report.summary()
    ratio = s["arrival_ratio_median"]
    seeds = f"{seed}-{seed + s['runs'] - 1}"
    row = (
        f"| {name} | {k} | {seeds} | {report.controller} | {s['runs']} | "
        f"{s['success_rate']:.1%} | "
        f"{s['collisions_per_run']:.3f} | {'-' if ratio is None else f'{ratio:.3f}'} | "
        f"{s['decision_us_median']:.0f} |"
    )
    print(row, file=sys.stderr)
    return row


def controller_rows(count: int, large_count: int, seeds: list[int]) -> list[str]:
    rows = []
    for name, k, runs in [*((name, 20, count) for name in SMALL), (LARGE, 200, large_count)]:
        grid = read_map(MOVINGAI / f"{name}.map")
        for seed in seeds if name != LARGE else seeds[:1]:
            for controller in ("learned", "replan"):
                report = evaluate(
                    grid, obstacles=k, count=runs, controller=controller, speed=0.5, seed=seed
                )
                rows.append(controller_row(name, k, seed, report))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modeled-count", type=int, default=10, help="scenarios per map and K")
    parser.add_argument("--eval-count", type=int, default=200, help="scenarios per map")
    parser.add_argument("--large-count", type=int, default=5, help="512x512 scenarios")
    parser.add_argument(
        "--eval-seeds", type=int, nargs="+", default=[0, 1000], help="non-modeled seed sets"
    )
    parser.add_argument(
        "--modeled-only", action="store_true", help="the modeled table only (no controllers)"
    )
    args = parser.parse_args()
    warm_up()
    command = shlex.join(["python", "benchmarks/dynamic_bench.py", *sys.argv[1:]])
    lines = [
        f"Command: `{command}`",
        f"Machine: {machine()}, {os.cpu_count()} cores; {datetime.date.today()}",
        "",
        "Modeled obstacles (speeds 0.25-1): dyna in space-time against the referee",
        "",
        "| map | K | scenarios | learned to the referee's arrival | collisions | "
        "referee ms (median) | dyna ms (median) | world + dyna ms | dyna / referee | "
        "dyna / referee (max) | "
        "dense world + dyna s | dense / first-touch | touched (median) | states (median) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | "
        "---: | ---: |",
        *modeled_rows(args.modeled_count),
    ]
    detail: list[str] = []
    lines += [
        large_row(args.large_count, detail),
        "",
        f"{LARGE}, K = 200, a line a scenario (growths: how often the index grew, what was "
        "learned kept; states: those the learner made; touched a plan: the states the searches "
        "expanded or repaired a plan; hits: the moves the learner tried that hit a static block "
        "or left the map / an obstacle; inferred: the moves it knew to fail without trying "
        "them, from a static hit at another tick or next to them)",
        "",
        "| seed | arrival | referee | referee ms | dyna ms | dyna / referee | episodes | "
        "growths | states | touched a plan | static hits | obstacle hits | inferred |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "| ---: |",
        *detail,
    ]
    if args.modeled_only:
        print("\n".join(lines))
        return
    lines += [
        "",
        "Non-modeled obstacles (random walkers, speeds 0.25-0.5), sensor range R = 3",
        "",
        "| map | K | seeds | controller | runs | success | collisions per run | "
        "arrival ratio (median) | decision µs (median) |",
        "| --- | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: |",
        *controller_rows(args.eval_count, args.large_count, args.eval_seeds),
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
