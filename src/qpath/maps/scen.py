"""Moving AI ``.scen`` scenario files: start, goal and optimal octile length, checked on the map.

``version 1`` (or ``1.0``), then ``bucket map width height start_x start_y goal_x goal_y
optimal`` per line, x being the column and y the row; ``optimal`` is the octile length without
corner cutting.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import MapFormatError
from ..grid import MAX_SIDE, Cell, Grid, _lines
from ._text import PathLike, _fields, _parse_int, _read_text
from .files import read_map

__all__ = ["Scenario", "load_scenarios", "read_scen", "resolve_scen_map"]

_SCEN_FIELDS = (
    "bucket",
    "map",
    "width",
    "height",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "optimal",
)


@dataclass(frozen=True)
class Scenario:
    """One Moving AI scenario: a start, a goal and the optimal octile length between them.

    ``start`` and ``goal`` are ``(row, col)``; the file gives them as x = column, y = row.
    ``index`` is the 0-based order of the scenario in its file, ``map_name`` is as written there.
    """

    index: int
    bucket: int
    map_name: str
    width: int
    height: int
    start: Cell
    goal: Cell
    optimal: float


def read_scen(path: PathLike) -> list[Scenario]:
    """Read a Moving AI ``.scen`` file (``version 1`` or ``1.0``; tab- or space-separated)."""
    return [scenario for _, scenario in _read_scen_lines(path)]


def _read_scen_lines(path: PathLike) -> list[tuple[int, Scenario]]:
    """The scenarios of a file with their 1-based line numbers."""
    lines = _lines(_read_text(Path(path), what="scenario file"))
    first = _scen_header(lines, path)
    numbered: list[tuple[int, Scenario]] = []
    for index in range(first, len(lines)):
        if lines[index].strip():
            scenario = _scen_line(lines[index], len(numbered), path=path, line=index + 1)
            numbered.append((index + 1, scenario))
    return numbered


def _scen_header(lines: Sequence[str], path: PathLike) -> int:
    """Check the ``version`` line; return the index of the line after it."""
    for index, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0].lower() != "version" or len(words) != 2:
            raise MapFormatError(
                f"expected the header 'version 1', got {line.strip()[:40]!r}",
                path=path,
                line=index + 1,
            )
        if words[1] not in ("1", "1.0"):
            raise MapFormatError(
                f"unsupported scenario version {words[1]!r} (only 1 and 1.0)",
                path=path,
                line=index + 1,
            )
        return index + 1
    raise MapFormatError("no 'version 1' header", path=path)


def _scen_line(text: str, index: int, *, path: PathLike, line: int) -> Scenario:
    """One scenario line; errors name the line, the field and its column."""
    fields = _fields(text)
    if len(fields) != len(_SCEN_FIELDS):
        raise MapFormatError(
            f"expected {len(_SCEN_FIELDS)} fields ({' '.join(_SCEN_FIELDS)}), got {len(fields)}",
            path=path,
            line=line,
        )
    values: dict[str, int | float] = {}
    columns: dict[str, int] = {}
    for name, (value, column) in zip(_SCEN_FIELDS, fields, strict=True):
        columns[name] = column
        if name != "map":
            values[name] = _scen_number(name, value, path=path, line=line, column=column)
    width, height = values["width"], values["height"]
    bounds = {
        "width": (1, MAX_SIDE),
        "height": (1, MAX_SIDE),
        "start_x": (0, width - 1),
        "start_y": (0, height - 1),
        "goal_x": (0, width - 1),
        "goal_y": (0, height - 1),
    }
    for name, (low, high) in bounds.items():
        if not low <= values[name] <= high:
            raise MapFormatError(
                f"{name} {values[name]} is outside {low}..{high}",
                path=path,
                line=line,
                column=columns[name],
            )
    return Scenario(
        index=index,
        bucket=int(values["bucket"]),
        map_name=fields[1][0],
        width=int(values["width"]),
        height=int(values["height"]),
        start=(int(values["start_y"]), int(values["start_x"])),
        goal=(int(values["goal_y"]), int(values["goal_x"])),
        optimal=float(values["optimal"]),
    )


def _scen_number(name: str, text: str, **where: Any) -> int | float:
    """A non-negative number field: ``optimal`` is a float, the others integers."""
    if name == "optimal":
        try:
            value: int | float | None = float(text)
        except ValueError:
            value = None
        kind = "number"
    else:
        value = _parse_int(text)
        kind = "integer"
    if value is None or not math.isfinite(value) or value < 0:
        raise MapFormatError(f"{name} {text!r} is not a non-negative {kind}", **where)
    return value


def resolve_scen_map(scen_path: PathLike, map_name: str) -> Path:
    """Find the map a scenario names, next to the ``.scen`` file.

    Tries ``map_name`` relative to the scenario's folder, then its bare file name there
    (``maps/dao/arena.map`` -> ``arena.map``).
    """
    folder = Path(scen_path).parent
    bare = re.split(r"[\\/]", map_name)[-1]
    candidates = list(dict.fromkeys([folder / map_name, folder / bare]))
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    looked = ", ".join(str(candidate) for candidate in candidates)
    raise MapFormatError(f"map {map_name!r} not found (looked for {looked})", path=scen_path)


def load_scenarios(scen_path: PathLike) -> tuple[Grid, list[Scenario]]:
    """Read a ``.scen`` file and its map; check every scenario against the map.

    All scenarios must name one map, declare its size (maps are not scaled) and have free
    start and goal cells; otherwise a :class:`MapFormatError` names the line.
    """
    numbered = _read_scen_lines(scen_path)
    if not numbered:
        raise MapFormatError("no scenarios in file", path=scen_path)
    map_name = numbered[0][1].map_name
    for line, scenario in numbered:
        if scenario.map_name != map_name:
            raise MapFormatError(
                f"map {scenario.map_name!r} differs from {map_name!r} of the first scenario; "
                "one map per file",
                path=scen_path,
                line=line,
            )
    map_path = resolve_scen_map(scen_path, map_name)
    grid = read_map(map_path)
    for line, scenario in numbered:
        _check_scenario(grid, scenario, map_path, path=scen_path, line=line)
    return grid, [scenario for _, scenario in numbered]


def _check_scenario(grid: Grid, scenario: Scenario, map_path: Path, **where: Any) -> None:
    if (scenario.width, scenario.height) != (grid.width, grid.height):
        raise MapFormatError(
            f"scenario declares a {scenario.width}x{scenario.height} map (width x height) but "
            f"{map_path.name} is {grid.width}x{grid.height}; maps are not scaled",
            **where,
        )
    for name in ("start", "goal"):
        cell = getattr(scenario, name)
        if grid.blocked[cell]:
            raise MapFormatError(f"{name} {cell} is a blocked cell of {map_path.name}", **where)
