"""Shared fixtures: paths to the examples and to the Moving AI benchmark set."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
MOVINGAI = ROOT.parent / "shared" / "benchmarks" / "movingai"

SMALL_MAPS = ("arena", "den201d", "lak104d")
LARGE_MAPS = ("lak303d", "maze512-1-0", "random512-10-0", "8room_000", "AR0011SR", "Berlin_0_256")


def movingai_file(name: str) -> Path:
    """Path of a file in ../shared/benchmarks/movingai, skipping the test when it is absent."""
    path = MOVINGAI / name
    if not path.exists():
        pytest.skip(f"Moving AI benchmark file {path} not present")
    return path
