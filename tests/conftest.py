"""Fixtures several test files share.

``fresh_source_hashes``
    The fingerprint's per-process cache of module sources cleared before and after a test that
    edits a source (tests/test_fingerprint.py, tests/test_store.py).
``random_states``
    Seeded random pendulum states for the model-against-Lagrangian tests
    (tests/test_plant.py, tests/test_rigid_plant.py).
``run_example``
    ``afsmc-study run`` of an example plugin's study, its manifest's controller origins checked
    (tests/test_plugin_example.py, tests/test_plant_example.py).

Helpers that are not fixtures live in importable modules beside the tests
(``installed_example``, ``report_samples``, ``full_disk``, ``parquet_damage``, ``store_layout``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.store import fingerprint


@pytest.fixture
def fresh_source_hashes() -> Iterator[None]:
    """The fingerprint's cache of module sources, cleared before and after the test."""
    fingerprint._source_sha256.cache_clear()
    yield
    fingerprint._source_sha256.cache_clear()


RandomStates = Callable[..., np.ndarray]


@pytest.fixture(scope="session")
def random_states() -> RandomStates:
    """``states(n, seed, q=1.2, qd=2.0)``: ``n`` pendulum states (q1, q2, q̇1, q̇2), the angles
    uniform in (−q, q) rad, the rates in (−qd, qd) rad/s."""

    def states(n: int, seed: int, q: float = 1.2, qd: float = 2.0) -> np.ndarray:
        rng = np.random.default_rng(seed)
        return np.column_stack([rng.uniform(-q, q, (n, 2)), rng.uniform(-qd, qd, (n, 2))])

    return states


RunExample = Callable[..., pd.DataFrame]


@pytest.fixture(scope="session")
def run_example() -> RunExample:
    """``run(config, out, origins, *options)``: ``afsmc-study run`` of ``config`` into ``out``
    (no report, no progress), each controller of ``origins`` checked to come from the
    (distribution, version) given (a version of None: any); the table without its
    nondeterministic columns."""
    from afsmc_study.main import main
    from study.store.folder import NONDETERMINISTIC_COLUMNS
    from study.store.reading import load_results

    def run(
        config: Path, out: Path, origins: Mapping[str, tuple[str, str | None]], *options: str
    ) -> pd.DataFrame:
        argv = ["run", str(config), "--out", str(out), "--no-report", "--no-progress", *options]
        assert main(argv) == 0
        table, manifest = load_results(out)
        found = {
            c["name"]: (c.get("distribution"), c.get("version")) for c in manifest["controllers"]
        }
        for name, (distribution, version) in origins.items():
            assert found[name][0] == distribution, name
            assert version is None or found[name][1] == version, name
        return table.drop(columns=list(NONDETERMINISTIC_COLUMNS))

    return run
