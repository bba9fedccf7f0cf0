"""The best learner (``dyna``) at scale: every Moving AI map of the open set, referee side by side.

For each ``.scen`` file: ``--sample`` evenly spaced scenarios (the indices ``qpath bench --sample``
takes), each learned by ``dyna`` (seed = scenario index) and solved by the referee
(:func:`qpath.plan.shortest_path`, graph already cached, median of ``--referee-repeat`` queries).
A row is optimal when training converged and the learned cost equals the referee's (1e-9) and the
``.scen`` optimum (within the file's printed precision). The table gives, per map: the optimal
rate, median / 95th-percentile episodes, median env steps, the median seconds of ``train`` (all
of it: world, learning, Q-table, greedy path) and of one referee query, and the median over
scenarios of their ratio. Numba compile time is excluded (a warm-up on a small map first).

    python benchmarks/dyna_scale.py                      # all 9 maps, 50 scenarios each
    python benchmarks/dyna_scale.py --sample 10 --maps random512-10-0 maze512-1-0
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from qpath.bench import matches_scen, sample_indices
from qpath.learn import train
from qpath.maps import load_scenarios, random_map
from qpath.plan import same_cost, shortest_path

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"
MAPS = (
    "arena",
    "den201d",
    "lak104d",
    "lak303d",
    "maze512-1-0",
    "random512-10-0",
    "8room_000",
    "AR0011SR",
    "Berlin_0_256",
)


def warm_up() -> None:
    """Compile (or load) every kernel once, outside all timings."""
    grid = random_map(24, 24, density=0.25, seed=1)
    free = np.argwhere(~grid.blocked)
    start, goal = tuple(int(v) for v in free[0]), tuple(int(v) for v in free[-1])
    for _ in range(2):
        shortest_path(grid, start, goal)
        train(grid, start=start, goal=goal)


def referee_seconds(grid, start, goal, repeat: int) -> tuple[float, float]:
    """Median seconds of one referee query (graph cached) and the optimal cost."""
    times = []
    cost = float("nan")
    for _ in range(repeat):
        t0 = time.perf_counter()
        cost = shortest_path(grid, start, goal).cost
        times.append(time.perf_counter() - t0)
    return statistics.median(times), cost


def run_map(name: str, sample: int, repeat: int) -> dict:
    grid, scenarios = load_scenarios(MOVINGAI / f"{name}.map.scen")
    shortest_path(grid, scenarios[0].start, scenarios[0].goal)  # build and cache the graph
    rows = []
    for index in sample_indices(len(scenarios), sample):
        scenario = scenarios[index]
        ref_s, ref_cost = referee_seconds(grid, scenario.start, scenario.goal, repeat)
        t0 = time.perf_counter()
        result = train(grid, start=scenario.start, goal=scenario.goal, seed=scenario.index)
        dyna_s = time.perf_counter() - t0
        optimal = (
            result.converged
            and same_cost(result.cost, ref_cost)
            and matches_scen(result.cost, scenario.optimal)
        )
        rows.append(
            {
                "index": scenario.index,
                "optimal": optimal,
                "episodes": result.episodes,
                "env_steps": result.env_steps,
                "dyna_s": dyna_s,
                "ref_s": ref_s,
                "ratio": dyna_s / ref_s,
            }
        )
    return {"name": name, "shape": grid.shape, "rows": rows}


def fmt_seconds(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([row[key] for row in rows], dtype=float)


def machine() -> str:
    """The CPU model (as ``lscpu`` names it), else the platform's machine type."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def table(results: list[dict]) -> list[str]:
    lines = [
        "| map | size | scenarios | optimal | episodes median / p95 | env steps median "
        "| dyna median | referee median | ratio median / p95 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for res in results:
        rows = res["rows"]
        episodes, ratio = column(rows, "episodes"), column(rows, "ratio")
        good = sum(row["optimal"] for row in rows)
        lines.append(
            f"| {res['name']} | {res['shape'][0]}x{res['shape'][1]} | {len(rows)} "
            f"| {100 * good / len(rows):.0f}% ({good}/{len(rows)}) "
            f"| {np.median(episodes):g} / {np.percentile(episodes, 95):g} "
            f"| {np.median(column(rows, 'env_steps')):.0f} "
            f"| {fmt_seconds(float(np.median(column(rows, 'dyna_s'))))} "
            f"| {fmt_seconds(float(np.median(column(rows, 'ref_s'))))} "
            f"| {np.median(ratio):.2f} / {np.percentile(ratio, 95):.2f} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=50, help="scenarios per map (default 50)")
    parser.add_argument("--maps", nargs="+", default=list(MAPS), help="map names (default all 9)")
    parser.add_argument("--referee-repeat", type=int, default=3, help="referee queries to median")
    parser.add_argument("--verbose", action="store_true", help="print every scenario")
    args = parser.parse_args(argv)
    missing = [m for m in args.maps if not (MOVINGAI / f"{m}.map.scen").exists()]
    if missing:
        print(f"missing in {MOVINGAI}: {', '.join(missing)}", file=sys.stderr)
        return 2
    warm_up()
    results = []
    for name in args.maps:
        res = run_map(name, args.sample, args.referee_repeat)
        results.append(res)
        if args.verbose:
            for row in res["rows"]:
                print(name, row, flush=True)
    command = shlex.join(["python", "benchmarks/dyna_scale.py", *sys.argv[1:]])
    lines = table(results)
    everything = [row for res in results for row in res["rows"]]
    large = [row for res in results if max(res["shape"]) >= 512 for row in res["rows"]]
    lines.append("")
    lines.append(
        f"All rows: {sum(r['optimal'] for r in everything)}/{len(everything)} optimal, "
        f"median episodes {statistics.median(r['episodes'] for r in everything):g}"
        + (
            f"; 512x512 maps: median ratio {statistics.median(r['ratio'] for r in large):.2f}"
            if large
            else ""
        )
        + "."
    )
    lines.append("")
    lines.append(f"Command: `{command}`")
    lines.append(f"Machine: {machine()}, {os.cpu_count()} cores; {datetime.date.today()}")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
