"""Atomic file writes: a file is either its old self or complete, never half-written.

Every output of the package (certificates, gains files, reports, CSV, figures, compiled libraries)
goes through :func:`replacing`: the content is written to a temporary file in the destination's
directory (the same file system, so the rename is atomic), moved over the destination with
:func:`os.replace` when it is complete, and removed on any exception (KeyboardInterrupt included).
:func:`atomic_write` does that for a text.
"""

from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional


def _temporary_name(path: Path, suffix: str) -> Path:
    # hidden, unique per process and call: concurrent writers of one destination never share a temp
    return path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp{suffix}")


def _fsync_directory(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:   # a platform that cannot open a directory (Windows): the rename is all it has
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def replacing(path, suffix: str = "", mode: Optional[int] = None, fsync: bool = False) -> Iterator[Path]:
    """Context manager: a temporary path beside ``path`` for the caller to write, moved onto ``path``
    when the block ends normally, removed when it raises (any exception, KeyboardInterrupt included).

    ``suffix``: the temporary name's ending (a writer that picks the format from it, e.g. ``.png``);
    ``mode``: permission bits given to the file before the move (default: as the writer created it);
    ``fsync``: flush the file and its directory to disk (durable across a power loss, slower).
    Nested blocks move their files in turn only after every block's content is complete."""
    path = Path(path)
    tmp = _temporary_name(path, suffix)
    try:
        yield tmp
        if mode is not None:
            os.chmod(tmp, mode)
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if fsync:
        _fsync_directory(path.parent)


def atomic_write(path, text: str, mode: Optional[int] = None, fsync: bool = False,
                 newline: Optional[str] = None) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`replacing`; ``newline`` as :func:`open`)."""
    with replacing(path, mode=mode, fsync=fsync) as tmp:
        with open(tmp, "x", encoding="utf-8", newline=newline) as fh:
            fh.write(text)
