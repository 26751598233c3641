"""Ctrl-C during runs, one path whatever the backend: an interrupt never becomes a result.

A ``KeyboardInterrupt`` raised while numba-compiled code is running does not always arrive
as itself: numba can turn it into another exception (``SystemError: CPUDispatcher(...)
returned a result with an exception set``, ``TypeError: _get_wrapper_address() ...``), which a
run's ``except Exception`` would store as a failed row. So while runs execute
(:func:`watching_interrupts`, entered by :func:`~study.run.backends.run_specs` and
:func:`~study.run.runner.run_study`), the SIGINT handler of the main process first records the
request, then does what the handler it replaced did (raise ``KeyboardInterrupt``); every
``except Exception`` on the run path calls :func:`reraise_if_interrupted`, which turns any
exception after a request back into ``KeyboardInterrupt``, and the command ends as
interrupted (one line, exit 130, ``complete: false``).

The other backends need no handler: local worker processes ignore SIGINT (the parent is
interrupted and terminates them, :mod:`study.run.backends`), and a Dask worker runs its tasks in
threads, which SIGINT never interrupts; their runs' exceptions are the runs' own. A process
that ignores SIGINT (a shell's background job) keeps ignoring it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = [
    "interrupt_requested",
    "reraise_if_interrupted",
    "watching_interrupts",
]

_state = {"requested": False}


def interrupt_requested() -> bool:
    """Whether SIGINT was received since the outermost :func:`watching_interrupts` began.

    Returns
    -------
    bool
        True once the handler of :func:`watching_interrupts` has recorded a SIGINT (the
        request is kept after the block is left), False otherwise.
    """
    return _state["requested"]


def reraise_if_interrupted(exc: BaseException) -> None:
    """Raise ``KeyboardInterrupt`` (from ``exc``) if an interrupt was requested; else return.

    Call it first in an ``except Exception`` that would record ``exc`` as a run's result.

    Parameters
    ----------
    exc : BaseException
        The exception caught; the ``KeyboardInterrupt`` is raised from it (its cause).

    Raises
    ------
    KeyboardInterrupt
        If SIGINT was received while watching.
    """
    if _state["requested"]:
        raise KeyboardInterrupt from exc


@contextlib.contextmanager
def watching_interrupts() -> Iterator[None]:
    """Record SIGINT while the block runs (in the main thread of the process; else a no-op).

    The request is forgotten on entering the outermost block and kept after leaving it (so
    that what ends the command can still tell an interrupt from a failure). The handler
    replaced is called after recording (Python's raises ``KeyboardInterrupt``) and restored
    on leaving; an ignored SIGINT stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if getattr(previous, "_records_interrupts", False):  # nested: the outer block records
        yield
        return
    _state["requested"] = False
    if not callable(previous):  # SIG_IGN (or SIG_DFL, or not set from Python): left as is
        yield
        return

    def record(signum: int, frame: FrameType | None) -> None:
        _state["requested"] = True
        previous(signum, frame)

    record._records_interrupts = True  # type: ignore[attr-defined]
    signal.signal(signal.SIGINT, record)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
