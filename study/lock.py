"""One writer per results folder: an ``fcntl.flock`` lock held while a study writes.

The lock is on ``<folder>/.lock``; the operating system releases it when the process ends,
however it ends (SIGKILL included), so a stale lock cannot block a rerun. The lock file holds
the writer's pid, for the message a second writer gets. Temporary files are named
``.<name>.<pid>.tmp``; :func:`remove_stale_temporaries` removes only those of dead processes.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import IO

from study.errors import UsageError

__all__ = ["FolderInUseError", "FolderLock", "remove_stale_temporaries"]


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
        self._handle: IO[str] | None = handle

    @staticmethod
    def check_free(folder: Path) -> None:
        """Fail at once if another process holds the lock of ``folder`` (which may not exist).

        Creates nothing: for a quick refusal before a config is validated; the lock itself is
        taken later by the writer.

        Raises
        ------
        FolderInUseError
            If another process holds the lock.
        """
        file = folder / ".lock"
        if file.is_file():
            FolderLock(folder).release()

    def release(self) -> None:
        """Release the lock (idempotent)."""
        if self._handle is not None:
            fcntl.flock(self._handle, fcntl.LOCK_UN)
            self._handle.close()
            self._handle = None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's live process
        return True
    return True


def remove_stale_temporaries(folder: Path) -> int:
    """Remove ``.*.<pid>.tmp`` files in ``folder`` whose process is dead; return how many."""
    removed = 0
    for path in folder.glob(".*.tmp"):
        pid_text = path.name.rsplit(".", 2)[-2]
        pid = int(pid_text) if pid_text.isdigit() else None
        if pid is None or pid == os.getpid() or not _alive(pid):
            path.unlink(missing_ok=True)
            removed += 1
    return removed
