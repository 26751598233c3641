"""Reaching a dask.distributed scheduler: the address checked, a clear error within seconds.

:func:`check_address` validates the form of ``--scheduler`` before anything else;
:func:`probe_scheduler` then asks the address for its identity under a hard deadline, so an
unreachable host, a port that is not Dask (an HTTP server answers garbage, a silent one never
answers) or a worker's address fails in :data:`CONNECT_TIMEOUT` seconds with one line, before
the results folder is touched. Reaching the host and port is tried first, whatever the
protocol, so a ``tls://`` address nothing listens at is "cannot connect" like a ``tcp://`` one;
a ``tls://`` scheduler is then spoken to with the client's TLS settings of the Dask config
(the ones :class:`distributed.Client` uses), and without them the error says so. Dask is an
extra (``pip install 'afsmc-study[dask]'``): without it ``--scheduler`` says what to install
(:func:`require_dask`), and nothing else imports it.
"""

from __future__ import annotations

import asyncio
import re
from typing import Any

from study.errors import StudyStoppedError, UsageError, import_extra

__all__ = [
    "CONNECT_TIMEOUT",
    "SchedulerError",
    "check_address",
    "probe_scheduler",
    "require_dask",
]

CONNECT_TIMEOUT = 3.0
"""Seconds allowed to connect to the scheduler and hear its identity."""
_ADDRESS = re.compile(r"^(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


class SchedulerError(StudyStoppedError):
    """The scheduler cannot be reached, is not a Dask scheduler, or was lost mid-run."""


def require_dask() -> None:
    """Check that dask.distributed is installed: an extra, ``pip install 'afsmc-study[dask]'``.

    Raises
    ------
    MissingExtraError
        If it is not.
    """
    import_extra("distributed", "dask", "--scheduler")


def check_address(address: str) -> str:
    """``address`` as ``tcp://host:port`` (a bare ``host:port`` gets ``tcp://``).

    Parameters
    ----------
    address : str
        The ``--scheduler`` address: ``host:port``, ``tcp://host:port`` or ``tls://host:port``
        (an IPv6 host in brackets), the port from 1 to 65535; surrounding whitespace is
        ignored.

    Returns
    -------
    str
        The address stripped of surrounding whitespace, with ``tcp://`` prepended if it named
        no protocol (a ``tls://`` address keeps its own).

    Raises
    ------
    UsageError
        If ``address`` is not of the form ``[tcp://|tls://]host:port``.
    """
    match = _ADDRESS.match(address.strip())
    if match is None or not 0 < int(match.group(3)) < 65536:
        raise UsageError(
            f"--scheduler: got {address!r}, expected a scheduler address "
            "tcp://HOST:PORT (or tls://HOST:PORT)"
        )
    return address.strip() if match.group(1) else f"tcp://{address.strip()}"


async def _reach(address: str) -> None:
    """Open (and close) a TCP connection to the scheduler's host and port, whatever its
    protocol: an address nothing listens at fails here, before any Dask or TLS setup."""
    host, _, port = address.split("://", 1)[-1].rpartition(":")
    _, writer = await asyncio.open_connection(host.strip("[]"), int(port))
    writer.close()


def _connection_args(address: str) -> dict[str, Any]:
    """The client's connection arguments of the Dask config (its TLS context for tls://).

    Raises
    ------
    SchedulerError
        If ``address`` is ``tls://`` and the Dask config gives the client no TLS context.
    """
    from distributed.security import Security

    args: dict[str, Any] = Security().get_connection_args("client")
    if address.startswith("tls://") and args.get("ssl_context") is None:
        raise SchedulerError(
            f"--scheduler {address}: reached, but the Dask config has no TLS settings for "
            "a client (distributed.comm.tls.ca-file, .client.cert, .client.key), expected "
            "them for a tls:// scheduler (or use its tcp:// address)"
        )
    return args


async def _identity(address: str, timeout: float) -> Any:
    from distributed.comm import connect

    await _reach(address)
    comm = await connect(address, timeout=timeout, **_connection_args(address))
    try:
        await comm.write({"op": "identity"})
        return await comm.read()
    finally:
        comm.abort()


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Check that a Dask scheduler answers at ``address`` within about ``timeout`` seconds.

    Parameters
    ----------
    address : str
        The scheduler's address with its protocol (``tcp://host:port`` or ``tls://host:port``,
        as :func:`check_address` returns it).
    timeout : float, optional
        Seconds allowed to connect (default: :data:`CONNECT_TIMEOUT`); reaching the address,
        connecting and hearing its identity together get 1.3 times as long.

    Raises
    ------
    MissingExtraError
        If Dask is not installed (the extra ``afsmc-study[dask]``).
    SchedulerError
        If nothing answers, or what answers is not a Dask scheduler.
    """
    require_dask()
    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout * 1.3))
    except TimeoutError:
        raise SchedulerError(
            f"--scheduler {address}: no Dask scheduler answered within "
            f"{timeout:g} s (is it running, and is this its address?)"
        ) from None
    except OSError as exc:
        raise SchedulerError(f"--scheduler {address}: cannot connect ({exc})") from None
    except SchedulerError:
        raise
    except Exception as exc:  # garbage from a server that is not Dask (even a MemoryError)
        raise SchedulerError(
            f"--scheduler {address}: what answers is not a Dask scheduler ({type(exc).__name__})"
        ) from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        raise SchedulerError(
            f"--scheduler {address}: answers as {kind or 'something'!s}, "
            "expected a Dask scheduler (a worker's address?)"
        )
