"""``GET /api/runs/{id}/events``: a run's progress as server-sent events, then one ``end``.

The stream polls the runner's live board (in memory) five times a second and sends a
``progress`` event when the run's state changed, a keep-alive comment every 15 s, and the run as
``GET /api/runs/{id}`` gives it once it is finished.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from typing import Any

from fastapi import APIRouter, Request
from fastapi.encoders import jsonable_encoder
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from ..deps import RunId, RunnerDep, StoreDep, find_run
from ..runner import Runner
from ..store import FINISHED_STATUSES, Store
from ..views import run_out

__all__ = ["router"]

router = APIRouter(tags=["runs"])


@router.get(
    "/api/runs/{run_id}/events",
    response_class=StreamingResponse,
    responses={200: {"content": {"text/event-stream": {}}}},
)
async def run_events(
    run_id: RunId, request: Request, store: StoreDep, runner: RunnerDep
) -> StreamingResponse:
    """Server-sent events: ``progress`` while the run is active, then one ``end``.

    ``progress`` data: ``{"status", "progress": {episodes, env_steps, seconds},
    "curve": {...} | null, "path": [[row, col], ...] | null}``; ``end`` data: the run as
    ``GET /api/runs/{id}`` gives it.
    """
    await run_in_threadpool(find_run, store, run_id)
    return StreamingResponse(
        _event_stream(run_id, request, store, runner),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
    )


async def _event_stream(
    run_id: int, request: Request, store: Store, runner: Runner
) -> AsyncIterator[str]:
    yield "retry: 2000\n\n"
    version = -1
    last_beat = time.monotonic()
    while True:
        if await request.is_disconnected():
            return
        live = runner.live.get(run_id)
        if live is None or live.status in FINISHED_STATUSES:
            record = await run_in_threadpool(store.get_run, run_id)
            if record is None:
                yield _sse("end", {"id": run_id, "deleted": True})
                return
            if record["status"] in FINISHED_STATUSES:
                yield _sse("end", jsonable_encoder(run_out(record, store, runner)))
                return
            if live is None and version == -1:
                version = 0
                yield _sse(
                    "progress",
                    {"status": record["status"], "progress": record["progress"],
                     "curve": None, "path": None},
                )  # fmt: skip
        elif live.version != version:
            version = live.version
            yield _sse(
                "progress",
                {"status": live.status, "progress": live.progress, "curve": live.curve,
                 "path": live.path, "queue_position": runner.queue_position(run_id)},
            )  # fmt: skip
            last_beat = time.monotonic()
        if time.monotonic() - last_beat > 15:
            last_beat = time.monotonic()
            yield ": keep-alive\n\n"
        if runner.stopping:
            return
        await asyncio.sleep(0.2)


def _sse(event: str, data: Any) -> str:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"
