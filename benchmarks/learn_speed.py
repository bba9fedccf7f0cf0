"""How fast each learner reaches the optimal path: a table for the paper's examples and more.

For each map and learner: the median over seeds of the time to the (proven) optimal path, the
episodes and env steps it took, env steps per second, the share of seeds that ended optimal, and
one referee query (scipy Dijkstra) on the same map measured in the same run. A second table runs
the best learner on every scenario of the small Moving AI maps and reports the optimal rate.

    python benchmarks/learn_speed.py                  # the full tables (about a minute)
    python benchmarks/learn_speed.py --seeds 3 --quick
    python benchmarks/learn_speed.py --throughput     # only the kernel throughput table
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from qpath import Grid, shortest_path
from qpath.learn import DEFAULT_LEARNER, LEARNERS, train
from qpath.maps import load_scenarios, random_map, read_map

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"


#: The learners as compared: each with its defaults, and the paper's learner with the paper's own
#: settings (alpha 0.99, gamma 0.9, Boltzmann, a random initial Q-table).
CONFIGS = [(name, {"learner": name}) for name in LEARNERS] + [
    ("q, paper settings", {"learner": "q", "alpha": 0.99, "gamma": 0.9, "init": "random"}),
]


def maps(quick: bool) -> list[tuple[str, Grid]]:
    out = [
        ("paper-8x8", read_map(ROOT / "examples" / "paper-8x8.txt")),
        ("paper-10x10", read_map(ROOT / "examples" / "paper-10x10.txt")),
        ("random-32x32-20%", random_map(32, 32, density=0.2, seed=0)),
    ]
    if not quick:
        for name in ("arena", "den201d", "lak104d"):
            scen = MOVINGAI / f"{name}.map.scen"
            if scen.exists():
                grid, scenarios = load_scenarios(scen)
                hardest = scenarios[-1]  # the last bucket holds the longest paths
                out.append(
                    (
                        f"{name} #{hardest.index}",
                        grid.replace(start=hardest.start, goal=hardest.goal),
                    )
                )
    return out


def referee_seconds(grid: Grid, repeat: int = 5) -> float:
    shortest_path(grid)  # build and cache the graph, as any repeated user would
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        shortest_path(grid)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def fmt_time(seconds: float) -> str:
    if not np.isfinite(seconds):
        return "-"
    return f"{seconds * 1e3:.3f} ms" if seconds < 1 else f"{seconds:.2f} s"


def learner_table(metric: str, seeds: int, quick: bool) -> None:
    print(f"\n### Time to the optimal path, metric `{metric}` (median over {seeds} seeds)\n")
    print("| map | learner | optimal | time | episodes | env steps | env steps/s | referee query |")
    print("|---|---|---|---|---|---|---|---|")
    for name, grid in maps(quick):
        optimal = shortest_path(grid, metric=metric).cost
        ref = referee_seconds(grid)
        for label, options in CONFIGS:
            train(grid, metric=metric, seed=0, **options)  # compile outside the timing
            runs = [train(grid, metric=metric, seed=s, **options) for s in range(seeds)]
            good = [r for r in runs if r.reached_goal and abs(r.cost - optimal) < 1e-9]
            med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
            secs = med([r.train_seconds for r in runs])
            steps = med([r.env_steps for r in runs])
            rate = med([r.env_steps / r.train_seconds for r in runs if r.train_seconds > 0])
            print(
                f"| {name} | {label} | {len(good)}/{len(runs)} | {fmt_time(secs)} | "
                f"{med([r.episodes for r in runs]):.0f} | {steps:,.0f} | {rate / 1e6:.1f} M | "
                f"{fmt_time(ref)} |"
            )


def throughput_table(steps: int, repeats: int = 3) -> None:
    """Raw kernel speed: the Q learners run a fixed budget of env steps on maps whose goal is
    walled in, so no stop rule ends the run and the figure is the kernel's, not the set-up's.
    Each row runs ``repeats`` seeds and gives the median rate and the range (a shared machine's
    speed drifts between runs)."""
    print(f"\n### Kernel throughput: {steps:,} env steps, goal walled in (never reached)\n")
    print(f"Median over {repeats} seeds, range in brackets.\n")
    print("| map | learner | exploration | episodes | seconds | env steps/s |")
    print("|---|---|---|---|---|---|")
    for name, side in (("32x32", 32), ("256x256", 256)):
        grid = random_map(side, side, density=0.2, seed=0)
        blocked = grid.blocked.copy()
        blocked[-2:, -2:] = True
        blocked[-1, -1] = False  # the goal, in the corner, behind a blocked L
        grid = grid.replace(blocked=blocked)
        for learner, init in (("q", "random"), ("q", "zero"), ("q-replay", "random")):
            for exploration in ("boltzmann", "epsilon"):
                label = f"{learner} (init {init})"
                if (learner, init, exploration) == ("q", "random", "boltzmann"):
                    label = "**q, the paper's settings** (init random)"
                options = {"learner": learner, "init": init, "exploration": exploration}
                train(grid, max_env_steps=10_000, **options)  # compile outside the timing
                runs = [train(grid, max_env_steps=steps, seed=s, **options) for s in range(repeats)]
                rates = sorted(r.env_steps / r.train_seconds / 1e6 for r in runs)
                secs = statistics.median(r.train_seconds for r in runs)
                print(
                    f"| random-{name}-20%, goal walled in | {label} | {exploration} | "
                    f"{runs[0].episodes} | {secs:.3f} | {statistics.median(rates):.1f} M "
                    f"({rates[0]:.1f}-{rates[-1]:.1f}) |"
                )


def scenario_table(learner: str) -> None:
    print(f"\n### `{learner}` on every scenario of the small Moving AI maps (octile)\n")
    print("| map | scenarios | optimal | median episodes | median time | max time |")
    print("|---|---|---|---|---|---|")
    for name in ("arena", "den201d", "lak104d"):
        scen = MOVINGAI / f"{name}.map.scen"
        if not scen.exists():
            print(f"| {name} | missing: {scen} | | | | |")
            continue
        grid, scenarios = load_scenarios(scen)
        good, episodes, secs = 0, [], []
        for sc in scenarios:
            g = grid.replace(start=sc.start, goal=sc.goal)
            r = train(g, learner=learner, seed=sc.index)
            good += r.reached_goal and abs(r.cost - shortest_path(g).cost) < 1e-9
            episodes.append(r.episodes)
            secs.append(r.train_seconds)
        print(
            f"| {name} | {len(scenarios)} | {good}/{len(scenarios)} | "
            f"{statistics.median(episodes):.0f} | {fmt_time(statistics.median(secs))} | "
            f"{fmt_time(max(secs))} |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--quick", action="store_true", help="only the paper maps and 32x32")
    parser.add_argument("--metric", choices=["octile", "steps", "both"], default="both")
    parser.add_argument(
        "--throughput", action="store_true", help="only the kernel throughput table"
    )
    args = parser.parse_args(argv)
    if args.throughput:
        throughput_table(20_000_000)
        return 0
    metrics = ["octile", "steps"] if args.metric == "both" else [args.metric]
    for metric in metrics:
        learner_table(metric, args.seeds, args.quick)
    if not args.quick:
        throughput_table(20_000_000)
        scenario_table(DEFAULT_LEARNER)
    return 0


if __name__ == "__main__":
    sys.exit(main())
