"""qpath: learn the shortest collision-free path on a grid map with tabular Q-learning,
checked against an exact planner, and hand the policy to a small robot.

>>> import qpath
>>> g = qpath.Grid.empty(8, 8, start=(6, 2), goal=(0, 6))
>>> qpath.shortest_path(g, metric="steps").cost
6.0
"""

from .env import GridNav  # importing qpath.env registers qpath/GridNav-v0 with gymnasium
from .errors import (
    CellError,
    InputError,
    MapFormatError,
    NoPathError,
    PolicyError,
    QpathError,
)
from .grid import METRICS, MOVE_DELTAS, Grid, Move, distance_field, move_costs, parse_cell
from .plan import PathResult, astar_path, cost_to_goal, path_cost, shortest_path
from .robot.env import RobotNav
from .robot.env import register as _register_robot_env

__version__ = "0.1.0"

_register_robot_env()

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
    "__version__",
    "astar_path",
    "cost_to_goal",
    "distance_field",
    "move_costs",
    "parse_cell",
    "path_cost",
    "shortest_path",
]
