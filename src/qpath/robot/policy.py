"""The robot's run-time policy: integer arithmetic and a 16-bit PRNG, bit for bit the C code.

The paper's state is heavily aliased (many places look the same), so a greedy deterministic table
loops; the robot therefore *samples* its action, driven by a tiny on-chip PRNG. Everything here
is integer arithmetic that an 8051 does in a few dozen cycles, and
:func:`qpath.robot.export.export_c` emits exactly these steps.

PRNG
    16-bit xorshift with shifts (7, 9, 8) (a linear-feedback shift register generator; every
    nonzero 16-bit state is on one cycle of length 65535)::

        x ^= x << 7;  x ^= x >> 9;  x ^= x << 8;      (16-bit unsigned arithmetic)

    The state advances once per decision in the ``epsilon`` and ``boltzmann`` modes and never in
    ``greedy``.

Modes (``row`` is the table row of the state: 6 signed integers)
    ``greedy`` (0)
        the first action with the largest value.
    ``epsilon`` (1), parameter ``p`` in 0..256 (the probability times 256)
        draw ``x``; if ``(x >> 8) < p`` the action is ``((x & 0xFF) * 6) >> 8`` (uniform), else
        greedy.
    ``boltzmann`` (2), parameter ``t`` = temperature x 16 (in table units)
        draw ``x``; ``w[a] = LUT[best - row[a]]`` (0 where the difference is past the LUT's
        end), with ``LUT[d] = round(255 * exp(-d / (t / 16)))`` cut before its first zero (at
        most 256 entries, ``LUT[0] = 255``); ``total = sum(w)``; ``r = (x * total) >> 16``; the
        action is the first ``a`` whose running sum of ``w`` exceeds ``r``. This is the paper's
        Boltzmann rule ``p(a) ~ exp(Q(s, a) / T)`` in fixed point.

>>> policy = RuntimePolicy("epsilon", 0.25)
>>> policy.param, policy.mode_code
(64, 1)
>>> rng = Xorshift16(0xACE1)
>>> [rng.next() for _ in range(3)]
[54031, 61861, 5940]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from ..errors import InputError
from .variants import Variant

__all__ = [
    "MODES",
    "RobotPolicy",
    "RuntimeMode",
    "RuntimePolicy",
    "Xorshift16",
    "boltzmann_lut",
    "decide",
    "greedy_action",
]

RuntimeMode = Literal["greedy", "epsilon", "boltzmann"]
MODES: tuple[RuntimeMode, ...] = ("greedy", "epsilon", "boltzmann")

#: Fixed-point scale of the Boltzmann temperature in the table file (4 fractional bits).
TEMPERATURE_ONE = 16
#: Scale of the epsilon probability (8 bits).
EPSILON_ONE = 256
_LUT_MAX = 256


class Xorshift16:
    """The robot's PRNG: 16-bit xorshift (7, 9, 8); ``seed`` must be nonzero."""

    def __init__(self, seed: int) -> None:
        seed = int(seed)
        if not 0 < seed <= 0xFFFF:
            raise InputError(f"the PRNG seed must be in 1..65535, got {seed}")
        self.state = seed

    def next(self) -> int:
        x = self.state
        x ^= (x << 7) & 0xFFFF
        x ^= x >> 9
        x ^= (x << 8) & 0xFFFF
        self.state = x
        return x


def boltzmann_lut(temperature: float) -> np.ndarray:
    """``LUT[d] = round(255 * exp(-d / temperature))`` up to (not including) its first zero."""
    if not (math.isfinite(temperature) and temperature > 0):
        raise InputError(f"the Boltzmann temperature must be > 0, got {temperature}")
    values = []
    for d in range(_LUT_MAX):
        w = math.floor(255.0 * math.exp(-d / temperature) + 0.5)
        if w == 0:
            break
        values.append(w)
    return np.array(values, dtype=np.int64)


@dataclass(frozen=True)
class RuntimePolicy:
    """How the robot picks an action from its table row: ``greedy``, ``epsilon`` or ``boltzmann``.

    ``value`` is the exploration probability (``epsilon``) or the temperature in table units
    (``boltzmann``); it is stored in fixed point (:attr:`param`), and the fixed-point value is
    what both Python and C use.
    """

    mode: RuntimeMode = "boltzmann"
    value: float = 8.0
    lut: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError(
                f"unknown run-time mode {self.mode!r}; choose one of {', '.join(MODES)}"
            )
        value = float(self.value)
        if self.mode == "epsilon" and not 0.0 <= value <= 1.0:
            raise InputError(f"epsilon must be in [0, 1], got {value}")
        if self.mode == "boltzmann" and not (math.isfinite(value) and 0 < value <= 4095):
            raise InputError(f"the Boltzmann temperature must be in (0, 4095], got {value}")
        object.__setattr__(self, "value", value)
        lut = (
            boltzmann_lut(self.param / TEMPERATURE_ONE)
            if self.mode == "boltzmann"
            else np.zeros(0, dtype=np.int64)
        )
        lut.flags.writeable = False
        object.__setattr__(self, "lut", lut)

    @property
    def mode_code(self) -> int:
        return MODES.index(self.mode)

    @property
    def param(self) -> int:
        """The fixed-point parameter stored in the table file (uint16)."""
        if self.mode == "epsilon":
            return round(self.value * EPSILON_ONE)
        if self.mode == "boltzmann":
            return max(1, round(self.value * TEMPERATURE_ONE))
        return 0

    @classmethod
    def from_code(cls, mode_code: int, param: int) -> RuntimePolicy:
        """The policy stored as ``(mode_code, param)`` in a table file."""
        if not 0 <= mode_code < len(MODES):
            raise InputError(f"unknown run-time mode code {mode_code}")
        mode = MODES[mode_code]
        if mode == "epsilon":
            if not 0 <= param <= EPSILON_ONE:
                raise InputError(f"epsilon parameter {param} is out of 0..{EPSILON_ONE}")
            return cls(mode, param / EPSILON_ONE)
        if mode == "boltzmann":
            if not 1 <= param <= 0xFFFF:
                raise InputError(f"Boltzmann temperature parameter {param} is out of 1..65535")
            return cls(mode, param / TEMPERATURE_ONE)
        return cls("greedy", 0.0)

    def describe(self) -> str:
        if self.mode == "epsilon":
            return f"epsilon {self.param}/{EPSILON_ONE}"
        if self.mode == "boltzmann":
            return f"boltzmann T={self.param / TEMPERATURE_ONE:g}"
        return "greedy"

    def to_json(self) -> dict:
        return {
            "mode": self.mode,
            "value": self.value,
            "param": self.param,
            "lut": [int(v) for v in self.lut],
        }


def greedy_action(row: Sequence[int]) -> int:
    """The first action with the largest value."""
    best = 0
    for a in range(1, len(row)):
        if row[a] > row[best]:
            best = a
    return best


def decide(row: Sequence[int], policy: RuntimePolicy, rng: Xorshift16) -> int:
    """One run-time decision for a table row (advances ``rng`` unless greedy)."""
    row = [int(v) for v in row]
    n = len(row)
    if policy.mode == "greedy":
        return greedy_action(row)
    x = rng.next()
    if policy.mode == "epsilon":
        if (x >> 8) < policy.param:
            return ((x & 0xFF) * n) >> 8
        return greedy_action(row)
    lut = policy.lut
    best = max(row)
    weights = [int(lut[best - v]) if best - v < lut.size else 0 for v in row]
    threshold = (x * sum(weights)) >> 16
    acc = 0
    for a, w in enumerate(weights):
        acc += w
        if threshold < acc:
            return a
    raise AssertionError("unreachable: the threshold is below the total weight")


class TableLike(Protocol):
    """What a :class:`RobotPolicy` reads of its :class:`~qpath.robot.table.RobotTable` (named by
    this protocol because :mod:`qpath.robot.table` imports this module)."""

    @property
    def variant(self) -> Variant: ...
    @property
    def values(self) -> np.ndarray: ...
    @property
    def policy(self) -> RuntimePolicy: ...
    @property
    def seed(self) -> int: ...


class RobotPolicy:
    """A table plus its run-time policy and PRNG: what the robot's firmware does, in Python.

    >>> from qpath.robot.table import RobotTable
    >>> import numpy as np
    >>> table = RobotTable("paper", np.zeros((128, 6), dtype=np.int64), 1.0,
    ...                    RuntimePolicy("greedy"), seed=1)
    >>> RobotPolicy(table).action(heading=0, bearing=0, hit_wall=0, hit_obstacle=0)
    0
    """

    def __init__(
        self, table: TableLike, *, seed: int | None = None, runtime: RuntimePolicy | None = None
    ) -> None:
        self.table = table
        self.runtime = table.policy if runtime is None else runtime
        self.rng = Xorshift16(table.seed if seed is None else seed)

    def decide(self, state: int) -> int:
        """The action for state number ``state`` (advances the PRNG unless greedy)."""
        n = self.table.variant.n_states
        if not 0 <= int(state) < n:
            raise InputError(f"state must be in 0..{n - 1}, got {state}")
        return decide(self.table.values[int(state)], self.runtime, self.rng)

    def action(self, **readings: int) -> int:
        """The action for named sensor readings (the C function ``policy(...)``)."""
        return self.decide(self.table.variant.encode(**readings))
