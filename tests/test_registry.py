"""afsmc.registry: entry points, runtime registration, broken plugins, origins."""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

from afsmc import registry
from afsmc.adaptive import make_afsmc
from study.config.study_config import parse_config
from study.config.validation import ConfigError

BUILTINS = {"afsmc", "fsmc", "lqr", "smc", "smc-boundary"}
ROOT = Path(__file__).resolve().parents[1]


def test_every_builtin_is_an_entry_point_of_this_distribution() -> None:
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group=registry.GROUP)}
    assert set(eps) >= BUILTINS
    assert {eps[name].dist.name for name in BUILTINS} == {"afsmc-study"}  # type: ignore[union-attr]
    assert set(registry.available_controllers()) >= BUILTINS


def test_origin_names_distribution_and_version() -> None:
    dist, version = registry.controller_origin("lqr")
    assert dist == "afsmc-study"
    assert version == importlib.metadata.version("afsmc-study")
    with pytest.raises(KeyError, match="nope"):
        registry.controller_origin("nope")


def test_building_the_papers_controller_imports_no_layer_above_it() -> None:
    # at run time, in a fresh process: what tests/test_layering.py's reading of the import
    # statements cannot see (an importlib call, an entry point loaded by the registry)
    code = (
        "import sys\n"
        "from afsmc import registry\n"
        "controller = registry.make_controller('afsmc')\n"
        "import numpy as np\n"
        "x = np.array([0.1, 0.1, 0.0, 0.0])\n"
        "z = controller.initial_state(x)\n"
        "controller.step(0.0, 1e-3, x, np.zeros(6), z)\n"
        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in"
        " ('baselines', 'study', 'reports', 'afsmc_study'))))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert done.stdout.split() == [], f"afsmc imported {done.stdout.strip()}"


def test_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(KeyError, match=r"'pd'.*afsmc, afsmc-cl, ctc-arm, fsmc, lqr"):
        registry.make_controller("pd")
    with pytest.raises(KeyError, match=r"did you mean 'sta-smc'\?"):
        registry.make_controller("sta_smc")


@pytest.mark.parametrize("name", [["lqr"], {"lqr": 1}, 3, None])
def test_a_name_that_is_not_a_str_is_the_documented_key_error(name: object) -> None:
    """A list used to reach the dict look-up first: ``TypeError: unhashable type``."""
    expected = rf"controller: got {re.escape(repr(name))} \(a {type(name).__name__}\), "
    expected += r"expected a controller name \(a str\), one of afsmc, afsmc-cl"
    for look_up in (registry.resolve_controller, registry.make_controller):
        with pytest.raises(KeyError, match=expected):
            look_up(name)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match=expected):
        registry.controller_origin(name)  # type: ignore[arg-type]


def test_runtime_registration(request: pytest.FixtureRequest) -> None:
    request.addfinalizer(lambda: registry.unregister_controller("afsmc-copy"))
    registry.register_controller("afsmc-copy", make_afsmc)
    assert "afsmc-copy" in registry.available_controllers()
    assert registry.make_controller("afsmc-copy", name="afsmc-copy").name == "afsmc-copy"
    assert registry.controller_origin("afsmc-copy")[0] == "afsmc-study"
    with pytest.raises(ValueError, match="already registered"):
        registry.register_controller("lqr", make_afsmc)
    with pytest.raises(TypeError, match="not callable"):
        registry.register_controller("bad", 3)  # type: ignore[arg-type]


def test_decorator_form(request: pytest.FixtureRequest) -> None:
    request.addfinalizer(lambda: registry.unregister_controller("decorated"))

    @registry.register_controller("decorated")
    def make(**overrides: object) -> object:
        return make_afsmc(name="decorated")

    assert registry.make_controller("decorated").name == "decorated"


@pytest.fixture
def broken_plugins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """A distribution on sys.path with a plugin that raises on import and one not callable."""
    info = tmp_path / "broken_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[afsmc_study.controllers]\n"
        "broken = broken_plugin_module:make\n"
        "notcallable = broken_plugin_module_ok:VALUE\n"
    )
    (tmp_path / "broken_plugin_module.py").write_text("raise ImportError('needs libfoo')\n")
    (tmp_path / "broken_plugin_module_ok.py").write_text("VALUE = 3\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.refresh()
    yield
    monkeypatch.undo()
    registry.refresh()


@pytest.mark.usefixtures("broken_plugins")
def test_listing_warns_and_skips_a_broken_plugin() -> None:
    with pytest.warns(RuntimeWarning) as record:
        names = registry.available_controllers()
    messages = sorted(str(w.message) for w in record)
    assert len(messages) == 2
    assert re.search(r"'broken'.*broken-plugin 0\.1.*needs libfoo", messages[0])
    assert "'notcallable'" in messages[1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        registry.available_controllers()  # warned once per process, not at every listing
    assert "broken" not in names
    assert "notcallable" not in names
    assert set(names) >= BUILTINS
    assert "int, not a factory" in registry.load_failures()["notcallable"]


@pytest.mark.usefixtures("broken_plugins")
def test_asking_for_a_broken_plugin_raises_naming_it() -> None:
    with pytest.raises(registry.ControllerLoadError, match=r"'broken'.*needs libfoo"):
        registry.make_controller("broken")


@pytest.mark.usefixtures("broken_plugins")
def test_a_config_naming_a_broken_plugin_raises_naming_it() -> None:
    text = '[[controllers]]\nname = "broken"\n[axes]\ninitial_angles = [[0.2, 0.2]]\n'
    with (
        pytest.warns(RuntimeWarning),
        pytest.raises(ConfigError, match=r"controllers\[0\]\.name.*needs libfoo"),
    ):
        parse_config(text, file="broken.toml")


def test_split_overrides_takes_the_nominal_model_a_plant_s_controller_declares() -> None:
    from afsmc.plant import NOMINAL
    from afsmc.registry import split_overrides

    nominal, name, rest = split_overrides("x", {"K": 1.0}, ("K",))
    assert nominal is NOMINAL
    assert name == "x"
    assert rest == {"K": 1.0}
    nominal, _, _ = split_overrides("heli", {}, (), default_nominal=None)
    assert nominal is None  # another plant's controller: no pendulum model slipped in
    given = object()
    assert split_overrides("heli", {"nominal": given}, (), None)[0] is given
    with pytest.raises(TypeError, match="unknown parameter"):
        split_overrides("heli", {"Q": 1}, ("K",), None)
