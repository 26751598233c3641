"""afsmc.signals.reference: the multisine and exciting references, the paper's left as it was."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afsmc.registry import make_controller
from afsmc.signals.reference import (
    EXCITING_REFERENCE,
    PAPER_REFERENCE,
    MultisineReference,
    SinusoidalReference,
    evaluate_reference,
)
from reports.render.reference_text import reference_text
from study.config.study_config import ConfigError, parse_config
from study.design.scenarios import expand_runs
from study.sim.simulator import SimulationSettings, _reference_samples, _reference_table, simulate
from study.store.manifest_record import json_safe

TWO = MultisineReference(
    amplitude=((0.2, -0.05, 0.03), (0.1,)),
    omega=((0.8, 3.1, 0.0), (1.3,)),
    phase=((0.4, -1.0, 0.7), (2.0,)),
    offset=(0.05, -0.1),
)
"""Three sinusoids (one of ω = 0) on q1, one on q2, with offsets."""


@pytest.mark.parametrize("reference", [TWO, EXCITING_REFERENCE], ids=["mixed", "exciting"])
def test_derivatives_are_those_of_the_sum(reference: MultisineReference) -> None:
    h = 1e-4
    for t in np.linspace(0.0, 20.0, 41):
        before, at, after = reference(t - h), reference(t), reference(t + h)
        # central differences: error h² y'''/6 ≈ 1e-9 · 2 for these frequencies
        np.testing.assert_allclose((after[0:2] - before[0:2]) / (2 * h), at[2:4], atol=1e-7)
        np.testing.assert_allclose((after[2:4] - before[2:4]) / (2 * h), at[4:6], atol=1e-7)
        second = (after[0:2] - 2 * at[0:2] + before[0:2]) / h**2
        np.testing.assert_allclose(second, at[4:6], atol=1e-5)


def test_the_value_is_the_formula() -> None:
    t = 1.7
    expected = [
        0.05
        + 0.2 * math.sin(0.8 * t + 0.4)
        - 0.05 * math.sin(3.1 * t - 1.0)
        + 0.03 * math.sin(0.7),
        -0.1 + 0.1 * math.sin(1.3 * t + 2.0),
    ]
    np.testing.assert_allclose(TWO(t)[0:2], expected, rtol=0, atol=1e-15)
    assert TWO.components == (3, 1)


def test_samples_are_the_values_at_k_ts() -> None:
    table = TWO.samples(0.01, 300)
    assert table.shape == (301, 6)
    for k in (0, 1, 150, 300):
        assert np.array_equal(table[k], TWO(k * 0.01))


def test_the_exciting_peaks_are_within_the_stated_bounds() -> None:
    peaks = np.abs(EXCITING_REFERENCE.samples(1e-3, 20_000)).max(axis=0)
    # the measured peaks (stated in the docstring and the docs), 0 … 20 s on a 1 ms grid
    np.testing.assert_allclose(peaks, [0.301, 0.283, 0.533, 0.551, 1.360, 1.650], atol=5e-4)
    assert peaks[0:2].max() <= 0.35
    assert peaks[4:6].max() <= 2.0
    omega = [np.array(w) for w in EXCITING_REFERENCE.omega]
    assert min(w.min() for w in omega) >= 0.5
    assert max(w.max() for w in omega) <= 4.5
    assert len(set(np.concatenate(omega))) == 6  # no frequency shared by the angles
    for amplitude, w in zip(EXCITING_REFERENCE.amplitude, omega, strict=True):
        a = np.abs(amplitude)
        assert a.sum() <= 0.35  # the bounds hold for every t
        assert (a * w**2).sum() <= 2.0


@pytest.mark.parametrize(
    ("kwargs", "field", "value"),
    [
        ({"amplitude": ((0.1,), (0.1, 0.2)), "omega": ((1.0,), (1.0,))}, "omega[1]", "[1.0]"),
        (
            {
                "amplitude": ((0.1,), (0.1,)),
                "omega": ((1.0,), (1.0,)),
                "phase": ((0.0, 1.0), (0.0,)),
            },
            "phase[0]",
            "[0.0, 1.0]",
        ),
        ({"amplitude": ((0.1,), (math.nan,)), "omega": ((1.0,), (1.0,))}, "amplitude[1]", "nan"),
        ({"amplitude": ((0.1,), (0.1,)), "omega": ((1.0,), (-2.0,))}, "omega[1]", "-2.0"),
        ({"amplitude": ((), (0.1,)), "omega": ((), (1.0,))}, "amplitude[0]", "()"),
        (
            {"amplitude": ((0.1,) * 17, (0.1,)), "omega": ((1.0,) * 17, (1.0,))},
            "amplitude[0]",
            "17",
        ),
        ({"amplitude": ((0.1,),), "omega": ((1.0,), (1.0,))}, "amplitude", "((0.1,),)"),
        ({"amplitude": (("a",), (0.1,)), "omega": ((1.0,), (1.0,))}, "amplitude[0]", "'a'"),
        (
            {"amplitude": ((0.1,), (0.1,)), "omega": ((1.0,), (1.0,)), "offset": (0.0, math.inf)},
            "offset",
            "inf",
        ),
        ({"amplitude": ((1.0, 0.6), (0.1,)), "omega": ((1.0, 2.0), (1.0,))}, "amplitude[0]", "1.6"),
        (
            {"amplitude": ((0.1,), (-1.5,)), "omega": ((1.0,), (1.0,)), "offset": (0.0, 0.1)},
            "amplitude[1]",
            "-1.5",
        ),
    ],
)
def test_bad_multisines_name_the_field_and_the_value(
    kwargs: dict[str, object], field: str, value: str
) -> None:
    with pytest.raises(ValueError, match=r"^reference\.") as info:
        MultisineReference(**kwargs)  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith(f"reference.{field}: got "), message
    assert value in message, message
    assert "expected" in message, message


def test_a_multisine_beyond_the_pendulums_range_says_so() -> None:
    with pytest.raises(ValueError, match=r"reference\.amplitude\[1\]: got \[0\.5, 1\.0\]") as info:
        MultisineReference(((0.1,), (0.5, 1.0)), ((1.0,), (1.0, 2.0)), offset=(0.0, 0.1))
    assert "π/2" in str(info.value)
    assert "fallen" in str(info.value)
    MultisineReference(((0.1,), (0.5, 0.9)), ((1.0,), (1.0, 2.0)), offset=(0.0, 0.1))  # 1.5 < π/2


def test_the_paper_reference_is_packed_and_sampled_as_before() -> None:
    packed = PAPER_REFERENCE.as_array()
    expected = np.array([math.pi / 15, math.pi / 10, 1.0, 1.0, 0.0, math.pi / 2, 0.0, 0.0])
    assert packed.dtype == np.float64
    assert packed.tobytes() == expected.tobytes()
    for Ts, n in ((1e-3, 20_000), (4e-3, 250), (0.0123, 77)):
        table = PAPER_REFERENCE.samples(Ts, n)
        assert table.tobytes() == _reference_table(packed, Ts, n).tobytes()
        r = np.empty(6)
        for k in (0, 1, n // 2, n):
            evaluate_reference(k * Ts, packed, r)  # the loop of the simulator before tables
            assert table[k].tobytes() == r.tobytes()
    settings = SimulationSettings(T=1.0, Ts=1e-3)
    assert _reference_samples(PAPER_REFERENCE, settings).tobytes() == (
        _reference_table(packed, 1e-3, settings.n_steps).tobytes()
    )


def test_a_multisine_never_packs_like_a_sinusoid() -> None:
    smallest = MultisineReference(((0.1,), (0.1,)), ((1.0,), (1.0,)))
    assert smallest.as_array().size == 11 != PAPER_REFERENCE.as_array().size
    assert smallest.as_array()[0] == -2.0
    assert EXCITING_REFERENCE.as_array().size == 5 + 3 * 6
    # same numbers as a sinusoid: another type, another cache entry, other samples' bits
    single = MultisineReference(((0.1,), (0.2,)), ((1.0,), (2.0,)), ((0.3,), (0.4,)), (0.5, 0.6))
    sinusoid = SinusoidalReference((0.1, 0.2), (1.0, 2.0), (0.3, 0.4), (0.5, 0.6))
    np.testing.assert_allclose(single(0.7), sinusoid(0.7), rtol=0, atol=1e-15)
    settings = SimulationSettings(T=0.5, Ts=1e-3)
    assert _reference_samples(single, settings) is not _reference_samples(sinusoid, settings)


IDS_TEXT = """
[study]
name = "ref-ids"
seed = 3

[[controllers]]
name = "lqr"

[simulation]
T = 1.0
Ts = 0.001
{reference}
[axes]
initial_angles = [[0.2, 0.2], [0.1, -0.1]]
"""
PAPER_RUN_IDS = ["cdccb191d4498e48", "e88ee7e624072b09"]
"""The run ids of IDS_TEXT before the multisine reference existed (commit 32b7b4a)."""


def _config(reference: str = ""):  # type: ignore[no-untyped-def]
    return parse_config(IDS_TEXT.format(reference=reference), file="ids.toml")


def test_run_ids_of_the_paper_reference_are_unchanged_and_the_exciting_ones_differ() -> None:
    for line in ("", 'reference = "paper"\n', "reference = { omega = [1, 1] }\n"):
        assert [s.run_id for s in expand_runs(_config(line))] == PAPER_RUN_IDS
    exciting = [s.run_id for s in expand_runs(_config('reference = "exciting"\n'))]
    assert len(set(exciting)) == 2
    assert set(exciting).isdisjoint(PAPER_RUN_IDS)
    assert expand_runs(_config('reference = "exciting"\n'))[0].reference is EXCITING_REFERENCE


def test_configs_select_the_exciting_reference_or_build_a_multisine() -> None:
    assert _config('reference = "exciting"\n').simulation.reference is EXCITING_REFERENCE
    docs_example = "reference = { amplitude = [[0.2, 0.05], [0.1]], omega = [[0.8, 3.1], [1.3]] }\n"
    built = _config(docs_example).simulation.reference
    assert built == MultisineReference(((0.2, 0.05), (0.1,)), ((0.8, 3.1), (1.3,)))
    assert built.phase == ((0.0, 0.0), (0.0,))
    assert built.offset == (0.0, 0.0)
    full = _config(
        "reference = { amplitude = [[0.1], [0.2, 0.1]], omega = [[2], [1, 3]], "
        "phase = [[0.5], [0, 1]], offset = [0.1, -0.2] }\n"
    ).simulation.reference
    assert full == MultisineReference(
        ((0.1,), (0.2, 0.1)), ((2,), (1, 3)), ((0.5,), (0, 1)), (0.1, -0.2)
    )
    # a table of pairs of numbers stays a sinusoid
    sinusoid = _config("reference = { amplitude = [0.1, 0.2] }\n").simulation.reference
    assert isinstance(sinusoid, SinusoidalReference)
    assert sinusoid.omega == (1.0, 1.0)
    assert expand_runs(_config(docs_example))[0].reference == built


@pytest.mark.parametrize(
    ("table", "field", "value"),
    [
        ("{ amplitude = [[0.1], [0.1]] }", "simulation.reference.omega", "missing"),
        ("{ omega = [[1.0], [1.0]] }", "simulation.reference.amplitude", "missing"),
        (
            "{ amplitude = [[0.1], [0.1]], omega = [[1.0], [-1.0]] }",
            "simulation.reference.omega[1][0]",
            "-1.0",
        ),
        (
            "{ amplitude = [[0.1, 0.2], [0.1]], omega = [[1.0], [1.0]] }",
            "simulation.reference.omega[0]",
            "[1.0]",
        ),
        (
            "{ amplitude = [[0.1], [0.1]], omega = [[1.0], [1.0]], phase = [[0.0], [0.0, 1.0]] }",
            "simulation.reference.phase[1]",
            "[0.0, 1.0]",
        ),
        (
            "{ amplitude = [[0.1], [0.1]], omega = [1.0, 1.0] }",
            "simulation.reference.omega[0]",
            "1.0",
        ),
        (
            "{ amplitude = [[0.1], []], omega = [[1.0], []] }",
            "simulation.reference.amplitude[1]",
            "[]",
        ),
        (
            "{ amplitude = [[0.1], [0.1], [0.1]], omega = [[1.0], [1.0]] }",
            "simulation.reference.amplitude",
            "[[0.1], [0.1], [0.1]]",
        ),
        (
            '{ amplitude = [[0.1], ["x"]], omega = [[1.0], [1.0]] }',
            "simulation.reference.amplitude[1][0]",
            "'x'",
        ),
        (
            "{ amplitude = [[0.1], [1.0, 0.6]], omega = [[1.0], [1.0, 2.0]] }",
            "simulation.reference.amplitude[1]",
            "[1.0, 0.6]",
        ),
        (
            "{ amplitude = [[0.1], [0.1]], omega = [[1.0], [1.0]], offset = [1.5, 0] }",
            "simulation.reference.amplitude[0]",
            "[0.1]",
        ),
        ('"excited"', "simulation.reference", "'excited'"),
    ],
)
def test_bad_multisine_tables_name_the_field_and_the_value(
    table: str, field: str, value: str
) -> None:
    with pytest.raises(ConfigError) as info:
        _config(f"reference = {table}\n")
    message = str(info.value)
    assert info.value.field == field, message
    assert f": {field}: " in message, message
    assert value in message, message
    assert "expected" in message, message
    if "Σ" in message:  # the two cases beyond the pendulum's range say so
        assert "π/2" in message, message
        assert "fallen" in message, message
        assert ("1.5" in table) or ("[1.0, 0.6]" in table), message


def test_simulating_the_exciting_reference_is_repeatable() -> None:
    settings = SimulationSettings(T=3.0, Ts=1e-3)
    runs = [
        simulate(make_controller("lqr"), settings=settings, reference=EXCITING_REFERENCE)
        for _ in range(2)
    ]
    first, second = runs
    assert first.success, first.message
    assert first.reference.tobytes() == EXCITING_REFERENCE.samples(1e-3, 3000).tobytes()
    for name in ("states", "inputs", "reference", "carriage"):
        assert getattr(first, name).tobytes() == getattr(second, name).tobytes(), name
    # past the initial transient the LQR tracks the multisine (to a few hundredths of a rad)
    assert np.abs(first.errors[1000:]).max() < 0.1


def test_the_report_writes_a_multisine_as_a_sum() -> None:
    record = json_safe(EXCITING_REFERENCE)
    texts = [
        reference_text(i + 1, *(record[k][i] for k in ("amplitude", "omega", "phase", "offset")))
        for i in (0, 1)
    ]
    assert texts == [
        "q_d1(t) = 0.16 sin(0.7 t) + 0.1 sin(1.9 t + π/3) + 0.07 sin(3.7 t + 2π/3) rad",
        "q_d2(t) = 0.15 sin(0.9 t + π/2) + 0.09 sin(2.3 t + 5π/6) + 0.06 sin(4.3 t + π/6) rad",
    ]
    record = json_safe(TWO)
    constant = format(0.05 + 0.03 * math.sin(0.7), ".3g")  # the ω = 0 term joins the offset
    text = reference_text(1, *(record[k][0] for k in ("amplitude", "omega", "phase", "offset")))
    assert text == f"q_d1(t) = 0.2 sin(0.8 t + 0.4) − 0.05 sin(3.1 t − 1) + {constant} rad"


def test_the_python_control_closed_loop_takes_a_multisine() -> None:
    from study.sim.interop import closed_loop_response, reference_nlsys

    system = reference_nlsys(EXCITING_REFERENCE)
    np.testing.assert_array_equal(system.output(1.3, [], []), EXCITING_REFERENCE(1.3))
    T = 1.0
    response = closed_loop_response(
        make_controller("lqr"), x0=(0.2, 0.2, 0, 0), T=T, reference=EXCITING_REFERENCE, n_points=11
    )
    sampled = simulate(
        make_controller("lqr"),
        x0=(0.2, 0.2, 0, 0),
        settings=SimulationSettings(T=T, Ts=1e-4),
        reference=EXCITING_REFERENCE,
    )
    # the continuous loop and the 0.1 ms sampled one agree to the hold's O(Ts)
    gap = np.abs(response.outputs[0:2].T - sampled.states[::1000, 0:2]).max()
    assert np.all(np.isfinite(response.outputs))
    assert gap < 1e-3, gap
