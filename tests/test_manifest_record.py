"""The manifest records what ran; the report reads it, not today's defaults or column names."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from afsmc.adaptive import AFSMCParameters, make_afsmc
from reports.data.manifest import OlderResultsError
from reports.data.result_set import load_result_set, scenario_axes
from reports.sections.provenance import controller_table, simulation_table
from study.config.axes import Axes
from study.config.study_config import parse_config
from study.design.scenarios import AXIS_COLUMNS, SCENARIO_COLUMNS
from study.run.runner import run_study
from study.store.manifest_record import json_safe

_CONFIG = """
[study]
name = "tiny"

[[controllers]]
name = "afsmc"

[[controllers]]
name = "smc"
label = "smc-k2"
params = { K = 2.0 }

[simulation]
T = 0.2
tail_start = 0.1

[axes]
disturbance = [{ label = "none", kind = "none" },
               { label = "step", kind = "step", amplitude = 0.1, t_on = 0.1 }]
initial_angles = [[0.2, 0.2], [0.1, -0.1]]

[[scenarios]]
label = "fast"
Ts = 0.002
u_max = 30.0

[output]
timeseries = false
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("manifest") / "tiny"
    run_study(parse_config(_CONFIG, file="tiny.toml"), out, jobs=1, progress=False)
    return out


def _patch_default(monkeypatch: pytest.MonkeyPatch, name: str, value: float) -> None:
    """Change a default of AFSMCParameters in this process, as an edit of the code would."""
    names = [f.name for f in dataclasses.fields(AFSMCParameters)]
    defaults = list(AFSMCParameters.__init__.__defaults__ or ())
    assert len(defaults) == len(names)
    defaults[names.index(name)] = value
    monkeypatch.setattr(AFSMCParameters.__init__, "__defaults__", tuple(defaults))


def test_report_shows_the_parameters_that_ran_not_todays_defaults(
    folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _patch_default(monkeypatch, "blend_width", 0.5)
    assert make_afsmc().describe()["blend_width"] == 0.5  # today's code has a new default
    table = controller_table(load_result_set(folder).record)
    rows = {row[0]: row for row in table.rows}
    assert "blend_width = 0.05;" in str(rows["afsmc"][3])
    assert "blend_width = 0.5;" not in str(rows["afsmc"][3])
    assert "K = [2, 2]" in str(rows["smc-k2"][3])  # as run, to 3 significant digits
    assert rows["smc-k2"][2] == json.dumps({"K": 2.0})


def test_manifest_parameters_are_exact_and_carry_the_fingerprint_hash(folder: Path) -> None:
    manifest = json.loads((folder / "manifest.json").read_text())
    entry = next(c for c in manifest["controllers"] if c["label"] == "afsmc")
    assert entry["parameters"] == json_safe(make_afsmc().describe())
    assert entry["parameters"]["eta"] == [0.02, 0.02]  # floats read back exactly
    hashes = manifest["fingerprints"]["controllers"]["afsmc"]["parameters_sha256"]
    assert entry["parameters_sha256"] == hashes
    # the header the kernel read, by field name: the override K = 2 of smc-k2 is in it
    smc = next(c for c in manifest["controllers"] if c["label"] == "smc-k2")
    assert smc["packed"]["K"] == [2.0, 2.0]
    assert entry["packed"]["n_sets"] == 5.0
    assert entry["packed"]["blend_width"] == entry["parameters"]["blend_width"]


def _row(values: list) -> tuple:
    """A row of values as a sortable tuple in which NaN (a sensor's unused cut-off) is equal
    to NaN."""
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in values)


def test_axis_map_equals_the_config_axes(folder: Path) -> None:
    manifest = json.loads((folder / "manifest.json").read_text())
    axes = manifest["axes"]
    assert set(axes) == {*(f.name for f in dataclasses.fields(Axes)), "scenario"}
    assert axes["disturbance"]["axis"] == ["none", "step"]
    assert axes["initial_angles"] == {
        "columns": ["q1_0", "q2_0"],
        "axis": [[0.2, 0.2], [0.1, -0.1]],
        "values": [[0.2, 0.2], [0.1, -0.1]],
    }
    assert axes["Ts"]["axis"] == [0.001]
    assert axes["Ts"]["values"] == [0.001, 0.002]  # the explicit scenario adds its own
    assert axes["u_max"]["values"] == [math.inf, 30.0]
    assert axes["scenario"]["values"] == ["axes", "fast"]
    result = load_result_set(folder)
    for name, axis in result.record.axes.items():
        assert set(axis.columns) <= set(SCENARIO_COLUMNS), name
        stored = result.metrics[list(axis.columns)].drop_duplicates()
        values = [v if isinstance(v, list) else [v] for v in axis.values]
        assert sorted(map(_row, stored.to_numpy().tolist())) == sorted(map(_row, values)), name
    keys = [axis.key for axis in scenario_axes(result.metrics, result.record.axes)]
    assert keys == ["disturbance", "q0", "scenario"]  # Ts, u_max split as 'scenario' does


def test_simulation_table_reads_the_recorded_settings(folder: Path) -> None:
    rows = dict(simulation_table(load_result_set(folder).record).rows)
    assert rows["duration T"] == "0.2 s"
    assert rows["metric tail"] == "t ≥ 0.1 s"


def test_axis_columns_name_every_axis_and_real_columns() -> None:
    assert set(AXIS_COLUMNS) == {f.name for f in dataclasses.fields(Axes)}
    assert {c for columns in AXIS_COLUMNS.values() for c in columns} <= set(SCENARIO_COLUMNS)


def test_an_older_manifest_is_refused_naming_the_folder_and_what_is_missing(
    folder: Path, tmp_path: Path
) -> None:
    old = tmp_path / "old"
    old.mkdir()
    (old / "metrics.parquet").write_bytes((folder / "metrics.parquet").read_bytes())
    manifest = json.loads((folder / "manifest.json").read_text())
    for key in ("axes", "simulation", "manifest_format"):
        del manifest[key]
    for entry in manifest["controllers"]:
        del entry["parameters"], entry["parameters_sha256"]
    (old / "manifest.json").write_text(json.dumps(manifest))
    result = load_result_set(old)  # the metrics stay readable (afsmc-study check works)
    with pytest.raises(OlderResultsError) as caught:
        _ = result.record
    message = str(caught.value)
    assert str(old) in message
    assert "'afsmc', 'smc-k2'" in message
    assert "'axes'" in message
    assert "'simulation'" in message


def test_json_safe_keeps_floats_and_turns_arrays_into_lists() -> None:
    value = {"a": np.array([[0.1, 1 / 3]]), "b": (np.float64(2.5), math.inf), "c": np.int64(3)}
    safe = json_safe(value)
    assert safe == {"a": [[0.1, 1 / 3]], "b": [2.5, math.inf], "c": 3}
    assert json.loads(json.dumps(safe)) == safe
    assert type(safe["c"]) is int
