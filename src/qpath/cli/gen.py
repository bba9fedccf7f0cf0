"""``qpath gen``: write a generated map (random obstacles, a maze or rooms)."""

from __future__ import annotations

import argparse
import sys

from .common import add_command

__all__ = ["add_gen_parser", "run_gen"]

GEN_EPILOG = """\
examples:
  qpath gen random --size 32x32 --density 0.2 --seed 0 -o random.txt
  qpath gen maze --size 21x41 --seed 3
  qpath gen rooms --size 64x64 --seed 1 -o rooms.map"""


def add_gen_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``gen`` to the ``qpath`` subparsers; returns its parser."""
    p = add_command(
        subparsers,
        "gen",
        help="generate a map",
        description="Generate a random, maze or rooms map and write it (stdout by default).",
        epilog=GEN_EPILOG,
        run=run_gen,
    )
    p.add_argument("kind", choices=["random", "maze", "rooms"])
    p.add_argument("--size", default="16x16", metavar="HxW", help="rows x cols (default 16x16)")
    p.add_argument("--density", type=float, help="random: obstacle probability (default 0.2)")
    p.add_argument("--corridor", type=int, help="maze: corridor width in cells (default 1)")
    p.add_argument("--room", type=int, help="rooms: room side in cells (default 8)")
    p.add_argument("--seed", type=int, help="random seed (default: fresh)")
    p.add_argument("-o", "--output", metavar="FILE", help="write here (.txt, .map, .json)")
    return p


def run_gen(args: argparse.Namespace) -> int:
    """The handler of ``qpath gen``."""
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
