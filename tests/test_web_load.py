"""Load on loopback: 50 clients post trainings at once; every one is answered, nothing is lost.

The server runs as its own process (``python -m qpath.cli.serve``) so that it can be killed hard
(SIGKILL, no shutdown) and started again on the same database.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")
httpx = pytest.importorskip("httpx")

from qpath.maps import generate  # noqa: E402
from qpath.plan import shortest_path  # noqa: E402

from .conftest import free_port  # noqa: E402

CLIENTS = 50
FINAL = {"done", "failed", "cancelled"}


class ServerProcess:
    """``python -m qpath.cli.serve`` on a free loopback port."""

    def __init__(self, db: Path, *extra: str) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = db.with_suffix(f".{self.port}.log")
        with self.log.open("wb") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "qpath.cli.serve", "--host", "127.0.0.1",
                 "--port", str(self.port), "--db", str(db), *extra],
                stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
            )  # fmt: skip
        deadline = time.monotonic() + 60
        while True:
            assert self.process.poll() is None, self.log.read_text()
            try:
                if httpx.get(f"{self.url}/api/info", timeout=2).status_code == 200:
                    return
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline, "the server did not start"
            time.sleep(0.1)

    def kill(self) -> None:
        """SIGKILL the server and its workers (its own process group): no clean shutdown."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(10)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(20)
            except subprocess.TimeoutExpired:
                self.kill()


def _body(index: int) -> dict:
    grid = generate("random", 16, 16, density=0.25, seed=index)
    rows = ["".join("#" if b else "." for b in row) for row in grid.blocked]
    return {
        "name": f"load {index}",
        "map": rows,
        "start": list(grid.start),
        "goal": list(grid.goal),
        "learner": ("q", "dyna", "q-replay")[index % 3],
        "seed": index,
    }


def test_fifty_concurrent_clients_are_all_answered_and_kept_after_a_kill(tmp_path):
    db = tmp_path / "load.db"
    server = ServerProcess(db, "--max-concurrent", "2", "--max-queued", "12", "--time-limit", "20")
    try:
        answers: dict[int, tuple[int, dict]] = {}
        errors: list[str] = []
        barrier = threading.Barrier(CLIENTS)

        def client(index: int) -> None:
            try:
                with httpx.Client(base_url=server.url, timeout=30) as http:
                    barrier.wait(10)
                    response = http.post("/api/runs", json=_body(index))
                    answers[index] = (response.status_code, response.json())
            except (httpx.HTTPError, threading.BrokenBarrierError, ValueError) as exc:
                # raised in this thread it would be lost: recorded, the main thread's
                # `assert not errors` names it (a transport error, a broken barrier, bad JSON)
                errors.append(f"client {index}: {type(exc).__name__}: {exc}")

        threads = [threading.Thread(target=client, args=(i,)) for i in range(CLIENTS)]
        began = time.monotonic()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(60)
        assert not errors, errors[:3]
        assert len(answers) == CLIENTS
        codes = {code for code, _ in answers.values()}
        assert codes <= {202, 429}, codes
        accepted = {i: data["id"] for i, (code, data) in answers.items() if code == 202}
        refused = [data for code, data in answers.values() if code == 429]
        assert accepted, "no training was accepted"
        assert all("busy" in data["detail"] for data in refused)
        assert all(data["status"] == "queued" for code, data in answers.values() if code == 202)
        assert time.monotonic() - began < 30
        print(f"{len(accepted)} accepted, {len(refused)} refused with 429")

        # every accepted training finishes; the server stays up throughout
        finished: dict[int, dict] = {}
        with httpx.Client(base_url=server.url, timeout=30) as http:
            deadline = time.monotonic() + 90
            while len(finished) < len(accepted):
                assert server.process.poll() is None, "the server died"
                assert time.monotonic() < deadline, f"{len(finished)}/{len(accepted)} finished"
                for index, run_id in accepted.items():
                    if index not in finished:
                        run = http.get(f"/api/runs/{run_id}").json()
                        if run["status"] in FINAL:
                            finished[index] = run
                time.sleep(0.2)
            assert http.get("/api/info").status_code == 200
        for index, run in finished.items():
            assert run["status"] == "done", run["error"]
            grid = generate("random", 16, 16, density=0.25, seed=index)
            assert run["result"]["optimal_cost"] == pytest.approx(shortest_path(grid).cost)
    finally:
        server.kill()

    # killed without a shutdown: every finished run is still in the database
    server = ServerProcess(db, "--max-concurrent", "1")
    try:
        with httpx.Client(base_url=server.url, timeout=30) as http:
            listed = http.get("/api/runs", params={"limit": 1000}).json()
            assert listed["total"] == len(accepted)
            kept = {run["id"]: run for run in listed["runs"]}
            for run in finished.values():
                assert kept[run["id"]]["status"] == "done"
                again = http.get(f"/api/runs/{run['id']}").json()
                assert again["result"] == run["result"]
            one = next(iter(finished.values()))["id"]
            assert http.get(f"/api/runs/{one}/q_table.npz").status_code == 200
    finally:
        server.stop()
    assert server.process.returncode == 0, server.log.read_text()
