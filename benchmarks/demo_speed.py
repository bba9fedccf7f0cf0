"""Episodes and env steps to the optimal path with and without a demonstration, per learner.

For the paper's examples and the small Moving AI maps, every learner is trained with no
demonstration, with an optimal one, with a poor one (about 1.5x the optimal cost) and with a
misleading one (into the dead end with the longest detour, and back out), the three built by
:func:`qpath.learn.demo.example_demos`. Each cell of the table is the median over the runs of
the episodes and the env steps until training stopped, and the share of runs whose learned path
has the referee's optimal cost. Paper maps: ``--seeds`` seeds; Moving AI maps: ``--scenarios``
scenarios spread over the buckets, ``--seeds`` seeds each.

    python benchmarks/demo_speed.py                 # the full table
    python benchmarks/demo_speed.py --quick         # paper maps only, fewer seeds
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from qpath import Grid, shortest_path
from qpath.learn import train
from qpath.learn.demo import example_demos, shortcut_cost
from qpath.maps import load_scenarios, read_map

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"
KINDS = ("none", "optimal", "poor", "misleading")

#: The learners compared: the paper's learner with the paper's settings first (the one the
#: demonstration is for), then every learner with its defaults.
CONFIGS = [
    ("q, paper settings (init random)", {"learner": "q", "init": "random"}),
    ("q (init heuristic)", {"learner": "q"}),
    ("q-replay (init heuristic)", {"learner": "q-replay"}),
    ("dyna", {"learner": "dyna"}),
]


def problems(quick: bool, scenarios: int) -> list[tuple[str, list[Grid]]]:
    """(map name, its start/goal set-ups) for the table."""
    out = [
        ("paper-8x8", [read_map(ROOT / "examples" / "paper-8x8.txt")]),
        ("paper-10x10", [read_map(ROOT / "examples" / "paper-10x10.txt")]),
    ]
    if quick:
        return out
    for name in ("arena", "den201d", "lak104d"):
        scen = MOVINGAI / f"{name}.map.scen"
        if not scen.exists():
            print(f"(skipping {name}: {scen} is missing)", file=sys.stderr)
            continue
        grid, all_scenarios = load_scenarios(scen)
        step = max(1, len(all_scenarios) // scenarios)
        sample = all_scenarios[step // 2 :: step][:scenarios]
        label = f"{name} ({len(sample)} scenarios)"
        out.append((label, [grid.replace(start=s.start, goal=s.goal) for s in sample]))
    return out


def cell(runs) -> str:
    episodes = statistics.median(r.episodes for r in runs)
    steps = statistics.median(r.env_steps for r in runs)
    return f"{episodes:g} / {steps:,.0f}"


def table(metric: str, seeds: int, quick: bool, scenarios: int) -> list[str]:
    """Print the table; return the maps where the paper's learner was not faster (episodes)."""
    print(f"\n### Episodes / env steps to the optimal path, metric `{metric}` (medians)\n")
    print("| map | learner | no demo | optimal demo | poor demo | misleading demo | optimal |")
    print("|---|---|---|---|---|---|---|")
    not_faster = []
    for name, setups in problems(quick, scenarios):
        demos = [example_demos(g, metric=metric) for g in setups]
        optimal = [shortest_path(g, metric=metric).cost for g in setups]
        ratios = {
            kind: statistics.median(
                shortcut_cost(d[kind], metric) / c for d, c in zip(demos, optimal, strict=True)
            )
            for kind in ("poor", "misleading")
        }
        for label, options in CONFIGS:
            row, good, total, misses = [], 0, 0, []
            medians = {}
            for kind in KINDS:
                runs, hits, limits, wrong = [], 0, 0, 0
                for grid, shown, cost in zip(setups, demos, optimal, strict=True):
                    given = None if kind == "none" else [shown[kind]]
                    for seed in range(seeds):
                        r = train(grid, metric=metric, seed=seed, demos=given, **options)
                        runs.append(r)
                        ok = r.reached_goal and abs(r.cost - cost) <= 1e-9
                        hits += ok
                        limits += not r.converged
                        wrong += r.converged and not ok  # a stop-rule failure: never expected
                medians[kind] = statistics.median(r.episodes for r in runs)
                row.append(cell(runs))
                good, total = good + hits, total + len(runs)
                if limits:
                    misses.append(f"{kind}: {limits} stopped at {options['learner']}'s limit")
                if wrong:
                    misses.append(f"{kind}: {wrong} CONVERGED ON A NON-OPTIMAL PATH")
            note = f" ({', '.join(misses)})" if misses else ""
            print(f"| {name} | {label} | {' | '.join(row)} | {good}/{total}{note} |")
            if options.get("init") == "random" and not medians["optimal"] < medians["none"]:
                not_faster.append(name)
        print(
            f"| | *demo cost (loops cut) / optimal, median: poor {ratios['poor']:.2f}x, "
            f"misleading {ratios['misleading']:.2f}x* | | | | | |"
        )
    return not_faster


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per map / scenario")
    parser.add_argument("--scenarios", type=int, default=10, help="scenarios per Moving AI map")
    parser.add_argument("--quick", action="store_true", help="paper maps only")
    parser.add_argument("--metric", choices=["octile", "steps", "both"], default="octile")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    metrics = ["octile", "steps"] if args.metric == "both" else [args.metric]
    not_faster = []
    for metric in metrics:
        not_faster += table(metric, args.seeds, args.quick, args.scenarios)
    verdict = (
        "fewer median episodes with an optimal demonstration on every map"
        if not not_faster
        else f"NOT fewer median episodes on: {', '.join(not_faster)}"
    )
    print(f"\nPaper's learner (q, paper settings): {verdict}.")
    print(f"Ran in {time.perf_counter() - t0:.1f} s.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
