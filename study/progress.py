"""Progress on stderr: a tqdm bar on a terminal, a few plain lines anywhere else.

A bar redraws itself with ``\\r`` frames, which a terminal overwrites and a log keeps: a CI log
or ``2>file`` of the main job held 112 KB of them. So :class:`Progress` draws the bar only when
its stream is a terminal; otherwise it writes one line when the stage starts, one each time
another tenth of it is done (at most :data:`LINES` lines in all) and one when it ends, e.g.::

    realism: 1,429 runs to do
    realism: 143/1,429 runs (10 %), 0 failed, 2.6 s
    ...
    realism: 1,429 runs done in 25.3 s, 0 failed

:func:`stage_note` is the one-line form for a stage without a count (the report's sections).
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

from tqdm import tqdm

__all__ = ["LINES", "Progress", "stage_note"]

LINES = 10
"""Lines between the first and the last one in a log: one per tenth of the stage."""


class _Bar(tqdm):
    """tqdm without its monitor thread (no thread alive when the worker processes fork)."""

    monitor_interval = 0


def stage_note(line: str, stream: TextIO | None = None) -> None:
    """Write ``line`` on ``stream`` (default stderr) at once: a stage begins or ends.

    Parameters
    ----------
    line : str
        The line, without its newline.
    stream : text stream, optional
        Where to write (default None: ``sys.stderr`` as it is at the call); flushed.
    """
    print(line, file=sys.stderr if stream is None else stream, flush=True)


class Progress:
    """Progress of one stage of ``total`` items: a bar on a terminal, lines elsewhere.

    Parameters
    ----------
    total : int
        Items in the stage (nothing is shown for 0).
    desc : str
        The stage's name, opening every line (e.g. the study's name).
    unit : str
        What an item is (``run``, ``trial``); an ``s`` is added for several.
    enabled : bool
        False shows nothing (``--no-progress``).
    stream : text stream, optional
        Where to write (default ``sys.stderr`` as it is when the stage starts).
    """

    def __init__(
        self,
        total: int,
        desc: str,
        unit: str,
        *,
        enabled: bool = True,
        stream: TextIO | None = None,
    ) -> None:
        self.total = total
        self.desc = desc
        self.unit = unit
        self.done = 0
        self.failed = 0
        self._stream = sys.stderr if stream is None else stream
        self._start = time.perf_counter()
        self._next_line = 1
        self._shown = enabled and total > 0
        self._bar: _Bar | None = None
        if not self._shown:
            return
        if _is_terminal(self._stream):
            self._bar = _Bar(
                total=total, unit=unit, desc=desc, file=self._stream, dynamic_ncols=True
            )
        else:
            self._line(f"{self._count(total)} to do")

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _count(self, n: int) -> str:
        return f"{n:,} {self.unit}{'' if n == 1 else 's'}"

    def _line(self, text: str) -> None:
        print(f"{self.desc}: {text}", file=self._stream, flush=True)

    def update(self, n: int = 1, *, failed: bool = False) -> None:
        """Count ``n`` more items done (``failed``: they failed)."""
        self.done += n
        self.failed += n if failed else 0
        if not self._shown:
            return
        if self._bar is not None:
            self._bar.set_postfix(failed=self.failed, refresh=False)
            self._bar.update(n)
            return
        if self.done >= self.total:
            return  # the last line is close()'s
        if self.done * LINES >= self._next_line * self.total:
            self._next_line = self.done * LINES // self.total + 1
            self._line(
                f"{self.done:,}/{self._count(self.total)} ({100 * self.done // self.total} %), "
                f"{self.failed} failed, {time.perf_counter() - self._start:.1f} s"
            )

    def describe(self, text: str) -> None:
        """What the stage is on now (the bar's postfix; a log gets no line for it)."""
        if self._bar is not None:
            self._bar.set_postfix_str(text)

    def close(self) -> None:
        """End the stage: close the bar, or write its last line."""
        if not self._shown:
            return
        self._shown = False
        if self._bar is not None:
            self._bar.close()
            return
        elapsed = time.perf_counter() - self._start
        what = self._count(self.done)
        if self.done < self.total:
            what = f"{self.done:,}/{self._count(self.total)}"
        self._line(f"{what} done in {elapsed:.1f} s, {self.failed} failed")


def _is_terminal(stream: Any) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if callable(isatty) else False
    except (OSError, ValueError):  # a closed stream
        return False
