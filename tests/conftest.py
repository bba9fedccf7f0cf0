"""Shared fixtures: paths to the examples and to the Moving AI benchmark set."""

from __future__ import annotations

import contextlib
import socket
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
