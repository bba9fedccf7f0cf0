"""The robot table file: a small header and quantised Q-values, at most 2048 bytes.

Layout (little-endian, offsets in bytes)::

    offset  size  field
    0       4     magic  b"QPRT"
    4       1     version (1)
    5       1     state variant id (0 paper, 1 sensors; qpath.robot.variants)
    6       2     number of states (uint16; must be the variant's)
    8       1     number of actions (6)
    9       1     bytes per value: 1 (int8) or 2 (int16)
    10      1     run-time mode: 0 greedy, 1 epsilon, 2 boltzmann (qpath.robot.policy)
    11      1     reserved, 0
    12      2     run-time parameter (uint16): epsilon x 256, or temperature x 16
    14      2     PRNG seed (uint16, nonzero)
    16      4     quantisation scale (float32, finite, > 0): Q = value x scale
    20      4     CRC-32 (zlib.crc32) of bytes 0..19 and of the values
    24      ...   values: states x actions signed integers, row-major (state, then action)

The paper's table is 24 + 128 x 6 = 792 bytes; the ``sensors`` variant 24 + 256 x 6 = 1560 bytes.
:func:`read_table` checks every field and refuses a corrupt file with a :class:`PolicyError`
that says what is wrong.

>>> import numpy as np
>>> from qpath.robot.policy import RuntimePolicy
>>> t = RobotTable("paper", np.zeros((128, 6), dtype=np.int64), 0.5, RuntimePolicy("greedy"))
>>> data = t.to_bytes()
>>> len(data), RobotTable.from_bytes(data).scale
(792, 0.5)
"""

from __future__ import annotations

import math
import os
import struct
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import PolicyError
from .policy import RuntimePolicy
from .variants import Variant, get_variant, variant_by_id

__all__ = [
    "HEADER_SIZE",
    "MAGIC",
    "MAX_FILE_SIZE",
    "VERSION",
    "RobotTable",
    "quantise",
    "read_table",
    "write_table",
]

MAGIC = b"QPRT"
VERSION = 1
N_ACTIONS = 6
MAX_FILE_SIZE = 2048
_HEAD = struct.Struct("<4sBBHBBBBHHf")  # bytes 0..19
_CRC = struct.Struct("<I")
HEADER_SIZE = _HEAD.size + _CRC.size  # 24
_LIMITS = {1: (-127, 127), 2: (-32767, 32767)}
_DTYPES: dict[int, np.dtype[Any]] = {1: np.dtype("<i1"), 2: np.dtype("<i2")}


def quantise(q_values: np.ndarray, value_bytes: int = 1) -> tuple[np.ndarray, float]:
    """Symmetric linear quantisation: ``(integers, scale)`` with ``q ~ integers * scale``.

    The largest magnitude maps to 127 (int8) or 32767 (int16); an all-zero table gets scale 1.
    """
    if value_bytes not in _LIMITS:
        raise PolicyError(f"bytes per value must be 1 (int8) or 2 (int16), got {value_bytes}")
    q = np.asarray(q_values, dtype=np.float64)
    if not np.all(np.isfinite(q)):
        raise PolicyError("the Q-table has non-finite values")
    top = _LIMITS[value_bytes][1]
    peak = float(np.max(np.abs(q))) if q.size else 0.0
    scale = peak / top if peak > 0 else 1.0
    scale = float(np.float32(scale))  # what the file can hold
    values = np.clip(np.rint(q / scale), -top, top).astype(np.int64)
    return values, scale


@dataclass(frozen=True, eq=False)
class RobotTable:
    """A quantised robot table: variant, integer values ``(states, 6)``, scale, run-time policy."""

    variant: Variant
    values: np.ndarray
    scale: float
    policy: RuntimePolicy
    seed: int = 0xACE1
    value_bytes: int = 1

    def __post_init__(self) -> None:
        variant = get_variant(self.variant)
        object.__setattr__(self, "variant", variant)
        values = np.array(self.values, dtype=np.int64, copy=True)
        if values.shape != (variant.n_states, N_ACTIONS):
            raise PolicyError(
                f"a {variant.name} table has shape ({variant.n_states}, {N_ACTIONS}), "
                f"got {values.shape}"
            )
        if self.value_bytes not in _LIMITS:
            raise PolicyError(f"bytes per value must be 1 or 2, got {self.value_bytes}")
        low, high = _LIMITS[self.value_bytes]
        if values.size and (values.min() < low or values.max() > high):
            raise PolicyError(
                f"table values must be in {low}..{high} for {self.value_bytes} byte(s)"
            )
        values.flags.writeable = False
        object.__setattr__(self, "values", values)
        scale = float(np.float32(self.scale))
        if not (math.isfinite(scale) and scale > 0):
            raise PolicyError(f"the quantisation scale must be finite and > 0, got {self.scale}")
        object.__setattr__(self, "scale", scale)
        if not 0 < int(self.seed) <= 0xFFFF:
            raise PolicyError(f"the PRNG seed must be in 1..65535, got {self.seed}")
        object.__setattr__(self, "seed", int(self.seed))
        if not isinstance(self.policy, RuntimePolicy):
            raise PolicyError("policy must be a RuntimePolicy")

    @property
    def q_values(self) -> np.ndarray:
        """The de-quantised values (float)."""
        return self.values * self.scale

    def with_policy(self, policy: RuntimePolicy) -> RobotTable:
        return RobotTable(
            self.variant, self.values, self.scale, policy, self.seed, self.value_bytes
        )

    # --- the file format ---------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        head = _HEAD.pack(
            MAGIC, VERSION, self.variant.id, self.variant.n_states, N_ACTIONS, self.value_bytes,
            self.policy.mode_code, 0, self.policy.param, self.seed, self.scale,
        )  # fmt: skip
        payload = self.values.astype(_DTYPES[self.value_bytes]).tobytes()
        crc = zlib.crc32(payload, zlib.crc32(head))
        data = head + _CRC.pack(crc) + payload
        if len(data) > MAX_FILE_SIZE:
            raise PolicyError(
                f"a {self.variant.name} table with {self.value_bytes}-byte values is "
                f"{len(data)} bytes, over the robot's {MAX_FILE_SIZE}"
            )
        return data

    @classmethod
    def from_bytes(cls, data: bytes, *, source: str = "table") -> RobotTable:
        """Parse and check a table file's bytes; :class:`PolicyError` names what is wrong."""

        def bad(reason: str) -> PolicyError:
            return PolicyError(f"{source}: not a valid robot table: {reason}")

        data = bytes(data)
        if len(data) < HEADER_SIZE:
            raise bad(f"truncated: {len(data)} bytes, the header alone is {HEADER_SIZE}")
        if len(data) > MAX_FILE_SIZE:
            raise bad(f"{len(data)} bytes, more than the {MAX_FILE_SIZE} a robot table may have")
        fields = _HEAD.unpack_from(data)
        magic, version, variant_id, states, actions, value_bytes = fields[:6]
        mode, reserved, param, seed, scale = fields[6:]
        if magic != MAGIC:
            raise bad(f"bad magic {magic!r}, expected {MAGIC!r}")
        if version != VERSION:
            raise bad(f"unsupported version {version} (this qpath reads version {VERSION})")
        if value_bytes not in _LIMITS:
            raise bad(f"bytes per value is {value_bytes}, expected 1 (int8) or 2 (int16)")
        expected_size = HEADER_SIZE + states * actions * value_bytes
        if len(data) < expected_size:
            raise bad(
                f"truncated: {len(data)} bytes, but the header announces {states} states x "
                f"{actions} actions x {value_bytes} byte(s) = {expected_size} bytes"
            )
        if len(data) > expected_size:
            raise bad(
                f"{len(data) - expected_size} trailing bytes after the {expected_size} the "
                "header announces"
            )
        (crc,) = _CRC.unpack_from(data, _HEAD.size)
        actual = zlib.crc32(data[HEADER_SIZE:], zlib.crc32(data[: _HEAD.size]))
        if crc != actual:
            raise bad(
                f"CRC mismatch (stored {crc:08x}, computed {actual:08x}): the file is corrupt"
            )
        try:
            variant = variant_by_id(variant_id)
        except KeyError:
            raise bad(f"unknown state variant id {variant_id}") from None
        if states != variant.n_states:
            raise bad(f"{states} states, but variant {variant.name!r} has {variant.n_states}")
        if actions != N_ACTIONS:
            raise bad(f"{actions} actions, but the robot has {N_ACTIONS}")
        if reserved != 0:
            raise bad(f"reserved byte is {reserved}, expected 0")
        try:
            policy = RuntimePolicy.from_code(mode, param)
        except Exception as exc:  # InputError from the policy's checks
            raise bad(str(exc)) from None
        if seed == 0:
            raise bad("the PRNG seed is 0 (a xorshift generator needs a nonzero seed)")
        if not (math.isfinite(scale) and scale > 0):
            raise bad(f"the quantisation scale {scale} is not a finite positive number")
        values = np.frombuffer(data, dtype=_DTYPES[value_bytes], offset=HEADER_SIZE)
        values = values.reshape(states, actions).astype(np.int64)
        low = _LIMITS[value_bytes][0]
        if values.size and values.min() < low:
            raise bad(f"a value is {values.min()}, below the symmetric range's {low}")
        return cls(variant, values, scale, policy, seed, value_bytes)

    def to_json(self) -> dict:
        return {
            "format": "qpath-robot-table",
            "version": VERSION,
            "variant": self.variant.to_json(),
            "states": self.variant.n_states,
            "actions": N_ACTIONS,
            "value_bytes": self.value_bytes,
            "scale": self.scale,
            "runtime": self.policy.to_json(),
            "prng": {"kind": "xorshift16-7-9-8", "seed": self.seed},
            "values": [[int(v) for v in row] for row in self.values],
            "greedy_actions": [int(np.argmax(row)) for row in self.values],
        }


def write_table(table: RobotTable, path: str | os.PathLike[str]) -> int:
    """Write ``table`` to ``path`` atomically; returns the file size in bytes."""
    from .._atomic import atomic_write_bytes

    data = table.to_bytes()
    atomic_write_bytes(path, data)
    return len(data)


def read_table(path: str | os.PathLike[str]) -> RobotTable:
    """Read and check a table file (:class:`PolicyError` if it is missing or corrupt)."""
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_SIZE + 1)
    except FileNotFoundError:
        raise PolicyError(f"{path}: no such robot table file") from None
    except IsADirectoryError:
        raise PolicyError(f"{path}: is a folder, not a robot table file") from None
    except OSError as exc:
        raise PolicyError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return RobotTable.from_bytes(data, source=str(path))
