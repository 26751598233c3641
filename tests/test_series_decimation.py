"""The stored series: the decimated rows of every column, cast as stored, bit for bit.

The reference gathers the rows by their indices (:func:`study.sim.series.decimated_rows`) and
casts each column (time float64, the rest float32), the straightforward definition that
:func:`study.sim.series.series_table` computes from strided views.
"""

from __future__ import annotations

import numpy as np
import pytest

from study.sim.result import SimulationResult
from study.sim.series import decimated_rows, series_frame, series_table


def _result(n: int, seed: int, *, applied: bool) -> SimulationResult:
    rng = np.random.default_rng(seed)
    states = rng.standard_normal((n, 8)) * np.exp(rng.standard_normal((n, 8)) * 3)
    if n > 2:
        states[-1, 2] = 1e39  # beyond float32's range: stored as inf
        states[n // 2, 3] = np.nan
    return SimulationResult(
        time=np.arange(n) * 1e-3,
        states=states[:, 0:4],
        inputs=rng.standard_normal((n, 2)),
        reference=rng.standard_normal((n, 6)),
        disturbance=rng.standard_normal((n, 2)),
        sliding=np.full((n, 2), np.nan),
        adaptation=rng.standard_normal((n, 2)),
        success=True,
        carriage=states[:, 4:8],
        applied=rng.standard_normal((n, 2)) if applied else None,
    )


def _reference(result: SimulationResult, every: int) -> dict[str, np.ndarray]:
    rows = decimated_rows(len(result.time), every)
    with np.errstate(over="ignore"):
        return {
            name: values if name == "time" else values.astype(np.float32)
            for name, values in result.columns(rows).items()
        }


@pytest.mark.parametrize(
    ("n", "every"), [(1, 1), (2, 1), (5, 2), (10, 3), (21, 10), (2001, 10), (2002, 10), (300, 1000)]
)
@pytest.mark.parametrize("applied", [False, True])
def test_the_stored_series_are_the_decimated_rows(n: int, every: int, applied: bool) -> None:
    result = _result(n, n + every, applied=applied)
    expected = _reference(result, every)
    table = series_table(result, every)
    frame = series_frame(result, every)
    assert table.column_names == list(expected) == list(frame.columns)
    for name, values in expected.items():
        stored = table[name].to_numpy()
        assert stored.dtype == values.dtype == frame[name].dtype, name
        assert stored.tobytes() == values.tobytes() == frame[name].to_numpy().tobytes(), name
