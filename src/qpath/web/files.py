"""File downloads built in memory: an attachment response, and a map in any of its formats."""

from __future__ import annotations

from fastapi.responses import Response

from ..grid import Grid

__all__ = ["attachment", "map_file"]


def attachment(data: bytes, media_type: str, filename: str) -> Response:
    """A download: ``data`` with a ``Content-Disposition: attachment`` header."""
    return Response(
        data,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{filename}"'},
    )


def map_file(grid: Grid, fmt: str, stem: str) -> Response:
    """The grid as an ASCII (``.txt``), Moving AI (``.map``) or JSON file download."""
    from ..maps import format_ascii, format_json, format_movingai

    if fmt == "movingai":
        return attachment(format_movingai(grid).encode(), "text/plain", f"{stem}.map")
    if fmt == "json":
        return attachment(format_json(grid).encode(), "application/json", f"{stem}.json")
    return attachment(format_ascii(grid).encode(), "text/plain", f"{stem}.txt")
