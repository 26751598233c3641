"""Each command module's usage line (the first paragraph of its docstring, which the docs'
command page shows) names every option its parser takes: ``run`` omitted ``--no-report`` and
``--no-progress``, ``tune`` ``--check-dimensions`` and ``--no-progress``."""

from __future__ import annotations

import argparse
import importlib

import pytest

from afsmc_study.main import _COMMANDS


@pytest.mark.parametrize("command", sorted(_COMMANDS))
def test_the_usage_line_names_every_option(command: str) -> None:
    module = importlib.import_module(_COMMANDS[command][0])
    parser = argparse.ArgumentParser()
    module.configure(parser)
    options = [
        action.option_strings[-1]
        for action in parser._actions
        if action.option_strings and "-h" not in action.option_strings
    ]
    assert module.__doc__ is not None
    usage = module.__doc__.split("\n\n", 1)[0]
    assert usage.startswith(f"``afsmc-study {command}")
    missing = [option for option in options if f"[{option}" not in usage]
    assert missing == [], f"afsmc-study {command}: the usage line omits {missing}"
