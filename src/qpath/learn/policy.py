"""Learned policy files: a Q-table with everything needed to check it belongs to a map.

A policy is saved as ``.npz`` (written atomically) holding the Q-table (``cells x 8`` float64,
move order N, NE, E, SE, S, SW, W, NW), the map itself (``blocked``, so that a policy can be shown
without its map file) and its fingerprint (:meth:`Grid.fingerprint`: size, blocked cells, goal),
the shape, the start and goal node numbers, the metric, the corner rule, the learner and its
settings (JSON in a 0-d string array) and a format version. :func:`load_policy` reads it with
``allow_pickle=False``, checks every field (the stored map must match the stored fingerprint),
and refuses a policy made for another map.

>>> import tempfile, os
>>> from qpath.grid import Grid
>>> from qpath.learn import train
>>> grid = Grid.empty(8, 8, start=(6, 2), goal=(0, 6))
>>> path = os.path.join(tempfile.mkdtemp(), "p.npz")
>>> save_policy(path, train(grid, metric="steps"), grid)
>>> load_policy(path, grid).greedy_path(grid).nodes[-1]
6
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, overload

import numpy as np

from .._atomic import atomic_write_bytes
from ..errors import CellError, PolicyError
from ..grid import METRICS, Cell, Grid
from .result import GreedyPath, TrainingResult, greedy_path

__all__ = ["FORMAT_VERSION", "Policy", "load_policy", "save_policy"]

FORMAT_VERSION = 1
_FIELDS = (
    "format_version",
    "q_table",
    "fingerprint",
    "blocked",
    "shape",
    "start",
    "goal",
    "metric",
    "corner_cutting",
    "learner",
    "settings",
)


@dataclass(frozen=True, eq=False)
class Policy:
    """A loaded policy: the Q-table and the map it was learned for.

    ``start`` / ``goal`` are cells ``(row, col)`` (the file stores node numbers); :attr:`grid`
    is the map with them.
    """

    q_table: np.ndarray
    fingerprint: str
    shape: tuple[int, int]
    start: Cell
    goal: Cell
    metric: str
    corner_cutting: bool
    learner: str
    settings: dict
    blocked: np.ndarray
    format_version: int = FORMAT_VERSION

    @property
    def grid(self) -> Grid:
        """The map the policy was learned on, with its start and goal."""
        return Grid(self.blocked, start=self.start, goal=self.goal)

    def greedy_path(self, grid: Grid, *, max_len: int | None = None) -> GreedyPath:
        """The greedy path of this policy on ``grid`` (which must be its map)."""
        self.check_grid(grid)
        return greedy_path(
            self.q_table,
            grid,
            start=self.start,
            goal=self.goal,
            metric=self.metric,
            corner_cutting=self.corner_cutting,
            max_len=max_len,
        )

    def check_grid(self, grid: Grid, *, source: str = "policy") -> None:
        """Raise :class:`PolicyError` unless ``grid`` is the map this policy was learned on."""
        if not isinstance(grid, Grid):
            raise PolicyError(f"{source}: expected a Grid to check against")
        if tuple(grid.shape) != tuple(self.shape):
            raise PolicyError(
                f"{source} was learned on a {self.shape[0]}x{self.shape[1]} map, "
                f"not this {grid.height}x{grid.width} one"
            )
        try:
            goal_grid = grid.replace(goal=self.goal)
        except CellError:
            raise PolicyError(
                f"{source} was learned on another map: its goal {self.goal} is blocked here"
            ) from None
        if goal_grid.fingerprint() != self.fingerprint:
            raise PolicyError(
                f"{source} was learned on another map (fingerprint {self.fingerprint}, this map "
                f"with the policy's goal has {goal_grid.fingerprint()}): blocked cells differ"
            )
        if grid.goal is not None and grid.goal != self.goal:
            raise PolicyError(
                f"{source} leads to the goal {self.goal}, but the map's goal is {grid.goal}"
            )


def save_policy(path: str | os.PathLike, result: TrainingResult, grid: Grid) -> None:
    """Save the Q-table of ``result`` (a :class:`~qpath.learn.TrainingResult`) for ``grid``.

    The fingerprint is that of ``grid`` with the goal the policy was trained for.
    """
    if not isinstance(grid, Grid):
        raise PolicyError(f"save_policy needs the Grid the policy was learned on, got {grid!r}")
    settings = dict(result.settings)
    q = np.ascontiguousarray(result.q_table, dtype=np.float64)
    if q.shape != (grid.cells, 8):
        raise PolicyError(
            f"the Q-table has shape {q.shape}, but this {grid.height}x{grid.width} map needs "
            f"({grid.cells}, 8): was it learned on another map?"
        )
    start = grid.node(tuple(settings["start"]))
    goal = grid.node(tuple(settings["goal"]))
    fingerprint = grid.replace(goal=tuple(settings["goal"])).fingerprint()
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        format_version=np.array(FORMAT_VERSION, dtype=np.int64),
        q_table=q,
        fingerprint=np.array(fingerprint),
        blocked=np.ascontiguousarray(grid.blocked, dtype=bool),
        shape=np.array(grid.shape, dtype=np.int64),
        start=np.array(start, dtype=np.int64),
        goal=np.array(goal, dtype=np.int64),
        metric=np.array(str(settings["metric"])),
        corner_cutting=np.array(bool(settings["corner_cutting"])),
        learner=np.array(str(result.learner)),
        settings=np.array(json.dumps(settings, sort_keys=True)),
    )
    atomic_write_bytes(path, buffer.getvalue())


def load_policy(path: str | os.PathLike, grid: Grid | None = None) -> Policy:
    """Read a policy file; with ``grid``, also check that it was learned on that map.

    Raises :class:`PolicyError` (naming the file) for a missing, unreadable, corrupt or
    non-npz file, an unknown format version, a malformed field, or a policy for another map.
    """
    name = str(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise PolicyError(f"{name}: no such policy file") from None
    except OSError as error:
        raise PolicyError(f"{name}: cannot read policy file ({error.strerror or error})") from None
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            fields = {key: data[key] for key in data.files}
    except (ValueError, OSError, zipfile.BadZipFile, EOFError, KeyError) as error:
        raise PolicyError(f"{name}: not a qpath policy file (.npz): {error}") from None
    if not isinstance(fields, dict) or not fields:
        raise PolicyError(f"{name}: not a qpath policy file (.npz)")
    policy = _policy_from_fields(fields, name)
    if grid is not None:
        policy.check_grid(grid, source=name)
    return policy


@overload
def _scalar(fields: dict, key: str, kind: Literal["int"], name: str) -> int: ...
@overload
def _scalar(fields: dict, key: str, kind: Literal["bool"], name: str) -> bool: ...
@overload
def _scalar(fields: dict, key: str, kind: Literal["str"], name: str) -> str: ...
def _scalar(fields: dict, key: str, kind: str, name: str) -> int | bool | str:
    value = fields[key]
    if value.shape != ():
        raise PolicyError(f"{name}: field {key!r} must be a single value")
    if kind == "int" and value.dtype.kind in "iu":
        return int(value)
    if kind == "bool" and value.dtype.kind == "b":
        return bool(value)
    if kind == "str" and value.dtype.kind == "U":
        return str(value)
    raise PolicyError(f"{name}: field {key!r} has the wrong type ({value.dtype})")


def _policy_from_fields(fields: dict, name: str) -> Policy:
    missing = [key for key in _FIELDS if key not in fields]
    if missing:
        raise PolicyError(f"{name}: not a qpath policy file (missing {', '.join(missing)})")
    version = _scalar(fields, "format_version", "int", name)
    if version != FORMAT_VERSION:
        raise PolicyError(
            f"{name}: policy format version {version} is not supported (this qpath reads "
            f"version {FORMAT_VERSION})"
        )
    shape_arr = fields["shape"]
    if shape_arr.shape != (2,) or shape_arr.dtype.kind not in "iu" or (shape_arr < 1).any():
        raise PolicyError(f"{name}: field 'shape' must be two positive integers")
    shape = (int(shape_arr[0]), int(shape_arr[1]))
    cells = shape[0] * shape[1]
    q = fields["q_table"]
    if q.dtype != np.float64 or q.shape != (cells, 8):
        raise PolicyError(
            f"{name}: field 'q_table' must be float64 of shape ({cells}, 8), "
            f"got {q.dtype} {q.shape}"
        )
    if np.isnan(q).any():
        raise PolicyError(f"{name}: field 'q_table' holds NaN values")
    start = _scalar(fields, "start", "int", name)
    goal = _scalar(fields, "goal", "int", name)
    for key, node in (("start", start), ("goal", goal)):
        if not 0 <= node < cells:
            raise PolicyError(f"{name}: {key} node {node} is outside the {shape[0]}x{shape[1]} map")
    metric = _scalar(fields, "metric", "str", name)
    if metric not in METRICS:
        raise PolicyError(f"{name}: unknown metric {metric!r}")
    fingerprint = _scalar(fields, "fingerprint", "str", name)
    if len(fingerprint) != 16 or any(ch not in "0123456789abcdef" for ch in fingerprint):
        raise PolicyError(f"{name}: malformed map fingerprint {fingerprint!r}")
    blocked = fields["blocked"]
    if blocked.dtype != np.bool_ or blocked.shape != shape:
        raise PolicyError(f"{name}: field 'blocked' must be a bool array of shape {shape}")
    start_cell, goal_cell = divmod(start, shape[1]), divmod(goal, shape[1])
    for key, cell in (("start", start_cell), ("goal", goal_cell)):
        if blocked[cell]:
            raise PolicyError(f"{name}: the {key} {cell} is a blocked cell of the stored map")
    if Grid(blocked, goal=goal_cell).fingerprint() != fingerprint:
        raise PolicyError(f"{name}: the stored map does not match its fingerprint (corrupt file)")
    try:
        settings = json.loads(_scalar(fields, "settings", "str", name))
    except json.JSONDecodeError as error:
        raise PolicyError(f"{name}: field 'settings' is not valid JSON ({error})") from None
    if not isinstance(settings, dict):
        raise PolicyError(f"{name}: field 'settings' must be a JSON object")
    q = np.array(q, copy=True)
    q.flags.writeable = False
    blocked = np.array(blocked, copy=True)
    blocked.flags.writeable = False
    return Policy(
        q_table=q,
        fingerprint=fingerprint,
        shape=shape,
        start=start_cell,
        goal=goal_cell,
        metric=metric,
        corner_cutting=_scalar(fields, "corner_cutting", "bool", name),
        learner=_scalar(fields, "learner", "str", name),
        settings=settings,
        blocked=blocked,
        format_version=version,
    )
