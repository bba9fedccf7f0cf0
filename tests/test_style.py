"""The code base stays lint- and format-clean (ruff, configured in pyproject.toml)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from .conftest import tool_command

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("args", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff_is_clean(args):
    folders = [name for name in ("src", "tests", "benchmarks") if (ROOT / name).is_dir()]
    proc = subprocess.run(
        [*tool_command("ruff"), *args, *folders], cwd=ROOT, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
