"""State variants: which sensor readings make up the robot's state, and how they are numbered.

A variant is an ordered list of *features*, each a small integer reading of the robot's sensors;
the state number is the mixed-radix number of the readings, first feature most significant. The
paper's variant is heading (8) x target bearing (4) x hit wall (2) x hit obstacle (2) = 128
states::

    state = ((heading * 4 + bearing) * 2 + hit_wall) * 2 + hit_obstacle

Features (the ``code`` is what the numba kernels and the table file use):

==========================  ====  ====  ========================================================
feature                     code  size  reading
==========================  ====  ====  ========================================================
``heading``                 0     8     the robot's heading, in move-table order (0 N .. 7 NW)
``bearing``                 1     4     target bearing relative to the heading: 0 front, 1 right,
                                        2 behind, 3 left (:func:`qpath.robot.actions.bearing4`)
``hit_wall``                2     2     1 if the last action was a wall hit (off the map)
``hit_obstacle``            3     2     1 if the last action was an obstacle hit
``bearing8``                4     8     bearing in 8 sectors of 45 degrees centred on the
                                        headings, 0 ahead, clockwise (:func:`bearing8`)
``blocked_<dir>``           8+k   2     1 if a move towards heading + k (k = 0 ahead, 1
                                        ahead_right, 2 right, 3 back_right, 4 back, 5
                                        back_left, 6 left, 7 ahead_left) would be a hit: a
                                        short-range free/blocked sensor (a bumper or an IR
                                        proximity sensor)
==========================  ====  ====  ========================================================

Variants (the ``id`` is stored in the table file):

* ``paper`` (id 0): ``heading, bearing, hit_wall, hit_obstacle`` (128 states);
* ``sensors`` (id 1): ``heading, bearing, blocked_ahead_left, blocked_ahead,
  blocked_ahead_right`` (256 states): three forward free/blocked sensors instead of the two hit
  flags. With int8 values the table is 256 x 6 = 1536 bytes, so it still fits 2 KB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = [
    "FEATURES",
    "RELATIVE_DIRECTIONS",
    "VARIANTS",
    "Feature",
    "Variant",
    "bearing8",
    "get_variant",
    "variant_by_id",
]

RELATIVE_DIRECTIONS: tuple[str, ...] = (
    "ahead",
    "ahead_right",
    "right",
    "back_right",
    "back",
    "back_left",
    "left",
    "ahead_left",
)


@dataclass(frozen=True)
class Feature:
    """One sensor reading: its name (a C identifier), code and number of values."""

    name: str
    code: int
    size: int


FEATURE_HEADING = 0
FEATURE_BEARING = 1
FEATURE_HIT_WALL = 2
FEATURE_HIT_OBSTACLE = 3
FEATURE_BEARING8 = 4
FEATURE_BLOCKED = 8  # + relative direction 0..7

FEATURES: dict[str, Feature] = {
    f.name: f
    for f in (
        Feature("heading", FEATURE_HEADING, 8),
        Feature("bearing", FEATURE_BEARING, 4),
        Feature("hit_wall", FEATURE_HIT_WALL, 2),
        Feature("hit_obstacle", FEATURE_HIT_OBSTACLE, 2),
        Feature("bearing8", FEATURE_BEARING8, 8),
        *(
            Feature(f"blocked_{d}", FEATURE_BLOCKED + k, 2)
            for k, d in enumerate(RELATIVE_DIRECTIONS)
        ),
    )
}


@dataclass(frozen=True)
class Variant:
    """A state variant: a name, a file id and its features (most significant first)."""

    name: str
    id: int
    features: tuple[Feature, ...]
    description: str

    @property
    def n_states(self) -> int:
        return math.prod(f.size for f in self.features)

    @property
    def feature_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features)

    @property
    def codes(self) -> np.ndarray:
        """Feature codes as an int64 array (what the numba kernels take)."""
        return np.array([f.code for f in self.features], dtype=np.int64)

    @property
    def sizes(self) -> np.ndarray:
        return np.array([f.size for f in self.features], dtype=np.int64)

    def encode(self, **readings: int) -> int:
        """State number of the named readings (every feature must be given, in range)."""
        missing = [n for n in self.feature_names if n not in readings]
        extra = sorted(set(readings) - set(self.feature_names))
        if missing or extra:
            raise InputError(
                f"variant {self.name!r} takes the readings {', '.join(self.feature_names)}"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(extra)}" if extra else "")
            )
        state = 0
        for f in self.features:
            value = int(readings[f.name])
            if not 0 <= value < f.size:
                raise InputError(f"{f.name} must be in 0..{f.size - 1}, got {value}")
            state = state * f.size + value
        return state

    def decode(self, state: int) -> dict[str, int]:
        """The readings of state number ``state`` (inverse of :meth:`encode`)."""
        if not 0 <= int(state) < self.n_states:
            raise InputError(f"state must be in 0..{self.n_states - 1}, got {state}")
        state = int(state)
        values: dict[str, int] = {}
        for f in reversed(self.features):
            state, values[f.name] = divmod(state, f.size)
        return {n: values[n] for n in self.feature_names}

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "id": self.id,
            "states": self.n_states,
            "features": [{"name": f.name, "size": f.size} for f in self.features],
            "description": self.description,
        }


def _variant(name: str, id: int, names: tuple[str, ...], description: str) -> Variant:
    return Variant(name, id, tuple(FEATURES[n] for n in names), description)


VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        _variant(
            "paper",
            0,
            ("heading", "bearing", "hit_wall", "hit_obstacle"),
            "the paper's state: heading x target bearing x hit wall x hit obstacle",
        ),
        _variant(
            "sensors",
            1,
            ("heading", "bearing", "blocked_ahead_left", "blocked_ahead", "blocked_ahead_right"),
            "heading x target bearing x three forward free/blocked sensors",
        ),
    )
}


def get_variant(name: str | Variant) -> Variant:
    """The variant called ``name`` (or ``name`` itself if it is a :class:`Variant`)."""
    if isinstance(name, Variant):
        return name
    try:
        return VARIANTS[name]
    except KeyError:
        raise InputError(
            f"unknown state variant {name!r}; choose one of {', '.join(VARIANTS)}"
        ) from None


def variant_by_id(variant_id: int) -> Variant:
    """The variant with file id ``variant_id``; :class:`KeyError` if there is none."""
    for v in VARIANTS.values():
        if v.id == variant_id:
            return v
    raise KeyError(variant_id)


def bearing8(ahead: int, right: int) -> int:
    """Sector (0 ahead, clockwise, 45 degrees each) of a vector given in the robot frame.

    Exact in integers: a vector is within 22.5 degrees of an axis when
    ``(|minor| + |major|)**2 < 2 * major**2`` (``tan 22.5 = sqrt 2 - 1``), which never ties.
    """
    a, b = abs(ahead), abs(right)
    if (a + b) ** 2 < 2 * a * a:
        return 0 if ahead > 0 else 4
    if (a + b) ** 2 < 2 * b * b:
        return 2 if right > 0 else 6
    if ahead > 0:
        return 1 if right > 0 else 7
    if ahead < 0:
        return 3 if right > 0 else 5
    return 0  # the zero vector (on the goal)
