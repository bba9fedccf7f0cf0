"""The robot's one action table: what each of the paper's 6 actions does to heading and cell.

The robot has a *heading*, one of the 8 moves of :data:`qpath.grid.MOVE_DELTAS` in their fixed
order (0 N, 1 NE, 2 E, 3 SE, 4 S, 5 SW, 6 W, 7 NW: clockwise from north). An action first turns
the robot in place by ``turn`` x 45 degrees (``-1`` left / counter-clockwise, ``+1`` right /
clockwise, ``0`` no turn), then drives it one move along the new heading (``drive = +1``, ahead)
or against it (``drive = -1``, back). The heading never changes while driving.

====  ===========  =====  =====  ===================  ===========================
code  name         turn   drive  new heading          direction of the move
====  ===========  =====  =====  ===================  ===========================
0     AHEAD          0     +1    h                    h
1     BACK           0     -1    h                    h + 4
2     AHEAD_LEFT    -1     +1    h - 1                h - 1
3     AHEAD_RIGHT   +1     +1    h + 1                h + 1
4     BACK_LEFT     -1     -1    h - 1                h + 3
5     BACK_RIGHT    +1     -1    h + 1                h + 5
====  ===========  =====  =====  ===================  ===========================

(all modulo 8). A move to a diagonal neighbour is sqrt 2 cells long, a straight one 1 cell. If the
move is a wall hit (off the map) or an obstacle hit (a blocked cell, or without corner cutting a
diagonal past a blocked orthogonal neighbour, the Moving AI rule of :meth:`qpath.grid.Grid.move`)
the robot stays in its cell **but keeps the new heading**: turning in place never collides.

The *target bearing* is the goal's direction relative to the heading, in 4 quadrants (the
paper's 0 front, 1 right, 2 behind, 3 left), computed in integers (:func:`bearing4`): with ``f``
the goal vector's component along the heading and ``s`` its component to the right, the goal is
in front if ``f > 0 and |s| <= f``, behind if ``f < 0 and |s| <= -f``, else right if ``s > 0``,
else left. Exactly 45 degrees off the heading counts as front, exactly 135 as behind.

This module is the single source of these tables: the learner, the C export
(:mod:`qpath.robot.export`) and the web page (:func:`action_table_json`) all read them here.

>>> [a.name for a in Action]
['AHEAD', 'BACK', 'AHEAD_LEFT', 'AHEAD_RIGHT', 'BACK_LEFT', 'BACK_RIGHT']
>>> apply_action(0, Action.BACK_RIGHT)  # heading N: turn right to NE, back up towards SW
(1, 5)
>>> bearing4((5, 5), (0, 5), heading=2)  # goal due north of a robot heading east: left
3
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

import numpy as np

from ..grid import MOVE_DELTAS, Move

__all__ = [
    "ACTION_DRIVE",
    "ACTION_TURN",
    "BEARING_NAMES",
    "HEADING_NAMES",
    "N_ACTIONS",
    "N_BEARINGS",
    "N_HEADINGS",
    "Action",
    "Bearing",
    "action_table",
    "action_table_json",
    "apply_action",
    "bearing4",
]


class Action(IntEnum):
    """The paper's 6 actions, in table order (the column order of every Q-table)."""

    AHEAD = 0
    BACK = 1
    AHEAD_LEFT = 2
    AHEAD_RIGHT = 3
    BACK_LEFT = 4
    BACK_RIGHT = 5


class Bearing(IntEnum):
    """Target bearing relative to the heading (the paper's 0..3)."""

    FRONT = 0
    RIGHT = 1
    BEHIND = 2
    LEFT = 3


N_ACTIONS = len(Action)
N_HEADINGS = len(Move)
N_BEARINGS = len(Bearing)

#: ``ACTION_TURN[a]``: turn before driving, in 45-degree steps (+1 clockwise = right).
ACTION_TURN = np.array([0, 0, -1, 1, -1, 1], dtype=np.int64)
#: ``ACTION_DRIVE[a]``: +1 drive ahead along the (new) heading, -1 drive back.
ACTION_DRIVE = np.array([1, -1, 1, 1, -1, -1], dtype=np.int64)
ACTION_TURN.flags.writeable = False
ACTION_DRIVE.flags.writeable = False

HEADING_NAMES: tuple[str, ...] = tuple(m.name for m in Move)
BEARING_NAMES: tuple[str, ...] = tuple(b.name.lower() for b in Bearing)

_ACTION_LABELS = {
    Action.AHEAD: "move ahead",
    Action.BACK: "move back",
    Action.AHEAD_LEFT: "turn left 45 degrees, then move ahead",
    Action.AHEAD_RIGHT: "turn right 45 degrees, then move ahead",
    Action.BACK_LEFT: "turn left 45 degrees, then move back",
    Action.BACK_RIGHT: "turn right 45 degrees, then move back",
}


def apply_action(heading: int, action: int) -> tuple[int, int]:
    """``(new_heading, move_direction)`` of ``action`` taken with ``heading`` (both 0..7).

    The move direction indexes :data:`qpath.grid.MOVE_DELTAS`.
    """
    new_heading = (int(heading) + int(ACTION_TURN[action])) % N_HEADINGS
    direction = new_heading if ACTION_DRIVE[action] > 0 else (new_heading + 4) % N_HEADINGS
    return new_heading, direction


def _frame(cell: tuple[int, int], goal: tuple[int, int], heading: int) -> tuple[int, int]:
    """Goal vector in the robot frame: (component ahead, component to the right), unnormalised."""
    vx, vy = goal[1] - cell[1], cell[0] - goal[0]  # x east, y north
    ux, uy = int(MOVE_DELTAS[heading][1]), -int(MOVE_DELTAS[heading][0])
    return vx * ux + vy * uy, vx * uy - vy * ux


def bearing4(cell: tuple[int, int], goal: tuple[int, int], heading: int) -> int:
    """The paper's target bearing (0 front, 1 right, 2 behind, 3 left); 0 on the goal itself."""
    ahead, right = _frame(cell, goal, heading)
    if ahead == 0 and right == 0:
        return int(Bearing.FRONT)
    if ahead > 0 and abs(right) <= ahead:
        return int(Bearing.FRONT)
    if ahead < 0 and abs(right) <= -ahead:
        return int(Bearing.BEHIND)
    return int(Bearing.RIGHT) if right > 0 else int(Bearing.LEFT)


def action_table() -> list[dict[str, Any]]:
    """The action table as a list of rows (one per action, in table order)."""
    rows = []
    for action in Action:
        rows.append(
            {
                "code": int(action),
                "name": action.name,
                "label": _ACTION_LABELS[action],
                "turn": int(ACTION_TURN[action]),
                "turn_degrees": 45 * int(ACTION_TURN[action]),
                "drive": int(ACTION_DRIVE[action]),
                "direction_offset": int(
                    (ACTION_TURN[action] + (0 if ACTION_DRIVE[action] > 0 else 4)) % N_HEADINGS
                ),
            }
        )
    return rows


def action_table_json() -> dict[str, Any]:
    """Everything a drawing of the robot needs: headings, bearings, actions and the rules.

    ``direction_offset`` is the move direction relative to the *old* heading (mod 8).
    """
    return {
        "format": "qpath-robot-actions",
        "version": 1,
        "headings": [
            {"code": m, "name": HEADING_NAMES[m], "delta": [int(v) for v in MOVE_DELTAS[m]]}
            for m in range(N_HEADINGS)
        ],
        "bearings": [{"code": int(b), "name": BEARING_NAMES[b]} for b in Bearing],
        "actions": action_table(),
        "rules": {
            "order": "turn in place by turn x 45 degrees (+ = clockwise), then drive one move "
            "along (drive +1) or against (drive -1) the new heading",
            "hit": "on a wall or obstacle hit the robot keeps its cell and the new heading",
            "bearing": "f = goal component ahead, s = to the right: front if f > 0 and |s| <= f; "
            "behind if f < 0 and |s| <= -f; else right if s > 0, else left",
        },
    }
