"""Demonstrations: paths shown to the learner, checked on the map, then used as told facts.

A *demonstration* is a sequence of cells from the start to the goal, each step a legal move of
the map's corner rule. It is read from a text file (one cell a line, a node number ``50`` or
``row,col`` ``6,2``; ``#`` starts a comment), from a JSON list of cells (``[50, 42]``,
``[[6, 2], [5, 2]]`` or ``["6,2", "5,2"]``) or from a string of cells (``"50 42 34"``).

Two layers, kept apart on purpose (the README's honesty rule):

* **Validation** (:func:`parse_demo`, :func:`read_demo`, :func:`demo_from_cells`) reads the
  :class:`~qpath.grid.Grid`, outside every learner and before training. Every problem is a
  :class:`DemoError` (an :class:`~qpath.errors.InputError`) naming the file, the line and the
  step: ``demo.txt:4: step 3 (6,2) -> (4,2) is not a legal move: the cells are not neighbours``.
* **Use** (:func:`seed_model`, :func:`demo_potential`, :func:`demo_advice`): the
  learner is handed only the validated ``(state, move, next_state)`` transitions of a
  :class:`Demonstration`. They are facts it is told: those moves are legal and lead there. It
  still never reads the blocked cells; a demonstrated transition is not an env query (it is not
  marked in ``queried``).

How the learners use a demonstration (seeding, potential-based shaping, look-ahead advice, the
``heuristic`` init's tie-break, ``dyna``'s known path and capped rounds) and why no demonstration
can make a learner stop on a non-optimal path is explained in ``docs/demonstrations.md``.

>>> from qpath.grid import Grid
>>> grid = Grid.empty(8, 8, start=(6, 2), goal=(0, 6))
>>> demo = parse_demo("50\\n42\\n34\\n27\\n20\\n13\\n6\\n", grid)
>>> demo.nodes, demo.cost("steps")
((50, 42, 34, 27, 20, 13, 6), 6.0)
>>> try:
...     parse_demo("6,2\\n4,2\\n", grid, path="bad.txt")
... except DemoError as error:
...     print(error)
bad.txt:2: step 1 (6,2) -> (4,2) is not a legal move: the cells are not neighbours
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numba as nb
import numpy as np

from ..errors import CellError, InputError
from ..grid import MOVE_DELTAS, MOVED, Cell, CellLike, Grid, Metric, move_costs, parse_cell
from . import model, qlearning
from .settings import SettingError
from .world import World

__all__ = [
    "DemoError",
    "Demonstration",
    "demo_advice",
    "demo_from_cells",
    "demo_potential",
    "demo_via",
    "example_demos",
    "parse_demo",
    "read_demo",
    "seed_model",
    "shortcut_cost",
]

#: Default scale of the demonstration potential for the ``zero`` / ``random`` inits.
DEFAULT_SHAPING = 0.5
#: The look-ahead advice against leaving the demonstration is this share of the scale (0.05 by
#: default: above the ``random`` init's spread of 0.01, small beside the temperature).
ADVICE_SHARE = 0.1
#: Relative raise of a demonstrated move's target in the first replay under the ``heuristic``
#: init (a tie-break); it compounds along a demonstration, so it is capped by TIE_BREAK_TOTAL /
#: steps.
TIE_BREAK = 1e-13
#: Cap of the compounded tie-break at the start, far below the certificates' tolerance
#: (:data:`~qpath.learn.model.CERT_TOL`, 1e-9).
TIE_BREAK_TOTAL = 1e-10
#: At most this many backward passes over the demonstrations per replay (each stops early once
#: no value moves by more than :data:`~qpath.learn.qlearning.REPLAY_TOL`).
MAX_REPLAY_PASSES = 200

_NUMBER_CELL = re.compile(r"^-?\d+(\s*,\s*-?\d+)?$")


class DemoError(InputError):
    """A demonstration that cannot be read or is not a legal path from the start to the goal.

    The message names where: ``file:line: reason`` (``file`` is ``--demo-path`` or similar for
    a demonstration given as a string).
    """

    def __init__(self, reason: str, *, path: str | Path | None = None, line: int | None = None):
        self.reason = reason
        self.path = None if path is None else str(path)
        self.line = line
        where = [str(p) for p in (self.path, line) if p is not None]
        super().__init__(":".join(where) + ": " + reason if where else reason)


@dataclass(frozen=True, eq=False)
class Demonstration:
    """A validated demonstration: its cells, its moves, and the map set-up it was checked for.

    Build one with :func:`parse_demo`, :func:`read_demo` or :func:`demo_from_cells`; they check
    every step against the map. ``moves[k]`` is the move (index of the move table) from
    ``cells[k]`` to ``cells[k + 1]``; ``lines[k]`` is the line of ``cells[k]`` in its source.
    """

    cells: tuple[Cell, ...]
    moves: tuple[int, ...]
    shape: tuple[int, int]
    corner_cutting: bool
    source: str | None = None
    lines: tuple[int | None, ...] = ()

    @property
    def nodes(self) -> tuple[int, ...]:
        width = self.shape[1]
        return tuple(r * width + c for r, c in self.cells)

    @property
    def start(self) -> Cell:
        return self.cells[0]

    @property
    def goal(self) -> Cell:
        return self.cells[-1]

    @property
    def steps(self) -> int:
        return len(self.moves)

    def cost(self, metric: str = "octile") -> float:
        """The summed cost of the demonstrated moves in ``metric``."""
        costs = move_costs(metric)  # type: ignore[arg-type]
        return float(sum(costs[m] for m in self.moves))

    def transitions(self) -> np.ndarray:
        """``(steps, 3)`` int64 rows ``(state, move, next_state)``: what a learner is told."""
        nodes = self.nodes
        out = np.empty((self.steps, 3), dtype=np.int64)
        for k, move in enumerate(self.moves):
            out[k] = (nodes[k], move, nodes[k + 1])
        return out

    def summary(self) -> dict:
        """A JSON-safe description (source, cells as node numbers, octile and steps cost)."""
        return {
            "source": self.source,
            "nodes": list(self.nodes),
            "steps": self.steps,
            "cost_octile": self.cost("octile"),
            "cost_steps": self.cost("steps"),
        }


# --- validation (reads the map; never inside a learner) -------------------------------------
def _text_cell(cell: Cell) -> str:
    return f"({cell[0]},{cell[1]})"


def _cell_of(raw: object, shape: tuple[int, int], source: str | None, line: int | None) -> Cell:
    """One demonstrated cell from a node number, a ``(row, col)`` pair or a ``"row,col"``."""
    try:
        if isinstance(raw, bool):
            raise TypeError
        if isinstance(raw, (int, np.integer)):
            return parse_cell(int(raw), shape)
        if isinstance(raw, (tuple, list)) and len(raw) == 2:
            if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in raw):
                raise TypeError
            return parse_cell((int(raw[0]), int(raw[1])), shape)
        if isinstance(raw, str) and _NUMBER_CELL.match(raw.strip()):
            return parse_cell(raw.strip(), shape)
        raise TypeError
    except TypeError:
        shown = raw if isinstance(raw, str) else json.dumps(raw, default=str)
        raise DemoError(
            f"{shown!r} is not a cell: give a node number like 50 or row,col like 6,2",
            path=source,
            line=line,
        ) from None
    except CellError as exc:
        raise DemoError(str(exc), path=source, line=line) from None


def _move_of(grid: Grid, here: Cell, there: Cell, corner_cutting: bool) -> tuple[int, str]:
    """``(move, "")`` if ``here -> there`` is a legal move, else ``(-1, why not)``."""
    dr, dc = there[0] - here[0], there[1] - here[1]
    if dr == 0 and dc == 0:
        return -1, "it stays in place"
    if max(abs(dr), abs(dc)) != 1:
        return -1, "the cells are not neighbours"
    move = next(m for m, (r, c) in enumerate(MOVE_DELTAS) if r == dr and c == dc)
    if grid.blocked[there]:
        return -1, f"{_text_cell(there)} is blocked"
    _, outcome = grid.move(here, move, corner_cutting=corner_cutting)
    if outcome != MOVED:
        side = (here[0], there[1]) if grid.blocked[here[0], there[1]] else (there[0], here[1])
        return -1, f"it cuts the corner of blocked {_text_cell(side)} (corner cutting is off)"
    return move, ""


def _validate(
    cells: Sequence[Cell],
    lines: Sequence[int | None],
    grid: Grid,
    start: CellLike | None,
    goal: CellLike | None,
    corner_cutting: bool,
    source: str | None,
) -> Demonstration:
    if not cells:
        raise DemoError("the demonstration has no cells", path=source)
    start = grid.start if start is None else start
    goal = grid.goal if goal is None else goal
    if start is None or goal is None:
        raise DemoError(
            f"a demonstration needs the map's {'start' if start is None else 'goal'}", path=source
        )
    start = grid.parse_cell(start, what="start")
    goal = grid.parse_cell(goal, what="goal")
    if tuple(cells[0]) != start:
        raise DemoError(
            f"the demonstration starts at {_text_cell(cells[0])}, not at the start "
            f"{_text_cell(start)}",
            path=source,
            line=lines[0],
        )
    moves = []
    for k in range(1, len(cells)):
        move, why = _move_of(grid, cells[k - 1], cells[k], corner_cutting)
        if move < 0:
            raise DemoError(
                f"step {k} {_text_cell(cells[k - 1])} -> {_text_cell(cells[k])} is not a legal "
                f"move: {why}",
                path=source,
                line=lines[k],
            )
        moves.append(move)
    if tuple(cells[-1]) != goal:
        raise DemoError(
            f"the demonstration ends at {_text_cell(cells[-1])}, not at the goal "
            f"{_text_cell(goal)}",
            path=source,
            line=lines[-1],
        )
    return Demonstration(
        cells=tuple((int(r), int(c)) for r, c in cells),
        moves=tuple(moves),
        shape=grid.shape,
        corner_cutting=bool(corner_cutting),
        source=source,
        lines=tuple(lines),
    )


def _check_grid(grid: object) -> None:
    if not isinstance(grid, Grid):
        raise InputError(f"grid must be a qpath Grid, got {type(grid).__name__}")


def demo_from_cells(
    cells: Iterable,
    grid: Grid,
    *,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    corner_cutting: bool = False,
    source: str | None = None,
) -> Demonstration:
    """Check ``cells`` (node numbers, ``(row, col)`` pairs or ``"row,col"`` strings) as a
    demonstration on ``grid`` from ``start`` to ``goal`` (default: the grid's own).

    A string is split on white space (``"50 42 34"``, ``"6,2 5,2"``). ``source`` names the
    demonstration in error messages; a bad one raises :class:`DemoError`.
    """
    _check_grid(grid)
    if isinstance(cells, str):
        cells = cells.replace(";", " ").split()
    items = list(cells)
    parsed = [_cell_of(raw, grid.shape, source, None) for raw in items]
    return _validate(parsed, [None] * len(parsed), grid, start, goal, corner_cutting, source)


def _skip(pattern: re.Pattern[str], text: str, index: int) -> int:
    """Where ``pattern`` (which matches the empty string too) stops matching from ``index``."""
    match = pattern.match(text, index)
    return index if match is None else match.end()


def _json_lines(text: str, count: int) -> list[int]:
    """The 1-based line of each element of the top-level JSON list in ``text`` (valid JSON)."""
    decoder = json.JSONDecoder()
    skip = re.compile(r"[\s,]*")
    index = _skip(skip, text, text.index("[") + 1)
    lines = []
    for _ in range(count):
        lines.append(text.count("\n", 0, index) + 1)
        _, index = decoder.raw_decode(text, index)
        index = _skip(skip, text, index)
    return lines


def _parse_items(text: str, source: str | None) -> tuple[list, list[int]]:
    """The raw cells of a demonstration text and their lines: JSON (a ``.json`` source, or a
    text starting with ``[`` or ``{``) or one cell a line."""
    body = text.lstrip("\ufeff")
    is_json = source is not None and source.lower().endswith(".json")
    if is_json or body.lstrip()[:1] in ("[", "{"):
        try:
            data = json.loads(body)
        except json.JSONDecodeError as exc:
            raise DemoError(f"not valid JSON: {exc.msg} (column {exc.colno})", path=source,
                            line=exc.lineno) from None  # fmt: skip
        if not isinstance(data, list):
            raise DemoError("a JSON demonstration must be one list of cells", path=source)
        return data, _json_lines(body, len(data))
    items, lines = [], []
    for number, line in enumerate(body.splitlines(), start=1):
        content = line.split("#", 1)[0].strip()
        if content:
            items.append(content)
            lines.append(number)
    return items, lines


def parse_demo(
    text: str,
    grid: Grid,
    *,
    path: str | Path | None = None,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    corner_cutting: bool = False,
) -> Demonstration:
    """Read a demonstration from ``text`` and check it on ``grid`` (see the module docstring).

    ``text`` is a JSON list of cells (read as JSON when ``path`` ends in ``.json`` or the text
    starts with ``[`` or ``{``), or one cell a line (``#`` comments, blank lines ignored).
    ``start`` / ``goal`` default to the grid's; ``corner_cutting`` is the map's corner rule.
    ``path`` names the source in messages. Raises :class:`DemoError` naming the line and step.
    """
    _check_grid(grid)
    if not isinstance(text, str):
        raise InputError(f"a demonstration text must be a string, got {type(text).__name__}")
    source = None if path is None else str(path)
    items, lines = _parse_items(text, source)
    cells = [
        _cell_of(raw, grid.shape, source, line) for raw, line in zip(items, lines, strict=True)
    ]
    return _validate(cells, lines, grid, start, goal, corner_cutting, source)


def read_demo(
    path: str | Path,
    grid: Grid,
    *,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    corner_cutting: bool = False,
) -> Demonstration:
    """:func:`parse_demo` on the file at ``path`` (a missing or binary file is a clear error)."""
    from ..maps import _read_text  # the project's one file reader, with its messages

    _check_grid(grid)
    text = _read_text(Path(path), what="demonstration")
    return parse_demo(text, grid, path=path, start=start, goal=goal, corner_cutting=corner_cutting)


def demo_via(
    grid: Grid,
    waypoints: Sequence[CellLike] = (),
    *,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    metric: Metric = "octile",
    corner_cutting: bool = False,
    source: str | None = None,
) -> Demonstration:
    """A demonstration from ``start`` through ``waypoints`` (in order) to ``goal``, each leg an
    optimal path of the referee (:func:`qpath.plan.shortest_path`). With no waypoints it is an
    optimal demonstration. A helper for experiments and tests: it reads the map.
    """
    from ..plan import shortest_path

    _check_grid(grid)
    start_cell, goal_cell = grid.endpoints(start, goal)
    stops = [start_cell, *(grid.parse_cell(w, what="waypoint") for w in waypoints), goal_cell]
    cells: list[Cell] = [start_cell]
    for here, there in itertools.pairwise(stops):
        leg = shortest_path(grid, here, there, metric=metric, corner_cutting=corner_cutting)
        cells.extend(leg.path[1:])
    return demo_from_cells(
        cells, grid, start=start_cell, goal=goal_cell, corner_cutting=corner_cutting, source=source
    )


def shortcut_cost(demo: Demonstration, metric: str = "octile") -> float:
    """The cost of ``demo`` with its loops cut out (where it revisits a cell it goes on from the
    last visit): what a learner that follows the best demonstrated move is actually shown."""
    costs = move_costs(metric)  # type: ignore[arg-type]
    last = {cell: k for k, cell in enumerate(demo.cells)}
    k, total = 0, 0.0
    while k < demo.steps:
        k = last[demo.cells[k]]
        if k >= demo.steps:
            break
        total += float(costs[demo.moves[k]])
        k += 1
    return total


def example_demos(
    grid: Grid,
    *,
    start: CellLike | None = None,
    goal: CellLike | None = None,
    metric: Metric = "octile",
    corner_cutting: bool = False,
    candidates: int = 16,
) -> dict[str, Demonstration]:
    """Three demonstrations used by the benchmark and the tests (they read the map):

    * ``optimal``: the referee's optimal path;
    * ``poor``: optimal legs via one free cell ``w`` (not a dead end) chosen so that the
      demonstration, loops cut out (:func:`shortcut_cost`), costs closest to 1.5 times the
      optimal cost;
    * ``misleading``: into a dead end and out again: optimal legs via the dead end (a reachable
      free cell with at most 3 legal moves: a pocket, a corridor's end, a map corner) that makes
      the demonstration, loops cut out, the longest: it leads the learner into a cul-de-sac.

    ``w`` is picked among the ``candidates`` cells whose detour ``d(s, w) + d(w, g)`` is nearest
    the aim (1.5 times the optimum; the longest).
    """
    from ..plan import cost_to_goal

    _check_grid(grid)
    start_cell, goal_cell = grid.endpoints(start, goal)
    to_start = cost_to_goal(grid, start_cell, metric=metric, corner_cutting=corner_cutting)
    to_goal = cost_to_goal(grid, goal_cell, metric=metric, corner_cutting=corner_cutting)
    detour = to_start.ravel() + to_goal.ravel()
    optimal = detour[grid.node(start_cell)]
    reachable = np.isfinite(detour)
    if not reachable[grid.node(goal_cell)]:
        from ..errors import NoPathError

        raise NoPathError(
            f"no path from {start_cell} to {goal_cell}: no demonstration can be shown"
        )
    legal = grid.transitions(corner_cutting=corner_cutting).outcome == MOVED
    dead_ends = reachable & (legal.sum(axis=1) <= 3)
    open_cells = reachable & ~dead_ends if (reachable & ~dead_ends).any() else reachable
    pool = dead_ends if dead_ends.any() else reachable

    def best(
        mask: np.ndarray,
        order_key: Callable[[np.ndarray], np.ndarray],
        score: Callable[[float], float],
    ) -> Demonstration:
        nodes = np.flatnonzero(mask)
        nodes = nodes[np.argsort(order_key(detour[nodes]), kind="stable")][:candidates]
        shown = [
            demo_via(grid, [grid.cell(int(n))], start=start_cell, goal=goal_cell, metric=metric,
                     corner_cutting=corner_cutting)
            for n in nodes
        ]  # fmt: skip
        return min(shown, key=lambda d: score(shortcut_cost(d, metric)))

    aim = 1.5 * optimal
    poor = best(open_cells, lambda x: np.abs(x - aim), lambda c: abs(c - aim))
    misleading = best(pool, lambda x: -x, lambda c: -c)
    optimal_demo = demo_via(
        grid, (), start=start_cell, goal=goal_cell, metric=metric, corner_cutting=corner_cutting
    )
    shown = {"optimal": optimal_demo, "poor": poor, "misleading": misleading}
    return {name: replace(demo, source=name) for name, demo in shown.items()}


def bind_demonstrations(
    demos: Iterable[Demonstration | Iterable[CellLike]] | None,
    grid: Grid,
    start: CellLike | None,
    goal: CellLike | None,
    corner_cutting: bool,
) -> tuple[Demonstration, ...]:
    """Check every demonstration of ``demos`` for training on ``grid`` from ``start`` to
    ``goal``: a :class:`Demonstration` is checked again for this set-up, anything else is read
    as a sequence of cells (:func:`demo_from_cells`)."""
    if demos is None:
        return ()
    if isinstance(demos, (Demonstration, str)):
        raise InputError("demos must be a list of demonstrations (wrap a single one in a list)")
    out = []
    for index, demo in enumerate(demos):
        if isinstance(demo, Demonstration):
            if demo.shape != grid.shape:
                raise DemoError(
                    f"the demonstration was read for a {demo.shape[0]}x{demo.shape[1]} map, "
                    f"this one is {grid.height}x{grid.width}",
                    path=demo.source,
                )
            lines = demo.lines or (None,) * len(demo.cells)
            out.append(_validate(demo.cells, lines, grid, start, goal, corner_cutting, demo.source))
        else:
            try:
                items = list(demo)
            except TypeError:
                raise InputError(
                    f"demos[{index}] must be a Demonstration or a sequence of cells, "
                    f"got {type(demo).__name__}"
                ) from None
            out.append(
                demo_from_cells(
                    items,
                    grid,
                    start=start,
                    goal=goal,
                    corner_cutting=corner_cutting,
                    source=f"demos[{index}]",
                )
            )
    return tuple(out)


def check_for_world(demos: Iterable[object] | None, world: World) -> tuple[Demonstration, ...]:
    """The demonstrations of ``demos`` if each was validated for ``world``'s shape, endpoints
    and corner rule (what a learner may know); legality was checked when they were built."""
    if demos is None:
        return ()
    if isinstance(demos, Demonstration):
        raise InputError("demos must be a list of demonstrations (wrap a single one in a list)")
    out = []
    for index, demo in enumerate(demos):
        if not isinstance(demo, Demonstration):
            raise InputError(
                f"demos[{index}] must be a Demonstration (train_world takes validated ones; "
                "train() also takes cells)"
            )
        name = demo.source or f"demos[{index}]"
        width = world.shape[1]
        if (
            demo.shape != tuple(world.shape)
            or demo.nodes[0] != world.start
            or demo.nodes[-1] != world.goal
            or demo.corner_cutting != bool(world.corner_cutting)
        ):
            raise DemoError(
                "the demonstration was validated for another map set-up (size, start "
                f"{_text_cell(demo.start)}, goal {_text_cell(demo.goal)}, corner rule); "
                f"this one runs from {_text_cell(divmod(world.start, width))} to "
                f"{_text_cell(divmod(world.goal, width))}",
                path=name,
            )
        out.append(demo)
    return tuple(out)


# --- use (transitions only) -----------------------------------------------------------------
def stacked_transitions(demos: Sequence[Demonstration]) -> tuple[np.ndarray, np.ndarray]:
    """All transitions, one demonstration after the other, and where each one starts
    (``bounds[i] .. bounds[i + 1]``)."""
    parts = [d.transitions() for d in demos]
    bounds = np.zeros(len(parts) + 1, dtype=np.int64)
    bounds[1:] = np.cumsum([len(p) for p in parts])
    rows = np.concatenate(parts) if parts else np.zeros((0, 3), dtype=np.int64)
    return np.ascontiguousarray(rows, dtype=np.int64), bounds


@nb.njit(cache=True)
def seed_model(transitions, width, height, learned, corner_cutting):
    """Record the demonstrated transitions in a Q learner's model (a
    :class:`~qpath.learn.model.QModel`), as if it had made them."""
    for i in range(transitions.shape[0]):
        model.observe(
            transitions[i, 0], transitions[i, 1], transitions[i, 2], MOVED, width, height,
            learned, corner_cutting,
        )  # fmt: skip


@nb.njit(cache=True)
def _demo_distance(width, height, sources, offsets, move_cost):
    """``min_k (d_free(s, sources[k]) + offsets[k])`` for every node: Dijkstra on the
    obstacle-free 8-grid from every source at once (what the map's size alone allows)."""
    n = width * height
    dist = np.full(n, np.inf)
    heap = np.empty(n, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)
    key1 = np.empty(n)
    key2 = np.zeros(n)
    meta = np.zeros(1, dtype=np.int64)
    for k in range(sources.shape[0]):
        s = sources[k]
        if offsets[k] < dist[s]:
            dist[s] = offsets[k]
            model.heap_set(heap, pos, key1, key2, meta, s, offsets[k], 0.0)
    while meta[0] > 0:
        u = heap[0]
        model.heap_remove(heap, pos, key1, key2, meta, u)
        for a in range(8):
            t = model.free_target(u, a, width, height)
            if t < 0:
                continue
            cand = dist[u] + move_cost[a]
            if cand < dist[t]:
                dist[t] = cand
                model.heap_set(heap, pos, key1, key2, meta, t, cand, 0.0)
    return dist


def demo_advice(cells: int, transitions: np.ndarray, weight: float) -> np.ndarray:
    """The look-ahead advice ``Psi(s, a)``: ``-weight`` for every move *not* demonstrated at a
    demonstrated state, 0 elsewhere (a state-action potential, Wiewiora, Cottrell & Elkan 2003).
    """
    shown = np.zeros((cells, 8), dtype=bool)
    shown[transitions[:, 0], transitions[:, 1]] = True
    advice = np.zeros((cells, 8))
    advice[np.any(shown, axis=1)[:, None] & ~shown] = -float(weight)
    return advice


def demo_potential(
    world: World, demos: Sequence[Demonstration], gamma: float, scale: float
) -> np.ndarray:
    """The shaping potential ``Phi(s) = scale * gamma ** (D(s) - 1)``, ``Phi(goal) = 0``.

    ``D(s) = min_k (d_free(s, s_k) + L_k)`` over the demonstrated cells ``s_k`` with ``L_k``
    the demonstration's remaining cost from ``s_k`` (the least over every visit and every
    demonstration): high near the demonstrations, rising along them towards the goal. Uses only
    the demonstrated cells and the map's size.
    """
    remaining: dict[int, float] = {}
    costs = np.asarray(world.move_cost, dtype=np.float64)
    for demo in demos:
        nodes = demo.nodes
        left = 0.0
        remaining[nodes[-1]] = 0.0
        for k in range(demo.steps - 1, -1, -1):
            left += float(costs[demo.moves[k]])
            remaining[nodes[k]] = min(remaining.get(nodes[k], math.inf), left)
    sources = np.array(list(remaining), dtype=np.int64)
    offsets = np.array([remaining[s] for s in remaining], dtype=np.float64)
    height, width = world.shape
    dist = _demo_distance(width, height, sources, offsets, costs)
    phi = scale * gamma ** (dist - 1.0)
    phi[world.goal] = 0.0
    return phi


# --- the Q learners' set-up with demonstrations -----------------------------------------------
def replay_boost(init: str, transitions: np.ndarray) -> float:
    """The factor on a demonstrated move's target in the replay before the first episode: ``1``
    except under the ``heuristic`` init, where it is ``1 + min(TIE_BREAK, TIE_BREAK_TOTAL /
    steps)``: among moves the table ranks equal the demonstrated one wins, the table stays an
    upper bound of ``Q*`` (raised, never lowered), and the raise compounded along the longest
    chain stays below TIE_BREAK_TOTAL."""
    if init != "heuristic" or len(transitions) == 0:
        return 1.0
    return 1.0 + min(TIE_BREAK, TIE_BREAK_TOTAL / len(transitions))


def prepare_q_learner(world: World, demos: Sequence[Demonstration], replays: qlearning.Replays,
                      q: np.ndarray, wstamp: np.ndarray, learned: model.QModel, settings: dict,
                      task: qlearning.QTask, cert: int,
                      scratch: qlearning.QScratch) -> tuple[dict, bool]:  # fmt: skip
    """Seed (and, for ``zero`` / ``random``, shape) a Q learner with ``demos``, in place;
    ``replays`` holds their transitions as :func:`stacked_transitions` gives them.

    Returns ``(stats, certified)``: ``certified`` is the learner's own stop certificate
    (:func:`qpath.learn.qlearning.certified`), checked on the seeded table and model before the
    first episode.
    """
    height, width = world.shape
    transitions = replays.transitions
    seed_model(transitions, width, height, learned, bool(world.corner_cutting))
    shaping = settings["demo_shaping"]
    if shaping:  # shaping in its initialisation form (Wiewiora 2003): the table stays unshaped
        q += demo_potential(world, demos, settings["gamma"], shaping)[:, None]
        q += demo_advice(world.cells, transitions, ADVICE_SHARE * shaping)
    passes = qlearning.replay_transitions(
        q, wstamp, replays, task.goal,
        task.disc, task.goal_reward, settings["alpha"], replay_boost(settings["init"], transitions),
    )  # fmt: skip
    certified = bool(qlearning.certified(q, task, learned, cert, scratch.seen, scratch.stamp))
    stats = {"demo_transitions": len(transitions), "demo_replay_passes": int(passes)}
    return stats, certified


def resolve_demo_settings(
    kind: str, settings: dict, demos: tuple[Demonstration, ...], shaping: object
) -> None:
    """Add ``demos`` (how many) and ``demo_shaping`` (the potential's scale) to ``settings``."""
    if shaping is not None:
        if isinstance(shaping, bool) or not isinstance(shaping, (int, float, np.number)):
            raise SettingError(
                "demo_shaping", f"demo_shaping must be a number in [0, 1], got {shaping!r}"
            )
        shaping = float(shaping)
        if not 0.0 <= shaping <= 1.0:
            raise SettingError("demo_shaping", f"demo_shaping must be in [0, 1], got {shaping!r}")
        if not demos:
            raise SettingError(
                "demo_shaping", "demo_shaping applies only with demonstrations (demos=[...])"
            )
        if shaping > 0 and kind == "dyna":
            raise SettingError(
                "demo_shaping",
                "demo_shaping does not apply to learner 'dyna' (it plans with undiscounted "
                "costs on its learned model; no reward to shape)",
            )
        if shaping > 0 and settings.get("init") == "heuristic":
            raise SettingError(
                "demo_shaping",
                "demo_shaping does not apply to init='heuristic': its table must stay an upper "
                "bound of Q* for the stop rule, and a demonstration only gives lower bounds",
            )
    elif demos and kind == "q" and settings.get("init") != "heuristic":
        shaping = DEFAULT_SHAPING
    settings["demos"] = len(demos)
    settings["demo_shaping"] = (shaping or 0.0) if demos and kind == "q" else None
