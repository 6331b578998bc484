"""Small file utilities shared by the caches, the database and the walk files: atomic
replacement, checksums, one-line error texts.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path

from .errors import DatabaseError

#: What :func:`atomic_replace` appends to a file name for its temporary file (and a pid).
TEMPORARY_SUFFIX = ".tmp-"


def one_line(exc: BaseException) -> str:
    """An exception's text on one line (its type name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def sha256_file(path: str | Path) -> str:
    """SHA-256 of a file's bytes, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def sources_digest(paths: Iterable[Path], *extra: str) -> str:
    """SHA-256 of files' names and bytes, and of ``extra`` strings (versions): the key part that
    says which code made a cache entry.
    """
    h = hashlib.sha256("\n".join(extra).encode())
    for path in paths:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def is_temporary(path: Path) -> bool:
    """Whether ``path`` is a file or folder of an unfinished write: :func:`atomic_replace`'s
    ``<name>.tmp-<pid>`` (and the ``*.tmp`` of earlier versions), a compile under way
    (``.<entry>-*`` folders of the compiled cache) or an entry moved aside (``*.bad-*``).
    """
    name = path.name
    return (
        TEMPORARY_SUFFIX in name
        or name.endswith(".tmp")
        or ".bad-" in name
        or (path.is_dir() and name.startswith("."))
    )


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_replace(
    path: Path, error: type[Exception] = DatabaseError, copy_existing: bool = False
) -> Iterator[Path]:
    """Write a file atomically: yield a temporary path beside ``path`` to write; on success it is
    fsynced and moved onto ``path`` (``os.replace``) and the directory fsynced; on any error it is
    removed, ``path`` is untouched, and an ``OSError`` becomes one line of ``error`` naming
    ``path``. ``copy_existing``: the temporary file starts as a byte copy of ``path``.
    """
    tmp = path.with_name(f"{path.name}{TEMPORARY_SUFFIX}{os.getpid()}")
    try:
        if copy_existing:
            shutil.copyfile(path, tmp)
            shutil.copymode(path, tmp)
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise error(f"{path}: writing failed: {one_line(exc)}") from exc
        raise
    _fsync_dir(path.parent)
