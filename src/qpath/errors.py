"""The one exception hierarchy of qpath.

::

    QpathError                 base of every error qpath raises on purpose
    ├── InputError             bad input from a user; the CLI exits with code 2
    │   ├── MapFormatError     a map / scenario / JSON file that cannot be read (file, line, column)
    │   ├── CellError          a cell outside the map, on a blocked cell, or malformed
    │   ├── PolicyError        a policy file that is corrupt or belongs to another map
    │   ├── SettingError       a learner setting out of range or not for that learner (its
    │   │                      ``field``; :mod:`qpath.learn.settings`)
    │   └── DemoError          a demonstration that is not a legal path (:mod:`qpath.learn.demo`)
    └── NoPathError            no path from start to goal; the CLI exits with code 1

The two learner errors live beside the code that raises them (the core below ``learn`` does not
know them); both are ``InputError``s.
``InputError`` also derives from ``ValueError`` so generic callers can catch it as such.
"""

from __future__ import annotations

import os

__all__ = [
    "CellError",
    "InputError",
    "MapFormatError",
    "NoPathError",
    "PolicyError",
    "QpathError",
]


class QpathError(Exception):
    """Base class of every error qpath raises on purpose."""


class InputError(QpathError, ValueError):
    """Input given by a user is invalid."""


class MapFormatError(InputError):
    """A map, scenario or JSON file that cannot be read.

    The message names the file and, where known, the line and column (1-based)::

        >>> str(MapFormatError("ragged row: 7 cells, expected 8", path="a.txt", line=3, column=8))
        'a.txt:3:8: ragged row: 7 cells, expected 8'
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | os.PathLike[str] | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.reason = reason
        self.path = None if path is None else str(path)
        self.line = line
        self.column = column
        where = [str(p) for p in (self.path, line, column) if p is not None]
        super().__init__(":".join(where) + ": " + reason if where else reason)


class CellError(InputError):
    """A cell that is malformed, outside the map, or on a blocked cell."""


class PolicyError(InputError):
    """A policy file that is corrupt, of an unknown version, or made for another map."""


class NoPathError(QpathError):
    """The goal cannot be reached from the start."""
