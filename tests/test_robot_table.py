"""The binary robot table file: <= 2048 bytes, every field checked, corrupt files refused."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from qpath.errors import PolicyError
from qpath.robot.policy import RuntimePolicy
from qpath.robot.table import (
    HEADER_SIZE,
    MAX_FILE_SIZE,
    RobotTable,
    quantise,
    read_table,
    write_table,
)


def _table(variant="paper", policy=None, value_bytes=1, seed=0xACE1) -> RobotTable:
    n = {"paper": 128, "sensors": 256}[variant]
    top = 127 if value_bytes == 1 else 32767
    values = np.random.default_rng(1).integers(-top, top + 1, size=(n, 6))
    policy = RuntimePolicy("boltzmann", 12.5) if policy is None else policy
    return RobotTable(variant, values, 0.037, policy, seed, value_bytes)


def _recrc(data: bytearray) -> bytes:
    crc = zlib.crc32(bytes(data[HEADER_SIZE:]), zlib.crc32(bytes(data[:20])))
    data[20:24] = struct.pack("<I", crc)
    return bytes(data)


@pytest.mark.parametrize(
    ("variant", "value_bytes", "size"),
    [("paper", 1, 792), ("sensors", 1, 1560), ("paper", 2, 1560)],
    ids=["paper-int8", "sensors-int8", "paper-int16"],
)
def test_table_file_is_at_most_2048_bytes_and_round_trips(tmp_path, variant, value_bytes, size):
    table = _table(variant, value_bytes=value_bytes)
    path = tmp_path / "t.bin"
    assert write_table(table, path) == size <= MAX_FILE_SIZE
    assert path.stat().st_size == size
    back = read_table(path)
    assert back.variant.name == variant and back.value_bytes == value_bytes
    assert np.array_equal(back.values, table.values)
    assert back.scale == pytest.approx(0.037) and back.seed == 0xACE1
    assert back.policy.mode == "boltzmann" and back.policy.param == table.policy.param


def test_header_holds_magic_version_counts_scale_and_crc():
    data = _table().to_bytes()
    magic, version, variant, states, actions, value_bytes, mode, _, param, seed, scale = (
        struct.unpack_from("<4sBBHBBBBHHf", data)
    )
    assert (magic, version, variant, states, actions, value_bytes) == (b"QPRT", 1, 0, 128, 6, 1)
    assert (mode, param, seed) == (2, 200, 0xACE1)
    assert scale == pytest.approx(0.037)
    (crc,) = struct.unpack_from("<I", data, 20)
    assert crc == zlib.crc32(data[24:], zlib.crc32(data[:20]))


def test_int16_sensors_table_is_refused_because_it_does_not_fit():
    with pytest.raises(PolicyError, match="over the robot's 2048"):
        _table("sensors", value_bytes=2).to_bytes()


def _corrupt(kind: str) -> bytes:
    data = bytearray(_table().to_bytes())
    if kind == "bad magic":
        data[0:4] = b"QPRX"
        return bytes(data)
    if kind == "bad crc":
        data[100] ^= 0x01
        return bytes(data)
    if kind == "crc field":
        data[21] ^= 0xFF
        return bytes(data)
    if kind == "truncated header":
        return bytes(data[:10])
    if kind == "truncated values":
        return bytes(data[:-1])
    if kind == "trailing bytes":
        return bytes(data) + b"\0"
    if kind == "wrong state count":
        data[6:8] = struct.pack("<H", 64)
        return _recrc(data[: HEADER_SIZE + 64 * 6])
    if kind == "wrong action count":
        data[8] = 4
        return _recrc(data[: HEADER_SIZE + 128 * 4])
    if kind == "bad version":
        data[4] = 9
        return _recrc(data)
    if kind == "unknown variant":
        data[5] = 77
        return _recrc(data)
    if kind == "bad value size":
        data[9] = 3
        return _recrc(data)
    if kind == "bad mode":
        data[10] = 5
        return _recrc(data)
    if kind == "zero seed":
        data[14:16] = b"\0\0"
        return _recrc(data)
    if kind == "bad scale":
        data[16:20] = struct.pack("<f", float("nan"))
        return _recrc(data)
    if kind == "reserved":
        data[11] = 1
        return _recrc(data)
    if kind == "too long":
        return bytes(data) + bytes(MAX_FILE_SIZE)
    raise AssertionError(kind)


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("bad magic", "bad magic"),
        ("bad crc", "CRC mismatch"),
        ("crc field", "CRC mismatch"),
        ("truncated header", "truncated: 10 bytes"),
        ("truncated values", "truncated: 791 bytes"),
        ("trailing bytes", "1 trailing bytes"),
        ("wrong state count", "64 states, but variant 'paper' has 128"),
        ("wrong action count", "4 actions, but the robot has 6"),
        ("bad version", "unsupported version 9"),
        ("unknown variant", "unknown state variant id 77"),
        ("bad value size", "bytes per value is 3"),
        ("bad mode", "unknown run-time mode code 5"),
        ("zero seed", "PRNG seed is 0"),
        ("bad scale", "scale nan"),
        ("reserved", "reserved byte"),
        ("too long", "more than the 2048"),
    ],
)
def test_corrupt_table_files_are_refused_with_a_clear_message(tmp_path, kind, message):
    path = tmp_path / "bad.bin"
    path.write_bytes(_corrupt(kind))
    with pytest.raises(PolicyError, match="not a valid robot table") as info:
        read_table(path)
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_missing_table_file_is_a_policy_error(tmp_path):
    with pytest.raises(PolicyError, match="no such robot table file"):
        read_table(tmp_path / "absent.bin")


def test_quantise_maps_the_largest_magnitude_to_the_int_range():
    q = np.array([[1.0, -2.0, 0.5], [0.0, 0.25, 2.0]])
    values, scale = quantise(q, 1)
    assert values.max() == 127 and values.min() == -127
    assert np.allclose(values * scale, q, atol=scale / 2 + 1e-9)
    values16, scale16 = quantise(q, 2)
    assert values16.max() == 32767 and scale16 < scale
    zeros, one = quantise(np.zeros((2, 3)))
    assert one == 1.0 and not zeros.any()
