"""The ``afsmc-study`` command line: one sub-command per module of :mod:`afsmc_study`.

Each command's module is imported when the command is used.

=========  ==============================  ==================================================
command    module                          what it does (and the library code it calls)
=========  ==============================  ==================================================
paper      :mod:`afsmc_study.paper`        the paper's §6 run: Fig. 4–7, metrics.csv
                                           (:mod:`study.run.paper`,
                                           :mod:`reports.assemble.paper_figures`)
run        :mod:`afsmc_study.run`          a study from a TOML config, then its report
                                           (:mod:`study.studies`,
                                           :mod:`reports.assemble.report`)
bench      :mod:`afsmc_study.bench`        speed figures, side by side with python-control
                                           (:mod:`study.bench.suite`)
report     :mod:`afsmc_study.report`       HTML and PDF report of a results folder
                                           (:mod:`reports.assemble.report`)
check      :mod:`afsmc_study.check`        metric thresholds on a results folder
                                           (:mod:`reports.check.folder`)
findings   :mod:`afsmc_study.findings`     the README's findings block from a results folder
                                           (:mod:`reports.assemble.findings`)
tune       :mod:`afsmc_study.tune`         equal-budget tuning: Pareto fronts, tuned.toml
                                           (:mod:`study.tune.search`)
=========  ==============================  ==================================================

Each module provides ``configure(parser)`` and ``execute(args) -> int``; the work itself is
done by plain functions of :mod:`study` and :mod:`reports`, and only this layer combines the
two (``study/`` never imports ``reports/``; tests/test_layering.py holds every package to its
layer). How a command ends (:mod:`study.errors`): bad input → one line, exit 2; a clean stop
(scheduler lost) → one line, exit 1; Ctrl-C → one line, exit 130, also during start-up (this
module imports only the standard library, so that everything else, :mod:`study` included, is
imported inside :func:`main`, where Ctrl-C is caught) and also when numba turned it into
another exception (:mod:`study.run.interrupts`); anything else is a bug → one line naming a log
file that holds the traceback, exit 3. ``afsmc-study --version`` prints
the installed package version and the code version (the git commit), importing nothing but the
standard library (well under a second). A mistyped command is answered with the closest one
("did you mean 'run'?"), also before anything is imported.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import importlib.metadata
import os
import signal
import subprocess
import sys
import tempfile
import threading
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

__all__ = ["INTERRUPTED_EXIT", "console", "main", "version_text"]

_COMMANDS = {
    "paper": ("afsmc_study.paper", "run the paper's §6 case and write Fig. 4–7 and metrics.csv"),
    "run": ("afsmc_study.run", "run a study config (default: default.toml) and build its report"),
    "bench": ("afsmc_study.bench", "print speed figures, side by side with python-control"),
    "report": ("afsmc_study.report", "build report.html and report.pdf from a results folder"),
    "check": ("afsmc_study.check", "check a results folder against metric thresholds"),
    "findings": ("afsmc_study.findings", "print the README's findings block from a results folder"),
    "tune": ("afsmc_study.tune", "tune every controller with the same budget; write tuned.toml"),
}
INTERRUPTED_EXIT = 128 + signal.SIGINT
"""Exit code after Ctrl-C (130, :attr:`study.errors.StudyInterruptedError.exit_code`)."""


def version_text() -> str:
    """``afsmc-study <package version> (code <git commit or package version>)``.

    The same as :func:`study.store.provenance.code_version` and
    :func:`~study.store.provenance.package_version` (tests/test_version.py holds the two to
    one answer), computed here with the standard library only: ``--version`` imports neither
    :mod:`study` nor numba, and answers in a fraction of a second.

    Returns
    -------
    str
        The package version (``unknown`` when not installed) and the code version:
        ``git <describe>`` (``git describe --always --dirty`` in the package's folder), else
        the package version, else ``unknown``.
    """
    try:
        package = importlib.metadata.version("afsmc-study")
    except importlib.metadata.PackageNotFoundError:
        package = None
    try:
        described = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        described = ""
    code = f"git {described}" if described else package or "unknown"
    return f"afsmc-study {package or 'unknown'} (code {code})"


class _Version(argparse.Action):
    """``--version``, computed only when asked for (it runs git)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help=str(kwargs.get("help", "")))

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        print(version_text())
        parser.exit()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``afsmc-study``: parse ``argv``, run the command, map how it ended to a code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: the command's own (0, or 1 for a failed check), 2 for bad input, 1 for a
        clean stop, 130 after Ctrl-C, 3 for a bug (the traceback in ``error.log``).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        return _main(argv)
    except KeyboardInterrupt:  # during start-up (imports, parsing), before a command runs
        chosen = next((a for a in argv if a in _COMMANDS), None)
        prefix = f"afsmc-study {chosen}" if chosen else "afsmc-study"
        print(f"{prefix}: interrupted", file=sys.stderr)
        return INTERRUPTED_EXIT


class _Parser(argparse.ArgumentParser):
    """An argument parser whose "invalid choice" error adds the closest choice, if any."""

    def error(self, message: str) -> NoReturn:
        """Print the usage and ``message`` (with "did you mean …?"), exit 2."""
        super().error(message + _close_choice(message))


def _close_choice(message: str) -> str:
    """``"; did you mean 'run'?"`` for argparse's ``invalid choice: 'rnu' (choose from …)``."""
    if "invalid choice: " not in message or "(choose from " not in message:
        return ""
    given = message.split("invalid choice: ", 1)[1].split(" (choose from ", 1)[0]
    listed = message.rsplit("(choose from ", 1)[1].rstrip(")")
    choices = [choice.strip().strip("'\"") for choice in listed.split(",")]
    close = difflib.get_close_matches(given.strip("'\""), choices, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _main(argv: list[str]) -> int:
    """:func:`main` once Ctrl-C is caught around it.

    Only the command that runs is imported, before parsing (its arguments); with no command
    or an unknown one (``--version``, ``--help``, a typo) nothing but the standard library is,
    and :mod:`study` (numba) only once the arguments parse.
    """
    parser = _Parser(
        prog="afsmc-study",
        description="Reproduce and compare Lin & Chen's adaptive fuzzy sliding mode controller.",
    )
    parser.add_argument("--version", action=_Version, help="print the package and code version")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )
    chosen = next((a for a in argv if not a.startswith("-")), None)
    modules = {}
    for name, (module_name, help_text) in _COMMANDS.items():
        sub_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name != chosen:
            continue  # import only the command that runs (a quick start, a quick refusal)
        module = importlib.import_module(module_name)
        module.configure(sub_parser)
        modules[name] = module
    args = parser.parse_args(argv)

    from study.errors import (
        InternalError,
        StudyInterruptedError,
        StudyStoppedError,
        UsageError,
        storage_error,
    )
    from study.run.interrupts import interrupt_requested

    prefix = f"afsmc-study {args.command}"
    try:
        return int(modules[args.command].execute(args))
    except (UsageError, FileNotFoundError) as exc:  # bad input: one clear line
        print(f"{prefix}: error: {exc}", file=sys.stderr)
        return UsageError.exit_code
    except (StudyStoppedError, InternalError) as exc:
        print(f"{prefix}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted", file=sys.stderr)
        return StudyInterruptedError.exit_code
    except Exception as exc:  # a bug: say so, keep the traceback in a file
        if interrupt_requested():  # Ctrl-C that numba turned into another exception
            print(f"{prefix}: interrupted", file=sys.stderr)
            return StudyInterruptedError.exit_code
        refused = storage_error(exc) if isinstance(exc, OSError) else None
        if refused is not None:  # the disk (no space, read-only), not a bug: one line
            print(f"{prefix}: {refused}", file=sys.stderr)
            return refused.exit_code
        log = _write_log(args)
        print(f"{prefix}: {InternalError(f'{type(exc).__name__}: {exc}', log)}", file=sys.stderr)
        return InternalError.exit_code


def _write_log(args: argparse.Namespace) -> Path:
    """Write the current traceback to ``error.log`` in the command's folder, else a temp file."""
    folder = next(
        (
            Path(value)
            for key in ("out", "results")
            if isinstance(value := getattr(args, key, None), (str, Path)) and Path(value).is_dir()
        ),
        None,
    )
    if folder is not None and os.access(folder, os.W_OK):
        log = folder / "error.log"
    else:
        handle, name = tempfile.mkstemp(prefix="afsmc-study-error-", suffix=".log")
        os.close(handle)
        log = Path(name)
    with log.open("a", encoding="utf-8") as stream:
        stream.write(traceback.format_exc())
    return log


def console() -> None:
    """The ``afsmc-study`` executable: :func:`main`, then exit with its code.

    After Ctrl-C, and after any failure that leaves a thread the interpreter would join (a
    full disk stopping a parallel study), the process ends with ``os._exit``: every result is
    already stored atomically and the folder lock is released by the OS, while a normal
    interpreter shutdown would join the process pool's manager thread, which can wait for ever
    on a worker terminated in the middle of a write to its queue (seen in CI after Ctrl-C, and
    after a full disk: the message printed, the process alive).
    """
    code = main()
    if code == INTERRUPTED_EXIT or (code != 0 and _threads_left()):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _threads_left() -> bool:
    """Whether a thread the interpreter would join at exit is still alive (e.g. a process
    pool's manager thread after a failed write stopped the study: a full disk)."""
    main_thread = threading.main_thread()
    return any(
        thread is not main_thread and thread.is_alive() and not thread.daemon
        for thread in threading.enumerate()
    )


if __name__ == "__main__":  # pragma: no cover
    console()
