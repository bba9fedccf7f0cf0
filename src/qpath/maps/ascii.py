"""The ASCII map format: one row a line, ``.`` free, ``#``/``@`` blocked, ``S`` start, ``G`` goal.

Blank lines and lines starting with ``;`` are ignored; LF, CRLF or CR line ends. The row parser
itself lives in :mod:`qpath.grid` (``Grid.from_rows`` needs it and the core grid imports nothing
from :mod:`qpath.maps`); this module gives it its public name, writes the format and reads files.

>>> print(format_ascii(parse_ascii("S.#\\n..G\\n"), [(1, 1)]), end="")
S.#
.*G
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..errors import CellError
from ..grid import Cell, Grid, _parse_ascii
from ._text import PathLike, _map_codes, _read_text, _rows_text

__all__ = ["format_ascii", "parse_ascii", "read_ascii"]


def parse_ascii(text: str, *, path: PathLike | None = None) -> Grid:
    """Read an ASCII map (``.`` free, ``#``/``@`` blocked, ``S`` start, ``G`` goal).

    Blank lines and lines starting with ``;`` are skipped, trailing whitespace is ignored.

    >>> parse_ascii("; a comment\\r\\nS.\\r\\n#G\\r\\n")
    Grid(2x2, blocked=1, start=(0, 0), goal=(1, 1))
    """
    return _parse_ascii(text, path=path)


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


def read_ascii(path: PathLike) -> Grid:
    """Read ``path`` as an ASCII map whatever its suffix (file errors as in :func:`read_map`)."""
    return parse_ascii(_read_text(Path(path)), path=path)
