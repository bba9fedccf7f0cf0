"""The qpath web app: a grid editor, live trainings and a store of maps and runs.

``qpath serve`` runs it (FastAPI + uvicorn, the ``qpath[web]`` extra). :func:`create_app` builds
the ASGI app on one SQLite file; the page under ``static/`` needs no build step and loads nothing
from elsewhere.
"""

from __future__ import annotations

from typing import Any

__all__ = ["create_app"]


def __getattr__(name: str) -> Any:
    # Imported lazily: the training worker processes import qpath.web.runner without FastAPI.
    if name == "create_app":
        from .app import create_app

        return create_app
    raise AttributeError(f"module 'qpath.web' has no attribute {name!r}")
