"""Reference (paper §6) and disturbance signals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afsmc.signals import disturbances
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.random_signals import counter_normal
from afsmc.signals.reference import PAPER_REFERENCE, SinusoidalReference


def test_paper_reference_is_the_printed_one():
    for t in np.linspace(0, 20, 41):
        r = PAPER_REFERENCE(t)
        assert r[0] == pytest.approx(math.pi / 15 * math.sin(t), abs=1e-15)
        assert r[1] == pytest.approx(
            math.pi / 15 * math.cos(t) + math.pi / 30 * math.cos(t), abs=1e-14
        )


def test_reference_derivatives_are_exact():
    ref = SinusoidalReference(
        amplitude=(0.3, 0.1), omega=(2.0, 0.5), phase=(0.1, 1.0), offset=(0.05, -0.02)
    )
    h = 1e-6
    for t in (0.3, 4.0, 11.1):
        r, rp, rm = ref(t), ref(t + h), ref(t - h)
        np.testing.assert_allclose(r[2:4], (rp[:2] - rm[:2]) / (2 * h), rtol=1e-7)
        np.testing.assert_allclose(r[4:6], (rp[2:4] - rm[2:4]) / (2 * h), rtol=1e-6)


@pytest.mark.parametrize(
    ("spec", "t", "expected"),
    [
        ({"kind": "none"}, 3.0, (0, 0)),
        ({"kind": "constant", "amplitude": (0.1, -0.2)}, 3.0, (0.1, -0.2)),
        ({"kind": "step", "amplitude": 0.2, "t_on": 5.0}, 4.999, (0, 0)),
        ({"kind": "step", "amplitude": 0.2, "t_on": 5.0}, 5.0, (0.2, 0.2)),
        ({"kind": "sinusoid", "amplitude": 0.1, "frequency": 0.25}, 1.0, (0.1, 0.1)),
        ({"kind": "impulse", "amplitude": 2.0, "t_on": 1.0, "width": 0.05}, 1.02, (2, 2)),
        ({"kind": "impulse", "amplitude": 2.0, "t_on": 1.0, "width": 0.05}, 1.06, (0, 0)),
    ],
)
def test_disturbance_values(spec, t, expected):
    np.testing.assert_allclose(Disturbance(**spec)(t), expected, atol=1e-15)


def test_band_limited_noise_has_its_rms_and_band_and_depends_only_on_seed():
    d = Disturbance(kind="noise", amplitude=(0.2, 0.1), cutoff=5.0, seed=11, components=64)
    t = np.arange(0, 200, 0.01)
    x = np.array([d(ti) for ti in t])
    np.testing.assert_allclose(np.sqrt(np.mean(x**2, axis=0)), [0.2, 0.1], rtol=0.1)
    spectrum = np.abs(np.fft.rfft(x[:, 0])) ** 2
    freqs = np.fft.rfftfreq(len(t), 0.01)
    assert spectrum[freqs > 5.5].sum() < 1e-3 * spectrum.sum()
    again = Disturbance(kind="noise", amplitude=(0.2, 0.1), cutoff=5.0, seed=11)
    assert np.array_equal(again(3.3), d(3.3))
    other = Disturbance(kind="noise", amplitude=(0.2, 0.1), cutoff=5.0, seed=12)
    assert not np.array_equal(other(3.3), d(3.3))


def test_counter_noise_is_standard_normal_and_a_pure_function():
    z = np.array([counter_normal(3, k, 0) for k in range(20000)])
    assert abs(z.mean()) < 0.03
    assert abs(z.std() - 1) < 0.03
    assert counter_normal(3, 17, 0) == z[17]
    assert counter_normal(4, 17, 0) != z[17]


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"kind": "gust"}, "kind"),
        ({"kind": "sinusoid", "amplitude": 1}, "frequency"),
        ({"kind": "impulse", "amplitude": 1}, "width"),
        ({"kind": "noise"}, "cutoff"),
        ({"kind": "step", "t_on": -1}, "t_on"),
        ({"kind": "constant", "amplitude": "big"}, "amplitude"),
    ],
)
def test_bad_disturbances_are_named(spec, field):
    with pytest.raises(ValueError, match=f"disturbance.{field}"):
        Disturbance(**spec)


@pytest.mark.parametrize("field", ["t_on", "width", "frequency", "phase", "cutoff"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "1", True])
def test_every_float_parameter_of_a_disturbance_must_be_finite(field, value):
    """phase was never checked: ``phase=nan`` gave d(t) = (nan, nan)."""
    with pytest.raises(ValueError, match=f"disturbance.{field}: got .*, expected a finite number"):
        Disturbance(**{"kind": "sinusoid", "amplitude": 1.0, "frequency": 1.0, field: value})


def test_a_negative_or_numpy_phase_is_a_phase():
    d = Disturbance(kind="sinusoid", amplitude=1.0, frequency=0.25, phase=np.float64(-math.pi))
    np.testing.assert_allclose(d(1.0), (-1.0, -1.0), atol=1e-15)


def test_noise_frequencies_are_drawn_from_zero_to_cutoff_as_documented():
    """The module table says f_k ~ U[0, cutoff), φ ~ U[0, 2π); the stored draws must not move."""
    d = Disturbance(kind="noise", amplitude=0.1, cutoff=5.0, seed=11, components=4)
    packed = d.as_array()
    header = packed.size - 3 * 4
    freqs, phases = packed[header : header + 4], packed[header + 4 :]
    rng = np.random.Generator(np.random.PCG64(11))
    np.testing.assert_array_equal(freqs, rng.uniform(0.0, 5.0, 4))
    np.testing.assert_array_equal(phases, rng.uniform(0.0, 2.0 * math.pi, (2, 4)).ravel())
    assert np.all((freqs >= 0) & (freqs < 5.0))
    assert np.all((phases >= 0) & (phases < 2.0 * math.pi))
    assert "U[0, cutoff)" in disturbances.__doc__
    assert "U(0, cutoff]" not in disturbances.__doc__


def test_unknown_disturbance_key_is_named():
    with pytest.raises(ValueError, match="amplitud"):
        Disturbance.from_mapping({"kind": "constant", "amplitud": 1.0})
