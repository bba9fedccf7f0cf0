"""The FastAPI application: the JSON API under ``/api``, the page at ``/``.

:func:`create_app` builds one app bound to one SQLite file. The page (``static/``) uses only the
API documented at ``/docs``. Nothing a request holds is used as a file name: maps arrive as
JSON rows or as file *content*, downloads are built in memory, the static files are a fixed list.
"""

from __future__ import annotations

import asyncio
import io
import json
import re
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import FastAPI, Query, Request
from fastapi import Path as PathParam
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import HTTPException, RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import JSONResponse, Response, StreamingResponse
from starlette.concurrency import run_in_threadpool

from .. import __version__
from ..errors import InputError, NoPathError
from ..grid import METRICS, Grid
from ..learn import DEFAULT_LEARNER, INITS, LEARNERS, Schedule
from ..plan import shortest_path
from . import schemas as s
from .robot import add_robot_routes, robot_available, robot_downloads
from .runner import Runner, default_concurrency
from .store import ACTIVE_STATUSES, FINISHED_STATUSES, Store, arrays_from_bytes
from .worker import bin_curve

__all__ = ["DEFAULT_MAX_SIDE", "DEFAULT_RUN_TIME_LIMIT", "create_app"]

#: Default largest map side the server takes.
DEFAULT_MAX_SIDE = 512
#: Default per-run time limit, seconds.
DEFAULT_RUN_TIME_LIMIT = 300.0
#: Largest request body, bytes (a 4096 x 4096 map as JSON rows fits).
MAX_BODY_BYTES = 20 * 1024 * 1024

_STATIC = {
    "index.html": "text/html; charset=utf-8",
    "app.js": "text/javascript; charset=utf-8",
    "style.css": "text/css; charset=utf-8",
    "favicon.svg": "image/svg+xml",
}

_DOCS_ASSETS = {
    "swagger-ui-bundle.js": "text/javascript; charset=utf-8",
    "swagger-ui.css": "text/css; charset=utf-8",
}

RunId = Annotated[int, PathParam(ge=1, le=2**53, description="run id", examples=[1])]
MapId = Annotated[int, PathParam(ge=1, le=2**53, description="map id", examples=[1])]
Limit = Annotated[int, Query(ge=1, le=1000, description="at most this many")]
Offset = Annotated[int, Query(ge=0, le=2**31, description="skip this many (newest first)")]

_TAGS = [
    {"name": "runs", "description": "Trainings: start, watch, cancel, list, reopen, delete."},
    {"name": "maps", "description": "Saved maps, generated maps and uploaded map files."},
    {"name": "downloads", "description": "Map files, policies, Q-tables, figures, robot exports."},
    {"name": "server", "description": "Limits and choices of this server."},
]

_DESCRIPTION = """\
Learn the shortest collision-free path on a grid map with tabular Q-learning, checked against
the exact planner (the *referee*).

* Cells are `[row, col]`, 0-based, row 0 at the top; node number = `row * width + col`.
* Maps are lists of ASCII rows: `.` free, `#` or `@` blocked, `S` start, `G` goal.
* `POST /api/runs` answers **202** with the run's `id`; follow it with `GET /api/runs/{id}` or
  the server-sent events of `GET /api/runs/{id}/events`. **429** means the queue is full.
* Every bad body is a **422** whose `detail[].loc` names the field and `message` says why.
"""


class _BodyTooLarge(Exception):
    pass


class _LimitBody:
    """ASGI middleware: refuse request bodies over ``limit`` bytes with 413."""

    def __init__(self, app, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            await _send_too_large(send, self.limit)
            return
        seen = 0
        started = False

        async def counting_receive():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise _BodyTooLarge
            return message

        async def tracking_send(message):
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, counting_receive, tracking_send)
        except _BodyTooLarge:
            if not started:
                await _send_too_large(send, self.limit)


async def _send_too_large(send, limit: int) -> None:
    body = json.dumps(
        {"detail": f"request body too large: at most {limit // (1024 * 1024)} MiB"}
    ).encode()
    await send(
        {
            "type": "http.response.start",
            "status": 413,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", b"%d" % len(body)),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


def _error_item(loc: Any, msg: str, kind: str) -> dict[str, Any]:
    return {"loc": [p if isinstance(p, int) else str(p) for p in loc], "msg": msg, "type": kind}


_UNION_TAG = re.compile(r"^(float|int|str|bool|none|.*[\[\]\-].*)$")


def _merge_union_errors(errors: Any) -> list[dict[str, Any]]:
    """Pydantic's errors, one per field: union branch tags (``alpha.float``) are dropped from
    the location and the branches' messages joined (``a valid number or a valid integer``)."""
    merged: dict[tuple, dict[str, Any]] = {}
    for error in errors:
        loc = tuple(
            part
            for part in error.get("loc", ())
            if isinstance(part, int) or not _UNION_TAG.match(str(part))
        )
        msg = str(error.get("msg", "invalid"))
        item = merged.get(loc)
        if item is None:
            merged[loc] = _error_item(loc, msg, str(error.get("type", "")))
        elif msg not in item["msg"]:
            item["msg"] += " or " + msg.removeprefix("Input should be ")
    return list(merged.values())


def _validation_response(items: list[dict[str, Any]]) -> JSONResponse:
    first = items[0] if items else {"loc": [], "msg": "invalid request"}
    where = ".".join(str(p) for p in first["loc"] if p != "body") or "body"
    return JSONResponse(
        status_code=422, content={"detail": items, "message": f"{where}: {first['msg']}"}
    )


def create_app(
    db_path: str | Path | None,
    *,
    max_concurrent: int | None = None,
    max_queued: int | None = None,
    run_time_limit: float = DEFAULT_RUN_TIME_LIMIT,
    max_side: int = DEFAULT_MAX_SIDE,
    warm_workers: bool = True,
) -> FastAPI:
    """Build the web app on the SQLite file ``db_path`` (``None``: the user's data folder).

    Args:
        db_path: the database file; its folder must exist.
        max_concurrent: trainings at once (default: the number of cores).
        max_queued: trainings waiting at most; one more gets 429 (default 4 x max_concurrent,
            at least 16).
        run_time_limit: seconds a training may take at most.
        max_side: longest map side accepted.
        warm_workers: start the worker processes with the server.

    Raises:
        InputError: the database cannot be opened, or a limit is out of range.
    """
    concurrency = default_concurrency() if max_concurrent is None else int(max_concurrent)
    if concurrency < 1:
        raise InputError(f"max_concurrent must be at least 1, got {concurrency}")
    queued = max(16, 4 * concurrency) if max_queued is None else int(max_queued)
    if queued < 0:
        raise InputError(f"max_queued must be at least 0, got {queued}")
    if not (isinstance(run_time_limit, (int, float)) and 0 < run_time_limit <= 86_400):
        raise InputError(f"run_time_limit must be in (0, 86400] seconds, got {run_time_limit!r}")
    if not 2 <= int(max_side) <= s.HARD_MAX_SIDE:
        raise InputError(f"max_side must be in 2..{s.HARD_MAX_SIDE}, got {max_side}")
    max_side = int(max_side)
    store = Store.open_default() if db_path is None else Store(db_path)
    runner = Runner(
        store, max_concurrent=concurrency, run_time_limit=run_time_limit, warm=warm_workers
    )

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        runner.start()
        try:
            yield
        finally:
            await run_in_threadpool(runner.stop)

    docs_assets = _swagger_assets()
    app = FastAPI(
        title="qpath",
        version=__version__,
        summary="Q-learning of shortest grid paths, checked against an exact planner.",
        description=_DESCRIPTION,
        openapi_tags=_TAGS,
        lifespan=lifespan,
        docs_url=None if docs_assets is not None else "/docs",
        redoc_url=None,
    )
    app.state.store = store
    app.state.runner = runner
    app.state.max_side = max_side
    app.state.max_queued = queued
    app.add_middleware(_LimitBody, limit=MAX_BODY_BYTES)

    # --- helpers (closures over the store) ------------------------------------------------------
    def _find_map(map_id: int) -> dict[str, Any]:
        record = store.get_map(map_id)
        if record is None:
            raise HTTPException(404, f"no map {map_id}")
        return record

    def _find_run(run_id: int) -> dict[str, Any]:
        record = store.get_run(run_id)
        if record is None:
            raise HTTPException(404, f"no run {run_id}")
        return record

    def _run_blob(run_id: int, name: str) -> bytes:
        record = _find_run(run_id)
        blob = store.run_blob(run_id, name)
        if blob is None:
            raise HTTPException(
                409 if record["status"] != "done" else 404,
                f"run {run_id} is {record['status']} and has no {name.replace('_', '-')}",
            )
        return blob

    def _run_out(record: dict[str, Any]) -> dict[str, Any]:
        out = {key: record[key] for key in (
            "id", "name", "status", "map_id", "created", "started", "finished", "height",
            "width", "start", "goal", "settings", "progress", "result", "error",
        )}  # fmt: skip
        out["map"] = record["rows"]
        out["demos"] = record["demos"] or []
        out["progress"] = out["progress"] or {}
        out["live_path"] = None
        out["downloads"] = _downloads(record, store.run_blob_names(record["id"]))
        if record["status"] in ACTIVE_STATUSES:
            live = runner.live.get(record["id"])
            if live is not None and live.status in ACTIVE_STATUSES:
                out["progress"] = live.progress
                out["live_path"] = live.path
        return out

    # --- errors ---------------------------------------------------------------------------------
    @app.exception_handler(RequestValidationError)
    async def _on_validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        return _validation_response(_merge_union_errors(exc.errors()))

    @app.exception_handler(s.FieldError)
    async def _on_field(request: Request, exc: s.FieldError) -> JSONResponse:
        return _validation_response([_error_item(exc.loc, exc.msg, "value_error")])

    # --- the page -------------------------------------------------------------------------------
    static = resources.files("qpath.web") / "static"

    def _static(name: str) -> Response:
        data = (static / name).read_bytes()
        return Response(data, media_type=_STATIC[name], headers={"Cache-Control": "no-cache"})

    @app.get("/", include_in_schema=False)
    def index() -> Response:
        return _static("index.html")

    @app.get("/static/{name}", include_in_schema=False)
    def static_file(name: str) -> Response:
        if name not in _STATIC:
            raise HTTPException(404, f"no static file {name!r}")
        return _static(name)

    if docs_assets is not None:  # Swagger UI from the swagger-ui-py package: no CDN

        @app.get("/docs", include_in_schema=False)
        def docs() -> Response:
            return get_swagger_ui_html(
                openapi_url=app.openapi_url or "/openapi.json",
                title="qpath API",
                swagger_js_url="/docs-assets/swagger-ui-bundle.js",
                swagger_css_url="/docs-assets/swagger-ui.css",
                swagger_favicon_url="/static/favicon.svg",
            )

        @app.get("/docs-assets/{name}", include_in_schema=False)
        def docs_asset(name: str) -> Response:
            if name not in _DOCS_ASSETS:
                raise HTTPException(404, f"no file {name!r}")
            return Response(
                (docs_assets / name).read_bytes(),
                media_type=_DOCS_ASSETS[name],
                headers={"Cache-Control": "max-age=86400"},
            )

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        return _static("favicon.svg")

    # --- server ---------------------------------------------------------------------------------
    @app.get("/api/info", tags=["server"], response_model=s.ServerInfo)
    def info() -> dict[str, Any]:
        """Learners, metrics and limits of this server."""
        return {
            "version": __version__,
            "learners": [
                {
                    "name": spec.name,
                    "summary": spec.summary,
                    "explorations": list(spec.explorations),
                    "q_settings": spec.kind == "q",
                    "defaults": dict(spec.defaults),
                }
                for spec in LEARNERS.values()
            ],
            "default_learner": DEFAULT_LEARNER,
            "inits": list(INITS),
            "metrics": list(METRICS),
            "max_side": max_side,
            "max_concurrent": concurrency,
            "max_queued": queued,
            "run_time_limit": float(run_time_limit),
            "robot": robot_available(),
        }

    # --- maps -----------------------------------------------------------------------------------
    @app.get("/api/maps", tags=["maps"], response_model=s.MapList)
    def list_maps(limit: Limit = 100, offset: Offset = 0) -> dict[str, Any]:
        """Saved maps, newest first."""
        return {"maps": store.list_maps(limit=limit, offset=offset), "total": store.count_maps()}

    @app.post("/api/maps", tags=["maps"], status_code=201, response_model=s.MapOut)
    def create_map(body: s.MapIn) -> dict[str, Any]:
        """Save a map (start and goal optional)."""
        grid = s.map_to_grid(body, max_side=max_side, need_endpoints=False)
        name = body.name or f"map {grid.height}x{grid.width}"
        record = store.add_map(
            name, s.rows_of(grid), s.cell_json(grid.start), s.cell_json(grid.goal)
        )
        return _map_out(record)

    @app.get("/api/maps/{map_id}", tags=["maps"], response_model=s.MapOut)
    def get_map(map_id: MapId) -> dict[str, Any]:
        """One saved map."""
        return _map_out(_find_map(map_id))

    @app.put("/api/maps/{map_id}", tags=["maps"], response_model=s.MapOut)
    def update_map(map_id: MapId, body: s.MapIn) -> dict[str, Any]:
        """Replace a saved map."""
        _find_map(map_id)
        grid = s.map_to_grid(body, max_side=max_side, need_endpoints=False)
        name = body.name or f"map {grid.height}x{grid.width}"
        record = store.update_map(
            map_id, name, s.rows_of(grid), s.cell_json(grid.start), s.cell_json(grid.goal)
        )
        if record is None:
            raise HTTPException(404, f"no map {map_id}")
        return _map_out(record)

    @app.delete("/api/maps/{map_id}", tags=["maps"], status_code=204)
    def delete_map(map_id: MapId) -> Response:
        """Delete a saved map (runs made from it keep their own copy)."""
        if not store.delete_map(map_id):
            raise HTTPException(404, f"no map {map_id}")
        return Response(status_code=204)

    @app.post("/api/maps/generate", tags=["maps"], response_model=s.MapData)
    def generate_map(body: s.GenerateIn) -> dict[str, Any]:
        """Generate a random, maze or rooms map (not saved)."""
        from ..maps import generate

        for name in ("height", "width"):
            if getattr(body, name) > max_side:
                raise s.FieldError(("body", name), f"at most {max_side} on this server")
        try:
            grid = generate(
                body.kind, body.height, body.width, density=body.density, seed=body.seed
            )
        except InputError as exc:
            field = "density" if "density" in str(exc) else "kind"
            raise s.FieldError(("body", field), str(exc)) from None
        return _map_data(grid)

    @app.post("/api/maps/parse", tags=["maps"], response_model=s.MapData)
    def parse_map(body: s.ParseIn) -> dict[str, Any]:
        """Read the content of an ASCII or Moving AI ``.map`` file (not saved)."""
        from ..maps import parse_ascii, parse_movingai

        text = body.text
        fmt = body.format
        if fmt == "auto":
            first = next((line for line in text.splitlines() if line.strip()), "")
            fmt = "movingai" if first.strip().lower().startswith("type") else "ascii"
        name = _display_name(body.filename)
        try:
            grid = (parse_movingai if fmt == "movingai" else parse_ascii)(text, path=name)
        except InputError as exc:
            raise s.FieldError(("body", "text"), str(exc)) from None
        if grid.height > max_side or grid.width > max_side:
            raise s.FieldError(
                ("body", "text"),
                f"the map is {grid.height}x{grid.width}; this server takes maps up to "
                f"{max_side}x{max_side}",
            )
        note = None
        if fmt == "movingai":
            note = (
                "Moving AI map: '.', 'G' and 'S' (swamp) are free; '@', 'O', 'T' and 'W' "
                "(water) are blocked. It has no start or goal: place them."
            )
        return _map_data(grid, note)

    # --- runs -----------------------------------------------------------------------------------
    @app.post(
        "/api/runs",
        tags=["runs"],
        status_code=202,
        response_model=s.RunCreated,
        responses={
            422: {"description": "a field is wrong; `message` and `detail[].loc` say which"},
            429: {"description": "too many trainings running or queued; try again later"},
        },
    )
    def create_run(body: s.RunIn, response: Response) -> Any:
        """Start a training in the background (queued if all workers are busy)."""
        grid = s.map_to_grid(body, max_side=max_side, need_endpoints=True)
        if body.time_limit is not None and body.time_limit > run_time_limit:
            raise s.FieldError(
                ("body", "time_limit"),
                f"at most {run_time_limit:g} s on this server, got {body.time_limit:g}",
            )
        try:
            shortest_path(grid, metric=body.metric, corner_cutting=body.corner_cutting)
        except NoPathError as exc:
            raise s.FieldError(("body", "goal"), f"the goal cannot be reached: {exc}") from None
        _check_learner_settings(body)
        demos = s.demos_on_grid(body.demos, grid, corner_cutting=body.corner_cutting)
        settings = body.model_dump(exclude={"map", "start", "goal", "name", "map_id", "demos"})
        name = body.name or f"{grid.height}x{grid.width} {body.learner}"
        record = store.add_run(
            name=name,
            map_id=body.map_id,
            rows=s.rows_of(grid),
            start=s.cell_json(grid.start),  # type: ignore[arg-type]
            goal=s.cell_json(grid.goal),  # type: ignore[arg-type]
            settings=settings,
            demos=[demo.cells for demo in demos],
            max_active=concurrency + queued,
        )
        if record is None:
            return JSONResponse(
                status_code=429,
                headers={"Retry-After": "10"},
                content={
                    "detail": f"the server is busy: {concurrency} trainings running and "
                    f"{queued} waiting, the most it takes; try again in a little while"
                },
            )
        runner.submit(record["id"])
        response.headers["Location"] = f"/api/runs/{record['id']}"
        return {
            "id": record["id"],
            "status": "queued",
            "queue_position": runner.queue_position(record["id"]),
        }

    @app.get("/api/runs", tags=["runs"], response_model=s.RunList)
    def list_runs(
        status: Literal["queued", "running", "done", "failed", "cancelled"] | None = None,
        limit: Limit = 100,
        offset: Offset = 0,
    ) -> dict[str, Any]:
        """Runs, newest first (optionally of one status)."""
        rows = store.list_runs(status=status, limit=limit, offset=offset)
        return {"runs": [_run_summary(r) for r in rows], "total": store.count_runs(status)}

    @app.get("/api/runs/{run_id}", tags=["runs"], response_model=s.RunOut)
    def get_run(run_id: RunId) -> dict[str, Any]:
        """A run: its status, progress and, when done, its result next to the optimum."""
        return _run_out(_find_run(run_id))

    @app.delete(
        "/api/runs/{run_id}",
        tags=["runs"],
        responses={200: {"model": s.RunOut, "description": "the run was active: cancelled"},
                   204: {"description": "the finished run was deleted"}},
    )  # fmt: skip
    def delete_run(run_id: RunId) -> Response:
        """Cancel a queued or running run; delete a finished one (with its data)."""
        record = _find_run(run_id)
        if record["status"] in ACTIVE_STATUSES and runner.cancel(run_id):
            return JSONResponse(jsonable_encoder(_run_out(_find_run(run_id))))
        if store.delete_run(run_id):
            return Response(status_code=204)
        record = _find_run(run_id)
        return JSONResponse(jsonable_encoder(_run_out(record)))

    @app.post("/api/runs/{run_id}/cancel", tags=["runs"], response_model=s.RunOut)
    def cancel_run(run_id: RunId) -> dict[str, Any]:
        """Cancel a queued or running run (a finished run is left as it is)."""
        _find_run(run_id)
        runner.cancel(run_id)
        return _run_out(_find_run(run_id))

    @app.get("/api/runs/{run_id}/curve", tags=["runs"], response_model=s.Curve)
    def run_curve(
        run_id: RunId,
        max_points: Annotated[int, Query(ge=10, le=100_000)] = 2000,
    ) -> dict[str, Any]:
        """The reward curve of a finished run (per episode and over wall time), binned."""
        record = _find_run(run_id)
        blob = store.run_blob(run_id, "curves")
        if blob is None:
            live = runner.live.get(run_id)
            if live is not None and live.curve is not None:
                return live.curve
            raise HTTPException(404, f"run {run_id} has no curve ({record['status']})")
        data = arrays_from_bytes(blob)
        return bin_curve(data["returns"], data["elapsed"], max_points)

    @app.get(
        "/api/runs/{run_id}/events",
        tags=["runs"],
        response_class=StreamingResponse,
        responses={200: {"content": {"text/event-stream": {}}}},
    )
    async def run_events(run_id: RunId, request: Request) -> StreamingResponse:
        """Server-sent events: ``progress`` while the run is active, then one ``end``.

        ``progress`` data: ``{"status", "progress": {episodes, env_steps, seconds},
        "curve": {...} | null, "path": [[row, col], ...] | null}``; ``end`` data: the run as
        ``GET /api/runs/{id}`` gives it.
        """
        await run_in_threadpool(_find_run, run_id)
        return StreamingResponse(
            _event_stream(run_id, request),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
        )

    async def _event_stream(run_id: int, request: Request) -> AsyncIterator[str]:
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
                    yield _sse("end", jsonable_encoder(_run_out(record)))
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

    # --- downloads ------------------------------------------------------------------------------
    @app.get("/api/maps/{map_id}/file", tags=["downloads"])
    def download_map(
        map_id: MapId, format: Literal["ascii", "movingai", "json"] = "ascii"
    ) -> Response:
        """The saved map as an ASCII, Moving AI ``.map`` or JSON file."""
        record = _find_map(map_id)
        return _map_file(_grid_of(record), format, f"map-{map_id}")

    @app.get("/api/runs/{run_id}/map", tags=["downloads"])
    def download_run_map(
        run_id: RunId, format: Literal["ascii", "movingai", "json"] = "ascii"
    ) -> Response:
        """The run's map as an ASCII, Moving AI ``.map`` or JSON file."""
        record = _find_run(run_id)
        return _map_file(_grid_of(record), format, f"run-{run_id}-map")

    @app.get("/api/runs/{run_id}/policy.npz", tags=["downloads"])
    def download_policy(run_id: RunId) -> Response:
        """The learned policy (``qpath.learn.policy.load_policy`` reads it)."""
        blob = _run_blob(run_id, "policy")
        return _attachment(blob, "application/octet-stream", f"run-{run_id}-policy.npz")

    @app.get("/api/runs/{run_id}/q_table.npz", tags=["downloads"])
    def download_q_table(run_id: RunId) -> Response:
        """The Q-table alone: ``q_table`` of shape (cells, 8), moves N, NE, ..., NW."""
        blob = _run_blob(run_id, "q_table")
        return _attachment(blob, "application/octet-stream", f"run-{run_id}-q_table.npz")

    @app.get("/api/runs/{run_id}/figures/{figure}.{fmt}", tags=["downloads"])
    def download_figure(
        run_id: RunId, figure: Literal["map", "rewards"], fmt: Literal["png", "svg", "pdf"]
    ) -> Response:
        """The map with the learned (green) and optimal paths, or the reward curve."""
        from ..plots import plot_map, plot_rewards

        record = _find_run(run_id)
        if record["status"] != "done" or record["result"] is None:
            raise HTTPException(409, f"run {run_id} is {record['status']}, not done")
        if figure == "map":
            q = arrays_from_bytes(_run_blob(run_id, "q_table"))["q_table"]
            grid = _grid_of(record)
            result = record["result"]
            fig = plot_map(
                grid,
                path=[tuple(c) for c in result["path"]] or None,
                optimal_path=[tuple(c) for c in result["optimal_path"]],
                q_table=q if max(grid.shape) <= 64 else None,
            )
        else:
            curves = arrays_from_bytes(_run_blob(run_id, "curves"))
            if curves["returns"].size == 0:
                raise HTTPException(409, f"run {run_id} has no episodes to plot")
            fig = plot_rewards(curves["returns"], curves["elapsed"])
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, dpi=120, metadata={"Date": None} if fmt != "png" else None)
        media = {"png": "image/png", "svg": "image/svg+xml", "pdf": "application/pdf"}[fmt]
        return _attachment(buffer.getvalue(), media, f"run-{run_id}-{figure}.{fmt}")

    add_robot_routes(app, store, _find_run, _attachment)

    return app


# --- module helpers -------------------------------------------------------------------------------
def _sse(event: str, data: Any) -> str:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


def _display_name(filename: str | None) -> str | None:
    """A file name for messages only: the last component, printable characters."""
    if not filename:
        return None
    base = filename.replace("\\", "/").rsplit("/", 1)[-1]
    clean = "".join(ch for ch in base if ch.isprintable())[:100]
    return clean or None


def _map_out(record: dict[str, Any]) -> dict[str, Any]:
    out = dict(record)
    out["map"] = out.pop("rows")
    return out


def _map_data(grid: Grid, note: str | None = None) -> dict[str, Any]:
    return {
        "height": grid.height,
        "width": grid.width,
        "map": s.rows_of(grid),
        "start": s.cell_json(grid.start),
        "goal": s.cell_json(grid.goal),
        "note": note,
    }


def _grid_of(record: dict[str, Any]) -> Grid:
    rows = record["rows"]
    blocked = np.array([[ch == "#" for ch in row] for row in rows], dtype=bool)
    start = tuple(record["start"]) if record.get("start") else None
    goal = tuple(record["goal"]) if record.get("goal") else None
    return Grid(blocked, start=start, goal=goal)


def _run_summary(record: dict[str, Any]) -> dict[str, Any]:
    result = record.get("result") or {}
    settings = record.get("settings") or {}
    progress = record.get("progress") or {}
    return {
        "id": record["id"],
        "name": record["name"],
        "status": record["status"],
        "map_id": record["map_id"],
        "height": record["height"],
        "width": record["width"],
        "learner": str(settings.get("learner", "")),
        "metric": str(settings.get("metric", "")),
        "created": record["created"],
        "finished": record["finished"],
        "episodes": int(result.get("episodes", progress.get("episodes", 0)) or 0),
        "cost": result.get("cost"),
        "optimal_cost": result.get("optimal_cost"),
        "optimal": result.get("optimal"),
        "error": record["error"],
    }


def _downloads(record: dict[str, Any], blobs: list[str]) -> list[dict[str, str]]:
    """The files a run offers, as the page lists them (in groups)."""
    base = f"/api/runs/{record['id']}"
    items = [
        {"group": "map", "label": "map .txt", "href": f"{base}/map?format=ascii"},
        {"group": "map", "label": "map .map", "href": f"{base}/map?format=movingai"},
    ]
    if record["status"] != "done":
        return items
    if "policy" in blobs:
        items.append({"group": "policy", "label": "policy .npz", "href": f"{base}/policy.npz"})
    if "q_table" in blobs:
        items.append({"group": "policy", "label": "Q-table .npz", "href": f"{base}/q_table.npz"})
        for fmt in ("png", "svg"):
            items.append(
                {
                    "group": "figures",
                    "label": f"map figure .{fmt}",
                    "href": f"{base}/figures/map.{fmt}",
                }
            )
    if "curves" in blobs and (record.get("result") or {}).get("episodes"):
        for fmt in ("png", "svg"):
            items.append(
                {"group": "figures", "label": f"reward figure .{fmt}",
                 "href": f"{base}/figures/rewards.{fmt}"}
            )  # fmt: skip
    items.extend({"group": "robot", **item} for item in robot_downloads(record))
    return items


def _attachment(data: bytes, media_type: str, filename: str) -> Response:
    return Response(
        data,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


def _map_file(grid: Grid, fmt: str, stem: str) -> Response:
    from ..maps import format_ascii, format_json, format_movingai

    if fmt == "movingai":
        return _attachment(format_movingai(grid).encode(), "text/plain", f"{stem}.map")
    if fmt == "json":
        return _attachment(format_json(grid).encode(), "application/json", f"{stem}.json")
    return _attachment(format_ascii(grid).encode(), "text/plain", f"{stem}.txt")


_Q_ONLY = ("alpha", "gamma", "temperature", "epsilon", "init", "hit_penalty")


def _check_learner_settings(body: s.RunIn) -> None:
    """Cross-field checks the learner would otherwise fail on inside the worker."""
    spec = LEARNERS[body.learner]
    if body.exploration is not None and body.exploration not in spec.explorations:
        raise s.FieldError(
            ("body", "exploration"),
            f"learner {body.learner!r} takes exploration "
            + " or ".join(repr(e) for e in spec.explorations)
            + (" only (it explores by optimism): leave it unset" if spec.kind != "q" else ""),
        )
    if spec.kind != "q":
        for name in _Q_ONLY:
            if getattr(body, name) is not None:
                raise s.FieldError(
                    ("body", name),
                    f"{name} does not apply to learner {body.learner!r} (it plans with "
                    "undiscounted costs on the model it learns): leave it unset",
                )
        return
    exploration = body.exploration or spec.defaults.get("exploration", "boltzmann")
    if body.temperature is not None and exploration != "boltzmann":
        raise s.FieldError(("body", "temperature"), "temperature is for exploration 'boltzmann'")
    if body.epsilon is not None and exploration != "epsilon":
        raise s.FieldError(("body", "epsilon"), "epsilon is for exploration 'epsilon'")
    placeholder = Schedule(1.0, 0.95, 0.01)
    for name, upper in (("temperature", None), ("epsilon", 1.0)):
        value = getattr(body, name)
        if value is None:
            continue
        try:
            Schedule.parse(value, name, placeholder, upper=upper)
        except InputError as exc:
            raise s.FieldError(("body", name), str(exc)) from None


def _swagger_assets():
    """The folder of Swagger UI's files from ``swagger-ui-py`` (the web extra), if installed.

    Without it ``/docs`` is FastAPI's default page, which loads Swagger UI from a CDN.
    """
    try:
        folder = resources.files("swagger_ui") / "static"
    except ModuleNotFoundError:
        return None
    return folder if all((folder / name).is_file() for name in _DOCS_ASSETS) else None
