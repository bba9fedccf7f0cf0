"""The learners' kernels at two git revisions, side by side in one run.

Each revision is checked out into a temporary git worktree; every measurement runs in a fresh
subprocess with that worktree's ``src`` first on ``sys.path``, alternating between the
revisions, so both see the same machine at about the same time. The Q learners' workload is
the throughput table's of ``learn_speed.py``: a random map with 20% obstacles whose goal is walled
in, a fixed budget of env steps, no stop rule; the table gives the median rate per revision and
their ratio. ``dyna`` spends its time planning on its model rather than stepping, so its table
gives the median time to its certified path on random maps (start top left, goal bottom right)
and checks that both revisions took the same number of env steps. A ratio above 1: the second
revision is faster.

    python benchmarks/kernel_revisions.py HEAD~1 HEAD
    python benchmarks/kernel_revisions.py v0.1 main --steps 5000000 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (learner, init, exploration); the first is the paper's learner with the paper's settings.
CONFIGS = [
    ("q", "random", "boltzmann"),
    ("q", "random", "epsilon"),
    ("q", "zero", "boltzmann"),
    ("q", "zero", "epsilon"),
    ("q-replay", "random", "boltzmann"),
    ("q-replay", "random", "epsilon"),
]

#: Run in the subprocess: only the public API every revision has (train, random_map).
MEASURE = """
import json, sys
from qpath.learn import train
try:
    from qpath.maps import random_map
except ImportError:  # revisions before the maps/ package
    from qpath.mapio import random_map
side, learner, init, exploration, steps, seed = json.loads(sys.argv[1])
grid = random_map(side, side, density=0.2, seed=0)
blocked = grid.blocked.copy()
blocked[-2:, -2:] = True
blocked[-1, -1] = False
grid = grid.replace(blocked=blocked)
options = dict(learner=learner, init=init, exploration=exploration)
train(grid, max_env_steps=10_000, **options)  # compile (or load the cache) outside the timing
r = train(grid, max_env_steps=steps, seed=seed, **options)
print(json.dumps(r.env_steps / r.train_seconds))
"""

#: The dyna measurement: seconds to the certified path, and the env steps it took.
MEASURE_DYNA = """
import json, sys
from qpath.learn import train
try:
    from qpath.maps import random_map
except ImportError:  # revisions before the maps/ package
    from qpath.mapio import random_map
side, seed = json.loads(sys.argv[1])
grid = random_map(side, side, density=0.2, seed=seed)
blocked = grid.blocked.copy()
blocked[:2, :2] = False
blocked[-2:, -2:] = False
grid = grid.replace(blocked=blocked, start=(0, 0), goal=(side - 1, side - 1))
train(grid.replace(blocked=blocked[:8, :8], start=(0, 0), goal=(7, 7)), learner="dyna")
r = train(grid, learner="dyna")
print(json.dumps([r.train_seconds, r.env_steps, r.stop_reason]))
"""


def _run(tree: Path, code: str, arguments: list) -> object:
    """Run ``code`` in a fresh interpreter with ``tree``'s sources first; its last JSON line."""
    env_path = str(tree / "src")
    proc = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {env_path!r})\n{code}",
         json.dumps(arguments)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    if proc.returncode != 0:
        raise SystemExit(f"measurement failed in {tree}:\n{proc.stderr.strip()}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def measure(tree: Path, config: tuple, steps: int, seed: int) -> float:
    """Env steps per second of one Q-learner run."""
    return float(_run(tree, MEASURE, [*config, steps, seed]))


def measure_dyna(tree: Path, side: int, seed: int) -> tuple[float, int]:
    """Seconds and env steps of one dyna run to its certified path."""
    seconds, env_steps, stop = _run(tree, MEASURE_DYNA, [side, seed])
    if stop != "converged":
        raise SystemExit(f"dyna did not converge in {tree} ({side}x{side}, seed {seed}): {stop}")
    return float(seconds), int(env_steps)


def dyna_table(trees: dict[str, Path], before: str, after: str, sizes: list[int], repeats: int):
    """Print the dyna table: median seconds per revision (one map per seed), and the ratio."""
    print(f"\n### dyna: time to the certified path, {before} against {after}\n")
    print(f"Random maps, 20% obstacles, corner to corner; median of {repeats} maps (seeds).\n")
    print(f"| map | {before} | {after} | ratio | same env steps |")
    print("|---|---|---|---|---|")
    for side in sizes:
        seconds: dict[str, list[float]] = {label: [] for label in trees}
        steps: dict[str, list[int]] = {label: [] for label in trees}
        for seed in range(repeats):
            for label, tree in trees.items():
                took, env_steps = measure_dyna(tree, side, seed)
                seconds[label].append(took)
                steps[label].append(env_steps)
        old = statistics.median(seconds["before"]) * 1e3
        new = statistics.median(seconds["after"]) * 1e3
        same = "yes" if steps["before"] == steps["after"] else "NO"
        print(
            f"| {side}x{side} | {old:.2f} ms | {new:.2f} ms | {old / new:.2f}x | {same} |",
            flush=True,
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", help="git revision measured first (e.g. HEAD~1)")
    parser.add_argument("after", help="git revision compared with it (e.g. HEAD)")
    parser.add_argument("--steps", type=int, default=20_000_000, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=3, help="seeds per configuration")
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 256], help="map sides")
    parser.add_argument(
        "--dyna-sizes", type=int, nargs="*", default=[64, 256, 512],
        help="map sides of the dyna table (none: no dyna table)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be positive")
    with tempfile.TemporaryDirectory(prefix="qpath-revisions-") as tmp:
        trees = {}
        for label, rev in (("before", args.before), ("after", args.after)):
            tree = Path(tmp) / label
            proc = subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev],
                capture_output=True, text=True, check=False,
            )  # fmt: skip
            if proc.returncode != 0:
                raise SystemExit(f"cannot check out {rev!r}: {proc.stderr.strip()}")
            trees[label] = tree
        try:
            print(f"\n### Q kernel throughput, {args.before} against {args.after}\n")
            print(f"{args.steps:,} env steps per run, median of {args.repeats} seeds.\n")
            print(f"| map | learner | exploration | {args.before} | {args.after} | ratio |")
            print("|---|---|---|---|---|---|")
            for side in args.sizes:
                for learner, init, exploration in CONFIGS:
                    config = (side, learner, init, exploration)
                    rates = {label: [] for label in trees}
                    for seed in range(args.repeats):
                        for label, tree in trees.items():
                            rates[label].append(measure(tree, config, args.steps, seed))
                    before = statistics.median(rates["before"]) / 1e6
                    after = statistics.median(rates["after"]) / 1e6
                    print(
                        f"| {side}x{side} | {learner} (init {init}) | {exploration} | "
                        f"{before:.1f} M | {after:.1f} M | {after / before:.2f}x |",
                        flush=True,
                    )
            if args.dyna_sizes:
                dyna_table(trees, args.before, args.after, args.dyna_sizes, args.repeats)
        finally:
            for tree in trees.values():
                subprocess.run(
                    ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                    capture_output=True,
                    check=False,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
