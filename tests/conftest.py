"""Shared fixtures: paths to the examples and to the Moving AI benchmark set."""

from __future__ import annotations

import contextlib
import shutil
import socket
import sys
import threading
import time
from collections.abc import Iterator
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


def free_port() -> int:
    """A TCP port on loopback that nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def serve_in_thread(app) -> Iterator[str]:
    """Serve an ASGI ``app`` with uvicorn on a free loopback port in a thread; yield its URL."""
    uvicorn = pytest.importorskip("uvicorn")
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        assert time.monotonic() < deadline and thread.is_alive(), "the server did not start"
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(20)


def bench_main(*argv: str) -> int:
    """``qpath bench ARGV`` in-process; returns the exit code (output on stdout / stderr)."""
    from qpath.cli import main

    return main(["bench", *argv])


# --- the paper's maps and a path check, shared by the learner tests ----------------------------
PAPER_10X10_ROWS = [
    "..........",
    "..........",
    "..#.......",
    "S.#......G",
    "..#.......",
    "..#.......",
    "..........",
    "..........",
    "..........",
    "..........",
]


def paper_8x8():
    """The paper's first example: empty 8x8, start node 50 = (6, 2), goal node 6 = (0, 6)."""
    from qpath.grid import Grid

    return Grid.empty(8, 8, start=(6, 2), goal=(0, 6))


def paper_10x10():
    """The paper's second example as in examples/paper-10x10.txt: goal node 39 = (3, 9), a wall
    of four obstacles across the straight line from the start."""
    import numpy as np

    from qpath.grid import Grid

    blocked = np.array([[ch == "#" for ch in row] for row in PAPER_10X10_ROWS])
    return Grid(blocked, start=(3, 0), goal=(3, 9))


def is_legal(grid, path, corner_cutting: bool = False) -> bool:
    """Whether every step of ``path`` (cells) is a legal move of ``grid``."""
    import itertools

    for here, there in itertools.pairwise(path):
        moves = dict((cell, m) for m, cell in grid.neighbors(here, corner_cutting=corner_cutting))
        if there not in moves:
            return False
    return True


def tool_command(name: str) -> list[str]:
    """The command of a test tool (ruff, mypy, lint-imports): beside this Python, else on PATH."""
    exe = Path(sys.executable).with_name(name)
    if exe.exists():
        return [str(exe)]
    found = shutil.which(name)
    if found is None:
        pytest.fail(f"{name} is not installed: install the test extras (pip install -e '.[test]')")
    return [found]
