"""``python -m afsmc_study``: the ``afsmc-study`` command (:func:`afsmc_study.main.console`)."""

from afsmc_study.main import console

console()
