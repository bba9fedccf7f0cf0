"""Reading and writing map files by suffix: ``.map`` Moving AI, ``.json`` JSON, else ASCII."""

from __future__ import annotations

from pathlib import Path

from .._atomic import atomic_write_text
from ..errors import InputError, MapFormatError
from ..grid import Grid
from ._text import PathLike, _read_text
from .ascii import format_ascii, parse_ascii
from .jsonmap import format_json, parse_json
from .movingai import _MOVINGAI_HEADER, format_movingai, parse_movingai

__all__ = ["read_map", "write_map"]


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
