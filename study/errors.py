"""How a command ends when it cannot go on: bad input, a clean stop, or a bug.

=========================  ====  ==========================================================
exception                  exit  meaning
=========================  ====  ==========================================================
:class:`UsageError`        2     bad input (config, thresholds, arguments, a folder that
                                 cannot be used): one line naming what and what was expected
:class:`StudyStoppedError`      1     the study stopped cleanly (scheduler lost, unreachable);
                                 what is stored is intact and a rerun resumes
:class:`StudyInterruptedError`       130   Ctrl-C: one line, a rerun resumes
:class:`InternalError`     3     a bug: one line, the traceback written to a log file
=========================  ====  ==========================================================
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["InternalError", "StudyInterruptedError", "StudyStoppedError", "UsageError"]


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
