"""One writer per results folder: an ``fcntl.flock`` lock held while a study writes.

The lock is on ``<folder>/.lock``; the operating system releases it when the process ends,
however it ends (SIGKILL included), so a stale lock cannot block a rerun. The lock file holds
the writer's pid, for the message a second writer gets. Temporary files are named
``.<name>.<pid>.tmp``; :func:`remove_stale_temporaries` removes those no live writer can own
(a dead process's, this process's own left by a failed write, and those with no pid), keeping
those of every other live process.

The commands take the lock of every folder they will write first, before they validate a
config or fingerprint any code (:func:`locked_folders`), so of two commands started on one
folder the first to start wins and the second is refused at once. A lock is re-entrant within
a process: the study's store locks the folder again under the command's lock (the two share
one ``flock``, counted, keyed by the folder's device and inode, so a folder moved aside and
made anew is locked anew).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from study.errors import UsageError

__all__ = [
    "FolderInUseError",
    "FolderLock",
    "created_by_this_process",
    "locked_folders",
    "remove_stale_temporaries",
]

_HELD: dict[tuple[int, int], list[object]] = {}
"""(device, inode) of a folder → [its lock file's handle, how many holders in this process]."""
_CREATED: set[Path] = set()
"""Folders :func:`locked_folders` created in this process (a store still counts them as new)."""


class FolderInUseError(UsageError):
    """Another process is writing to the results folder."""


class FolderLock:
    """An exclusive, non-blocking lock on a results folder.

    Parameters
    ----------
    folder : Path
        The results folder (it must exist).

    Raises
    ------
    FolderInUseError
        If another process holds the lock (the message names its pid).
    """

    def __init__(self, folder: Path) -> None:
        self.file = folder / ".lock"
        info = folder.stat()
        self._key = (info.st_dev, info.st_ino)
        held = _HELD.get(self._key)
        if held is not None:  # this process holds it already: one more holder
            held[1] = int(held[1]) + 1  # type: ignore[call-overload]
            self._handle: IO[str] | None = held[0]  # type: ignore[assignment]
            return
        handle: IO[str] = open(self.file, "a+", encoding="utf-8")  # noqa: SIM115 (held open)
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            pid = handle.read().strip() or "unknown"
            handle.close()
            raise FolderInUseError(
                f"{folder}: another afsmc-study run (pid {pid}) is writing to this folder; "
                "wait for it to finish, or use another --out"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        self._handle = handle
        _HELD[self._key] = [handle, 1]

    def release(self) -> None:
        """Release this holder's share of the lock (idempotent); the last one unlocks."""
        if self._handle is None:
            return
        self._handle = None
        held = _HELD.get(self._key)
        if held is None:  # pragma: no cover - released twice through another holder
            return
        held[1] = int(held[1]) - 1  # type: ignore[call-overload]
        if int(held[1]) <= 0:  # type: ignore[call-overload]
            del _HELD[self._key]
            handle: IO[str] = held[0]  # type: ignore[assignment]
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()


def created_by_this_process(folder: Path) -> bool:
    """Whether :func:`locked_folders` created ``folder`` in this process.

    Parameters
    ----------
    folder : Path
        The folder (compared by its resolved path).

    Returns
    -------
    bool
        True while a :func:`locked_folders` block of this process that created ``folder``
        is running (it is forgotten when the block ends), else False.
    """
    return folder.resolve() in _CREATED


@contextlib.contextmanager
def locked_folders(folders: Iterable[Path]) -> Iterator[list[FolderLock]]:
    """Lock every folder of ``folders`` (created if missing) for the block, before any work.

    A folder this created that holds nothing but its lock when the block ends is removed
    again, so a command refused later (a bad config) leaves nothing behind.

    Parameters
    ----------
    folders : iterable of Path
        The results folders to lock, in order (a missing one is created).

    Yields
    ------
    list of FolderLock
        The locks held, one per folder, released when the block ends.

    Raises
    ------
    FolderInUseError
        If another process holds one of the locks (those already taken are released).
    UsageError
        If a path is a file, or a folder cannot be created.
    """
    locks: list[FolderLock] = []
    created: list[Path] = []
    try:
        for folder in folders:
            folder = Path(folder)
            if folder.exists() and not folder.is_dir():
                raise UsageError(f"{folder}: is a file, expected a results folder (or a new path)")
            if not folder.exists():
                try:
                    folder.mkdir(parents=True)
                except OSError as exc:
                    raise UsageError(
                        f"{folder}: cannot create the results folder ({exc.strerror or exc})"
                    ) from None
                created.append(folder)
                _CREATED.add(folder.resolve())
            locks.append(FolderLock(folder))
        yield locks
    finally:
        for lock in locks:
            lock.release()
        for folder in created:
            _CREATED.discard(folder.resolve())
            entries = {p.name for p in folder.iterdir()} if folder.is_dir() else None
            if entries is not None and entries <= {".lock"}:
                shutil.rmtree(folder, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's live process
        return True
    return True


def remove_stale_temporaries(folder: Path) -> int:
    """Remove the ``.*.tmp`` files in ``folder`` that no live writer owns: a dead process's,
    this process's own and those whose name holds no process id; return how many.

    Called under the folder's lock, when this process writes nothing there (a
    :class:`~study.store.folder.ResultStore` as it opens; the study commands write from the
    main thread only, each write whole before the next): a temporary of this process is then
    the leftover of a write that failed before its move (a full disk), or of a dead writer
    whose pid this process now has. A name without a pid is no temporary of
    :func:`~study.store.folder.write_bytes_atomic`. Another live process's temporaries are kept:
    a report built elsewhere writes into a results folder without its lock.

    Parameters
    ----------
    folder : Path
        The folder searched (not its subfolders).

    Returns
    -------
    int
        The number of files removed.
    """
    removed = 0
    for path in folder.glob(".*.tmp"):
        pid_text = path.name.rsplit(".", 2)[-2]
        pid = int(pid_text) if pid_text.isdigit() else None
        if pid is None or pid == os.getpid() or not _alive(pid):
            path.unlink(missing_ok=True)
            removed += 1
    return removed
