"""compute_metrics's fused passes give the numbers of the metric definitions, bit for bit.

The reference below is the straightforward composition of the module's public metric functions
(one numpy expression per formula, boolean masks for the tail), as compute_metrics computed the
row before its passes were fused; the fused row must equal it exactly (NaN == NaN), on real runs
of the smoke study (every controller; failed runs; a real actuator; the carriage) and on
synthetic edge cases.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from study.config.study_config import load_config
from study.design.scenarios import RunSpec, expand_runs
from study.run.execution import _metric_options, build_controller, simulate_spec
from study.sim.metrics import (
    carriage_speed_peak,
    carriage_travel,
    chatter_share,
    combined_tail_rms,
    compute_metrics,
    high_frequency_power,
    integral_abs_error,
    integral_square_error,
    integral_time_abs_error,
    rate_rms,
    settling_time,
    tail_rms,
    total_variation,
)
from study.sim.result import SimulationResult


def _reference(
    result: SimulationResult,
    *,
    tail_start: float | None = None,
    settle_band: float = 0.02,
    chatter_cutoff_hz: float = 25.0,
    track_band: float = 0.05,
) -> dict[str, Any]:
    """The metric row by the definitions, each on its own masked copy of the samples."""
    t = result.time
    row: dict[str, Any] = {}
    if result.carriage is not None:
        row.update(
            carriage_travel=carriage_travel(result.carriage),
            carriage_speed_peak=carriage_speed_peak(result.carriage),
        )
    if not result.success or len(t) < 2:
        return row
    e = result.reference[:, 0:2] - result.states[:, 0:2]
    force = result.applied_force
    applied = force[:-1]
    step = float(t[1] - t[0])
    tail = t >= (t[-1] / 2 if tail_start is None else tail_start)
    rms = tail_rms(e[tail])
    worst = float(np.max(np.abs(e[tail])))
    t_tail, u_tail = t[tail][:-1], force[tail][:-1]
    row.update(
        iae=integral_abs_error(t, e),
        ise=integral_square_error(t, e),
        itae=integral_time_abs_error(t, e),
        rms_tail_q1=float(rms[0]),
        rms_tail_q2=float(rms[1]),
        rms_tail=combined_tail_rms(float(rms[0]), float(rms[1])),
        max_abs_err_tail=worst,
        tracked=bool(worst <= track_band),
        settling_time=settling_time(t, e, settle_band),
        u_energy=float(np.sum(applied**2) * step),
        u_peak=float(np.max(np.abs(applied))),
        u_tv=total_variation(applied),
        chatter_hf_share=chatter_share(t_tail, u_tail, chatter_cutoff_hz),
        u_hf_power=high_frequency_power(t_tail, u_tail, chatter_cutoff_hz),
        u_rate_rms=rate_rms(t_tail, u_tail),
        theta_drift_final=float(result.adaptation[-1, 0]),
        w_drift_final=float(result.adaptation[-1, 1]),
    )
    return row


def _same(value: Any, expected: Any) -> bool:
    if isinstance(expected, float) and math.isnan(expected):
        return isinstance(value, float) and math.isnan(value)
    return bool(value == expected) and type(value) is type(expected)


def _assert_bit_identical(result: SimulationResult, **options: Any) -> None:
    row = compute_metrics(result, **options)
    expected = _reference(result, **options)
    differ = {
        name: (row[name], value) for name, value in expected.items() if not _same(row[name], value)
    }
    assert not differ, differ


def _smoke_runs() -> list[RunSpec]:
    specs = expand_runs(load_config("smoke"))
    labels: dict[str, int] = {}
    chosen = []
    for spec in specs:  # two runs of each controller, and every explicit scenario's
        count = labels.get(spec.controller.label, 0)
        if count < 2 or spec.scenario.actuator.active or spec.scenario.sensor.active:
            chosen.append(spec)
            labels[spec.controller.label] = count + 1
    return chosen


_SMOKE = _smoke_runs()


@pytest.mark.parametrize("spec", _SMOKE, ids=[spec.run_id for spec in _SMOKE])
def test_the_metrics_of_a_smoke_run_are_those_of_the_definitions(spec: RunSpec) -> None:
    controller = build_controller(spec.controller.name, spec.controller.params)
    result = simulate_spec(controller, spec)
    _assert_bit_identical(result, **_metric_options(spec))


def _synthetic(n: int, seed: int, *, applied: bool = False, carriage: bool = False) -> Any:
    rng = np.random.default_rng(seed)
    states = rng.standard_normal((n, 8))[:, 0:4]  # a strided view, as the simulator's
    reference = rng.standard_normal((n, 6)) * 0.01
    reference.flags.writeable = False  # the shared reference table is read-only
    u = rng.standard_normal((n, 2)) * np.exp(rng.standard_normal((n, 2)) * 3)
    track = rng.standard_normal((n, 4)) if carriage else None
    return SimulationResult(
        time=np.arange(n) * 1e-3,
        states=states,
        inputs=u,
        reference=reference,
        disturbance=np.zeros((n, 2)),
        sliding=np.zeros((n, 2)),
        adaptation=rng.standard_normal((n, 2)),
        success=True,
        carriage=track,
        applied=rng.standard_normal((n, 2)) if applied else None,
    )


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 128, 1001, 4097, 20001])
def test_the_fused_metrics_of_random_signals_of_every_length(n: int) -> None:
    _assert_bit_identical(_synthetic(n, n, applied=n % 2 == 0, carriage=n % 3 == 0))


@pytest.mark.parametrize(
    "options",
    [
        {"tail_start": 0.0},
        {"tail_start": -1.0},
        {"tail_start": 0.0035},
        {"tail_start": 1.9985},
        {"chatter_cutoff_hz": 0.0},
        {"chatter_cutoff_hz": -1.0},
        {"chatter_cutoff_hz": 499.0},
        {"chatter_cutoff_hz": 600.0},
        {"settle_band": 0.0, "track_band": 10.0},
        {"settle_band": 10.0},
    ],
)
def test_the_fused_metrics_with_other_windows_and_bands(options: dict[str, float]) -> None:
    _assert_bit_identical(_synthetic(2000, 3, carriage=True), **options)


def test_a_nan_sample_propagates_as_in_the_definitions() -> None:
    result = _synthetic(3000, 5, carriage=True)
    result.states[2500, 1] = np.nan
    result.carriage[10, 2] = np.nan
    _assert_bit_identical(result)


@pytest.mark.filterwarnings("ignore:Mean of empty slice:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_an_empty_tail_raises_as_before() -> None:
    with pytest.raises(ValueError, match="zero-size array"):
        compute_metrics(_synthetic(100, 1), tail_start=5.0)
    with pytest.raises(ValueError, match="zero-size array"):
        _reference(_synthetic(100, 1), tail_start=5.0)


@pytest.mark.parametrize("scale", [0.0, 1e-170, 1e-3, 1.0, 1e150, 1e200])
def test_the_carriage_peaks_at_every_scale(scale: float) -> None:
    result = _synthetic(5000, 11, carriage=True)
    assert result.carriage is not None
    result.carriage[:] *= scale
    _assert_bit_identical(result)


def test_a_carriage_with_nan_and_inf_peaks_as_np_max_of_np_hypot() -> None:
    result = _synthetic(500, 12, carriage=True)
    assert result.carriage is not None
    result.carriage[7, 0], result.carriage[7, 1] = np.nan, np.inf  # hypot(nan, inf) = inf
    _assert_bit_identical(result)
    result.carriage[9, 3] = np.nan
    _assert_bit_identical(result)


@pytest.mark.parametrize("layout", ["fortran", "strided"])
def test_a_force_of_another_layout_gives_the_same_numbers(layout: str) -> None:
    result = _synthetic(3001, 13)
    wide = np.repeat(result.inputs, 2, axis=1)
    result.inputs = {
        "fortran": np.asfortranarray(result.inputs),
        "strided": wide[:, 0:4:2],
    }[layout]
    _assert_bit_identical(result)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 0.0, -0.0])
def test_a_force_sample_of_any_value_peaks_and_sums_as_the_definitions(value: float) -> None:
    result = _synthetic(2000, 14)
    result.inputs[700, 1] = value  # before the tail (no non-finite spectrum)
    result.inputs[0, 0] = value
    _assert_bit_identical(result)


@pytest.mark.parametrize("still", [(0, 1), (2, 3)])
def test_a_carriage_with_one_peak_at_rest(still: tuple[int, int]) -> None:
    result = _synthetic(1000, 15, carriage=True)
    assert result.carriage is not None
    result.carriage[:, list(still)] = 0.0
    _assert_bit_identical(result)
