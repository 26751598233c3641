"""Sphinx directives that render tables straight from the code, so they are written once.

``config-reference``
    every table and key of a study config (:data:`study.config.schema.SCHEMA`);
``tune-config-reference``
    every table and key of a tune config (:data:`study.tune.schema.TUNE_SCHEMA`);
``deviations-table``
    every deviation from the paper (:data:`afsmc.deviations.DEVIATIONS`);
``controller-table``
    every controller registered through the entry-point group, with its distribution;
``plant-catalogue``
    every registered plant: its states, inputs, parameters, bounds, reference and ranges;
``controller-catalogue``
    every registered controller with the plants it serves and every parameter, its default
    and its meaning (from the parameters class's numpydoc docstring).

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
        from study.config.schema import render_rst

        return render_rst()


class TuneConfigReference(_RstDirective):
    def text(self) -> str:
        from study.config.schema import render_rst
        from study.tune.schema import TUNE_SCHEMA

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


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    return str(value)


def plant_catalogue() -> str:
    """reStructuredText of every registered plant (the ``plant-catalogue`` directive)."""
    from afsmc.plants.registry import available_plants, get_plant, plant_origin

    parts = []
    for name in available_plants():
        plant = get_plant(name)
        dist, version = plant_origin(name)
        title = f"Plant ``{name}``"
        parts.append(f".. rubric:: {title}\n")
        parts.append(
            f"{_escape(plant.description)} ({_escape(plant.citation)}); from {dist} {version}. "
            f"Equations: {_escape(plant.equation)}. Family ``{plant.family}``; model-based "
            f"controllers assume the ``{plant.nominal_model}`` model; "
            f"{'a built-in compiled model' if plant.model_code is not None else 'a plugin'}.\n"
        )
        states = [
            [
                f"``{s.name}``",
                s.unit,
                s.noise,
                "yes" if s.measured else "no",
                _fmt(lo),
                _fmt(hi),
                _escape(s.description),
            ]
            for s, lo, hi in zip(plant.states, plant.lower, plant.upper, strict=True)
        ]
        parts.append(
            _list_table(
                ["state", "unit", "noise", "measured", "lower", "upper", "meaning"],
                states,
                "12 10 10 10 12 12 34",
            )
        )
        params = [
            [
                f"``{key}``",
                _fmt(value),
                plant.parameter_docs.get(key, ("", ""))[1],
                "yes" if key in plant.mismatch else "no",
                _escape(plant.parameter_docs.get(key, ("", ""))[0]),
            ]
            for key, value in plant.parameters.items()
        ]
        parts.append(
            _list_table(
                ["parameter", "nominal", "unit", "a study may scale it", "meaning"],
                params,
                "16 14 12 16 42",
            )
        )
        ref = plant.reference
        parts.append(
            f"Inputs {', '.join(plant.inputs)} ({plant.input_unit}). Leaving a bound ends a run: "
            f"*{_escape(plant.limit_cause)}*. Track states: "
            f"{', '.join(plant.state_names[i] for i in plant.track_states) or 'none'}. "
            "Default reference q_d,i = A_i sin(ω_i t + φ_i) + c_i with "
            f"A = {_fmt(ref['amplitude'])}, "
            f"ω = {_fmt(ref['omega'])}, φ = {_fmt(ref['phase'])}, c = {_fmt(ref['offset'])}; "
            f"x0 = {_fmt(plant.x0)}; fuzzy ranges of (q1, q2, q̇1, q̇2): "
            f"{_fmt(plant.fuzzy_ranges)}.\n"
        )
    return "\n".join(parts)


def _field_docs(cls: type) -> dict[str, str]:
    from numpydoc.docscrape import ClassDoc

    docs = {}
    for entry in ClassDoc(cls, config={"show_class_members": False})["Parameters"]:
        for field in entry.name.split(","):
            docs[field.strip()] = " ".join(entry.desc)
    return docs


def controller_catalogue() -> str:
    """reStructuredText of every registered controller (the ``controller-catalogue`` directive)."""
    import dataclasses

    from afsmc.registry import available_controllers, controller_origin, make_controller

    parts = []
    for name in available_controllers():
        controller = make_controller(name)
        dist, _ = controller_origin(name)
        title = f"Controller ``{name}``"
        parts.append(f".. rubric:: {title}\n")
        doc = (type(controller).__doc__ or "").strip().splitlines()
        params = getattr(controller, "params", None)
        family = controller.plant_family or "any (it uses no plant model, or does not say)"
        if params is not None and hasattr(params, "nominal_model"):
            family += " with its defaults; that of the plant its nominal_model names otherwise"
        parts.append(
            f"{_escape(doc[0] if doc else type(controller).__name__)} Class "
            f"``{type(controller).__module__}.{type(controller).__name__}``, from {dist}. "
            f"Serves the plants of the family: {family}.\n"
        )
        if params is not None and dataclasses.is_dataclass(params):
            docs = _field_docs(type(params))
            rows = [
                [
                    f"``{f.name}``",
                    _escape(_fmt(getattr(params, f.name))),
                    _escape(docs.get(f.name, "")),
                ]
                for f in dataclasses.fields(params)
                if f.init
            ]
            parts.append(_list_table(["parameter", "default", "meaning"], rows, "20 25 55"))
        else:
            described = {k: v for k, v in controller.describe().items() if k != "name"}
            if described:
                rows = [[f"``{k}``", _escape(_fmt(v)), ""] for k, v in described.items()]
                parts.append(_list_table(["parameter", "default", "meaning"], rows, "20 25 55"))
    return "\n".join(parts)


class PlantCatalogue(_RstDirective):
    def text(self) -> str:
        return plant_catalogue()


class ControllerCatalogue(_RstDirective):
    def text(self) -> str:
        return controller_catalogue()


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
    app.add_directive("plant-catalogue", PlantCatalogue)
    app.add_directive("controller-catalogue", ControllerCatalogue)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
