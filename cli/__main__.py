"""``python -m cli``: the ``afsmc-study`` command (:func:`cli.main.console`)."""

from cli.main import console

console()
