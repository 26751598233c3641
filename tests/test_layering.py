"""The layers: each package imports only the packages below it, and so does each sub-package.

    afsmc_study  the command line, on top: combines study/ and reports/
    reports      figures, tables, the report, thresholds (reads results; may use study/)
    study        configs, simulator, metrics, store, runner, tuning, bench
    baselines    the comparison controllers
    afsmc        the paper's method, the plant and its python-control model, and below the
                 controllers the plant-side signals (afsmc.signals) and hardware (afsmc.hardware)

Inside ``study`` (bottom to top): ``errors`` and ``progress`` (neither imports the other);
``config`` and ``sim`` (neither imports the other); ``design`` (a config expanded into runs);
``store``; ``run``; ``tune`` and ``bench`` (neither imports the other); ``studies``. Inside
``reports``: ``style``; ``data``; ``render``; ``stats``; ``sections``; ``check`` (reads a
folder's numbers only: data and style); ``assemble``.

Every ``.py`` file of each package is parsed with :mod:`ast`: ``import``, ``from … import``
(relative ones resolved), at module level or inside a function, and calls of
``importlib.import_module("…")`` / ``__import__("…")`` with a literal name.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

TOP: dict[str, frozenset[str]] = {
    "afsmc": frozenset({"baselines", "study", "reports", "afsmc_study"}),
    "baselines": frozenset({"study", "reports", "afsmc_study"}),
    "study": frozenset({"reports", "afsmc_study"}),
    "reports": frozenset({"afsmc_study"}),
}
"""Top-level package → the top-level packages it must not import."""


def _above(*names: str) -> frozenset[str]:
    return frozenset(names)


_STUDY_ABOVE_SIM = ("study.design", "study.store", "study.run", "study.tune", "study.bench")
_REPORTS_ABOVE_RENDER = ("reports.stats", "reports.sections", "reports.check", "reports.assemble")
_AFSMC_CONTROLLERS_AND_PLANT = (
    "afsmc.adaptive",
    "afsmc.checks",
    "afsmc.controller",
    "afsmc.learning_afsmc",
    "afsmc.model_based",
    "afsmc.plant",
    "afsmc.plant_iosys",
    "afsmc.plant_models",
    "afsmc.plants",
    "afsmc.python_controller",
    "afsmc.registry",
    "afsmc.rigid_plant",
)

INSIDE: dict[str, frozenset[str]] = {
    # afsmc: the plant-side signals and hardware sit below the controllers and the plant
    "afsmc.signals": _above(*_AFSMC_CONTROLLERS_AND_PLANT, "afsmc.hardware"),
    "afsmc.hardware": _above(*_AFSMC_CONTROLLERS_AND_PLANT),
    # study
    "study.errors": _above("study.config", "study.sim", *_STUDY_ABOVE_SIM, "study.studies"),
    "study.progress": _above(
        "study.errors", "study.config", "study.sim", *_STUDY_ABOVE_SIM, "study.studies"
    ),
    "study.config": _above("study.sim", *_STUDY_ABOVE_SIM, "study.studies"),
    "study.sim": _above("study.config", *_STUDY_ABOVE_SIM, "study.studies"),
    "study.design": _above(*_STUDY_ABOVE_SIM[1:], "study.studies"),
    "study.store": _above(*_STUDY_ABOVE_SIM[2:], "study.studies"),
    "study.run": _above("study.tune", "study.bench", "study.studies"),
    "study.tune": _above("study.bench", "study.studies"),
    "study.bench": _above("study.tune", "study.studies"),
    # reports
    "reports.style": _above("reports.data", "reports.render", *_REPORTS_ABOVE_RENDER),
    "reports.data": _above("reports.render", *_REPORTS_ABOVE_RENDER),
    "reports.render": _above(*_REPORTS_ABOVE_RENDER),
    "reports.stats": _above("reports.sections", "reports.check", "reports.assemble"),
    "reports.sections": _above("reports.check", "reports.assemble"),
    "reports.check": _above(
        "reports.render", "reports.stats", "reports.sections", "reports.assemble"
    ),
}
"""Sub-package (or module) → the modules, at any depth below them, it must not import."""

ON_TOP = frozenset({"study.studies", "reports.assemble"})
"""Parts of ``study`` and ``reports`` that nothing inside their package may import."""

FORBIDDEN: dict[str, frozenset[str]] = {**TOP, **INSIDE}
"""Package, sub-package or module → what it must not import (a name and everything below it)."""


def _module_parts(root: Path, file: Path) -> list[str]:
    parts = list(file.relative_to(root).with_suffix("").parts)
    return parts[:-1] if parts[-1] == "__init__" else parts


def _dynamic_name(node: ast.Call) -> str | None:
    """The literal module name of ``importlib.import_module("x")``, ``import_module("x")`` or
    ``__import__("x")``; None for any other call or a computed name."""
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if name not in ("import_module", "__import__") or not node.args:
        return None
    first = node.args[0]
    return first.value if isinstance(first, ast.Constant) and isinstance(first.value, str) else None


def imported_modules(root: Path, file: Path) -> Iterator[tuple[int, str]]:
    """(line, absolute module name) of every import in ``file``, wherever it stands."""
    tree = ast.parse(file.read_text(encoding="utf-8"), filename=str(file))
    package = _module_parts(root, file)
    if file.name != "__init__.py":
        package = package[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                yield node.lineno, ".".join([*base, *([node.module] if node.module else [])])
            elif node.module:
                yield node.lineno, node.module
        elif isinstance(node, ast.Call) and (name := _dynamic_name(node)) is not None:
            yield node.lineno, name


def _files(root: Path, package: str) -> list[Path]:
    """The ``.py`` files of ``package`` (a dotted package or module name) under ``root``."""
    path = root.joinpath(*package.split("."))
    if path.is_dir():
        return sorted(path.rglob("*.py"))
    module = path.with_suffix(".py")
    return [module] if module.is_file() else []


def is_within(module: str, prefix: str) -> bool:
    """Whether ``module`` is ``prefix`` or below it (``study.run.x`` is, ``study.runner`` not)."""
    return module == prefix or module.startswith(prefix + ".")


def layering_violations(
    root: Path, forbidden: Mapping[str, frozenset[str]] = FORBIDDEN
) -> list[str]:
    """``file:line: <package> imports <module> (<package> must not import <…>)`` per breach."""
    found = []
    for package, banned in forbidden.items():
        for file in _files(root, package):
            for line, module in imported_modules(root, file):
                if any(is_within(module, name) for name in banned):
                    found.append(
                        f"{file.relative_to(root).as_posix()}:{line}: {package} imports "
                        f"{module} ({package} must not import {', '.join(sorted(banned))})"
                    )
    return found


def assert_layered(root: Path) -> None:
    """Fail with one line per forbidden import under ``root``."""
    found = layering_violations(root)
    assert not found, "imports against the layering:\n" + "\n".join(found)


def test_every_package_has_files() -> None:
    for package in [*TOP, "afsmc_study"]:
        files = _files(ROOT, package)
        assert len(files) > 3, f"{package}: {len(files)} files (is the test looking elsewhere?)"
    for package in INSIDE:
        assert _files(ROOT, package), f"{package}: no files (moved without the rule?)"


def test_every_part_of_study_and_reports_has_its_layer() -> None:
    # a new sub-package or top-level module is not left outside the rules
    for top in ("study", "reports"):
        parts = {
            f"{top}.{p.stem if p.suffix else p.name}"
            for p in (ROOT / top).iterdir()
            if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
        }
        assert parts - set(INSIDE) - ON_TOP == set(), f"{top}: parts without a layer"
    for top_part in ON_TOP:
        for package, banned in INSIDE.items():
            if package.split(".")[0] == top_part.split(".")[0]:
                assert any(is_within(top_part, name) for name in banned), (package, top_part)


def test_no_package_imports_a_layer_above_it() -> None:
    assert_layered(ROOT)


def test_the_parser_sees_the_imports_the_packages_do_have() -> None:
    # the allowed direction is seen, so an empty list of breaches is not an empty parse
    seen = {m for f in (ROOT / "afsmc_study").rglob("*.py") for _, m in imported_modules(ROOT, f)}
    assert {"study.run.paper", "reports.assemble.paper_figures", "reports.assemble.report"} <= seen
    assert "afsmc_study.run" not in seen  # main.py names it in a table, not an import call
    seen = {m for _, m in imported_modules(ROOT, ROOT / "afsmc_study" / "main.py")}
    assert "study.errors" in seen


def _write(root: Path, relative: str, text: str) -> None:
    file = root / relative
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(text, encoding="utf-8")


@pytest.fixture
def tangled(tmp_path: Path) -> Path:
    """A tree with one forbidden import of each kind, and allowed ones around them."""
    _write(tmp_path, "afsmc/__init__.py", "")
    _write(tmp_path, "afsmc/model.py", "import numpy\nimport baselines.lqr\n")
    _write(tmp_path, "baselines/__init__.py", "from afsmc import model\n")
    _write(
        tmp_path, "baselines/gain.py", "def f():\n    from study.sim.interop import plant_nlsys\n"
    )
    _write(tmp_path, "study/__init__.py", "")
    _write(
        tmp_path,
        "study/sub/job.py",
        "import importlib\n\n\ndef build():\n"
        '    return importlib.import_module("reports.assemble.report")\n',
    )
    _write(tmp_path, "study/sub/__init__.py", "from .. import job_free\nfrom ..sub import job\n")
    _write(tmp_path, "reports/__init__.py", "from study import config\n")
    _write(tmp_path, "reports/late.py", "if True:\n    __import__('afsmc_study.main')\n")
    return tmp_path


def test_a_forbidden_import_fails_naming_file_and_line(tangled: Path) -> None:
    assert layering_violations(tangled) == [
        "afsmc/model.py:2: afsmc imports baselines.lqr "
        "(afsmc must not import afsmc_study, baselines, reports, study)",
        "baselines/gain.py:2: baselines imports study.sim.interop "
        "(baselines must not import afsmc_study, reports, study)",
        "study/sub/job.py:5: study imports reports.assemble.report "
        "(study must not import afsmc_study, reports)",
        "reports/late.py:2: reports imports afsmc_study.main (reports must not import afsmc_study)",
    ]
    with pytest.raises(AssertionError, match=r"study/sub/job\.py:5: study imports reports"):
        assert_layered(tangled)


def test_relative_imports_are_resolved(tangled: Path) -> None:
    # a relative import never leaves its top-level package: resolved, it is allowed
    init = tangled / "study" / "sub" / "__init__.py"
    assert [m for _, m in imported_modules(tangled, init)] == ["study", "study.sub"]
    _write(tangled, "reports/deep/part.py", "from ..late import x\nfrom . import y\n")
    part = tangled / "reports" / "deep" / "part.py"
    assert [m for _, m in imported_modules(tangled, part)] == ["reports.late", "reports.deep"]


@pytest.fixture
def tangled_inside(tmp_path: Path) -> Path:
    """A tree with forbidden imports between sub-packages, and allowed ones around them."""
    _write(tmp_path, "study/__init__.py", "from study.sim.simulator import simulate\n")
    _write(tmp_path, "study/errors.py", "import json\n")
    _write(tmp_path, "study/sim/__init__.py", "")
    _write(
        tmp_path,
        "study/sim/simulator.py",
        "from afsmc.signals.reference import Reference\nfrom study.errors import UsageError\n"
        "\n\ndef simulate():\n    from study.run.runner import run_study\n",
    )
    _write(
        tmp_path, "study/sim/metrics.py", "from ..config.axes import Axes\nfrom . import result\n"
    )
    _write(
        tmp_path, "study/run/runner.py", "from study.sim import simulator\nimport study.runner_x\n"
    )
    _write(tmp_path, "reports/render/html.py", "import reports.sections.verdict\n")
    _write(tmp_path, "reports/sections/verdict.py", "from reports.render.html import render\n")
    _write(
        tmp_path, "afsmc/signals/reference.py", "from afsmc.layout import L\nimport afsmc.plants\n"
    )
    return tmp_path


def test_a_forbidden_import_between_sub_packages_fails(tangled_inside: Path) -> None:
    found = layering_violations(tangled_inside)
    assert [line.split(" (")[0] for line in found] == [
        "afsmc/signals/reference.py:2: afsmc.signals imports afsmc.plants",
        "study/sim/metrics.py:1: study.sim imports study.config.axes",
        "study/sim/simulator.py:6: study.sim imports study.run.runner",
        "reports/render/html.py:1: reports.render imports reports.sections.verdict",
    ]
    assert "(study.sim must not import study.bench, study.config, study.design," in found[1]
    with pytest.raises(AssertionError, match=r"study/sim/simulator\.py:6: study\.sim imports"):
        assert_layered(tangled_inside)


def test_a_rule_holds_a_name_and_what_is_below_it_only() -> None:
    assert is_within("study.run", "study.run")
    assert is_within("study.run.runner", "study.run")
    assert not is_within("study.runner_x", "study.run")
    assert not is_within("afsmc.plants.arm", "afsmc.plant")
