"""The example plant plugin examples/helicopter: installed, checked, run locally and on Dask.

As in ``test_plugin_example.py``, the package is installed with ``pip install --no-deps
--no-build-isolation --target`` into a temporary folder put on ``sys.path`` and ``PYTHONPATH``
(the test environment is left as it was; worker processes find the plugin through their own
entry-point scan). It brings a plant (``helicopter``, group ``afsmc_study.plants``) and a
controller (``heli-pd``, group ``afsmc_study.controllers``).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import RunExample
from installed_example import installed_example

from afsmc import registry
from afsmc.checks import check_controller
from afsmc.plants import registry as plants
from afsmc.plants.checks import check_plant

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "helicopter"
CONFIG = EXAMPLE / "helicopter.toml"
DIST = ("afsmc-helicopter", "0.1.0")

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def plugin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    with installed_example(EXAMPLE, tmp_path_factory.mktemp("site"), "afsmc_helicopter") as target:
        yield target


@pytest.mark.usefixtures("plugin")
def test_the_installed_plant_and_controller_are_entry_points() -> None:
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group=plants.GROUP)}
    assert eps["helicopter"].dist.name == DIST[0]  # type: ignore[union-attr]
    assert plants.plant_origin("helicopter") == DIST
    assert "helicopter" in plants.available_plants()
    assert registry.controller_origin("heli-pd") == DIST
    plant = plants.get_plant("helicopter")
    assert plant.family == "helicopter"
    assert plant.model_code is None  # integrated through its compiled derivative


@pytest.mark.usefixtures("plugin")
def test_the_plant_passes_the_contract_checks() -> None:
    results = check_plant(plants.get_plant("helicopter"))
    assert {r.status for r in results} == {"passed"}


@pytest.mark.usefixtures("plugin")
def test_its_gain_is_not_symmetric_and_gravity_acts_at_rest() -> None:
    plant = plants.get_plant("helicopter")
    f, G = plant.drift_and_gain(np.zeros(4), plant.packed())
    assert abs(G[0, 1] - G[1, 0]) > 0.1 * abs(G[0, 1])  # K_py / H11 against K_yp / H22
    assert f[0] < 0  # the nose falls at rest
    assert f[1] == 0  # and nothing turns the yaw
    # hovering level with the yaw at rest: V_p ≈ 12.5 V, V_y ≈ −3.8 V (Quanser's values)
    p = plant.parameters
    hover = np.linalg.solve(G, -f)
    np.testing.assert_allclose(
        hover[0] * p["K_pp"] + hover[1] * p["K_py"], p["m"] * p["g"] * p["l"]
    )


@pytest.mark.usefixtures("plugin")
def test_a_transposed_gain_fails_the_contract_checks() -> None:
    plant = plants.get_plant("helicopter")

    def transposed(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, G = plant.drift_and_gain(x, p)
        return f, G.T.copy()

    faulty = dataclasses.replace(plant, drift_and_gain=transposed)
    results = {r.check_name: r.status for r in check_plant(faulty, on_fail=None)}
    assert results["check_plant_drift_and_gain"] == "failed"
    assert results["check_plant_gain_by_finite_differences"] == "failed"
    assert results["check_plant_kinematics"] == "passed"  # the derivative itself is fine
    with pytest.raises(AssertionError, match="check_plant_drift_and_gain"):
        check_plant(faulty)


@pytest.mark.usefixtures("plugin")
def test_the_plugin_controller_passes_its_contract_checks() -> None:
    controller = registry.make_controller("heli-pd")
    assert controller.plant_family == "helicopter"
    results = check_controller(controller)
    assert {r.status for r in results} <= {"passed", "skipped"}


ORIGINS = {"heli-pd": DIST, "afsmc": ("afsmc-study", None)}


TAIL_BOUND = 0.05
"""rad: bound on the tail RMS error (second half of the run) of every run but heli-pd's on the
heavy helicopter. The reference swings 0.4 rad in pitch and 1 rad in yaw; an error of 0.05 rad
(3°) is an eighth of the pitch swing. The nominal-model runs reach ≈ 0.001 rad (fsmc) to
0.02 rad (afsmc, heli-pd); AFSMC on the heavy helicopter ≈ 0.03 rad."""
PD_HEAVY_BOUND = 0.25
"""rad: heli-pd on m × 1.5 feeds forward the nominal gravity torque, two thirds of the true one:
the pitch settles with an offset ΔT / (Kp H11) ≈ 0.14 rad (plus a 1.5 × inertia), below this."""


@pytest.mark.slow
@pytest.mark.usefixtures("plugin")
# distributed's scheduler, started with worker processes, sometimes leaves an unbound socket
# of its HTTP server to the garbage collector (laddr 0.0.0.0:0): its leak, not ours
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_the_plant_runs_in_a_study_locally_and_on_a_dask_cluster(
    tmp_path: Path, run_example: RunExample
) -> None:
    local = run_example(CONFIG, tmp_path / "local", ORIGINS, "--jobs", "1")
    assert len(local) == 3 * 2 * 2 * 2  # controllers × masses × initial angles × disturbances
    assert local["success"].all()
    assert set(local["plant"]) == {"helicopter"}
    tail = local[["rms_tail_q1", "rms_tail_q2"]].max(axis=1)
    heavy_pd = (local["controller"] == "heli-pd") & (local["m_factor"] == 1.5)
    assert (tail[~heavy_pd] < TAIL_BOUND).all(), local.loc[~heavy_pd, ["controller", "m_factor"]]
    assert (tail[heavy_pd] < PD_HEAVY_BOUND).all()
    # the adaptive controller copes with the heavier helicopter better than the fixed PD
    by = local.groupby(["controller", "m_factor"])["rms_tail_q1"].max()
    assert by[("afsmc", 1.5)] < by[("heli-pd", 1.5)]
    # a separate worker process: it finds the plant and the controller by its own scan
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=True,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        remote = run_example(
            CONFIG, tmp_path / "dask", ORIGINS, "--scheduler", cluster.scheduler_address
        )
    pd.testing.assert_frame_equal(remote, local)
    manifest = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert manifest["n_failed"] == 0
    origin = manifest["simulation"]["plant_origins"]["helicopter"]
    assert (origin["distribution"], origin["version"]) == DIST  # which package made the plant


def test_the_tutorial_shows_files_that_exist() -> None:
    text = (ROOT / "docs" / "own-plant.md").read_text(encoding="utf-8")
    includes = re.findall(r"\{literalinclude\} (\S+)", text)
    assert includes
    for include in includes:
        assert (ROOT / "docs" / include).resolve().is_file(), include


def _cli(*args: str) -> str:
    """``afsmc-study`` in a new process, as a user runs it (its own module caches)."""
    done = subprocess.run(
        [sys.executable, "-m", "afsmc_study", *args], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.slow
def test_an_edited_plugin_plant_recomputes_its_runs(plugin: Path, tmp_path: Path) -> None:
    """A plant is found through an entry point, so the run path never imports it: its own
    module is a part of every run's fingerprint (study.store.fingerprint.plant_part), and editing it
    marks every run on it stale."""
    out = str(tmp_path / "study")
    args = ("run", str(CONFIG), "--out", out, "--no-report", "--no-progress", "--jobs", "1")
    assert "24 computed, 0 already stored" in _cli(*args)
    assert "0 computed, 24 already stored" in _cli(*args)
    module = plugin / "afsmc_helicopter.py"
    original = module.read_text(encoding="utf-8")
    try:
        module.write_text(original + "\n# an edit: its code is no longer what computed the runs\n")
        printed = _cli(*args)
    finally:
        module.write_text(original, encoding="utf-8")
    assert "24 computed, 0 already stored" in printed
    assert "plant code (afsmc_helicopter) changed" in printed
