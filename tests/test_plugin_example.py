"""The example plugin examples/computed_torque: installed with pip, run locally and on Dask.

The test installs the package with ``pip install --no-deps --no-build-isolation --target``
into a temporary folder put on ``sys.path`` and ``PYTHONPATH`` (so the test environment is
left as it was, and worker processes see the plugin through their own entry-point scan).
"""

from __future__ import annotations

import importlib.metadata
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import RunExample
from installed_example import installed_example

from afsmc import registry
from afsmc.checks import check_controller

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "computed_torque"
CONFIG = EXAMPLE / "computed_torque.toml"
NAMES = ("computed-torque", "computed-torque-jit")

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def plugin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    site = tmp_path_factory.mktemp("site")
    with installed_example(EXAMPLE, site, "afsmc_computed_torque") as target:
        yield target


@pytest.mark.usefixtures("plugin")
def test_the_installed_plugin_is_an_entry_point() -> None:
    eps = {ep.name: ep for ep in importlib.metadata.entry_points(group=registry.GROUP)}
    for name in NAMES:
        assert eps[name].dist.name == "afsmc-computed-torque"  # type: ignore[union-attr]
        assert registry.controller_origin(name) == ("afsmc-computed-torque", "0.1.0")
    assert set(NAMES) <= set(registry.available_controllers())


@pytest.mark.usefixtures("plugin")
@pytest.mark.parametrize("name", NAMES)
def test_the_plugin_passes_the_contract_checks(name: str) -> None:
    results = check_controller(registry.make_controller(name))
    assert {r.status for r in results} == {"passed"}


ORIGINS = {"computed-torque": ("afsmc-computed-torque", "0.1.0"), "lqr": ("afsmc-study", None)}


@pytest.mark.slow
@pytest.mark.usefixtures("plugin")
# distributed's scheduler, started with worker processes, sometimes leaves an unbound socket
# of its HTTP server to the garbage collector (laddr 0.0.0.0:0): its leak, not ours
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_the_plugin_runs_in_a_study_locally_and_on_a_dask_cluster(
    tmp_path: Path, run_example: RunExample
) -> None:
    local = run_example(CONFIG, tmp_path / "local", ORIGINS, "--jobs", "1")
    assert len(local) == 16
    assert local["success"].all()
    by = local.set_index(["controller", "m1_factor", "q1_0"])
    metrics = ["iae", "ise", "u_energy", "u_peak", "u_tv", "rms_tail_q1", "rms_tail_q2"]
    python = by.loc["computed-torque", metrics].to_numpy()
    compiled = by.loc["computed-torque-jit", metrics].to_numpy()
    np.testing.assert_array_equal(python, compiled)  # the two ways give the same numbers
    nominal = by.loc[("computed-torque", 1.0, 0.2), "rms_tail_q1"]
    mismatched = by.loc[("computed-torque", 1.5, 0.2), "rms_tail_q1"]
    assert nominal < mismatched  # exact cancellation only on the model
    # a separate worker process: it finds the plugin through its own entry-point scan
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
