"""Map generators: random obstacles, perfect mazes and rooms with doors; map sizes ``HxW``.

:func:`generate` picks one by name (:data:`MAP_KINDS`); :func:`parse_size` reads ``--size``.
Every side is checked against :data:`~qpath.grid.MAX_SIDE`.
"""

from __future__ import annotations

import inspect
import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InputError
from ..grid import MAX_SIDE, Cell, CellLike, Grid, parse_cell
from ._text import _parse_int

__all__ = ["MAP_KINDS", "generate", "maze_map", "parse_size", "random_map", "rooms_map"]

Seed = int | np.random.Generator | None
_Spans = tuple[np.ndarray, np.ndarray]  # starts and lengths of lattice cells along one axis

_SIZE = re.compile(r"\s*([0-9]+)\s*(?:[xX×]\s*([0-9]+)\s*)?")
_RANDOM_TRIES = 100


def random_map(
    height: int,
    width: int,
    *,
    density: float = 0.2,
    seed: Seed = None,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    ensure_path: bool = True,
) -> Grid:
    """A map whose cells are blocked with probability ``density`` (start and goal kept free).

    Start and goal default to the top-left and bottom-right corners. With ``ensure_path`` the
    map is drawn again (up to 100 times, then :class:`InputError`) until the goal can be reached
    from the start by 8-connected moves without corner cutting.

    >>> random_map(6, 8, density=0.3, seed=1) == random_map(6, 8, density=0.3, seed=1)
    True
    """
    shape = (_check_side(height, "height"), _check_side(width, "width"))
    density = _check_fraction(density, "density", upper_open=True)
    start = parse_cell((0, 0) if start is None else start, shape, what="start")
    goal = parse_cell((shape[0] - 1, shape[1] - 1) if goal is None else goal, shape, what="goal")
    rng = np.random.default_rng(seed)
    for _ in range(_RANDOM_TRIES):
        blocked = rng.random(shape) < density
        blocked[start] = blocked[goal] = False
        if not ensure_path or _connected(blocked, start, goal):
            return Grid(blocked, start=start, goal=goal)
    raise InputError(
        f"no {shape[0]}x{shape[1]} map at density {density} with a path from start to goal "
        f"in {_RANDOM_TRIES} tries; lower the density"
    )


def _connected(blocked: np.ndarray, a: Cell, b: Cell) -> bool:
    """Whether ``b`` can be reached from ``a`` by 8-connected moves without corner cutting.

    Without corner cutting a diagonal move needs both orthogonal cells it passes free, so the
    cells reachable are exactly the 4-connected free component, which ``ndimage.label`` finds.
    """
    from scipy import ndimage  # imported here: reading maps should not pay for scipy

    labels, _ = ndimage.label(~blocked)
    return bool(labels[a] != 0 and labels[a] == labels[b])


def maze_map(height: int, width: int, *, corridor: int = 1, seed: Seed = None) -> Grid:
    """A perfect maze: corridors ``corridor`` cells wide between walls 1 cell thick.

    Every two corridor cells of the lattice are joined by exactly one route (a random spanning
    tree by depth-first search). Rows and columns that do not fit the lattice stay blocked.
    Start is the top-left free cell, goal the bottom-right one.

    >>> from qpath.maps import format_ascii
    >>> print(format_ascii(maze_map(5, 5, seed=0)), end="")
    S#...
    .#.#.
    ...#.
    ####.
    ....G
    """
    height, width = _check_side(height, "height"), _check_side(width, "width")
    corridor = _check_count(corridor, "corridor", 1, min(height, width))
    rows, cols = (
        _spans(height, corridor, stretch_last=False),
        _spans(width, corridor, stretch_last=False),
    )
    if len(rows[0]) * len(cols[0]) < 2:
        raise InputError(f"a {height}x{width} map is too small for a maze with corridor {corridor}")
    rng = np.random.default_rng(seed)
    blocked = _lattice_walls(height, width, rows, cols)
    _open_walls(blocked, _spanning_tree(len(rows[0]), len(cols[0]), rng), rows, cols, None, rng)
    goal = (int(rows[0][-1] + rows[1][-1] - 1), int(cols[0][-1] + cols[1][-1] - 1))
    return Grid(blocked, start=(0, 0), goal=goal)


def rooms_map(
    height: int,
    width: int,
    *,
    room: int = 8,
    seed: Seed = None,
    door_width: int = 1,
    extra_doors: float = 0.25,
) -> Grid:
    """Rooms of ``room`` x ``room`` cells with 1-cell walls and doors ``door_width`` wide.

    The doors of a random spanning tree connect every room; each other pair of neighbouring
    rooms gets a door with probability ``extra_doors``. The last row and column of rooms take up
    the remaining space. Start is the top-left cell, goal the bottom-right one.
    """
    height, width = _check_side(height, "height"), _check_side(width, "width")
    room = _check_count(room, "room", 1, MAX_SIDE)
    door_width = _check_count(door_width, "door_width", 1, MAX_SIDE)
    extra_doors = _check_fraction(extra_doors, "extra_doors", upper_open=False)
    rows, cols = _spans(height, room, stretch_last=True), _spans(width, room, stretch_last=True)
    rng = np.random.default_rng(seed)
    blocked = _lattice_walls(height, width, rows, cols)
    n_rows, n_cols = len(rows[0]), len(cols[0])
    tree = _spanning_tree(n_rows, n_cols, rng)
    others = _non_tree_edges(n_rows, n_cols, tree)
    doors = np.concatenate([tree, others[rng.random(len(others)) < extra_doors]])
    _open_walls(blocked, doors, rows, cols, door_width, rng)
    return Grid(blocked, start=(0, 0), goal=(height - 1, width - 1))


def _spans(size: int, cell: int, *, stretch_last: bool) -> _Spans:
    """Starts and lengths of lattice cells ``cell`` long with 1-cell walls along one axis."""
    count = max(1, (size + 1) // (cell + 1))
    starts = np.arange(count, dtype=np.int64) * (cell + 1)
    lengths = np.full(count, min(cell, size), dtype=np.int64)
    if stretch_last:
        lengths[-1] = size - starts[-1]
    return starts, lengths


def _lattice_walls(height: int, width: int, rows: _Spans, cols: _Spans) -> np.ndarray:
    """All blocked except the interiors of the lattice cells."""
    return ~np.outer(_inside(height, *rows), _inside(width, *cols))


def _inside(size: int, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    position = np.arange(size)
    owner = np.searchsorted(starts, position, side="right") - 1
    return position < starts[owner] + lengths[owner]


def _spanning_tree(n_rows: int, n_cols: int, rng: np.random.Generator) -> np.ndarray:
    """Edges ``(k, 2)`` of a random spanning tree of the lattice (randomized depth-first search)."""
    total = n_rows * n_cols
    draws = rng.random(total).tolist()
    visited = bytearray(total)
    visited[0] = 1
    stack = [0]
    edges: list[tuple[int, int]] = []
    while stack:
        node = stack[-1]
        row, col = divmod(node, n_cols)
        options = [
            nxt
            for nxt, ok in (
                (node - n_cols, row > 0),
                (node + 1, col < n_cols - 1),
                (node + n_cols, row < n_rows - 1),
                (node - 1, col > 0),
            )
            if ok and not visited[nxt]
        ]
        if not options:
            stack.pop()
            continue
        nxt = options[int(draws[len(edges)] * len(options))]
        visited[nxt] = 1
        edges.append((node, nxt))
        stack.append(nxt)
    return np.array(edges, dtype=np.int64).reshape(-1, 2)


def _non_tree_edges(n_rows: int, n_cols: int, tree: np.ndarray) -> np.ndarray:
    """The lattice's neighbour pairs ``(low, high)`` that are not edges of ``tree``."""
    nodes = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    pairs = np.concatenate(
        [
            np.stack([nodes[:, :-1].ravel(), nodes[:, 1:].ravel()], axis=1),
            np.stack([nodes[:-1, :].ravel(), nodes[1:, :].ravel()], axis=1),
        ]
    )
    keys = pairs[:, 0] * (n_rows * n_cols) + pairs[:, 1]
    tree_keys = tree.min(axis=1) * (n_rows * n_cols) + tree.max(axis=1)
    return pairs[~np.isin(keys, tree_keys)]


def _open_walls(
    blocked: np.ndarray,
    edges: np.ndarray,
    rows: _Spans,
    cols: _Spans,
    door: int | None,
    rng: np.random.Generator,
) -> None:
    """Open a door in the wall between the two lattice cells of each edge, in place.

    ``door`` is the door width (clipped to the side), ``None`` for the whole side; the door's
    place along the side is random.
    """
    if len(edges) == 0:
        return
    n_cols = len(cols[0])
    low, high = edges.min(axis=1), edges.max(axis=1)
    row, col = np.divmod(low, n_cols)
    side_by_side = high // n_cols == row  # same lattice row: the wall is a column
    along_start = np.where(side_by_side, rows[0][row], cols[0][col])
    along_length = np.where(side_by_side, rows[1][row], cols[1][col])
    wall = np.where(side_by_side, cols[0][col] + cols[1][col], rows[0][row] + rows[1][row])
    size = along_length if door is None else np.minimum(door, along_length)
    offset = along_start + (rng.random(len(edges)) * (along_length - size + 1)).astype(np.int64)
    step = np.arange(int(size.max()))
    mask = step[None, :] < size[:, None]
    along = (offset[:, None] + step[None, :])[mask]
    across = np.broadcast_to(wall[:, None], mask.shape)[mask]
    flat = np.broadcast_to(side_by_side[:, None], mask.shape)[mask]
    blocked[np.where(flat, along, across), np.where(flat, across, along)] = False


def _check_side(value: object, name: str) -> int:
    return _check_count(value, name, 2, MAX_SIDE)


def _check_count(value: object, name: str, low: int, high: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or not low <= value <= high
    ):
        raise InputError(f"{name} must be an integer in {low}..{high}, got {value!r}")
    return int(value)


def _check_fraction(value: Any, name: str, *, upper_open: bool) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (0 <= number < 1 if upper_open else 0 <= number <= 1):
        interval = "[0, 1)" if upper_open else "[0, 1]"
        raise InputError(f"{name} must be in {interval}, got {value!r}")
    return number


_GENERATORS: dict[str, Callable[..., Grid]] = {
    "random": random_map,
    "maze": maze_map,
    "rooms": rooms_map,
}
#: The map kinds :func:`generate` knows.
MAP_KINDS = tuple(_GENERATORS)


def generate(
    kind: str,
    height: int,
    width: int,
    *,
    density: float | None = None,
    seed: Seed = None,
    **options: Any,
) -> Grid:
    """Generate a map of ``kind`` ``'random'``, ``'maze'`` or ``'rooms'``.

    ``density`` is for random maps only; other ``options`` go to :func:`random_map`,
    :func:`maze_map` or :func:`rooms_map`.

    >>> generate("maze", 9, 9, seed=3).shape
    (9, 9)
    """
    build = _GENERATORS.get(kind)
    if build is None:
        raise InputError(f"unknown map kind {kind!r}; choose one of {', '.join(MAP_KINDS)}")
    if density is not None:
        if kind != "random":
            raise InputError(f"density is for random maps, not {kind!r} maps")
        options["density"] = density
    known = set(inspect.signature(build).parameters) - {"height", "width", "seed"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise InputError(
            f"unknown option {unknown[0]!r} for {kind} maps; known: {', '.join(sorted(known))}"
        )
    return build(height, width, seed=seed, **options)


def parse_size(text: str | int) -> tuple[int, int]:
    """Read a map size ``HxW`` (or one number for a square); sides in 2..MAX_SIDE.

    >>> parse_size("8x10"), parse_size("12")
    ((8, 10), (12, 12))
    """
    match = _SIZE.fullmatch(str(text))
    if match is None:
        raise InputError(f"size {text!r} is not HxW (like 8x10) or one number")
    sides = [_parse_int(side) for side in (match.group(1), match.group(2) or match.group(1))]
    if not all(side is not None and 2 <= side <= MAX_SIDE for side in sides):
        raise InputError(f"size {text!r}: each side must be in 2..{MAX_SIDE}")
    return sides[0], sides[1]  # type: ignore[return-value]
