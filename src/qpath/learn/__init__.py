"""Learning the shortest path: tabular Q-learning and a model-based learner, in numba kernels.

Learners (:data:`LEARNERS`, names used by the CLI):

* ``q`` — the paper's one-step Q-learning (eq. 2) with Boltzmann exploration (eq. 4);
* ``q-replay`` — the same plus backward replay of each finished episode (Lin 1992);
* ``dyna`` (the default, :data:`DEFAULT_LEARNER`) — model-based (Dyna): it tries untried moves
  within a growing cost bound, plans by backward A* sweeps on the model learned from its own
  moves (untried moves assumed free), then walks and certifies the planned path.

A learner may also be shown demonstrations (:class:`Demonstration`, :func:`parse_demo`,
:func:`read_demo`; see :mod:`qpath.learn.demo`): paths checked on the map before training, whose
transitions seed it and whose potential shapes its reward.

Every setting is checked by :func:`resolve_settings` (:mod:`qpath.learn.settings`), the one
validator that :func:`train` and the web API share; a bad one raises :class:`SettingError` (an
:class:`~qpath.errors.InputError`) naming the field.

Each learner sees the map only through a :class:`World` (size, start, goal, move costs, and the
dynamics behind one step function). Training stops when the greedy path is *proven* optimal from
what the learner has seen (no referee involved), or at a limit.

>>> from qpath.grid import Grid
>>> result = train(Grid.empty(8, 8, start=(6, 2), goal=(0, 6)), metric="steps")
>>> result.stop_reason, result.cost, result.nodes[0], result.nodes[-1]
('converged', 6.0, 50, 6)
"""

from .demo import DemoError, Demonstration, demo_from_cells, parse_demo, read_demo
from .explore import EXPLORATIONS, Schedule
from .registry import DEFAULT_LEARNER, INITS, LEARNERS, InitName, LearnerName, LearnerSpec
from .result import STOP_REASONS, GreedyPath, TrainingResult, TrainingSnapshot, greedy_path
from .settings import SettingError, Settings, resolve_settings
from .train import train, train_world
from .world import World

__all__ = [
    "DEFAULT_LEARNER",
    "EXPLORATIONS",
    "INITS",
    "LEARNERS",
    "STOP_REASONS",
    "DemoError",
    "Demonstration",
    "GreedyPath",
    "InitName",
    "LearnerName",
    "LearnerSpec",
    "Schedule",
    "SettingError",
    "Settings",
    "TrainingResult",
    "TrainingSnapshot",
    "World",
    "demo_from_cells",
    "greedy_path",
    "parse_demo",
    "read_demo",
    "resolve_settings",
    "train",
    "train_world",
]
