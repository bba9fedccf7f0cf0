"""The package type-checks: mypy over all of src/qpath (configured in pyproject.toml).

``py.typed`` promises users typed signatures; this test keeps the promise honest.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _mypy() -> list[str]:
    exe = Path(sys.executable).with_name("mypy")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("mypy")
    if found is None:
        pytest.fail("mypy is not installed: install the test extras (pip install -e '.[test]')")
    return [found]


def test_package_type_checks_with_mypy():
    proc = subprocess.run([*_mypy()], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
