"""The ``qpath`` command. ``main(argv) -> int`` is the whole CLI, testable in-process.

Exit codes: 0 success, 1 no path (or a check that failed), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .. import __version__
from ..errors import InputError, NoPathError, QpathError
from ..grid import METRICS, Cell, Grid

PROG = "qpath"

MAIN_EPILOG = """\
examples:
  qpath solve examples/paper-8x8.txt                learn the paper's 8x8 example and show the path
  qpath solve examples/paper-10x10.txt --learner q --init random --plot out.png
  qpath plan examples/paper-8x8.txt                 optimal path of the paper's 8x8 example
  qpath plan examples/paper-10x10.txt --metric steps --json
  qpath gen maze --size 21x21 --seed 1 -o maze.txt  write a generated map

run 'qpath COMMAND --help' for the options of a command."""

PLAN_EPILOG = """\
examples:
  qpath plan examples/paper-8x8.txt
  qpath plan examples/paper-8x8.txt --start 6,2 --goal 6 --metric steps
  qpath plan maps/arena.map --start 3,3 --goal 40,45 --json
  qpath plan maps/arena.map.scen --sample 20     check the referee against a Moving AI .scen

CELL is a node number (50) or row,col (6,2); node = row * width + col."""

SOLVE_EPILOG = """\
examples:
  qpath solve examples/paper-8x8.txt
  qpath solve examples/paper-10x10.txt --learner q --alpha 0.99 --gamma 0.9 --init random
  qpath solve examples/paper-10x10.txt --metric steps --seed 3 --json
  qpath solve examples/paper-8x8.txt --save policy.npz --plot path.png
  qpath solve examples/paper-10x10.txt --learner q --init random \
      --demo-path "30 20 11 12 13 24 35 36 37 38 39"
  qpath solve examples/paper-10x10.txt --learner q --init random \
      --demo examples/paper-10x10-demo.txt

A demonstration (--demo FILE: one cell a line, node number or row,col, '#' comments, or a JSON
list of cells; --demo-path "CELL CELL ...") is a path from the start to the goal shown to the
learner: it is checked on the map, then seeds the learner and shapes its reward (qpath.learn.demo).

The learned path is checked against the exact referee (qpath plan). --plot FILE.png writes the
map with the learned path (green) over the optimal one, and FILE-rewards.png the reward curve
over episodes and over wall time."""

SHOW_EPILOG = """\
examples:
  qpath solve examples/paper-8x8.txt --save policy.npz
  qpath show policy.npz
  qpath show policy.npz --map examples/paper-8x8.txt --plot policy.png"""

GEN_EPILOG = """\
examples:
  qpath gen random --size 32x32 --density 0.2 --seed 0 -o random.txt
  qpath gen maze --size 21x41 --seed 3
  qpath gen rooms --size 64x64 --seed 1 -o rooms.map"""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise instead of exiting, so ``main`` returns a code."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _formatter(prog: str) -> argparse.HelpFormatter:
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


def _add_common_map_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--start", metavar="CELL", help="start cell (default: the map's S)")
    p.add_argument("--goal", metavar="CELL", help="goal cell (default: the map's G)")
    p.add_argument(
        "--metric", choices=METRICS, default="octile", help="move costs (default: octile)"
    )
    p.add_argument(
        "--corner-cutting",
        action="store_true",
        help="allow diagonal moves past a blocked orthogonal neighbour",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _add_learner_options(p: argparse.ArgumentParser) -> None:
    from ..learn import DEFAULT_LEARNER, LEARNERS

    g = p.add_argument_group("learner")
    g.add_argument(
        "--learner",
        choices=list(LEARNERS),
        default=DEFAULT_LEARNER,
        help=f"learning method (default: {DEFAULT_LEARNER}; q is the paper's)",
    )
    g.add_argument("--exploration", choices=["boltzmann", "epsilon"], help="action selection")
    g.add_argument("--alpha", type=float, metavar="A", help="learning rate (paper: 0.99)")
    g.add_argument("--gamma", type=float, metavar="G", help="discount (paper: 0.9)")
    g.add_argument("--temperature", type=float, metavar="T", help="Boltzmann temperature")
    g.add_argument("--epsilon", type=float, metavar="E", help="epsilon-greedy rate")
    g.add_argument("--init", choices=["zero", "random", "heuristic"], help="Q-table start")
    g.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    g.add_argument("--max-episodes", type=int, metavar="N", help="stop after N episodes")
    g.add_argument("--time-limit", type=float, metavar="S", help="stop after S seconds")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Learn the shortest collision-free path on a grid map with Q-learning, "
        "checked against an exact planner.",
        epilog=MAIN_EPILOG,
        formatter_class=_formatter,
    )
    parser.add_argument("--version", action="version", version=f"qpath {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser(
        "plan",
        help="exact optimal path (the referee)",
        description="Print the optimal path from start to goal, its cost and a drawing.",
        epilog=PLAN_EPILOG,
        formatter_class=_formatter,
    )
    p.add_argument(
        "map", metavar="MAP", help="map file (.txt ASCII, .map Moving AI, .json), or a .scen"
    )
    _add_common_map_options(p)
    p.add_argument(
        "--sample", type=int, metavar="N", help="with a .scen: check N evenly spaced scenarios"
    )
    p.set_defaults(run=_cmd_plan)

    p = sub.add_parser(
        "solve",
        help="learn the shortest path with Q-learning",
        description="Train a learner on the map, print the learned path and check it "
        "against the exact referee.",
        epilog=SOLVE_EPILOG,
        formatter_class=_formatter,
    )
    p.add_argument("map", metavar="MAP", help="map file (.txt ASCII, .map Moving AI, .json)")
    _add_common_map_options(p)
    _add_learner_options(p)
    p.add_argument("--save", metavar="FILE.npz", help="save the learned policy")
    p.add_argument("--plot", metavar="FILE.png", help="write figures (.png, .svg or .pdf)")
    g = p.add_argument_group("demonstrations (repeatable)")
    g.add_argument(
        "--demo", action="append", default=[], metavar="FILE", help="a demonstration file"
    )
    g.add_argument(
        "--demo-path",
        action="append",
        default=[],
        metavar="CELLS",
        help='a demonstration given inline: "50 42 34 ..." or "6,2 5,2 ..."',
    )
    p.set_defaults(run=_cmd_solve)

    p = sub.add_parser(
        "show",
        help="show a saved policy's greedy path",
        description="Load a policy saved by 'qpath solve --save' and show its greedy path.",
        epilog=SHOW_EPILOG,
        formatter_class=_formatter,
    )
    p.add_argument("policy", metavar="FILE.npz")
    p.add_argument("--map", metavar="MAP", help="check the policy against this map file")
    p.add_argument("--plot", metavar="FILE.png", help="write the map with the greedy path")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_cmd_show)

    p = sub.add_parser(
        "gen",
        help="generate a map",
        description="Generate a random, maze or rooms map and write it (stdout by default).",
        epilog=GEN_EPILOG,
        formatter_class=_formatter,
    )
    p.add_argument("kind", choices=["random", "maze", "rooms"])
    p.add_argument("--size", default="16x16", metavar="HxW", help="rows x cols (default 16x16)")
    p.add_argument("--density", type=float, help="random: obstacle probability (default 0.2)")
    p.add_argument("--corridor", type=int, help="maze: corridor width in cells (default 1)")
    p.add_argument("--room", type=int, help="rooms: room side in cells (default 8)")
    p.add_argument("--seed", type=int, help="random seed (default: fresh)")
    p.add_argument("-o", "--output", metavar="FILE", help="write here (.txt, .map, .json)")
    p.set_defaults(run=_cmd_gen)

    from .bench import add_bench_parser
    from .robot import add_robot_parser
    from .serve import add_serve_parser

    add_bench_parser(sub)
    add_robot_parser(sub)
    add_serve_parser(sub)
    return parser


# --- helpers -------------------------------------------------------------------------------


def _load(path: str) -> Grid:
    from ..maps import read_map

    return read_map(path)


def _endpoints(grid: Grid, args: argparse.Namespace) -> Grid:
    """The grid with --start/--goal applied and both present."""
    start = grid.parse_cell(args.start, what="--start") if args.start else grid.start
    goal = grid.parse_cell(args.goal, what="--goal") if args.goal else grid.goal
    if start is None:
        raise InputError("no start: the map has no S; give --start CELL")
    if goal is None:
        raise InputError("no goal: the map has no G; give --goal CELL")
    return grid.replace(start=start, goal=goal)


def _cell_json(cell: Cell) -> list[int]:
    return [int(cell[0]), int(cell[1])]


def _cell_text(cell: Cell | list[int]) -> str:
    return f"{cell[0]},{cell[1]}"


def _print_json(obj: object) -> None:
    print(json.dumps(obj))


# --- commands ------------------------------------------------------------------------------


def _cmd_plan(args: argparse.Namespace) -> int:
    from ..maps import format_ascii
    from ..plan import shortest_path

    if args.map.endswith(".scen"):
        return _plan_scenarios(args)
    grid = _endpoints(_load(args.map), args)
    result = shortest_path(grid, metric=args.metric, corner_cutting=args.corner_cutting)
    if args.json:
        _print_json(
            {
                "map": args.map,
                "path": [_cell_json(c) for c in result.path],
                "nodes": result.nodes,
                "cost": result.cost,
                "moves": len(result.path) - 1,
                "metric": args.metric,
                "corner_cutting": args.corner_cutting,
                "start": _cell_json(grid.start),
                "goal": _cell_json(grid.goal),
            }
        )
        return 0
    print(f"path (nodes): {' '.join(map(str, result.nodes))}")
    print(f"path (cells): {' '.join(_cell_text(c) for c in result.path)}")
    rule = "corner cutting allowed" if args.corner_cutting else "no corner cutting"
    print(f"cost: {result.cost:.6g} ({args.metric}, {rule}), {len(result.path) - 1} moves")
    if grid.height <= 64 and grid.width <= 120:
        print()
        print(format_ascii(grid, path_cells=result.path), end="")
    return 0


def _plan_scenarios(args: argparse.Namespace) -> int:
    """``qpath plan FILE.scen``: referee against the scenario file's optimal lengths."""
    from ..bench import matches_scen
    from ..maps import load_scenarios
    from ..plan import shortest_path

    grid, scenarios = load_scenarios(args.map)
    if args.sample is not None:
        if args.sample < 1:
            raise InputError("--sample must be at least 1")
        step = max(1, len(scenarios) // args.sample)
        scenarios = scenarios[::step][: args.sample]
    rows, bad = [], 0
    for sc in scenarios:
        g = grid.replace(start=sc.start, goal=sc.goal)
        try:
            cost = shortest_path(g, metric="octile").cost
        except NoPathError:
            cost = float("inf")
        ok = matches_scen(cost, sc.optimal)
        bad += not ok
        rows.append(
            {
                "index": sc.index,
                "bucket": sc.bucket,
                "start": _cell_json(sc.start),
                "goal": _cell_json(sc.goal),
                "scen_optimal": sc.optimal,
                "cost": cost,
                "match": ok,
            }
        )
    if args.json:
        _print_json({"scen": args.map, "scenarios": len(rows), "mismatches": bad, "rows": rows})
    else:
        print(
            f"{'index':>6} {'bucket':>6} {'start':>9} {'goal':>9} {'.scen':>12} {'referee':>12}  ok"
        )
        for r in rows:
            print(
                f"{r['index']:>6} {r['bucket']:>6} {_cell_text(r['start']):>9} "
                f"{_cell_text(r['goal']):>9} {r['scen_optimal']:>12.6f} "
                f"{r['cost']:>12.6f}  {'yes' if r['match'] else 'NO'}"
            )
        print(f"{len(rows) - bad} of {len(rows)} scenarios match the .scen optimal length")
    return 1 if bad else 0


class _Progress:
    """A one-line progress display on stderr, shown only on a terminal and after one second."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.enabled = sys.stderr.isatty()
        self.shown = False

    def __call__(self, episodes: int, env_steps: int, seconds: float) -> None:
        if self.enabled and seconds >= 1.0:
            self.shown = True
            print(
                f"\r{self.label}: {episodes} episodes, {env_steps:,} env steps, {seconds:.1f} s",
                end="",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self.shown:
            print(file=sys.stderr)


def _training_kwargs(args: argparse.Namespace) -> dict:
    names = ("exploration", "alpha", "gamma", "temperature", "epsilon", "init", "max_episodes")
    kwargs = {name: getattr(args, name) for name in names if getattr(args, name) is not None}
    if args.time_limit is not None:
        kwargs["time_limit"] = args.time_limit
    return kwargs


def _cmd_solve(args: argparse.Namespace) -> int:
    from ..learn import train
    from ..maps import format_ascii
    from ..plan import shortest_path

    grid = _endpoints(_load(args.map), args)
    demos = _read_demos(grid, args)
    optimal = shortest_path(grid, metric=args.metric, corner_cutting=args.corner_cutting)
    progress = _Progress(f"training {args.learner}")
    try:
        result = train(
            grid,
            learner=args.learner,
            metric=args.metric,
            corner_cutting=args.corner_cutting,
            seed=args.seed,
            progress=progress,
            demos=demos or None,
            **_training_kwargs(args),
        )
    finally:
        progress.close()
    is_optimal = result.reached_goal and _same_cost(result.cost, optimal.cost)
    if args.save:
        from ..learn.policy import save_policy

        save_policy(args.save, result, grid)
    if args.plot:
        _write_solve_figures(args.plot, grid, result, optimal.path)
    if args.json:
        _print_json(
            {
                "map": args.map,
                "learner": result.learner,
                "path": [_cell_json(c) for c in result.path],
                "nodes": list(result.nodes),
                "cost": result.cost,
                "optimal_cost": optimal.cost,
                "optimal": is_optimal,
                "reached_goal": result.reached_goal,
                "converged": result.converged,
                "stop_reason": result.stop_reason,
                "episodes": result.episodes,
                "env_steps": result.env_steps,
                "train_seconds": result.train_seconds,
                "metric": args.metric,
                "corner_cutting": args.corner_cutting,
                "start": _cell_json(grid.start),
                "goal": _cell_json(grid.goal),
                "settings": result.settings,
                "demos": [d.summary() for d in demos],
            }
        )
        return 0 if result.reached_goal else 1
    episodes = _plural(result.episodes, "episode")
    print(
        f"learner: {result.learner} ({result.stop_reason} after {episodes}, "
        f"{result.env_steps:,} env steps, {_duration(result.train_seconds)})"
    )
    for d in demos:
        print(f"demonstration {d.source}: {d.steps} moves, cost {d.cost(args.metric):.6g}")
    print(f"path (nodes): {' '.join(map(str, result.nodes))}")
    if result.reached_goal:
        verdict = "yes" if is_optimal else "NO"
        print(f"cost: {result.cost:.6g}, optimal cost: {optimal.cost:.6g}, optimal: {verdict}")
    else:
        print(f"the greedy path does not reach the goal (optimal cost: {optimal.cost:.6g})")
    if grid.height <= 64 and grid.width <= 120:
        print()
        print(format_ascii(grid, path_cells=result.path), end="")
    return 0 if result.reached_goal else 1


def _read_demos(grid: Grid, args: argparse.Namespace) -> list:
    """The demonstrations of --demo FILE / --demo-path CELLS, checked on the map (InputError)."""
    from ..learn import demo_from_cells, read_demo

    rule = {"corner_cutting": args.corner_cutting}
    demos = [read_demo(path, grid, **rule) for path in args.demo]
    for index, cells in enumerate(args.demo_path, start=1):
        name = "--demo-path" if len(args.demo_path) == 1 else f"--demo-path #{index}"
        demos.append(demo_from_cells(cells, grid, source=name, **rule))
    return demos


def _plural(count: int, word: str) -> str:
    return f"{count} {word}" + ("" if count == 1 else "s")


def _same_cost(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def _duration(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.2f} s"


def _write_solve_figures(target: str, grid: Grid, result, optimal_path) -> None:
    from ..plots import plot_map, plot_rewards, save_figure

    path = Path(target)
    save_figure(
        plot_map(grid, path=result.path, optimal_path=optimal_path, q_table=result.q_table), path
    )
    rewards = path.with_name(f"{path.stem}-rewards{path.suffix}")
    save_figure(plot_rewards(result.episode_returns, result.episode_seconds), rewards)
    print(f"wrote {path} and {rewards}", file=sys.stderr)


def _cmd_show(args: argparse.Namespace) -> int:
    from ..learn import greedy_path
    from ..learn.policy import load_policy
    from ..maps import format_ascii

    grid = _load(args.map) if args.map else None
    policy = load_policy(args.policy, grid=grid)
    grid = policy.grid if grid is None else grid.replace(start=policy.start, goal=policy.goal)
    walk = greedy_path(
        policy.q_table, grid, metric=policy.metric, corner_cutting=policy.corner_cutting
    )
    if args.plot:
        from ..plots import plot_map, save_figure

        save_figure(plot_map(grid, path=walk.path, q_table=policy.q_table), args.plot)
    if args.json:
        _print_json(
            {
                "policy": args.policy,
                "learner": policy.learner,
                "metric": policy.metric,
                "path": [_cell_json(c) for c in walk.path],
                "nodes": walk.nodes,
                "cost": walk.cost,
                "reached_goal": walk.reached_goal,
            }
        )
        return 0 if walk.reached_goal else 1
    print(f"policy: {args.policy} ({policy.learner}, {policy.metric})")
    print(f"path (nodes): {' '.join(map(str, walk.nodes))}")
    print(f"cost: {walk.cost:.6g}" + ("" if walk.reached_goal else " (does not reach the goal)"))
    if grid.height <= 64 and grid.width <= 120:
        print()
        print(format_ascii(grid, path_cells=walk.path), end="")
    return 0 if walk.reached_goal else 1


def _cmd_gen(args: argparse.Namespace) -> int:
    from ..maps import format_ascii, generate, parse_size, write_map

    height, width = parse_size(args.size)
    extra = {k: v for k, v in (("corridor", args.corridor), ("room", args.room)) if v is not None}
    grid = generate(args.kind, height, width, density=args.density, seed=args.seed, **extra)
    if args.output:
        write_map(grid, args.output)
        print(f"wrote {args.output} ({height}x{width} {args.kind} map)", file=sys.stderr)
    else:
        print(format_ascii(grid), end="")
    return 0


# --- entry point ---------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return _usage_error(exc)
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    run: Callable[[argparse.Namespace], int] | None = getattr(args, "run", None)
    if run is None:
        parser.print_help()
        return 2
    try:
        return run(args)
    except _UsageError as exc:  # a check of the arguments that argparse cannot make
        return _usage_error(exc)
    except InputError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except NoPathError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 1
    except QpathError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def _usage_error(exc: _UsageError) -> int:
    print(f"{exc}\nrun '{PROG} --help' for usage", file=sys.stderr)
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
