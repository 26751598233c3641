"""The ``afsmc-study`` command line, the layer on top of :mod:`afsmc`, :mod:`baselines`,
:mod:`study` and :mod:`reports`; the package is named after the distribution.

:mod:`afsmc_study.main` parses the command line and maps how a command ended to an exit code;
each other module is one command, with ``configure(parser)`` (its arguments) and
``execute(args) -> int``. The work is done by plain functions of :mod:`study` (simulate, run a
study, tune, time) and :mod:`reports` (figures, the report, thresholds, findings); this is the
only package that combines the two. Nothing is imported here, so that a command imports only
what it uses.
"""

__all__: list[str] = []
