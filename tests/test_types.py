"""The package type-checks: mypy over all of src/qpath (configured in pyproject.toml).

``py.typed`` promises users typed signatures; this test keeps the promise honest.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from .conftest import tool_command

ROOT = Path(__file__).resolve().parents[1]


def test_package_type_checks_with_mypy():
    proc = subprocess.run(
        [*tool_command("mypy")], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
