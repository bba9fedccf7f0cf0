"""qpath: learn the shortest collision-free path on a grid map with tabular Q-learning,
checked against an exact planner, and hand the policy to a small robot.

The public API at the top level: :class:`Grid` and :func:`read_map` (maps), :func:`train` and
:class:`TrainingResult` (learning), :func:`shortest_path` and :func:`astar_path` (the exact
referee), the Gymnasium envs :class:`GridNav` and :class:`RobotNav` (registered as
``qpath/GridNav-v0`` and ``qpath/RobotNav-v0``) and the errors of :mod:`qpath.errors`.
Everything heavier than the grid (the planner and numba, the learners, the envs, the robot) is
imported on first use, so ``import qpath`` stays fast.

>>> import qpath
>>> g = qpath.Grid.empty(8, 8, start=(6, 2), goal=(0, 6))
>>> qpath.shortest_path(g, metric="steps").cost
6.0
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import TYPE_CHECKING, Any

from ._envs import register_envs as _register_envs
from .errors import (
    CellError,
    InputError,
    MapFormatError,
    NoPathError,
    PolicyError,
    QpathError,
)
from .grid import METRICS, MOVE_DELTAS, Grid, Move, distance_field, move_costs, parse_cell

if TYPE_CHECKING:
    from .env import GridNav
    from .learn.result import TrainingResult
    from .learn.train import train
    from .maps import read_map
    from .plan import PathResult, astar_path, cost_to_goal, path_cost, shortest_path
    from .robot.env import RobotNav

__version__ = "0.1.0"

__all__ = [
    "METRICS",
    "MOVE_DELTAS",
    "CellError",
    "Grid",
    "GridNav",
    "InputError",
    "MapFormatError",
    "Move",
    "NoPathError",
    "PathResult",
    "PolicyError",
    "QpathError",
    "RobotNav",
    "TrainingResult",
    "__version__",
    "astar_path",
    "cost_to_goal",
    "distance_field",
    "move_costs",
    "parse_cell",
    "path_cost",
    "read_map",
    "shortest_path",
    "train",
]

#: Names imported on first use, and the module each comes from.
_LAZY = {
    "GridNav": "qpath.env",
    "PathResult": "qpath.plan",
    "RobotNav": "qpath.robot.env",
    "TrainingResult": "qpath.learn.result",
    "astar_path": "qpath.plan",
    "cost_to_goal": "qpath.plan",
    "path_cost": "qpath.plan",
    "read_map": "qpath.maps",
    "shortest_path": "qpath.plan",
    "train": "qpath.learn.train",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'qpath' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    submodules = [
        name
        for name, value in globals().items()
        if isinstance(value, ModuleType) and value.__name__.startswith("qpath.")
    ]
    return sorted({*__all__, *submodules})


_register_envs()
