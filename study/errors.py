"""How a command ends when it cannot go on: bad input, a clean stop, or a bug.

==============================  ====  ===========================================================
exception                       exit  meaning
==============================  ====  ===========================================================
:class:`UsageError`             2     bad input (config, thresholds, arguments, a folder that
                                      cannot be used): one line naming what and what was expected
:class:`StudyStoppedError`      1     the study stopped cleanly (scheduler lost, unreachable);
                                      what is stored is intact and a rerun resumes
:class:`StorageError`           1     the disk refused a write (no space, read-only, no
                                      permission): one line naming the file and the cause
:class:`StudyInterruptedError`  130   Ctrl-C: one line, a rerun resumes
:class:`InternalError`          3     a bug: one line, the traceback written to a log file
:class:`MissingExtraError`      2     an optional dependency is not installed (Dask for
                                      ``--scheduler``, Optuna for ``tune``): the extra to install
==============================  ====  ===========================================================
"""

from __future__ import annotations

import errno
import importlib
from pathlib import Path
from types import ModuleType

__all__ = [
    "STORAGE_ERRNOS",
    "InternalError",
    "MissingExtraError",
    "StorageError",
    "StudyInterruptedError",
    "StudyStoppedError",
    "UsageError",
    "import_extra",
    "storage_error",
]

STORAGE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO}
)
"""OS errors that are the machine's state, not a bug: no space, quota, read-only, no
permission, an I/O error of the disk."""


class UsageError(ValueError):
    """Bad input other than a bug: the message names the input, the value and the rule."""

    exit_code = 2


class StudyStoppedError(Exception):
    """A study stopped before the end, cleanly; the message says how to go on."""

    exit_code = 1


class StudyInterruptedError(StudyStoppedError):
    """The user interrupted the study (Ctrl-C).

    Parameters
    ----------
    done, total : int
        Runs stored in the folder, and runs of the study.
    """

    exit_code = 130

    def __init__(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        super().__init__(
            f"interrupted after {done} of {total} runs; run the same command to resume"
        )


class InternalError(Exception):
    """An unexpected exception (a bug), with the file holding its traceback.

    Parameters
    ----------
    message : str
        ``Type: message`` of the original exception.
    log : Path or None
        The file the traceback was written to.
    """

    exit_code = 3

    def __init__(self, message: str, log: Path | None) -> None:
        self.log = log
        where = f"; traceback in {log}" if log is not None else ""
        super().__init__(f"internal error (a bug, not bad input): {message}{where}")


class StorageError(StudyStoppedError):
    """The disk refused a write or a read: the message names the file and the cause.

    What was stored before is intact (every file is written atomically), so once the cause is
    removed the same command resumes.
    """

    exit_code = 1


def storage_error(exc: OSError) -> StorageError | None:
    """A :class:`StorageError` for ``exc`` when it is one of :data:`STORAGE_ERRNOS`, else None.

    Parameters
    ----------
    exc : OSError
        The error the operating system raised.

    Returns
    -------
    StorageError or None
        The error naming the file (or "a results file") and the cause, and how to resume;
        None when ``exc.errno`` is not in :data:`STORAGE_ERRNOS`.
    """
    if exc.errno not in STORAGE_ERRNOS:
        return None
    where = exc.filename if exc.filename is not None else "a results file"
    cause = exc.strerror or str(exc)
    return StorageError(
        f"{where}: {cause.lower()} (errno {exc.errno}); what is stored is intact: free the "
        "space or fix the permission, then run the same command to resume"
    )


class MissingExtraError(UsageError):
    """An optional dependency that the asked-for feature needs is not installed."""


def import_extra(module: str, extra: str, feature: str) -> ModuleType:
    """Import ``module`` of the optional dependencies ``extra``, or say what to install.

    Dask and Optuna are extras (``pip install 'afsmc-study[dask]'``, ``[tune]``): the main
    job, the report and the checks need neither, and each is imported only where it is used.

    Parameters
    ----------
    module : str
        The module to import (``distributed``, ``optuna``).
    extra : str
        The extra of afsmc-study that installs it (``dask``, ``tune``).
    feature : str
        What needs it, for the message (``--scheduler``, ``afsmc-study tune``).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingExtraError
        If ``module`` cannot be imported.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{feature} needs {module}, which is not installed ({exc}): install it with "
            f"pip install 'afsmc-study[{extra}]'"
        ) from None
