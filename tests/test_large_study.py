"""A study of 20,000 short runs through the CLI, SIGKILLed once and resumed (issue 24).

The folder holds O(chunks) files, not two per run; the resume recomputes only what the kill
lost (the store's unflushed buffer), and the table holds every run once, with the numbers and
series a fresh computation of a sample of runs gives.
"""

from __future__ import annotations

import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from store_layout import chunk_runs, rows_chunks, stored_runs

from study.bench.overhead import overhead_config
from study.design.scenarios import expand_runs
from study.run.execution import execute_stored
from study.sim.metrics import METRIC_COLUMNS
from study.store.folder import FLUSH_RUNS, NONDETERMINISTIC_COLUMNS
from study.store.reading import load_results, load_timeseries

ROOT = Path(__file__).resolve().parents[1]


def _chunk_state(out: Path) -> dict[str, tuple[int, int]]:
    return {c.name: (c.stat().st_ino, c.stat().st_mtime_ns) for c in rows_chunks(out)}


@pytest.mark.slow
def test_a_large_study_killed_and_resumed_holds_every_run_once(tmp_path: Path) -> None:
    config = overhead_config(20_000)
    specs = expand_runs(config)
    assert len(specs) >= 20_000
    file = tmp_path / "large.toml"
    file.write_text(config.text, encoding="utf-8")
    out = tmp_path / "large"
    command = [sys.executable, "-m", "afsmc_study", "run", str(file), "--out", str(out)]
    command += ["--no-report", "--no-progress", "--jobs", "2"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if stored_runs(out) >= 3 * FLUSH_RUNS:
            break
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate()
    assert process.returncode == -signal.SIGKILL
    before = stored_runs(out)
    assert 3 * FLUSH_RUNS <= before < len(specs), "the study was not killed mid-way"
    kept = _chunk_state(out)
    assert json.loads((out / "manifest.json").read_text())["complete"] is False

    rerun = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    found = re.search(r"\((\d+) computed, (\d+) already stored\)", rerun.stdout)
    assert found is not None, rerun.stdout
    assert (int(found[1]), int(found[2])) == (len(specs) - before, before)
    after = _chunk_state(out)
    assert {name: after[name] for name in kept} == kept  # nothing stored was rewritten

    files = [p for p in out.rglob("*") if p.is_file()]
    chunks = len(rows_chunks(out))
    assert chunks <= math.ceil(len(specs) / FLUSH_RUNS) + 20  # O(chunks): a few per 1,000 runs
    assert len(files) == 2 * chunks + 5  # + .lock, config, manifest, metrics, series index
    records = [run_id for chunk in rows_chunks(out) for run_id in chunk_runs(chunk)]
    assert sorted(records) == sorted(s.run_id for s in specs)  # every run once: no dead record

    table, manifest = load_results(out)
    assert manifest["complete"] is True
    assert manifest["layout"] == {"version": 2, "chunks": chunks}
    assert list(table["run_id"]) == [s.run_id for s in specs]
    sample = random.Random(24).sample(specs, 40)
    by_id = table.set_index("run_id")
    for spec in sample:  # the numbers and series a fresh computation gives
        row, series = execute_stored(spec)
        stored = by_id.loc[spec.run_id]
        for name in METRIC_COLUMNS:
            if name in NONDETERMINISTIC_COLUMNS or (pd.isna(stored[name]) and pd.isna(row[name])):
                continue
            assert stored[name] == row[name], (spec.run_id, name)
        assert series is not None
        fresh = pq.read_table(pa.BufferReader(series.data)).to_pandas()
        pd.testing.assert_frame_equal(load_timeseries(out, spec.run_id), fresh)
