"""The learners' settings, checked once: one validator serves :func:`~qpath.learn.train` and the
web API.

:func:`resolve_settings` takes a learner's name and the settings a caller gave (``None`` = the
learner's default, see :data:`~qpath.learn.LEARNERS`) and returns every setting the learner
will use, or raises :class:`SettingError` (an :class:`~qpath.errors.InputError`) whose
``field`` names the setting that is wrong.

>>> resolve_settings("q", alpha=0.5)["alpha"]
0.5
>>> try:
...     resolve_settings("dyna", gamma=0.9)
... except SettingError as error:
...     print(error.field)
gamma
"""

from __future__ import annotations

import math
from typing import Any, TypedDict

import numpy as np

from ..errors import InputError
from .explore import ExplorationName, Schedule
from .registry import INITS, LEARNERS, InitName, LearnerSpec

__all__ = [
    "Q_SETTINGS",
    "SETTING_NAMES",
    "SettingError",
    "Settings",
    "learner_spec",
    "resolve_settings",
]

#: Settings that only the Q learners take.
Q_SETTINGS = ("exploration", "alpha", "gamma", "temperature", "epsilon", "init", "hit_penalty")
#: Every setting :func:`resolve_settings` takes.
SETTING_NAMES = (
    *Q_SETTINGS, "seed", "max_episodes", "max_env_steps", "time_limit", "max_episode_steps",
)  # fmt: skip

#: Exploration schedules by init. An optimistic (heuristic) table explores by itself, so it
#: needs little noise; zero / random tables rely on the noise to find the goal at all.
TEMPERATURE = {
    "heuristic": Schedule(0.01, 0.9, 0.0),
    "zero": Schedule(1.0, 0.95, 0.5),
    "random": Schedule(1.0, 0.95, 0.5),
}
EPSILON = {
    "heuristic": Schedule(0.05, 0.9, 0.0),
    "zero": Schedule(1.0, 0.95, 0.2),
    "random": Schedule(1.0, 0.95, 0.2),
}


class SettingError(InputError):
    """A setting that is wrong; ``field`` is its name (``"alpha"``, ``"learner"``, ...)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


class Settings(TypedDict, total=False):
    """What :func:`resolve_settings` returns (the Q-only keys only for a Q learner;
    ``max_episode_steps`` is ``None`` when no map size was given to default it)."""

    learner: str
    exploration: ExplorationName
    alpha: float
    gamma: float
    hit_penalty: float
    init: InitName
    temperature: dict[str, float] | None
    epsilon: dict[str, float] | None
    seed: int
    max_episodes: int
    max_env_steps: int
    max_episode_steps: int | None
    time_limit: float | None


def _number(value: Any, name: str, *, low: float, high: float, low_open: bool,
            high_open: bool) -> float:  # fmt: skip
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SettingError(name, f"{name} must be a number, got {value!r}")
    value = float(value)
    ok = math.isfinite(value) and (value > low if low_open else value >= low)
    ok = ok and (value < high if high_open else value <= high)
    if not ok:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise SettingError(name, f"{name} must be in {left}{low:g}, {high:g}{right}, got {value!r}")
    return value


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise SettingError(name, f"{name} must be a positive whole number, got {value!r}")
    return int(value)


def _schedule(value: Any, name: str, default: Schedule, upper: float | None) -> dict[str, float]:
    try:
        return Schedule.parse(value, name, default, upper=upper).to_json()
    except InputError as exc:
        raise SettingError(name, str(exc)) from None


def default_episode_steps(kind: str, cells: int) -> int:
    """The default step limit of an episode on a map of ``cells`` cells: a Q learner's episode
    may wander (100 steps a cell, capped); dyna's robot walks at most a few times the map
    before its model proves the goal or its absence."""
    if kind == "q":
        return min(100 * cells + 1000, 10_000_000)
    return 20 * cells + 1000


def learner_spec(learner: Any) -> LearnerSpec:
    """The registered learner named ``learner`` (:class:`SettingError` if there is none)."""
    if not isinstance(learner, str) or learner not in LEARNERS:
        raise SettingError(
            "learner", f"unknown learner {learner!r}; choose one of {', '.join(LEARNERS)}"
        )
    return LEARNERS[learner]


def resolve_settings(learner: str, *, cells: int | None = None, **given: Any) -> Settings:
    """Every setting of ``learner``: the ones ``given`` (checked), the defaults for the rest.

    ``given`` takes the names of :data:`SETTING_NAMES`; ``None`` stands for the default.
    ``cells`` (the map's size) sets the default of ``max_episode_steps``; without it that stays
    ``None`` unless given. Raises :class:`SettingError` naming the first wrong setting.
    """
    spec = learner_spec(learner)
    unknown = set(given) - set(SETTING_NAMES)
    if unknown:
        raise SettingError(
            sorted(unknown)[0], f"unknown training option(s): {', '.join(sorted(unknown))}"
        )
    d = spec.defaults
    out: Settings = {"learner": spec.name}
    exploration = given.get("exploration")
    exploration = d["exploration"] if exploration is None else exploration
    if exploration not in spec.explorations:
        if spec.kind == "dyna":
            raise SettingError(
                "exploration",
                f"exploration {exploration!r} does not apply to learner 'dyna': it takes "
                "exploration 'greedy' only (it explores by optimism, untried moves assumed "
                "free, and acts greedily); leave exploration unset",
            )
        raise SettingError(
            "exploration",
            f"unknown exploration {exploration!r}; choose one of {', '.join(spec.explorations)}",
        )
    out["exploration"] = exploration
    if spec.kind == "dyna":
        named = [k for k in Q_SETTINGS if k != "exploration" and given.get(k) is not None]
        if named:
            raise SettingError(
                named[0],
                f"{', '.join(named)} {'does' if len(named) == 1 else 'do'} not apply to learner "
                "'dyna' (it plans with "
                "undiscounted costs on its learned model): leave it unset",
            )
    else:
        alpha, gamma, penalty, init = (
            given.get(k) for k in ("alpha", "gamma", "hit_penalty", "init")
        )
        out["alpha"] = _number(d["alpha"] if alpha is None else alpha, "alpha",
                               low=0, high=1, low_open=True, high_open=False)  # fmt: skip
        out["gamma"] = _number(d["gamma"] if gamma is None else gamma, "gamma",
                               low=0, high=1, low_open=True, high_open=True)  # fmt: skip
        out["hit_penalty"] = _number(d["hit_penalty"] if penalty is None else penalty,
                                     "hit_penalty", low=0, high=1e6, low_open=False,
                                     high_open=False)  # fmt: skip
        init = d["init"] if init is None else init
        if init not in INITS:
            raise SettingError("init", f"unknown init {init!r}; choose one of {', '.join(INITS)}")
        out["init"] = init
        temperature = given.get("temperature")
        epsilon = given.get("epsilon")
        if temperature is not None and exploration != "boltzmann":
            raise SettingError("temperature", "temperature applies only to exploration='boltzmann'")
        if epsilon is not None and exploration != "epsilon":
            raise SettingError("epsilon", "epsilon applies only to exploration='epsilon'")
        out["temperature"] = None
        out["epsilon"] = None
        if exploration == "boltzmann":
            out["temperature"] = _schedule(temperature, "temperature", TEMPERATURE[init], None)
        elif exploration == "epsilon":
            out["epsilon"] = _schedule(epsilon, "epsilon", EPSILON[init], 1.0)
    seed = given.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise SettingError("seed", f"seed must be a whole number in 0 .. 2**64-1, got {seed!r}")
    out["seed"] = int(seed)
    for name in ("max_episodes", "max_env_steps"):
        value = given.get(name)
        out[name] = _count(d[name] if value is None else value, name)
    steps = given.get("max_episode_steps")
    if steps is None and cells is not None:
        steps = default_episode_steps(spec.kind, cells)
    out["max_episode_steps"] = None if steps is None else _count(steps, "max_episode_steps")
    limit = given.get("time_limit")
    if limit is not None:
        limit = _number(limit, "time_limit", low=0, high=1e9, low_open=True, high_open=False)
    out["time_limit"] = limit
    return out
