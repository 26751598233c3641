"""The code part of a run's fingerprint covers every module whose code can change its numbers.

An edit of a module's source is simulated by making :meth:`pathlib.Path.read_bytes` return
the file with a line appended (the fingerprint reads sources through it); the plugin cases
edit real files in a temporary folder.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from afsmc import registry
from afsmc.controller import Controller
from study.config.study_config import parse_config
from study.run.runner import run_study
from study.store import fingerprint

RUN_PATH_SAMPLE = (
    "study.run.execution",  # executes the run
    "study.design.scenarios",  # x0, the true plant, the settings
    "study.sim.series",  # the stored series
    "study.sim.simulator",
    "study.sim.metrics",
    "afsmc.plant",
    "afsmc.adaptive",  # the controller's module
    "afsmc.fuzzy",  # a helper the controller's module imports
    "afsmc.sliding",
)
NOT_NUMERIC = (
    "afsmc_study.main",
    "afsmc_study.run",
    "reports.assemble.report",
    "study.store.folder",
    "study.run.backends",
)


pytestmark = pytest.mark.usefixtures("fresh_source_hashes")  # tests/conftest.py


def _edit(monkeypatch: pytest.MonkeyPatch, module_name: str) -> None:
    """Make the source of ``module_name`` read with one more line, as after an edit."""
    target = Path(str(sys.modules[module_name].__file__)).resolve()
    read = Path.read_bytes

    def edited(self: Path) -> bytes:
        data = read(self)
        return data + b"\nEDITED = 1\n" if self.resolve() == target else data

    monkeypatch.setattr(Path, "read_bytes", edited)
    fingerprint._source_sha256.cache_clear()


def _afsmc() -> Controller:
    return registry.make_controller("afsmc")


def test_the_run_path_and_the_controller_are_in_the_code_part() -> None:
    code = fingerprint.code_hashes(_afsmc())
    missing = [name for name in RUN_PATH_SAMPLE if name not in code]
    assert not missing, f"not in a run's code part: {missing}"
    for name in NOT_NUMERIC:  # they cannot change a number: outside by construction
        assert name not in code


def test_an_edit_of_any_module_of_the_closure_changes_the_code_hash(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    controller = _afsmc()
    before = fingerprint.code_hashes(controller)
    for name in (*RUN_PATH_SAMPLE, *sorted(before)):
        with monkeypatch.context() as patch:
            _edit(patch, name)
            after = fingerprint.code_hashes(controller)
        fingerprint._source_sha256.cache_clear()
        assert name in after, name
        assert {k for k in after if after[k] != before.get(k)} == {name}


def test_an_edit_of_scenarios_recomputes_the_stored_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = parse_config(
        '[study]\nname = "edit"\nseed = 1\n[[controllers]]\nname = "afsmc"\n'
        "[simulation]\nT = 0.2\nTs = 0.001\n[axes]\nmass = { m1 = [1.0, 2.0] }\n",
        file="edit.toml",
    )
    out = tmp_path / "out"
    first = run_study(config, out, jobs=1, progress=False, note=lambda line: None)
    assert first.n_computed == 2
    _edit(monkeypatch, "study.design.scenarios")  # e.g. a changed initial rate
    again = run_study(config, out, jobs=1, progress=False, note=lambda line: None)
    assert (again.n_computed, again.n_skipped) == (2, 0)
    assert again.recomputed == {"code of afsmc changed (study.design.scenarios)": 2}


PLUGIN = '''
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
from {helper} import GAIN


class HelpedController(AdaptiveFuzzySlidingMode):
    """The AFSMC under a plugin's class, with a helper module of the plugin's own."""


def make(**overrides):
    from {lazy} import scale  # imported when the controller is built

    controller = make_afsmc(**overrides)
    controller.__class__ = HelpedController
    return controller
'''


@pytest.fixture
def plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Callable[[], Controller]]:
    """A plugin module ``helped_ctl`` beside its helpers ``helped_gain`` and ``helped_lazy``."""
    (tmp_path / "helped_ctl.py").write_text(PLUGIN.format(helper="helped_gain", lazy="helped_lazy"))
    (tmp_path / "helped_gain.py").write_text("GAIN = 2.0\n")
    (tmp_path / "helped_lazy.py").write_text("def scale(x):\n    return 2.0 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("helped_ctl")
    registry.register_controller("helped", module.make)
    yield lambda: registry.make_controller("helped")
    registry.unregister_controller("helped")
    for name in ("helped_ctl", "helped_gain", "helped_lazy"):
        sys.modules.pop(name, None)


@pytest.mark.parametrize("helper", ["helped_gain", "helped_lazy"])
def test_an_edit_of_a_plugin_helper_changes_the_code_hash(
    plugin: Callable[[], Controller], tmp_path: Path, helper: str
) -> None:
    controller = plugin()
    before = fingerprint.code_hashes(controller)
    assert {"helped_ctl", helper} <= set(before)
    file = tmp_path / f"{helper}.py"
    file.write_text(file.read_text() + "# an edit\n")
    fingerprint._source_sha256.cache_clear()
    after = fingerprint.code_hashes(controller)
    assert {k for k in after if after[k] != before.get(k)} == {helper}
    assert "numpy" not in after  # third-party code is the packages part, not the code part


def _many(entries: list[tuple[str, str]]) -> str:
    """A study of one run per ``(name, params)`` entry, each its own label."""
    blocks = "".join(
        f'[[controllers]]\nname = "{name}"\nlabel = "{name}-{i}"\nparams = {{ {params} }}\n'
        for i, (name, params) in enumerate(entries)
    )
    return (
        f'[study]\nname = "many"\n{blocks}[simulation]\nT = 0.1\n'
        "[axes]\ninitial_angles = [[0.1, 0.1]]\n"
    )


def test_code_and_package_parts_are_computed_once_per_controller_class(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 2,000 entries of one controller once walked the module closure 2,000 times (~40 s)
    from study.design.scenarios import expand_runs
    from study.run.runner import run_fingerprints

    walks: list[tuple[str, ...]] = []
    versions: list[str] = []
    closure, version = fingerprint.module_closure, fingerprint.package_version

    def counted_closure(roots: tuple[str, ...]) -> tuple[str, ...]:
        walks.append(roots)
        return closure(roots)

    def counted_version(name: str) -> str:
        versions.append(name)
        return version(name)

    monkeypatch.setattr(fingerprint, "module_closure", counted_closure)
    monkeypatch.setattr(fingerprint, "package_version", counted_version)
    entries = [("smc", f"K = {1.0 + i / 100}") for i in range(40)]
    entries += [("lqr", f"R = {0.01 + i / 1000}") for i in range(10)]
    specs = expand_runs(parse_config(_many(entries), file="many.toml"))
    found = run_fingerprints(specs)
    assert len(found) == 50
    assert len({fp for _, fp in found.values()}) == 50  # each run its own fingerprint
    controller_walks = [roots for roots in walks if "study.run.execution" in roots]
    assert len(controller_walks) == len(set(controller_walks)) == 2  # smc's and lqr's classes
    assert sorted(versions) == sorted(fingerprint.NUMERIC_PACKAGES)  # read once
    codes: dict[str, list[dict[str, str]]] = {}
    for spec in specs:
        codes.setdefault(spec.controller.name, []).append(found[spec.run_id][0]["code"])
    for name, same in codes.items():  # the shared part is each class's own code closure
        assert all(code == same[0] for code in same), name
    assert codes["smc"][0] != codes["lqr"][0]


TWO_MODULE_CONTROLLER = '''
import importlib

from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
{imported}


class TwoModuleController(AdaptiveFuzzySlidingMode):
    """The AFSMC under a plugin's class, its adaptation gain from the plugin's helper."""


def make(**overrides):
    controller = make_afsmc(**{{"gamma": {gain}, **overrides}})
    controller.__class__ = TwoModuleController
    return controller
'''
HELPER_USES = {
    "imported": ("from .helper import GAIN", "GAIN"),
    # a gain table chosen by name: no import statement names the helper
    "by name": ("", 'importlib.import_module(__package__ + ".helper").GAIN'),
}
TINY = (
    '[study]\nname = "two-module"\nseed = 1\n[[controllers]]\nname = "two-module"\n'
    "[simulation]\nT = 0.05\nTs = 0.001\n[axes]\nmass = { m1 = [1.0] }\n"
)


@pytest.fixture
def two_module_plugin(tmp_path: Path) -> Iterator[Path]:
    """A plugin package ``two_module_plugin/`` in ``tmp_path``; yields its folder."""
    yield tmp_path / "site" / "two_module_plugin"
    registry.unregister_controller("two-module")
    for name in [name for name in sys.modules if name.startswith("two_module_plugin")]:
        sys.modules.pop(name)


@pytest.mark.parametrize("use", sorted(HELPER_USES))
def test_an_edit_of_a_plugin_packages_helper_recomputes_its_runs(
    two_module_plugin: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, use: str
) -> None:
    package = two_module_plugin
    package.mkdir(parents=True)
    (package / "__init__.py").write_text('"""A plugin of two modules."""\n')
    (package / "helper.py").write_text("GAIN = 2.0\n")
    imported, gain = HELPER_USES[use]
    (package / "controller.py").write_text(
        TWO_MODULE_CONTROLLER.format(imported=imported, gain=gain)
    )
    monkeypatch.syspath_prepend(str(package.parent))
    registry.register_controller(
        "two-module", importlib.import_module("two_module_plugin.controller").make
    )
    config = parse_config(TINY, file="two-module.toml")
    out = tmp_path / "out"

    def run() -> tuple[int, int, dict[str, int]]:
        summary = run_study(config, out, jobs=1, progress=False, note=lambda line: None)
        return summary.n_computed, summary.n_skipped, dict(summary.recomputed)

    assert run() == (1, 0, {})
    assert run() == (0, 1, {})  # nothing edited: reused
    (package / "helper.py").write_text("GAIN = 2.5\n")  # only the helper
    fingerprint._source_sha256.cache_clear()  # as in a new process
    assert run() == (1, 0, {"code of two-module changed (two_module_plugin.helper)": 1})
    assert run() == (0, 1, {})


def test_a_plugin_package_too_large_to_hash_is_refused(
    two_module_plugin: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    two_module_plugin.mkdir(parents=True)
    for name in ("__init__", "a", "b"):
        (two_module_plugin / f"{name}.py").write_text("X = 1\n")
    (two_module_plugin / "sub").mkdir()
    (two_module_plugin / "sub" / "c.py").write_text("Y = 2\n")
    monkeypatch.syspath_prepend(str(two_module_plugin.parent))
    hashes = fingerprint.package_hashes("two_module_plugin")
    assert list(hashes) == [
        "two_module_plugin",
        "two_module_plugin.a",
        "two_module_plugin.b",
        "two_module_plugin.sub.c",
    ]
    assert fingerprint.package_hashes("afsmc_no_such_package") == {}
    monkeypatch.setattr(fingerprint, "MAX_PACKAGE_FILES", 3)
    with pytest.raises(fingerprint.PackageTooLargeError, match=r"more than 3 \.py files"):
        fingerprint.package_hashes("two_module_plugin")
