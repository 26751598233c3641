"""Sphinx directives that render tables straight from the code, so they are written once.

``config-reference``
    every table and key of a study config (:data:`study.config_schema.SCHEMA`);
``tune-config-reference``
    every table and key of a tune config (:data:`study.tune_schema.TUNE_SCHEMA`);
``deviations-table``
    every deviation from the paper (:data:`afsmc.deviations.DEVIATIONS`);
``controller-table``
    every controller registered through the entry-point group, with its distribution.

It also escapes the bars of absolute values and norms (``|s|``, ``‖θ‖`` is fine) in
docstrings, which reStructuredText would otherwise read as substitutions.
"""

from __future__ import annotations

from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


class _RstDirective(SphinxDirective):
    """A directive whose content is reStructuredText produced by :meth:`text`."""

    has_content = False

    def text(self) -> str:  # pragma: no cover - overridden
        raise NotImplementedError

    def run(self) -> list[nodes.Node]:
        container = nodes.container()
        lines = StringList(self.text().splitlines(), source=f"<{self.name}>")
        self.state.nested_parse(lines, self.content_offset, container)
        return container.children


def _escape(text: str) -> str:
    """Plain text for an rST cell: bars are absolute values, not substitutions."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")


def _list_table(header: list[str], rows: list[list[str]], widths: str) -> str:
    lines = [".. list-table::", "   :header-rows: 1", f"   :widths: {widths}", ""]
    for row in [header, *rows]:
        lines.append(f"   * - {row[0]}")
        lines += [f"     - {cell}" for cell in row[1:]]
    return "\n".join(lines) + "\n"


class ConfigReference(_RstDirective):
    def text(self) -> str:
        from study.config_schema import render_rst

        return render_rst()


class TuneConfigReference(_RstDirective):
    def text(self) -> str:
        from study.config_schema import render_rst
        from study.tune_schema import TUNE_SCHEMA

        return render_rst(TUNE_SCHEMA)


class DeviationsTable(_RstDirective):
    def text(self) -> str:
        from afsmc.deviations import DEVIATIONS

        rows = [
            [_escape(d[key]) for key in ("item", "paper", "here", "reason")] for d in DEVIATIONS
        ]
        return _list_table(["item", "the paper", "here", "why, and the test"], rows, "16 24 26 34")


class ControllerTable(_RstDirective):
    def text(self) -> str:
        from afsmc.registry import available_controllers, controller_origin, make_controller

        rows = []
        for name in available_controllers():
            dist, _ = controller_origin(name)
            controller = make_controller(name)
            kind = type(controller).__name__
            rows.append([f"``{name}``", kind, dist])
        return _list_table(["name", "class", "distribution"], rows, "20 40 40")


def escape_bars(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    """``|x|`` in a docstring is an absolute value, not an rST substitution: escape it."""
    for i, line in enumerate(lines):
        bare = line.strip()
        grid_row = bare.startswith(("|", "+")) and bare.endswith(("|", "+"))
        if "|" in line and not grid_row:
            lines[i] = line.replace("\\|", "|").replace("|", "\\|")


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("autodoc-process-docstring", escape_bars, priority=100)
    app.add_directive("config-reference", ConfigReference)
    app.add_directive("tune-config-reference", TuneConfigReference)
    app.add_directive("deviations-table", DeviationsTable)
    app.add_directive("controller-table", ControllerTable)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
