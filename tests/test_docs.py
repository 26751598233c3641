"""The documentation: every public function of the API pages has a page; the pages cover
every report section and the model pages reach no file outside the repository.

The site itself is built, with warnings as errors, by ``.ci/run``.
"""

from __future__ import annotations

import importlib
import inspect
import re
import runpy
import sys
import tomllib
from pathlib import Path

import pytest

from afsmc.checks import check_controller
from reports.assemble.report import SECTION_KEYS

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
API_MODULES = (
    "afsmc",
    "afsmc.registry",
    "afsmc.checks",
    "afsmc.python_controller",
    "afsmc.plant_iosys",
    "afsmc.lowlevel",
    "study.sim.simulator",
    "study.sim.interop",
    "study.run.paper",
    "study.studies",
    "reports.assemble.paper_figures",
)


def _listed() -> set[str]:
    """Every ``module.name`` an autosummary block of docs/api.rst lists."""
    listed, module = set(), ""
    for line in (DOCS / "api.rst").read_text(encoding="utf-8").splitlines():
        if match := re.match(r"\.\. currentmodule:: (\S+)", line):
            module = match.group(1)
        elif re.match(r"   [A-Za-z_]\w*$", line):
            listed.add(f"{module}.{line.strip()}")
    return listed


@pytest.mark.parametrize("module_name", API_MODULES)
def test_every_public_function_and_class_of_the_api_modules_has_a_page(module_name: str) -> None:
    module = importlib.import_module(module_name)
    listed = _listed()
    missing = [
        name
        for name in module.__all__
        if (
            inspect.isfunction(obj := getattr(module, name))
            or inspect.isclass(obj)
            or hasattr(obj, "py_func")
        )
        and f"{module_name}.{name}" not in listed
        and not any(entry.endswith(f".{name}") for entry in listed)
    ]
    assert not missing, f"{module_name}: no API page for {', '.join(missing)}"


def test_every_report_section_is_described() -> None:
    text = (DOCS / "report.md").read_text(encoding="utf-8")
    missing = [key for key in SECTION_KEYS if f"`{key}`" not in text]
    assert not missing, f"docs/report.md does not describe {', '.join(missing)}"


def test_no_page_cites_a_file_outside_the_repository() -> None:
    for page in DOCS.rglob("*.md"):
        text = page.read_text(encoding="utf-8")
        assert "DESIGN.md" not in text, page
        assert "../shared" not in text, page


def test_the_example_plugin_shown_in_the_tutorial_exists() -> None:
    text = (DOCS / "own-controller.md").read_text(encoding="utf-8")
    includes = [(DOCS / i).resolve() for i in re.findall(r"\{literalinclude\} (\S+)", text)]
    example = DOCS.parent / "examples" / "computed_torque"
    # the tutorial shows the example's package and the module its entry points name (an
    # empty list, a renamed module or a stale path fails)
    assert {p.name for p in includes} >= {"pyproject.toml", "afsmc_computed_torque.py"}
    for path in includes:
        assert path.is_file(), path
        assert path.is_relative_to(example), path
    project = tomllib.loads((example / "pyproject.toml").read_text(encoding="utf-8"))
    targets = project["project"]["entry-points"]["afsmc_study.controllers"].values()
    assert {f"{t.split(':')[0]}.py" for t in targets} <= {p.name for p in includes}


def test_the_tutorials_controllers_pass_the_checks(tmp_path: Path) -> None:
    text = (DOCS / "own-controller.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    code = "\n\n".join(block for block in blocks if "my_package" not in block)
    (tmp_path / "tutorial_controllers.py").write_text(code, encoding="utf-8")
    sys.path.insert(0, str(tmp_path))
    try:
        tutorial = importlib.import_module("tutorial_controllers")
    finally:
        sys.path.remove(str(tmp_path))
    for controller in (tutorial.PD(), tutorial.CompiledPD(), tutorial.NominalCT()):
        results = check_controller(controller)
        assert {r.status for r in results} == {"passed"}, controller.name
    # the model-based one on the arm: its family follows the model, and its checks run there
    on_arm = tutorial.NominalCT(nominal_model="arm")
    assert on_arm.plant_family == "arm"
    assert {r.status for r in check_controller(on_arm)} == {"passed"}


def test_the_config_page_names_every_bundled_config() -> None:
    text = (DOCS / "config.md").read_text(encoding="utf-8")
    bundled = sorted(p.stem for p in (DOCS.parent / "study" / "configs").glob("*.toml"))
    missing = [name for name in bundled if f"`{name}`" not in text]
    assert not missing, f"docs/config.md does not name the bundled configs {missing}"


def test_the_maths_renders_offline_from_the_built_site() -> None:
    """MathJax is served from the build's ``_static`` (the sphinx-mathjax-offline package of
    the docs extra), not from a CDN: offline, a CDN's maths shows as raw LaTeX."""
    conf = runpy.run_path(str(DOCS / "conf.py"))
    assert "sphinx-mathjax-offline" in conf["extensions"]
    path = conf["mathjax_path"]
    assert not re.match(r"(https?:)?//", path), path
    offline = pytest.importorskip("sphinx-mathjax-offline")
    assert (Path(offline.__file__).parent / "static" / path).is_file()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    docs = project["optional-dependencies"]["docs"]
    assert any(dep.startswith("sphinx-mathjax-offline") for dep in docs)
