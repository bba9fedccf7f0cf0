"""The robot's downloads: its compact table (binary, JSON), the C firmware, a run's motion plan.

The robot's table (:mod:`qpath.robot`) is egocentric and map-independent: it is learned once per
state variant and seed over a curriculum of generated maps, not from a run. The server learns it
on the first request in a process of its own (``python -m qpath.web.worker --robot-table``, a
few seconds), checks it, and keeps it in the database. A run's motion plan is the stepper
commands that drive its learned path (:func:`qpath.robot.motion.plan_path`).

(No ``from __future__ import annotations`` here: the routes' parameter types are built at run
time, and FastAPI must see them as objects, not as names to resolve.)
"""

import importlib.util
import io
import json
import subprocess
import sys
import threading
import zipfile
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias

from fastapi import APIRouter, Query
from fastapi import Path as PathParam
from fastapi.exceptions import HTTPException
from fastapi.responses import Response

from .deps import StoreDep, find_run
from .store import Store

__all__ = ["robot_available", "robot_downloads", "robot_router"]

#: Seconds the server waits for a robot table to be learned.
ROBOT_TABLE_TIMEOUT = 180.0
#: The robot table offered with every finished run.
DEFAULT_VARIANT = "paper"


def robot_available() -> bool:
    """Whether :mod:`qpath.robot` with its table, export and motion modules is installed."""
    try:
        return all(
            importlib.util.find_spec(f"qpath.robot.{name}") is not None
            for name in ("table", "train", "export", "motion")
        )
    except ImportError:
        return False


def robot_downloads(record: dict[str, Any]) -> list[dict[str, str]]:
    """The robot's files listed with a finished run."""
    if not robot_available():
        return []
    items = []
    result = record.get("result") or {}
    if result.get("reached_goal"):
        items.append(
            {"label": "robot motion .json", "href": f"/api/runs/{record['id']}/robot/motion.json"}
        )
    base = f"/api/robot/{DEFAULT_VARIANT}"
    items += [
        {"label": "robot table .bin", "href": f"{base}/table.bin"},
        {"label": "robot table .json", "href": f"{base}/table.json"},
        {"label": "robot C firmware .zip", "href": f"{base}/firmware.zip"},
    ]
    return items


def robot_router() -> APIRouter | None:
    """``/api/robot/...`` and ``/api/runs/{id}/robot/motion.json`` (None without qpath.robot)."""
    if not robot_available():
        return None
    from ..robot.export import c_sources, table_json
    from ..robot.motion import plan_path
    from ..robot.table import RobotTable
    from ..robot.variants import VARIANTS
    from .files import attachment

    if TYPE_CHECKING:
        variant_type: TypeAlias = str
    else:  # the variants' names, as an enum in /docs
        variant_type = Literal[tuple(VARIANTS)]
    seed_type = Annotated[int, Query(ge=0, le=2**31 - 1, description="training seed")]
    run_id_type = Annotated[int, PathParam(ge=1, le=2**53, description="run id")]
    building = threading.Lock()  # one table is learned at a time: it takes a core
    router = APIRouter(tags=["downloads"])

    def table(store: Store, variant: str, seed: int) -> RobotTable:
        data = store.robot_table(variant, seed)
        if data is None:
            with building:
                data = store.robot_table(variant, seed)
                if data is None:
                    data = _learn_table(variant, seed)
                    RobotTable.from_bytes(data, source="the learned table")  # checked first
                    store.put_robot_table(variant, seed, data)
        return RobotTable.from_bytes(data, source=f"robot table {variant}/{seed}")

    @router.get("/api/robot/{variant}/table.bin")
    def robot_table_bin(variant: variant_type, store: StoreDep, seed: seed_type = 0) -> Response:
        """The robot's binary table (at most 2048 bytes), learned on first use and kept."""
        data = table(store, variant, seed).to_bytes()
        return attachment(data, "application/octet-stream", f"robot-{variant}-{seed}.bin")

    @router.get("/api/robot/{variant}/table.json")
    def robot_table_json(variant: variant_type, store: StoreDep, seed: seed_type = 0) -> Response:
        """The robot's table as JSON: values, run-time policy, actions, motion constants."""
        text = json.dumps(table_json(table(store, variant, seed)), indent=1) + "\n"
        return attachment(text.encode(), "application/json", f"robot-{variant}-{seed}.json")

    @router.get("/api/robot/{variant}/firmware.zip")
    def robot_firmware(variant: variant_type, store: StoreDep, seed: seed_type = 0) -> Response:
        """The C export for an 8051 (``qpath_robot.c`` and ``.h``; gcc and sdcc compile it)."""
        header, source = c_sources(table(store, variant, seed), name="qpath_robot")
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("qpath_robot.h", header)
            archive.writestr("qpath_robot.c", source)
        return attachment(
            buffer.getvalue(), "application/zip", f"robot-{variant}-{seed}-firmware.zip"
        )

    @router.get("/api/runs/{run_id}/robot/motion.json")
    def robot_motion(run_id: run_id_type, store: StoreDep) -> Response:
        """Stepper commands and timing that drive the run's learned path (robot facing north)."""
        record = find_run(store, run_id)
        result = record.get("result") or {}
        if record["status"] != "done" or not result.get("reached_goal"):
            raise HTTPException(409, f"run {run_id} has no learned path to the goal")
        plan = plan_path([tuple(cell) for cell in result["path"]], heading=0)
        text = json.dumps({"run": run_id, "path": result["path"], **plan.to_json()}, indent=1)
        return attachment(text.encode(), "application/json", f"run-{run_id}-motion.json")

    return router


def _learn_table(variant: str, seed: int) -> bytes:
    command = [sys.executable, "-m", "qpath.web.worker", "--robot-table", variant, str(seed)]
    try:
        done = subprocess.run(
            command, capture_output=True, timeout=ROBOT_TABLE_TIMEOUT, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired:
        raise HTTPException(503, "learning the robot table took too long; try again") from None
    if done.returncode != 0 or not done.stdout:
        reason = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
        raise HTTPException(500, f"learning the robot table failed: {reason[0][:300]}")
    return done.stdout
