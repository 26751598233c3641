"""Every metric against a signal with a known answer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from study.sim.metrics import (
    carriage_speed_peak,
    carriage_travel,
    chatter_share,
    combined_tail_rms,
    compute_metrics,
    integral_abs_error,
    integral_square_error,
    integral_time_abs_error,
    settling_time,
    tail_rms,
    total_variation,
)
from study.sim.result import SimulationResult

Ts = 1e-3


def _result(e: np.ndarray, u: np.ndarray, success: bool = True) -> SimulationResult:
    n = len(e)
    reference = np.zeros((n, 6))
    states = np.zeros((n, 4))
    states[:, :2] = -e  # e = y_d − y with y_d = 0
    return SimulationResult(
        time=np.arange(n) * Ts,
        states=states,
        inputs=u,
        reference=reference,
        disturbance=np.zeros((n, 2)),
        sliding=np.zeros((n, 2)),
        adaptation=np.tile([0.5, 0.25], (n, 1)),
        success=success,
    )


def test_integral_errors_of_a_constant_error():
    t = np.arange(1000) * Ts  # 1 s
    e = np.full((1000, 2), 0.1)
    assert integral_abs_error(t, e) == pytest.approx(0.2)
    assert integral_square_error(t, e) == pytest.approx(0.02)
    assert integral_time_abs_error(t, e) == pytest.approx(0.2 * 0.4995, rel=1e-6)


def test_tail_rms_of_a_sinusoid():
    t = np.arange(0, 10, Ts)
    e = np.column_stack([0.3 * np.sin(2 * np.pi * t), np.full_like(t, -0.2)])
    np.testing.assert_allclose(tail_rms(e), [0.3 / math.sqrt(2), 0.2], rtol=1e-6)


def test_rms_tail_is_the_rms_over_both_angles_of_the_second_half():
    # e1 = 0.1 on the first half and 0.3 sin(2πt) on the second, e2 = 0.4 then −0.2: the
    # stored rms_tail covers the second half only, both angles pooled
    n = 4001  # t = 0 … 4 s, tail t ≥ 2 s: samples 2000 … 4000
    t = np.arange(n) * Ts
    e = np.empty((n, 2))
    head = t < 2.0
    e[head] = (0.1, 0.4)
    e[~head, 0] = 0.3 * np.sin(2 * np.pi * t[~head])
    e[~head, 1] = -0.2
    tail = e[~head]
    by_hand = math.sqrt(float(np.sum(tail**2)) / tail.size)
    metrics = compute_metrics(_result(e, np.zeros((n, 2))))
    assert metrics["rms_tail"] == pytest.approx(by_hand, rel=1e-12)
    assert metrics["rms_tail"] == pytest.approx(math.sqrt((0.09 / 2 + 0.04) / 2), rel=1e-3)
    assert metrics["rms_tail"] == combined_tail_rms(metrics["rms_tail_q1"], metrics["rms_tail_q2"])
    assert math.isnan(compute_metrics(_result(e, np.zeros((n, 2)), success=False))["rms_tail"])


def test_settling_time_is_the_last_exit_from_the_band():
    t = np.arange(0, 5, Ts)
    e = np.zeros((len(t), 2))
    e[:, 1] = np.where(t < 2.0, 0.5, 0.001)
    assert settling_time(t, e, 0.02) == pytest.approx(2.0)
    e[-1, 0] = 1.0
    assert math.isnan(settling_time(t, e, 0.02))


def test_total_variation_of_a_square_wave():
    u = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [1.0, 3.0]])
    assert total_variation(u) == pytest.approx(2 + 2 + 0 + 3)


def test_chatter_share_separates_slow_and_fast_controls():
    t = np.arange(0, 4, Ts)
    slow = np.column_stack([np.sin(2 * np.pi * 1 * t)] * 2)
    fast = np.column_stack([np.sin(2 * np.pi * 200 * t)] * 2)
    assert chatter_share(t, slow, 25.0) < 1e-6
    assert chatter_share(t, fast, 25.0) > 1 - 1e-6
    mixed = slow + fast
    assert chatter_share(t, mixed, 25.0) == pytest.approx(0.5, abs=1e-6)


def test_compute_metrics_of_a_known_run():
    n = 2001
    e = np.full((n, 2), 0.01)
    u = np.tile([2.0, -1.0], (n, 1))
    u[-1] = 100.0  # the last sample's u is never applied: it must not count
    metrics = compute_metrics(_result(e, u))
    assert metrics["success"] is True
    assert metrics["rms_tail_q1"] == pytest.approx(0.01)
    assert metrics["max_abs_err_tail"] == pytest.approx(0.01)
    assert metrics["u_peak"] == pytest.approx(2.0)
    assert metrics["u_tv"] == 0.0
    assert metrics["u_energy"] == pytest.approx(5.0 * (n - 1) * Ts)
    assert metrics["settling_time"] == 0.0
    assert metrics["theta_drift_final"] == 0.5
    assert metrics["w_drift_final"] == 0.25


def test_failed_runs_have_no_tracking_metrics():
    e = np.zeros((100, 2))
    result = _result(e, np.zeros((100, 2)), success=False)
    result.t_fail, result.cause = 0.099, "pendulum angle beyond pi/2 (fell)"
    metrics = compute_metrics(result)
    assert metrics["success"] is False
    assert metrics["t_fail"] == 0.099
    assert all(math.isnan(metrics[k]) for k in ("iae", "rms_tail_q1", "u_tv", "u_energy"))


def test_tracked_needs_success_and_a_small_tail_error():
    n = 2001
    u = np.zeros((n, 2))
    close = compute_metrics(_result(np.full((n, 2), 0.01), u))
    far = compute_metrics(_result(np.full((n, 2), 0.3), u))
    assert close["tracked"] is True
    assert close["success"] is True
    assert far["tracked"] is False
    assert far["success"] is True
    assert compute_metrics(_result(np.full((n, 2), 0.3), u), track_band=0.5)["tracked"] is True


def test_carriage_travel_and_speed_of_a_circle_from_an_offset_start():
    """A carriage on a circle of radius 0.5 m around (1, −2) at ω = 2 rad/s, from (1.5, −2):
    the farthest point from the start is the opposite side, 1 m away; the speed is 1 m/s."""
    t = np.arange(0, 2 * np.pi, Ts)
    xc, yc = 1.0 + 0.5 * np.cos(2 * t), -2.0 + 0.5 * np.sin(2 * t)
    carriage = np.column_stack([xc, yc, -np.sin(2 * t), np.cos(2 * t)])
    assert carriage_travel(carriage) == pytest.approx(1.0, rel=1e-6)
    assert carriage_speed_peak(carriage) == pytest.approx(1.0, rel=1e-12)
    # a carriage that goes out 3 m along x and comes back: travel is the excursion, not the end
    out_and_back = np.column_stack([3 * np.sin(t / 2), np.zeros_like(t), np.zeros((len(t), 2))])
    assert carriage_travel(out_and_back) == pytest.approx(3.0, rel=1e-6)
    assert math.isnan(carriage_travel(np.zeros((0, 4))))


def test_carriage_metrics_are_kept_on_a_failed_run():
    n = 100
    result = _result(np.zeros((n, 2)), np.zeros((n, 2)), success=False)
    result.carriage = np.column_stack(
        [np.linspace(0, 2, n), np.zeros(n), np.full(n, 0.5), np.full(n, -1.2)]
    )
    row = compute_metrics(result)
    assert row["carriage_travel"] == pytest.approx(2.0)
    assert row["carriage_speed_peak"] == pytest.approx(1.3)
    assert math.isnan(row["rms_tail_q1"])
    # a result built without a carriage (e.g. older code) reports NaN, not 0
    assert math.isnan(
        compute_metrics(_result(np.zeros((n, 2)), np.zeros((n, 2))))["carriage_travel"]
    )


def _sinusoid(freq_hz: float, amplitude: float, Ts: float = 1e-3, periods: int = 40):
    n = round(periods / (freq_hz * Ts))
    t = np.arange(n) * Ts
    u = np.column_stack([amplitude * np.sin(2 * np.pi * freq_hz * t), np.zeros(n)])
    return t, u


def test_high_frequency_power_of_a_sinusoid_is_its_analytic_power() -> None:
    """A²/2 above the cut-off, 0 below it (a sinusoid on a DFT bin: no leakage)."""
    from study.sim.metrics import high_frequency_power

    t, u = _sinusoid(50.0, 3.0)
    assert high_frequency_power(t, u, 25.0) == pytest.approx(3.0**2 / 2, rel=1e-12)
    assert high_frequency_power(t, u, 75.0) == pytest.approx(0.0, abs=1e-20)
    slow_t, slow_u = _sinusoid(5.0, 3.0)
    assert high_frequency_power(slow_t, slow_u, 25.0) == pytest.approx(0.0, abs=1e-20)
    # two inputs add; a constant offset carries no power above 0 Hz
    both = np.column_stack([u[:, 0], 2.0 * u[:, 0] + 7.0])
    assert high_frequency_power(t, both, 25.0) == pytest.approx(5 * 3.0**2 / 2, rel=1e-12)


def test_the_nyquist_bin_counts_once() -> None:
    """u alternating ±A at every sample is all power at the Nyquist frequency: A², not 2A²."""
    from study.sim.metrics import high_frequency_power

    n = 1000
    t = np.arange(n) * 1e-3
    u = np.column_stack([2.0 * (-1.0) ** np.arange(n), np.zeros(n)])
    assert high_frequency_power(t, u, 25.0) == pytest.approx(4.0, rel=1e-12)


def test_rate_rms_of_a_sampled_sinusoid_is_its_closed_form() -> None:
    from study.sim.metrics import rate_rms

    Ts, f, A = 1e-3, 20.0, 1.5
    t, u = _sinusoid(f, A, Ts)
    expected = A * (2 / Ts) * np.sin(np.pi * f * Ts) / np.sqrt(2)
    assert rate_rms(t, u) == pytest.approx(expected, rel=1e-3)
    assert rate_rms(t, np.ones_like(u)) == 0.0


def test_the_chattering_metrics_are_stored_with_every_run() -> None:
    from study.sim.metrics import METRIC_COLUMNS

    assert {"u_hf_power", "u_rate_rms"} <= set(METRIC_COLUMNS)


def test_a_stored_series_says_its_decimation() -> None:
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    from study.sim.series import decimation_meta, encode_series

    meta = decimation_meta(10, 1e-3)
    record = json.loads(meta["afsmc.decimation"])
    assert record == {
        "store_every": 10,
        "sample_period_s": 1e-3,
        "stored_period_s": 1e-2,
        "last_sample_kept": True,
    }
    encoded = encode_series(pa.table({"time": [0.0, 0.01]}), {"afsmc.run_id": "x", **meta})
    schema = pq.read_schema(pa.BufferReader(encoded.data))
    assert json.loads(schema.metadata[b"afsmc.decimation"])["store_every"] == 10
