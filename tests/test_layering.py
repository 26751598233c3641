"""The layers: each package imports only the packages below it.

    afsmc_study  the command line, on top: combines study/ and reports/
    reports    figures, tables, the report, thresholds (reads results; may use study/)
    study      configs, simulator, metrics, runner
    baselines  the comparison controllers
    afsmc      the paper's method, the plant and its python-control model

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

FORBIDDEN: dict[str, frozenset[str]] = {
    "afsmc": frozenset({"baselines", "study", "reports", "afsmc_study"}),
    "baselines": frozenset({"study", "reports", "afsmc_study"}),
    "study": frozenset({"reports", "afsmc_study"}),
    "reports": frozenset({"afsmc_study"}),
}
"""Package → the top-level packages it must not import."""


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


def layering_violations(
    root: Path, forbidden: Mapping[str, frozenset[str]] = FORBIDDEN
) -> list[str]:
    """``file:line: <package> imports <module> (<package> must not import <top>)`` per breach."""
    found = []
    for package, banned in forbidden.items():
        for file in sorted((root / package).rglob("*.py")):
            for line, module in imported_modules(root, file):
                top = module.split(".")[0]
                if top in banned:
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
    for package in [*FORBIDDEN, "afsmc_study"]:
        files = list((ROOT / package).rglob("*.py"))
        assert len(files) > 3, f"{package}: {len(files)} files (is the test looking elsewhere?)"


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
