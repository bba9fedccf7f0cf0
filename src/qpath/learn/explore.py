"""Exploration: a seeded random generator, the action selection rules, their schedules.

The selection itself is written out inside :func:`qpath.learn.qlearning.q_chunk` (per step, no
nested calls); this module holds the generator, the rule codes and the schedules.

* ``boltzmann`` (the paper's eq. 4): ``p(a) ∝ exp(Q(s, a) / T)``, computed stably as
  ``exp((Q - max Q) / T)``; ``T`` follows a :class:`Schedule` (``T0``, decay per episode, floor).
* ``epsilon``: with probability ``epsilon`` a uniformly random move, else a greedy one;
  ``epsilon`` follows a :class:`Schedule` too.
* ``greedy``: the best move; ties among best moves are broken by the random generator.

The generator is splitmix64, implemented here as numba functions (the kernels keep its state in
a local ``uint64`` and store it back in a one-element array between chunks): the same seed gives
the same run, whatever numpy's or numba's global generators do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba as nb
import numpy as np

from ..errors import InputError

__all__ = ["EXPLORATIONS", "ExplorationName", "Schedule", "new_rng"]

ExplorationName = Literal["boltzmann", "epsilon", "greedy"]
EXPLORATIONS: tuple[ExplorationName, ...] = ("boltzmann", "epsilon", "greedy")
#: Kernel codes of the exploration rules.
GREEDY, BOLTZMANN, EPSILON = 0, 1, 2
EXPLORATION_CODE = {"greedy": GREEDY, "boltzmann": BOLTZMANN, "epsilon": EPSILON}

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


def new_rng(seed: int) -> np.ndarray:
    """The generator state for ``seed`` (a one-element ``uint64`` array)."""
    return np.array([int(seed) % (1 << 64)], dtype=np.uint64)


@nb.njit(cache=True)
def splitmix(x):
    """One splitmix64 step on a scalar state: ``(new_state, 64 random bits)``.

    Scalar-only, so hot loops can keep the state in a local variable (no array traffic).
    """
    x = x + _GOLDEN
    z = (x ^ (x >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return x, z ^ (z >> _S31)


@nb.njit(cache=True)
def bits_to_unit(bits):
    """A float uniform in [0, 1) from 64 random bits."""
    return float(bits >> _S11) * _TO_UNIT


@nb.njit(cache=True)
def rng_next(state):
    """Next 64 random bits (splitmix64)."""
    z = state[0] + _GOLDEN
    state[0] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@nb.njit(cache=True)
def rng_uniform(state):
    """A float uniform in [0, 1)."""
    return float(rng_next(state) >> _S11) * _TO_UNIT


@dataclass(frozen=True)
class Schedule:
    """A value decaying per episode: ``max(floor, start * decay ** episode)``."""

    start: float
    decay: float = 1.0
    floor: float = 0.0

    @classmethod
    def parse(
        cls, value: object, name: str, default: Schedule, *, upper: float | None = None
    ) -> Schedule:
        """Read ``value``: ``None`` (``default``), a number (the start value, default decay and
        floor, the floor capped at the start), or ``(start, decay, floor)``."""
        if value is None:
            return default
        if isinstance(value, Schedule):
            parts = (value.start, value.decay, value.floor)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            parts = (float(value), default.decay, min(default.floor, float(value)))
        elif isinstance(value, (tuple, list)) and len(value) == 3:
            parts = tuple(value)
        else:
            raise InputError(
                f"{name} must be a number or a (start, decay per episode, floor) triple, "
                f"got {value!r}"
            )
        try:
            start, decay, floor = (float(v) for v in parts)
        except (TypeError, ValueError):
            raise InputError(f"{name} schedule values must be numbers, got {value!r}") from None
        if any(isinstance(v, bool) for v in parts) or not all(
            math.isfinite(v) for v in (start, decay, floor)
        ):
            raise InputError(f"{name} schedule values must be finite numbers, got {value!r}")
        if start < 0 or (upper is not None and start > upper):
            bound = f"0..{upper:g}" if upper is not None else ">= 0"
            raise InputError(f"{name} start value must be in {bound}, got {start:g}")
        if not 0.0 < decay <= 1.0:
            raise InputError(f"{name} decay per episode must be in (0, 1], got {decay:g}")
        if not 0.0 <= floor <= start:
            raise InputError(f"{name} floor must be in 0..start ({start:g}), got {floor:g}")
        return cls(start, decay, floor)

    def as_array(self) -> np.ndarray:
        """``[current, decay, floor]`` as the kernels keep it (current starts at ``start``)."""
        return np.array([self.start, self.decay, self.floor], dtype=np.float64)

    def to_json(self) -> dict:
        return {"start": self.start, "decay": self.decay, "floor": self.floor}
