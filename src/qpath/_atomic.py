"""Atomic file writes: every file qpath writes goes through these two functions.

The data goes to a new temporary file in the target's folder, is flushed and fsync'ed, and then
``os.replace`` puts it in place in one step. A reader sees either the old file or the new one,
never a half-written file; if anything fails, the old file is left untouched and the temporary
file is removed. An existing file keeps its permission bits; a new one gets the usual ``0o666``
less the umask. A symlink is followed: the file it points to is replaced.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text"]

_TEMP_ATTEMPTS = 100


def atomic_write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (no newline translation)."""
    atomic_write_bytes(path, text.encode(encoding))


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; raises ``OSError`` if that is impossible."""
    target = Path(path)
    if target.is_symlink():
        target = target.resolve()
    temp, fd = _create_temp(target)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        _copy_mode(target, temp)
        os.replace(temp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temp)
        raise
    _fsync_folder(target.parent)


def _create_temp(target: Path) -> tuple[Path, int]:
    """Create a fresh temporary file next to ``target``; return its path and descriptor."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(_TEMP_ATTEMPTS):
        temp = target.parent / f".{target.name[:200]}.{secrets.token_hex(6)}.tmp"
        try:
            return temp, os.open(temp, flags, 0o666)
        except FileExistsError:
            continue
    raise FileExistsError(f"could not create a temporary file next to {target}")


def _copy_mode(target: Path, temp: Path) -> None:
    """Give ``temp`` the permission bits of ``target`` if ``target`` already exists."""
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        return
    os.chmod(temp, mode)


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable where the platform allows it (best effort)."""
    if os.name == "nt":
        return
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
