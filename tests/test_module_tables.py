"""Module docstrings whose tables the docs render: each parses as reStructuredText, and each
limit of study.config.validation carries its own description."""

from __future__ import annotations

import ast
import importlib
import inspect
import itertools

import docutils.core
import pytest
from docutils import nodes
from docutils.parsers.rst import roles

SPHINX_ROLES = ("class", "data", "func", "mod", "meth", "attr", "exc")
"""The Sphinx cross-reference roles the docstrings use (plain docutils knows none of them)."""


@pytest.mark.parametrize("module_name", ["study.errors", "study.config.validation"])
def test_the_module_docstring_parses_without_a_docutils_message(module_name: str) -> None:
    for role in SPHINX_ROLES:
        roles.register_generic_role(role, nodes.literal)
    doc = importlib.import_module(module_name).__doc__
    assert doc
    # halt_level 2: any warning or error (a malformed table) raises instead of being printed
    tree = docutils.core.publish_doctree(
        doc, settings_overrides={"halt_level": 2, "report_level": 5}
    )
    assert tree.findall(nodes.table)


def _constant_docs(module_name: str) -> dict[str, str]:
    """Each module-level constant → the string literal right after its assignment."""
    body = ast.parse(inspect.getsource(importlib.import_module(module_name))).body
    out = {}
    for statement, following in itertools.pairwise(body):
        if (
            isinstance(statement, ast.Assign)
            and isinstance(statement.targets[0], ast.Name)
            and isinstance(following, ast.Expr)
            and isinstance(following.value, ast.Constant)
            and isinstance(following.value.value, str)
        ):
            out[statement.targets[0].id] = following.value.value
    return out


def test_each_seed_limit_has_its_own_description() -> None:
    docs = _constant_docs("study.config.validation")
    assert "int64" in docs["MAX_SEED"]
    assert "32 bits" in docs["MAX_TUNE_SEED"]
    assert "int64" not in docs["MAX_TUNE_SEED"]
