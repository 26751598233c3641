"""A real sensor: measurement delay, encoder quantisation and a derived-rate estimate.

At sample t_k = k Ts the controller reads, in this order:

1. **Delay.** The true state at t_k − δ, δ = (m + φ) Ts with m whole samples and
   0 ≤ φ < 1 a fraction: x(t_{k−m}) when φ = 0, else the linear interpolation
   (1 − φ) x(t_{k−m}) + φ x(t_{k−m−1}) of the recorded samples; before t = 0 the sensor
   reads x(0). A delay within 10⁻⁹ samples of a whole number of samples is that number.
2. **Noise.** The measurement noise of the scenario (``noise_q``, ``noise_qdot``) at sample k,
   as without a sensor model.
3. **Quantisation.** With ``counts`` > 0, every angle (a state whose noise channel is
   ``"angle"``) is rounded to the encoder's grid, q̃ = Δ round(q / Δ), Δ = 2π / counts
   (rad per count).
4. **Rate estimate.** With ``rate = "difference"`` the rates are not measured: each rate is a
   first-order low-pass filtered backward difference of its measured angle,

       ŵ_k = ŵ_{k−1} + α ((q̃_k − q̃_{k−1}) / Ts − ŵ_{k−1}),   α = 1 − exp(−2π f_c Ts),

   f_c the filter's cut-off in Hz (``inf``: the raw difference, α = 1), started at ŵ₀ = 0
   with q̃_{−1} = q̃_0 (the studies start at rest). The rate noise ``noise_qdot`` is then not
   added (no rate sensor); the angle noise reaches the estimate through the difference.
   With ``rate = "measured"`` (default) the rates are read like the angles.

Every step is a pure function of the config, the noise seed and the sample index, so a run
is the same on every backend. A :class:`Sensor` with no delay, no quantisation and measured
rates is the ideal sensor (:attr:`Sensor.active` is False) and the simulator then measures
as before, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from afsmc.validation import FieldError, is_number

__all__ = ["IDEAL_SENSOR", "RATE_ESTIMATES", "SENSOR_KEYS", "Sensor", "SensorError"]

SENSOR_KEYS = ("label", "delay", "counts", "rate", "rate_cutoff")
"""The keys of a sensor table in a study config."""
RATE_ESTIMATES = ("measured", "difference")
"""How the rates are obtained: measured, or a filtered difference of the measured angles."""
DEFAULT_RATE_CUTOFF = 100.0
"""Default cut-off f_c of the rate estimate's low-pass, Hz."""
MAX_DELAY = 1.0
"""Largest measurement delay accepted, s."""
MAX_COUNTS = 2**40
"""Largest encoder resolution accepted, counts per revolution."""


class SensorError(FieldError):
    """A sensor field is invalid (:class:`~afsmc.validation.FieldError`: owner, field, value and
    what was expected).

    Parameters
    ----------
    owner : str
        What holds the field, e.g. ``"axes.sensor[1]"`` (the sensor's ``owner``).
    field : str
        The invalid field, e.g. ``"delay"``.
    value : Any
        The value given.
    expected : str
        What the field should have held.
    """


@dataclass(frozen=True)
class Sensor:
    """Delay, encoder quantisation and rate estimation of the measurement (module docstring).

    Parameters
    ----------
    delay : float
        δ ≥ 0, s (default 0), at most :data:`MAX_DELAY`.
    counts : int
        Encoder counts per revolution of each angle, 0 (default) for no quantisation.
    rate : str
        ``"measured"`` (default) or ``"difference"`` (the filtered difference estimate).
    rate_cutoff : float
        f_c > 0 of the estimate's low-pass, Hz (default :data:`DEFAULT_RATE_CUTOFF`; ``inf``
        for the raw difference). Read only with ``rate = "difference"``.
    label : str, optional
        Name in tables and figures; default :meth:`describe`.
    owner : str
        Prefix of the validation errors (e.g. ``"axes.sensor[1]"``); not part of the value.

    Raises
    ------
    SensorError
        If a field is out of its range (a :class:`ValueError` naming the field, the value and
        what was expected).
    """

    delay: float = 0.0
    counts: int = 0
    rate: str = "measured"
    rate_cutoff: float = DEFAULT_RATE_CUTOFF
    label: str = "ideal"

    def __init__(
        self,
        delay: Any = 0.0,
        counts: Any = 0,
        rate: Any = "measured",
        rate_cutoff: Any = DEFAULT_RATE_CUTOFF,
        label: str | None = None,
        *,
        owner: str = "sensor",
    ) -> None:
        set_ = object.__setattr__
        if not (is_number(delay) and math.isfinite(delay) and 0 <= delay <= MAX_DELAY):
            raise SensorError(owner, "delay", delay, f"a number in [0, {MAX_DELAY:g}] (s)")
        set_(self, "delay", float(delay))
        if isinstance(counts, bool) or not isinstance(counts, int) or not 0 <= counts <= MAX_COUNTS:
            raise SensorError(
                owner, "counts", counts, "an int ≥ 0 (encoder counts per revolution; 0: none)"
            )
        set_(self, "counts", int(counts))
        if rate not in RATE_ESTIMATES:
            raise SensorError(owner, "rate", rate, f"one of {', '.join(map(repr, RATE_ESTIMATES))}")
        set_(self, "rate", rate)
        if not (is_number(rate_cutoff) and not math.isnan(rate_cutoff) and rate_cutoff > 0):
            raise SensorError(owner, "rate_cutoff", rate_cutoff, "a number > 0 (Hz; inf: none)")
        set_(self, "rate_cutoff", float(rate_cutoff))
        if label is not None and not (isinstance(label, str) and label.strip()):
            raise SensorError(owner, "label", label, "a non-empty string")
        set_(self, "label", label if label is not None else self.describe())

    @property
    def active(self) -> bool:
        """True when the sensor delays, quantises or estimates (else the ideal path runs)."""
        return self.delay > 0 or self.counts > 0 or self.rate != "measured"

    @property
    def estimated(self) -> bool:
        """True when the rates are the filtered-difference estimate, not measured."""
        return self.rate == "difference"

    @property
    def quantum(self) -> float:
        """Δ = 2π / counts, rad per count (0 without quantisation)."""
        return 2.0 * math.pi / self.counts if self.counts else 0.0

    def delay_samples(self, Ts: float) -> tuple[int, float]:
        """(m, φ): δ / Ts split into whole samples and a fraction in [0, 1).

        Parameters
        ----------
        Ts : float
            Sample period, s.

        Returns
        -------
        tuple of (int, float)
            A ratio within 10⁻⁹ of a whole number is that number with φ = 0.
        """
        ratio = self.delay / Ts
        whole = round(ratio)
        if abs(ratio - whole) <= 1e-9:
            return int(whole), 0.0
        return math.floor(ratio), ratio - math.floor(ratio)

    def filter_gain(self, Ts: float) -> float:
        """α = 1 − exp(−2π f_c Ts) of the rate estimate (1 for ``rate_cutoff = inf``)."""
        if not math.isfinite(self.rate_cutoff):
            return 1.0
        return -math.expm1(-2.0 * math.pi * self.rate_cutoff * Ts)

    def as_array(self, Ts: float) -> np.ndarray:
        """The packed vector (m, φ, Δ, α, estimated) the simulator reads at sample period Ts."""
        whole, fraction = self.delay_samples(Ts)
        return np.array(
            [whole, fraction, self.quantum, self.filter_gain(Ts), float(self.estimated)],
            dtype=np.float64,
        )

    def describe(self) -> str:
        """The sensor in words, e.g. ``"5 ms, 4096 counts, rate diff 100 Hz"``; ``"ideal"``."""
        if not self.active:
            return "ideal"
        parts = []
        if self.delay > 0:
            parts.append(f"{self.delay * 1e3:g} ms")
        if self.counts:
            parts.append(f"{self.counts} counts")
        if self.estimated:
            parts.append(f"rate diff {self.rate_cutoff:g} Hz")
        return ", ".join(parts)

    def columns(self) -> dict[str, Any]:
        """The metrics-table columns: label, delay, counts, rate estimate and its cut-off (the
        declared one also when the rates are measured and it is not read: a scenario column is
        a pairing key, and NaN never equals NaN)."""
        return {
            "sensor": self.label,
            "delay": self.delay,
            "encoder_counts": self.counts,
            "rate_estimate": self.rate,
            "rate_cutoff": self.rate_cutoff,  # never NaN: the columns are pairing keys
        }

    def spec(self) -> dict[str, Any]:
        """The sensor as plain JSON data (the run-id spec, the manifest)."""
        spec: dict[str, Any] = {"label": self.label, "delay": self.delay, "counts": self.counts}
        spec["rate"] = self.rate
        if self.estimated:
            spec["rate_cutoff"] = self.rate_cutoff if math.isfinite(self.rate_cutoff) else "inf"
        return spec


IDEAL_SENSOR = Sensor(label="ideal")
"""The ideal sensor: no delay, no quantisation, measured rates (the default of every scenario)."""
