"""Atomic writes: a result file is either its old whole self or its new whole self.

Every file a command writes (JSON, CSV, YAML, Markdown, plots, models, datasets, checkpoints)
goes through :func:`atomic_path`: the writer fills a temporary file beside the target, the
temporary file is flushed to disk (``fsync``), renamed over the target in one step
(``os.replace``, atomic on POSIX within one file system) and the directory entry is flushed
too. A process killed at any point leaves the old file or the new one, never a truncated one
(at most a stray hidden ``.NAME.tmp.SUFFIX`` beside it, which the next write of the same file
replaces). A full disk raises :class:`DiskFullError` naming the file; the earlier file stays as it was.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["DiskFullError", "atomic_path", "sync_directory", "sync_tree", "write_bytes",
           "write_text"]

_FULL = {errno.ENOSPC, errno.EDQUOT}
"""``errno`` values of a full disk or an exhausted quota."""


class DiskFullError(OSError):
    """No space left to write a file (the earlier file, if any, is intact)."""


def _temporary(path: Path) -> Path:
    """The temporary file that :func:`atomic_path` writes for ``path``: in the same directory
    (the rename stays on one file system), hidden (no glob of results picks it up) and with
    ``path``'s suffix (``model.zip`` -> ``.model.tmp.zip``)."""
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


def _fsync(path: str | os.PathLike[str]) -> None:
    """Flush the file or directory ``path`` to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def sync_directory(directory: Path) -> None:
    """Flush ``directory``'s entries (the rename) to disk."""
    _fsync(directory)


def sync_tree(directory: str | os.PathLike[str]) -> None:
    """Flush every file and directory under ``directory`` (itself included) to disk: a tree
    that another library wrote, before it is renamed into place."""
    for parent, _, files in os.walk(directory):
        for name in files:
            _fsync(os.path.join(parent, name))
        sync_directory(Path(parent))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to; on a normal exit it replaces
    ``path`` atomically, on an exception it is removed and ``path`` is left as it was.

    The writer may be anything that writes to a path (``np.savez``, ``Figure.savefig``,
    ``model.save``). Where a writer adds a suffix of its own (``np.savez`` adds ``.npz``,
    SB3's ``save`` adds ``.zip``), the target path must already end with it: the temporary
    path keeps the target's suffix.

    Parameters
    ----------
    path
        The file to write; its directory must exist.

    Yields
    ------
    Path
        The temporary file to write.

    Raises
    ------
    DiskFullError
        If the disk (or the quota) is full; ``path`` is untouched.
    """
    target = Path(path)
    tmp = _temporary(target)
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, target)
        sync_directory(target.parent)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.errno in _FULL:
            raise DiskFullError(exc.errno, f"no space left on the device to write {target} "
                                f"(the earlier file, if any, is intact)") from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_path`)."""
    write_bytes(path, text.encode("utf-8"))
