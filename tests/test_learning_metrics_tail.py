"""The learning columns over the tail, bit for bit those of the masked definition."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.sim.learning_metrics import LearningTrace, learning_metrics


def _trace(n: int, seed: int) -> LearningTrace:
    rng = np.random.default_rng(seed)
    out = rng.standard_normal((n, 20)) * np.exp(rng.standard_normal((n, 20)))
    return LearningTrace(  # views of one table, as learning_trace returns them
        time=np.arange(n) * 1e-3,
        f=out[:, 0:2],
        f_hat=out[:, 2:4],
        G=out[:, 4:8].reshape(n, 2, 2),
        G_hat=out[:, 8:12].reshape(n, 2, 2),
        G_nominal=out[:, 12:16].reshape(n, 2, 2),
        u=rng.standard_normal((n, 2)),
        u_eq=out[:, 16:18],
        xi_norm2=np.abs(out[:, 18:20]),
    )


def _reference(trace: LearningTrace, tail_start: float | None) -> dict[str, float]:
    t = trace.time
    tail = t >= (t[-1] / 2 if tail_start is None else tail_start)

    def total(a: np.ndarray) -> float:
        return float(np.sum(a[tail] ** 2))

    gain_error = total(trace.G - trace.G_hat)
    equivalent = math.sqrt(total(trace.u_eq))
    hitting = math.sqrt(total(trace.u - trace.u_eq))
    return {
        "f_error_ratio": math.sqrt(total(trace.f - trace.f_hat) / total(trace.f)),
        "gain_error_ratio": math.sqrt(gain_error / total(trace.G)),
        "gain_mismatch_ratio": math.sqrt(gain_error / total(trace.G - trace.G_nominal)),
        "learned_share": equivalent / (equivalent + hitting),
        "xi_f_min": float(np.min(trace.xi_norm2[:, 0])),
        "xi_f_mean": float(np.mean(trace.xi_norm2[:, 0])),
        "xi_g_min": float(np.min(trace.xi_norm2[:, 1])),
        "xi_g_mean": float(np.mean(trace.xi_norm2[:, 1])),
    }


@pytest.mark.parametrize("n", [2, 3, 9, 128, 1001, 20000])
@pytest.mark.parametrize("tail_start", [None, 0.0, 0.0005, 0.0015])
def test_the_learning_columns_are_those_of_the_masked_sums(
    n: int, tail_start: float | None
) -> None:
    trace = _trace(n, n)
    if tail_start is not None and tail_start > trace.time[-1]:  # an empty tail: below
        return
    assert learning_metrics(trace, tail_start) == _reference(trace, tail_start)


TAIL_RATIOS = ("f_error_ratio", "gain_error_ratio", "gain_mismatch_ratio", "learned_share")
"""The learning columns summed over the tail (the ξ columns are over the whole run)."""


@pytest.mark.parametrize("n", [2, 3, 9])
def test_an_empty_tail_gives_undefined_ratios_not_an_exception(n: int) -> None:
    """tail_start = T is a valid config (the other tail metrics keep the final sample) but the
    trace ends one sample earlier: the sums were 0 and the run became an "exception" row."""
    trace = _trace(n, n)
    whole = learning_metrics(trace, 0.0)
    row = learning_metrics(trace, float(trace.time[-1]) + 1e-3)
    assert all(math.isnan(row[name]) for name in TAIL_RATIOS), row
    assert {k: v for k, v in row.items() if k not in TAIL_RATIOS} == {
        k: v for k, v in whole.items() if k not in TAIL_RATIOS
    }


def test_a_drift_that_is_zero_over_the_tail_leaves_its_ratio_undefined() -> None:
    """f ≡ 0 over the tail: Σ‖f − f̂‖² / Σ‖f‖² has a zero denominator (perfect f̂ or not)."""
    trace = _trace(1001, 7)
    trace.f[500:] = 0.0
    row = learning_metrics(trace)
    assert math.isnan(row["f_error_ratio"])
    trace.f_hat[500:] = 0.0
    assert math.isnan(learning_metrics(trace)["f_error_ratio"])
    reference = _reference(_trace(1001, 7), None)  # the other columns are those of the sums
    assert row["gain_error_ratio"] == reference["gain_error_ratio"]
    assert row["xi_f_mean"] == reference["xi_f_mean"]
