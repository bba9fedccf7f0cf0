"""Map files (ASCII, Moving AI ``.map``/``.scen``, JSON) and map generators (random, maze, rooms).

File formats (DESIGN.md):

- **ASCII**: one row a line; ``.`` free, ``#`` or ``@`` blocked, ``S`` start, ``G`` goal; blank
  lines and lines starting with ``;`` are ignored; LF, CRLF or CR line ends.
- **Moving AI** ``.map``: header ``type octile``, ``height H``, ``width W``, ``map``, then H rows
  of W characters. It carries no start or goal.
- **JSON**: ``{"format": "qpath-map", "version": 1, "height": H, "width": W, "rows": [...],
  "start": [r, c] | null, "goal": [r, c] | null}`` with rows in the ASCII legend minus S and G.
- **Moving AI** ``.scen``: ``version 1`` then ``bucket map width height start_x start_y goal_x
  goal_y optimal``; x is the column and y the row.

Every problem with a file is a :class:`~qpath.errors.MapFormatError` naming the file and, where
known, the 1-based line and column.

>>> grid = parse_ascii("S.#\\n..G\\n")
>>> grid.shape, grid.start, grid.goal
((2, 3), (0, 0), (1, 2))
>>> print(format_ascii(grid, [(1, 1)]), end="")
S.#
.*G
>>> parse_ascii("..\\n.x\\n", path="m.txt")
Traceback (most recent call last):
...
qpath.errors.MapFormatError: m.txt:2:2: unknown character 'x' (expected one of . # @ S G)
"""

from __future__ import annotations

import inspect
import json
import math
import os
import re
import stat
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._atomic import atomic_write_text
from ..errors import CellError, InputError, MapFormatError
from ..grid import Cell, Grid, parse_cell

__all__ = [
    "MAP_KINDS",
    "MAX_FILE_BYTES",
    "MAX_SIDE",
    "Scenario",
    "format_ascii",
    "format_json",
    "format_movingai",
    "generate",
    "load_scenarios",
    "maze_map",
    "parse_ascii",
    "parse_json",
    "parse_movingai",
    "parse_size",
    "random_map",
    "read_ascii",
    "read_map",
    "read_scen",
    "resolve_scen_map",
    "rooms_map",
    "write_map",
]

PathLike = str | os.PathLike[str]
Seed = int | np.random.Generator | None
_Spans = tuple[np.ndarray, np.ndarray]  # starts and lengths of lattice cells along one axis

#: Largest map side accepted from any file, generator or ``--size``.
MAX_SIDE = 4096
#: Largest map or scenario file read (64 MiB).
MAX_FILE_BYTES = 64 * 1024 * 1024

_ASCII_LEGEND = ".#@SG"
_ASCII_BLOCKED = "#@"
_JSON_LEGEND = ".#@"
_MOVINGAI_LEGEND = ".GS@OTW"
_MOVINGAI_BLOCKED = "@OTW"
_MOVINGAI_KEYS = ("type", "height", "width")
_MOVINGAI_HEADER = re.compile(r"\s*type\s", re.IGNORECASE)
_JSON_FORMAT = "qpath-map"
_INT = re.compile(r"[+-]?[0-9]+")
_SIZE = re.compile(r"\s*([0-9]+)\s*(?:[xX×]\s*([0-9]+)\s*)?")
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
_RANDOM_TRIES = 100


# --- shared text helpers --------------------------------------------------------------------
def _lines(text: str) -> list[str]:
    """Split on LF, CRLF or CR; a final line end adds no empty line."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if lines[-1] == "":
        lines.pop()
    return lines


def _fields(line: str) -> list[tuple[str, int]]:
    """Whitespace-separated fields of ``line`` with their 1-based columns."""
    return [(m.group(), m.start() + 1) for m in re.finditer(r"\S+", line)]


def _parse_int(text: str) -> int | None:
    """``text`` as an integer (ASCII digits only), or ``None``."""
    if _INT.fullmatch(text) is None:
        return None
    try:
        return int(text)
    except ValueError:  # more digits than Python converts
        return None


def _codes(chars: str) -> np.ndarray:
    return np.frombuffer(chars.encode("ascii"), dtype=np.uint8)


def _row_problem(
    rows: Sequence[str], legend: str, width: int, expected: str = ""
) -> tuple[int, int, str] | None:
    """First bad row as ``(row index, 0-based column, reason)``, or ``None`` if all are good.

    ``expected`` is added to the ragged-row reason to say where the width comes from.
    """
    allowed = set(legend)
    for index, row in enumerate(rows):
        unknown = set(row) - allowed
        if unknown:
            column = next(i for i, char in enumerate(row) if char in unknown)
            return (
                index,
                column,
                f"unknown character {row[column]!r} (expected one of {' '.join(legend)})",
            )
        if len(row) != width:
            reason = f"ragged row: {len(row)} cells, expected {width}{expected}"
            return index, min(len(row), width), reason
    return None


def _char_array(rows: Sequence[str], width: int) -> np.ndarray:
    """Checked rows as a ``uint8`` array of character codes."""
    return np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(len(rows), width)


def _rows_text(codes: np.ndarray) -> str:
    """Rows of character codes as text, one row a line."""
    newline = np.full((codes.shape[0], 1), ord("\n"), dtype=np.uint8)
    return np.hstack([codes.astype(np.uint8), newline]).tobytes().decode("ascii")


def _map_codes(grid: Grid, free: str, blocked: str) -> np.ndarray:
    return np.where(grid.blocked, ord(blocked), ord(free)).astype(np.uint8)


def _check_rows(
    rows: Sequence[str],
    linenos: Sequence[int],
    legend: str,
    width: int,
    expected: str,
    path: PathLike | None,
) -> np.ndarray:
    """Rows from a text file as character codes; errors name the line and column."""
    problem = _row_problem(rows, legend, width, f" ({expected})")
    if problem is not None:
        index, column, reason = problem
        raise MapFormatError(reason, path=path, line=linenos[index], column=column + 1)
    return _char_array(rows, width)


# --- ASCII ------------------------------------------------------------------------------------
def parse_ascii(text: str, *, path: PathLike | None = None) -> Grid:
    """Read an ASCII map (``.`` free, ``#``/``@`` blocked, ``S`` start, ``G`` goal).

    Blank lines and lines starting with ``;`` are skipped, trailing whitespace is ignored.

    >>> parse_ascii("; a comment\\r\\nS.\\r\\n#G\\r\\n")
    Grid(2x2, blocked=1, start=(0, 0), goal=(1, 1))
    """
    rows: list[str] = []
    linenos: list[int] = []
    for number, line in enumerate(_lines(text), start=1):
        line = line.rstrip()
        if line and not line.lstrip().startswith(";"):
            rows.append(line)
            linenos.append(number)
    if not rows:
        raise MapFormatError("empty map: no rows", path=path)
    if len(rows) > MAX_SIDE:
        raise MapFormatError(f"more than {MAX_SIDE} rows", path=path, line=linenos[MAX_SIDE])
    width = len(rows[0])
    if width > MAX_SIDE:
        raise MapFormatError(
            f"row of {width} cells is over the limit of {MAX_SIDE}", path=path, line=linenos[0]
        )
    chars = _check_rows(rows, linenos, _ASCII_LEGEND, width, f"as on line {linenos[0]}", path)
    start = _marker(chars, "S", "start", linenos, path)
    goal = _marker(chars, "G", "goal", linenos, path)
    return Grid(np.isin(chars, _codes(_ASCII_BLOCKED)), start=start, goal=goal)


def _marker(
    chars: np.ndarray, letter: str, what: str, linenos: Sequence[int], path: PathLike | None
) -> Cell | None:
    """The one cell marked ``letter``, ``None`` if there is none; two are an error."""
    found = np.argwhere(chars == ord(letter))
    if len(found) > 1:
        (row0, col0), (row, col) = found[0], found[1]
        raise MapFormatError(
            f"second {what} {letter!r} (the first is at line {linenos[row0]}, column {col0 + 1})",
            path=path,
            line=linenos[row],
            column=int(col) + 1,
        )
    return (int(found[0][0]), int(found[0][1])) if len(found) else None


def format_ascii(grid: Grid, path_cells: Iterable[Cell] | None = None) -> str:
    """The ASCII form of ``grid`` (``#`` blocked), optionally with ``*`` on ``path_cells``.

    ``S`` and ``G`` stay visible on a drawn path. A drawn path is for showing: ``*`` is not part
    of the file legend. If start and goal are the same cell only ``G`` shows.

    >>> print(format_ascii(Grid.from_rows(["S.#", "..G"]), [(0, 0), (1, 1), (1, 2)]), end="")
    S.#
    .*G
    """
    codes = _map_codes(grid, ".", "#")
    if path_cells is not None:
        cells = _cell_array(path_cells, grid.shape)
        codes[cells[:, 0], cells[:, 1]] = ord("*")
    for cell, letter in ((grid.start, "S"), (grid.goal, "G")):
        if cell is not None:
            codes[cell] = ord(letter)
    return _rows_text(codes)


def _cell_array(cells: Iterable[Cell], shape: tuple[int, int]) -> np.ndarray:
    """``cells`` as an ``(n, 2)`` int array, every cell checked to be inside ``shape``."""
    array = np.array([tuple(cell) for cell in cells], dtype=np.int64).reshape(-1, 2)
    outside = (array < 0).any(axis=1) | (array >= np.array(shape)).any(axis=1)
    if outside.any():
        row, col = array[np.argmax(outside)]
        raise CellError(f"path cell ({row}, {col}) is outside the {shape[0]}x{shape[1]} map")
    return array


# --- Moving AI .map ----------------------------------------------------------------------------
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


def _header_value(key: str, text: str, **where) -> int | str:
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


# --- JSON -------------------------------------------------------------------------------------
def parse_json(text: str, *, path: PathLike | None = None) -> Grid:
    """Read the JSON map form; errors name the field (``rows[3]``) or the JSON line/column.

    >>> parse_json('{"format": "qpath-map", "version": 1, "height": 1, "width": 2,'
    ...            ' "rows": [".#"], "start": [0, 0], "goal": null}')
    Grid(1x2, blocked=1, start=(0, 0), goal=None)
    """
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise MapFormatError(
            f"invalid JSON: {error.msg}", path=path, line=error.lineno, column=error.colno
        ) from None
    except RecursionError:
        raise MapFormatError("invalid JSON: nested too deeply", path=path) from None
    if not isinstance(data, dict):
        raise MapFormatError(f"expected a JSON object, got {type(data).__name__}", path=path)
    if _json_field(data, "format", path) != _JSON_FORMAT:
        raise MapFormatError(
            f"format: expected {_JSON_FORMAT!r}, got {data['format']!r}", path=path
        )
    version = _json_field(data, "version", path)
    if type(version) is not int or version != 1:
        raise MapFormatError(f"version: expected 1, got {version!r}", path=path)
    height = _json_side(data, "height", path)
    width = _json_side(data, "width", path)
    blocked = _json_rows(_json_field(data, "rows", path), height, width, path)
    start, goal = (_json_cell(data, name, path) for name in ("start", "goal"))
    try:
        return Grid(blocked, start=start, goal=goal)
    except CellError as error:
        raise MapFormatError(str(error), path=path) from None


def _json_field(data: dict, name: str, path: PathLike | None) -> object:
    if name not in data:
        raise MapFormatError(f"missing field {name!r}", path=path)
    return data[name]


def _json_side(data: dict, name: str, path: PathLike | None) -> int:
    value = _json_field(data, name, path)
    if type(value) is not int or not 1 <= value <= MAX_SIDE:
        raise MapFormatError(
            f"{name}: expected an integer in 1..{MAX_SIDE}, got {value!r}", path=path
        )
    return value


def _json_rows(rows: object, height: int, width: int, path: PathLike | None) -> np.ndarray:
    if not isinstance(rows, list) or len(rows) != height:
        got = f"{len(rows)} rows" if isinstance(rows, list) else type(rows).__name__
        raise MapFormatError(f"rows: expected a list of {height} strings, got {got}", path=path)
    for index, row in enumerate(rows):
        if not isinstance(row, str):
            raise MapFormatError(
                f"rows[{index}]: expected a string, got {type(row).__name__}", path=path
            )
    problem = _row_problem(rows, _JSON_LEGEND, width)
    if problem is not None:
        index, column, reason = problem
        raise MapFormatError(f"rows[{index}]: {reason} (at column {column + 1})", path=path)
    return np.isin(_char_array(rows, width), _codes(_ASCII_BLOCKED))


def _json_cell(data: dict, name: str, path: PathLike | None) -> Cell | None:
    value = data.get(name)
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 2 and all(type(v) is int for v in value)):
        raise MapFormatError(f"{name}: expected [row, col] or null, got {value!r}", path=path)
    return (value[0], value[1])


def format_json(grid: Grid) -> str:
    """The JSON form of ``grid`` (rows use ``.`` and ``#``), one row a line."""
    rows = ",\n".join(
        f"    {json.dumps(row)}" for row in _rows_text(_map_codes(grid, ".", "#")).splitlines()
    )

    def cell(value: Cell | None) -> str:
        return "null" if value is None else f"[{value[0]}, {value[1]}]"

    return (
        f'{{\n  "format": "{_JSON_FORMAT}",\n  "version": 1,\n'
        f'  "height": {grid.height},\n  "width": {grid.width},\n'
        f'  "rows": [\n{rows}\n  ],\n'
        f'  "start": {cell(grid.start)},\n  "goal": {cell(grid.goal)}\n}}\n'
    )


# --- files ------------------------------------------------------------------------------------
def _read_text(path: Path, what: str = "map") -> str:
    """The text of a file, or a one-line :class:`MapFormatError` naming it."""
    try:
        info = path.stat()
    except (FileNotFoundError, NotADirectoryError):
        raise MapFormatError("no such file", path=path) from None
    except ValueError:
        raise MapFormatError("invalid file name", path=path) from None
    except OSError as error:
        raise MapFormatError(_os_reason(error), path=path) from None
    if stat.S_ISDIR(info.st_mode):
        raise MapFormatError("is a directory", path=path)
    if not stat.S_ISREG(info.st_mode):
        raise MapFormatError("not a regular file", path=path)
    data = _read_bytes(path, info.st_size)
    if not data:
        raise MapFormatError("empty file", path=path)
    if b"\0" in data:
        raise MapFormatError(f"binary file, not a {what}", path=path)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise MapFormatError(f"binary file, not a {what} (not UTF-8 text)", path=path) from None


def _read_bytes(path: Path, size: int) -> bytes:
    too_large = f"file too large: over {MAX_FILE_BYTES // (1024 * 1024)} MiB"
    if size > MAX_FILE_BYTES:
        raise MapFormatError(too_large, path=path)
    try:
        with path.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        raise MapFormatError(_os_reason(error), path=path) from None
    if len(data) > MAX_FILE_BYTES:
        raise MapFormatError(too_large, path=path)
    return data


def _os_reason(error: OSError) -> str:
    if isinstance(error, PermissionError):
        return "permission denied"
    if isinstance(error, IsADirectoryError):
        return "is a directory"
    return f"cannot read file: {error.strerror or error}"


def read_map(path: PathLike) -> Grid:
    """Read a map file, by suffix: ``.map`` Moving AI, ``.json`` JSON, anything else ASCII.

    A file of another suffix that starts with ``type `` is read as Moving AI. Every problem,
    including a missing, binary, empty or oversized file, is a one-line :class:`MapFormatError`.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".scen":
        raise MapFormatError(
            "a .scen file lists scenarios, it is not a map (use read_scen or load_scenarios)",
            path=path,
        )
    text = _read_text(path)
    if suffix == ".map" or (suffix != ".json" and _MOVINGAI_HEADER.match(text)):
        return parse_movingai(text, path=path)
    if suffix == ".json":
        return parse_json(text, path=path)
    return parse_ascii(text, path=path)


def read_ascii(path: PathLike) -> Grid:
    """Read ``path`` as an ASCII map whatever its suffix (file errors as in :func:`read_map`)."""
    return parse_ascii(_read_text(Path(path)), path=path)


def write_map(grid: Grid, path: PathLike) -> None:
    """Write ``grid`` atomically, by suffix: ``.map`` Moving AI, ``.json`` JSON, else ASCII.

    A ``.map`` file keeps no start or goal. The ASCII form cannot hold a start that is also the
    goal: that is an :class:`InputError` (use ``.json``).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".map":
        text = format_movingai(grid)
    elif suffix == ".json":
        text = format_json(grid)
    elif grid.start is not None and grid.start == grid.goal:
        raise InputError(f"{path}: the ASCII format cannot hold start == goal; use .json")
    else:
        text = format_ascii(grid)
    try:
        atomic_write_text(path, text)
    except OSError as error:
        raise InputError(f"{path}: cannot write map: {error.strerror or error}") from None


# --- Moving AI .scen ---------------------------------------------------------------------------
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


def _scen_number(name: str, text: str, **where) -> int | float:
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


def _check_scenario(grid: Grid, scenario: Scenario, map_path: Path, **where) -> None:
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


# --- generators -------------------------------------------------------------------------------
def random_map(
    height: int,
    width: int,
    *,
    density: float = 0.2,
    seed: Seed = None,
    start: Cell | str | int | None = None,
    goal: Cell | str | int | None = None,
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


def _check_fraction(value: object, name: str, *, upper_open: bool) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (0 <= number < 1 if upper_open else 0 <= number <= 1):
        interval = "[0, 1)" if upper_open else "[0, 1]"
        raise InputError(f"{name} must be in {interval}, got {value!r}")
    return number


_GENERATORS = {"random": random_map, "maze": maze_map, "rooms": rooms_map}
#: The map kinds :func:`generate` knows.
MAP_KINDS = tuple(_GENERATORS)


def generate(
    kind: str,
    height: int,
    width: int,
    *,
    density: float | None = None,
    seed: Seed = None,
    **options,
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
