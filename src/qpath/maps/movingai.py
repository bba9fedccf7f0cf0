"""The Moving AI ``.map`` format: header ``type octile``, ``height H``, ``width W``, ``map``, rows.

Terrain ``.`` ``G`` ``S`` is passable (``S``, swamp, counts as free), ``@`` ``O`` ``T`` ``W`` is
blocked (``W``, water, counts as blocked). A ``.map`` file carries no start or goal.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import MapFormatError
from ..grid import MAX_SIDE, Grid, _check_rows, _codes, _lines
from ._text import PathLike, _fields, _map_codes, _parse_int, _rows_text

__all__ = ["format_movingai", "parse_movingai"]

_MOVINGAI_LEGEND = ".GS@OTW"
_MOVINGAI_BLOCKED = "@OTW"
_MOVINGAI_KEYS = ("type", "height", "width")
_MOVINGAI_HEADER = re.compile(r"\s*type\s", re.IGNORECASE)


def parse_movingai(text: str, *, path: PathLike | None = None) -> Grid:
    """Read a Moving AI ``.map`` (header ``type octile``, ``height``, ``width``, ``map``; rows).

    Terrain: ``.`` and ``G`` are free; ``S`` (swamp) is treated as free; ``@`` and ``O`` (out of
    bounds), ``T`` (trees) and ``W`` (water) are blocked: water can be entered only from water
    in Moving AI, and a single-terrain grid has no such rule, so water counts as blocked.
    Header keys come in any order and any case before ``map``. The map has no start or goal.

    >>> parse_movingai("type octile\\nheight 2\\nwidth 3\\nmap\\n.T.\\nSW@\\n")
    Grid(2x3, blocked=3, start=None, goal=None)
    """
    lines = _lines(text)
    height, width, first = _movingai_header(lines, path)
    rows = [line.rstrip() for line in lines[first:]]
    while rows and not rows[-1]:
        rows.pop()
    if len(rows) != height:
        line = first + min(len(rows), height) + 1
        reason = f"{len(rows)} map rows, expected height {height}"
        raise MapFormatError(reason, path=path, line=line)
    linenos = range(first + 1, first + 1 + height)
    chars = _check_rows(rows, linenos, _MOVINGAI_LEGEND, width, "the declared width", path)
    return Grid(np.isin(chars, _codes(_MOVINGAI_BLOCKED)))


def _movingai_header(lines: Sequence[str], path: PathLike | None) -> tuple[int, int, int]:
    """Read the header: ``(height, width, index of the first map row)``."""
    values: dict[str, int | str] = {}
    seen_on: dict[str, int] = {}
    for index, line in enumerate(lines):
        number = index + 1
        fields = _fields(line)
        if not fields:
            continue
        key = fields[0][0].lower()
        if key == "map" and len(fields) == 1:
            missing = [name for name in _MOVINGAI_KEYS if name not in values]
            if missing:
                raise MapFormatError(
                    f"missing header line {missing[0]!r} before 'map'", path=path, line=number
                )
            return int(values["height"]), int(values["width"]), index + 1
        if key not in _MOVINGAI_KEYS or len(fields) != 2:
            raise MapFormatError(
                f"bad header line {line.strip()[:40]!r}: expected 'type octile', "
                "'height H', 'width W' or 'map'",
                path=path,
                line=number,
                column=1,
            )
        if key in values:
            raise MapFormatError(
                f"duplicate header {key!r} (first on line {seen_on[key]})", path=path, line=number
            )
        text, column = fields[1]
        values[key] = _header_value(key, text, path=path, line=number, column=column)
        seen_on[key] = number
    raise MapFormatError("header without a 'map' line", path=path, line=len(lines) or None)


def _header_value(key: str, text: str, **where: Any) -> int | str:
    """A checked header value: the type, or a side within 1..MAX_SIDE."""
    if key == "type":
        if text.lower() != "octile":
            raise MapFormatError(f"unknown map type {text!r} (only 'octile')", **where)
        return text
    value = _parse_int(text)
    if value is None:
        raise MapFormatError(f"{key} {text!r} is not an integer", **where)
    if not 1 <= value <= MAX_SIDE:
        raise MapFormatError(f"{key} {value} is outside 1..{MAX_SIDE}", **where)
    return value


def format_movingai(grid: Grid) -> str:
    """The Moving AI ``.map`` form of ``grid`` (``.`` free, ``@`` blocked; no start or goal).

    >>> print(format_movingai(Grid.from_rows(["S#", ".G"])), end="")
    type octile
    height 2
    width 2
    map
    .@
    ..
    """
    header = f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n"
    return header + _rows_text(_map_codes(grid, ".", "@"))
