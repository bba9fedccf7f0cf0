"""A ``qpath bench`` run killed with SIGKILL and started again loses and doubles no row."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qpath.bench import deterministic, read_rows, row_key, run_bench

from .conftest import movingai_file

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")

# A 512x512 map: every row costs at least a cold referee query there (~0.2 s), so the kill lands
# in the middle of the run however fast the learner gets.
MAP = "random512-10-0"
SAMPLE = 6


def complete_lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def group_members(group: int) -> list[int]:
    """Processes of a process group (Linux /proc), to see that no orphaned worker lingers."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, IndexError, ValueError):
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if fields[0] != "Z" and int(fields[2]) == group:
                members.append(int(stat.parent.name))
    return members


def test_a_killed_run_resumes_without_losing_or_doubling_rows(tmp_path):
    scen = str(movingai_file(f"{MAP}.map.scen"))
    out = tmp_path / "rows.jsonl"
    args = [scen, "--solver", "dyna", "--sample", str(SAMPLE), "--seed", "1"]
    command = [sys.executable, "-m", "qpath", "bench", *args, "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 90
        while complete_lines(out) < 2:
            assert proc.poll() is None, f"the run ended before the kill: {proc.stderr.read()!r}"
            assert time.monotonic() < deadline, "no rows after 90 s"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        if Path("/proc").is_dir():  # the orphaned pool workers notice and end themselves
            deadline = time.monotonic() + 20
            while group_members(proc.pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            assert group_members(proc.pid) == []
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stderr.close()
    at_kill = read_rows(out)
    assert 2 <= len(at_kill) < SAMPLE, "the kill did not land in the middle of the run"
    with out.open("a") as file:  # and as if it had died in the middle of writing a row
        file.write('{"scen": "' + scen[:10])

    again = subprocess.run([*command, "--json"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    resumed = json.loads(again.stdout)
    assert resumed["resumed"] == len(at_kill)

    stored = read_rows(out)
    keys = [row_key(r) for r in stored]
    assert len(stored) == SAMPLE and len(set(keys)) == SAMPLE, "a row is lost or doubled"
    assert out.read_text().endswith("}\n")

    whole = run_bench([scen], solvers=["dyna"], sample=SAMPLE, seed=1, workers=2)
    assert [deterministic(r) for r in resumed["rows"]] == [deterministic(r) for r in whole.rows]
    assert sorted(map(deterministic, stored), key=row_key) == [deterministic(r) for r in whole.rows]
    assert [deterministic(s) for s in resumed["summary"]] == [
        deterministic(s) for s in whole.summary
    ]
